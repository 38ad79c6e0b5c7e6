"""MuJoCo backend against closed forms and the static load split (skipped without mujoco)."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.export import ContactSettings
from skidsteer.loads import static_loads
from skidsteer.simulate import SimulationError
from skidsteer.vehicle import STANDARD_GRAVITY, ParameterError

mujoco = pytest.importorskip("mujoco")

from skidsteer.mujoco_backend import STATE_NAMES, simulate_mujoco


def _loads(traj, i=-1):
    return np.array([traj.outputs[f"N{k}"][i] for k in range(1, 5)])


def test_straight_run_matches_closed_form(p3at):
    # Envelope drive, speed limit off: constant torque, constant acceleration from rest,
    # m_eff a = 2τ/r − fr m g with m_eff = m + 2 J / r² (each side's rotating inertia J =
    # motor.side_inertia: wheel bodies plus hinge armature, export.wheel_armature).
    vehicle = p3at.with_changes(**{"drive.no_load_speed": math.inf})
    tau, duration = 3.4362, 3.0
    tr = simulate_mujoco(vehicle, inputs=ss.ConstantTorque(tau, tau), duration=duration,
                         drive="envelope")
    m, r = vehicle.mass.mass, vehicle.geometry.wheel_radius
    acc = (2 * tau / r - vehicle.tyre.rolling_resistance * m * STANDARD_GRAVITY) / (
        m + 2 * vehicle.motor.side_inertia / r**2)
    # 1 %: the soft contacts sink by hundredths of a mm (rolling radius r − δ) and slip by a
    # noslip residual; both are far below 1 %, the rotors' missing armature (+10 %) or a
    # rolling resistance on the wrong load would not be.
    assert tr.distance() == pytest.approx(acc * duration**2 / 2, rel=0.01)
    assert abs(tr.plane_xy[-1, 1]) < 1e-3 and abs(tr.heading[-1]) < 1e-3  # symmetric: straight


@pytest.mark.parametrize("slope_deg", [0.0, 10.0])
def test_static_loads_at_rest(p3at, slope_deg):
    plane = ss.Plane.from_degrees(slope_deg)
    tr = simulate_mujoco(p3at, inputs=ss.Hold(), terrain=plane, duration=0.3)
    n = _loads(tr)
    weight_n = p3at.weight * math.cos(plane.slope)
    # 1 %: at rest the contact normal forces balance the weight's normal component; only the
    # solver's residual separates them.
    assert n.sum() == pytest.approx(weight_n, rel=0.01)
    ref = np.array(static_loads(p3at, plane, 0.0))
    # 5 %: front/rear split by moments (statically determinate under left/right symmetry);
    # the chassis pitches slightly on its soft contacts, which shifts the split a little.
    assert n[0] + n[1] == pytest.approx(ref[0] + ref[1], rel=0.05)
    assert n[2] + n[3] == pytest.approx(ref[2] + ref[3], rel=0.05)
    if slope_deg:
        assert n[0] + n[1] < 0.75 * (n[2] + n[3])  # the slope really moved load to the rear


def test_held_robot_holds_below_and_slides_above_friction_angle(p3at):
    # Facing across the slope: facing uphill, this robot tips backwards at the same angle it
    # would slide (b/h = 0.506 = µ), so only across the slope is sliding the first failure.
    friction_angle = math.degrees(math.atan(p3at.tyre.friction_coefficient))  # 26.8°
    across = ss.InitialState(heading=math.pi / 2)
    below = simulate_mujoco(p3at, inputs=ss.Hold(), duration=5.0, initial=across,
                            terrain=ss.Plane.from_degrees(friction_angle - 4))
    # 1 mm in 5 s: the noslip solver removes MuJoCo's soft-contact creep (without it the
    # robot creeps about 0.6 mm/s at 10°); what remains is solver round-off.
    assert np.linalg.norm(below.plane_xy[-1] - below.plane_xy[0]) < 1e-3
    above = simulate_mujoco(p3at, inputs=ss.Hold(), duration=1.0, initial=across,
                            terrain=ss.Plane.from_degrees(friction_angle + 4))
    # sliding: a = g (sin α − µ cos α) = 0.77 m/s² gives 0.38 m in 1 s; 0.1 m is clearly moving
    moved = above.plane_xy[-1] - above.plane_xy[0]
    assert np.linalg.norm(moved) > 0.1
    assert moved[0] < -0.9 * np.linalg.norm(moved)  # straight down the slope (uphill is +x)


def test_states_follow_the_analytic_definitions(p3at):
    # Facing 90° left of uphill on a 10° plane and driving: heading stays about π/2, the world
    # pose lies on the tilted plane, and the plane-frame states are the analytic model's.
    plane = ss.Plane.from_degrees(10.0)
    init = ss.InitialState(x=1.0, y=-0.5, heading=math.pi / 2)
    tr = simulate_mujoco(p3at, inputs=ss.ConstantTorque(2.0, 2.0), terrain=plane,
                         duration=0.5, initial=init, drive="envelope")
    assert tr.model == "mujoco" and tr.state_names == STATE_NAMES
    assert tr.plane_xy[0] == pytest.approx([1.0, -0.5], abs=1e-4)
    assert tr.heading[0] == pytest.approx(math.pi / 2, abs=1e-4)
    height = (tr.pose[:, :3] @ plane.rotation())[:, 2]  # CG height along the plane normal
    assert height == pytest.approx(p3at.geometry.cg_height, abs=1e-3)
    # body x across the slope: roll is the slope angle, pitch about 0 (REP-103 signs)
    assert abs(tr.pose[0, 3]) == pytest.approx(plane.slope, abs=2e-3)
    # vx integrates to the distance travelled along the heading (forward, to plane +y)
    assert tr.plane_xy[-1, 1] - tr.plane_xy[0, 1] == pytest.approx(
        np.trapezoid(tr.velocity[:, 0], tr.t), rel=0.02)


@pytest.mark.parametrize("drive", ["motor", "envelope"])
def test_prescribed_speed_is_ideal_and_hold_reports_the_holding_torque(p3at, drive):
    speeds = ss.drive.PrescribedSpeed.constant(0.3, 0.3)
    tr = simulate_mujoco(p3at, inputs=speeds, duration=1.0, drive=drive)
    w = np.array([tr.outputs[f"w{k}"][-1] for k in range(1, 5)])
    # 0.1 %: the wheel angles follow their targets through a stiff lock (2 ms), which leaves
    # no steady speed error; a servo's τ/kv error or a torque limit would show here.
    assert w * p3at.geometry.wheel_radius == pytest.approx(0.3, rel=1e-3)
    # 1 %: the body rolls at the rim speed less the contacts' sinkage (0.02 mm of 107 mm)
    assert tr.velocity[-1, 0] == pytest.approx(0.3, rel=0.01)
    # held on a 10° slope facing uphill, each side holds half the downhill pull at radius r:
    # τ = m g sin α r / 2 (statics)
    plane = ss.Plane.from_degrees(10.0)
    held = simulate_mujoco(p3at, inputs=ss.Hold(), duration=0.3, terrain=plane, drive=drive)
    tau = p3at.weight * math.sin(plane.slope) * p3at.geometry.wheel_radius / 2
    # 2 %: the soft contacts sink (r − δ) and the support is hyperstatic (rocking); a lock
    # that carried no torque or a wrong sign would be 100 % off.
    assert held.outputs["tau_left"][-1] == pytest.approx(tau, rel=0.02)
    assert held.outputs["tau_right"][-1] == pytest.approx(tau, rel=0.02)


def test_torque_mode_plateau_is_the_envelopes(p3at):
    # Under the DC envelope the speed settles where the delivered torque balances rolling
    # resistance: 2 τ_max (1 − v/v₀)/r = fr m g, so v = v₀ (1 − fr m g r / (2 τ_max)) = 0.919 m/s.
    tr = simulate_mujoco(p3at, inputs=ss.ConstantTorque(10.0, 10.0), duration=6.0,
                         drive="envelope")
    d, r = p3at.drive, p3at.geometry.wheel_radius
    plateau = d.no_load_speed * (1 - p3at.tyre.rolling_resistance * p3at.weight * r
                                 / (2 * d.max_side_torque))
    # 0.5 %: the approach to the plateau is exponential with a ~0.9 s time constant, e^{-6/0.9}
    # leaves 0.1 % of the 0.92 m/s; the rest is contact slip.
    assert tr.velocity[-1, 0] == pytest.approx(plateau, rel=0.005)
    assert tr.outputs["tau_left"][-1] < 0.5 * d.max_side_torque  # the envelope cut the 10 N·m


def test_bad_input(p3at):
    with pytest.raises(ParameterError, match="duration"):
        simulate_mujoco(p3at, inputs=ss.Hold(), duration=-1)
    with pytest.raises(ParameterError, match="output_dt"):
        simulate_mujoco(p3at, inputs=ss.Hold(), duration=1, output_dt=0.0015)
    with pytest.raises(ParameterError, match="inputs"):
        simulate_mujoco(p3at, duration=1)
    with pytest.raises(ParameterError, match="timestep"):
        simulate_mujoco(p3at, inputs=ss.Hold(), duration=1, contact=ContactSettings(timestep=0.5))
    with pytest.raises(ParameterError, match="unknown"):
        simulate_mujoco(p3at, "no-such-scenario")


def test_divergence_raises_simulation_error(p3at):
    # a 1e6 N·m drive with the limits off spins the wheels past any sane speed
    wild = p3at.with_changes(**{"drive.max_side_torque": math.inf,
                                "drive.no_load_speed": math.inf})
    with pytest.raises(SimulationError):
        simulate_mujoco(wild, inputs=ss.ConstantTorque(1e6, 1e6), duration=1.0,
                        contact=ContactSettings(), drive="envelope")
