"""MuJoCo backend against closed forms and the static load split (skipped without mujoco)."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import SimulationError
from skidsteer.physics.loads import static_loads
from skidsteer.vehicle import STANDARD_GRAVITY, ParameterError
from skidsteer.views.export import ContactSettings

mujoco = pytest.importorskip("mujoco")

from skidsteer.backends.mujoco import STATE_NAMES, simulate_mujoco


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
    # body x across the slope: roll is the slope angle plus the tyres' (export.suspension_slides):
    # the downhill (left) wheels carry more and sink (N_downhill − N_uphill)/k_t deeper across
    # the track, 2.1 mrad. 0.5 mrad: MuJoCo's own contacts sink by 0.3 mm under their load as
    # well (0.1 mm more downhill, 0.3 mrad); a rigid tyre (the 2.1 mrad missing) would fail.
    from skidsteer.physics.loads import tyre_spring

    n = np.array(static_loads(p3at, plane, math.pi / 2))
    tyre_roll = (n[0] + n[2] - n[1] - n[3]) / 2 / tyre_spring(p3at.mass.mass)[0] / p3at.geometry.track
    assert abs(tr.pose[0, 3]) == pytest.approx(plane.slope + tyre_roll, abs=5e-4)
    # vx integrates to the distance travelled along the heading (forward, to plane +y)
    assert tr.plane_xy[-1, 1] - tr.plane_xy[0, 1] == pytest.approx(
        np.trapezoid(tr.velocity[:, 0], tr.t), rel=0.02)


@pytest.mark.parametrize("drive", ["motor", "envelope"])
def test_prescribed_speed_is_ideal_and_hold_reports_the_holding_torque(p3at, drive):
    speeds = ss.PrescribedSpeed.constant(0.3, 0.3)
    tr = simulate_mujoco(p3at, inputs=speeds, duration=1.0, drive=drive)
    w = np.array([tr.outputs[f"w{k}"][-1] for k in range(1, 5)])
    # 0.1 %: the wheel angles follow their targets through a stiff lock (2 ms), which leaves
    # no steady speed error; a servo's τ/kv error or a torque limit would show here.
    assert w * p3at.geometry.wheel_radius == pytest.approx(0.3, rel=1e-3)
    # 1 %: the body rolls at the rim speed less the contacts' sinkage (0.47 mm of 107.5 mm on
    # the tyre joints' light wheels, 0.44 %) and their soft slip: measured −0.77 %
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


def test_motor_drive_plateau_is_the_dc_motors(p3at):
    # drive="motor": a 10 N·m command through the slip model's DC motor. On the flat the
    # speed settles where each side's torque balances its rolling resistance,
    # τ = fr (m g / 2) r, and the battery-limited current i = (V − Kt G ω)/R gives that τ:
    # ω = (V − τ R / (n Kt G)) / (Kt G).
    tr = simulate_mujoco(p3at, inputs=ss.ConstantTorque(10.0, 10.0), duration=5.0)
    mo, r = p3at.motor, p3at.geometry.wheel_radius
    ktg = mo.torque_constant * mo.gear_ratio
    tau = p3at.tyre.rolling_resistance * p3at.weight / 2 * r
    omega = (mo.battery_voltage - tau * mo.winding_resistance / (mo.motors_per_side * ktg)) / ktg
    # 0.5 %: the approach is exponential (J_eff R/(n (Kt G)²) ≈ 0.5 s), e^{-10} is gone by 5 s;
    # the rest is contact sinkage (0.3 %) and the soft rolling-resistance sign.
    assert tr.outputs["w1"][-1] == pytest.approx(omega, rel=0.005)
    assert tr.outputs["tau_left"][-1] == pytest.approx(tau, rel=0.05)  # 5 %: sinkage of N, r
    assert tr.outputs["current_left"][-1] == pytest.approx(tau / (mo.motors_per_side * ktg),
                                                           rel=0.05)
    assert tr.settings["drive"].startswith("DC motor")


def test_pi_speed_command_tracks_without_steady_error(p3at):
    # SpeedCommand (mode "pid"): the PI loop's integral removes the steady error that rolling
    # resistance would leave a P controller (τ_rr / kp = 0.19 N·m / 20 = 9.6 mm/s).
    tr = simulate_mujoco(p3at, inputs=ss.SpeedCommand.constant(0.4, 0.4), duration=3.0)
    rim = tr.outputs["w1"][-1] * p3at.geometry.wheel_radius
    # 1 mm/s: a tenth of the P-only error; the integral time 0.33 s has settled 9 times over
    assert rim == pytest.approx(0.4, abs=1e-3)
    assert np.isfinite(tr.outputs["current_left"]).all()


def test_straight_run_agrees_with_slip_model(p3at):
    # Like-for-like: the same DC motor, the same side inertia J (armature), the same rolling
    # resistance. Straight, the friction law hardly matters (small slip), so the MuJoCo and
    # slip runs must cover the same distance.
    mj = simulate_mujoco(p3at, "straight")
    sl = ss.simulate(p3at, "straight", model="slip")
    # 1 %: what separates them is MuJoCo's 0.3 mm contact sinkage (rolling radius −0.3 %),
    # its pitching start and its soft friction; without the armature MuJoCo's spin-up is 10 %
    # lighter and the envelope drive would run to another plateau.
    assert mj.distance() == pytest.approx(sl.distance(), rel=0.01)


def test_armature_makes_side_inertia_the_vehicles(p3at):
    # MuJoCo's own mass matrix: a side's two chained hinges together rotate with J.
    from skidsteer.views.export import WHEEL_NAMES, to_mjcf, wheel_armature

    model = mujoco.MjModel.from_xml_string(to_mjcf(p3at))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    dof = [model.joint(n).dofadr[0] for n in WHEEL_NAMES]
    assert full[dof[0], dof[0]] + full[dof[2], dof[2]] == pytest.approx(
        p3at.motor.side_inertia, rel=1e-9)
    assert wheel_armature(p3at) > 0
    with pytest.raises(ParameterError, match="side_inertia"):
        wheel_armature(p3at.with_changes(**{"motor.side_inertia": 0.001}))


def test_huge_torque_limit_raises_and_leaves_no_log(p3at, tmp_path, monkeypatch, capfd):
    # issue 14 item 16: MuJoCo's "Nan, Inf or huge value" warning (here on a 1e27 N·m control
    # from a 1e30 N·m envelope past its no-load speed) must end the run, quietly.
    monkeypatch.chdir(tmp_path)
    # the vehicle file now refuses a stall torque past 100 m g r (issue 25); the backend's
    # own guard is tested past that bound
    monkeypatch.setattr("skidsteer.vehicle.params.MAX_TORQUE_WEIGHTS", math.inf)
    wild = p3at.with_changes(**{"drive.max_side_torque": 1e30})
    with pytest.raises(SimulationError, match="huge value"):
        simulate_mujoco(wild, "curve", drive="envelope")
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert mujoco.get_mju_user_warning() is None  # the handler was restored


def test_drive_choice_is_checked(p3at):
    with pytest.raises(ParameterError, match="drive"):
        simulate_mujoco(p3at, "straight", drive="magic")
    with pytest.raises(ParameterError, match="PI"):
        simulate_mujoco(p3at, inputs=ss.SpeedCommand.constant(0.3, 0.3), duration=1,
                        drive="envelope")
    bare = ss.vehicle.from_dict({k: v for k, v in ss.vehicle.to_dict(p3at).items()
                                 if k != "motor"})
    with pytest.raises(ParameterError, match="motor"):
        simulate_mujoco(bare, "straight")
    assert simulate_mujoco(bare, "straight", drive="envelope", duration=0.1).settings[
        "armature"] == 0


@pytest.mark.parametrize("slope_deg", [0.0, 10.0])
@pytest.mark.parametrize("inputs", [ss.Hold(), ss.ConstantTorque(0.0, 0.0)],
                         ids=["held", "free"])
def test_energy_never_rises_with_the_drive_off(p3at, slope_deg, inputs):
    # Sliding (wheels held) or rolling freely while yawing, from a push: friction and rolling
    # resistance can only take energy out. Counted: MuJoCo's kinetic energy (chassis, wheels,
    # armature = rotor spin) + gravity's potential + the soft contacts' elastic energy.
    # Integrated by RK4, not the documented implicitfast: on its tyres (export.suspension_slides)
    # the held robot on 10° rocks back after braking until its front wheels leave the ground,
    # and at each landing the first-order integrators gain energy in proportion to the step
    # (implicitfast: 74 mJ in 10 ms at 1 ms, 46 mJ at 0.5 ms, 22 mJ at 0.25 ms; RK4 at 1 ms:
    # 6 mJ; rigid wheels at 1 ms: 0.1 mJ), an error of the integration, not a source in the
    # model, which is what this test is about.
    init = ss.InitialState(vx=0.5, yaw_rate=0.5)
    tr = simulate_mujoco(p3at, inputs=inputs, duration=2.0, initial=init,
                         terrain=ss.Plane.from_degrees(slope_deg),
                         contact=ContactSettings(integrator="RK4"))
    o = tr.outputs
    energy = o["kinetic_energy"] + o["potential_energy"] + o["contact_energy"]
    # The elastic term is a linear spring's ½ N δ; MuJoCo's contact impedance rises from 0.95
    # to 0.99 over the first millimetre of penetration and its force has a damping part, so
    # the term is uncertain by a few per cent of the stored 0.05–0.1 J: 5 % of the largest
    # stored energy bounds a rise (the worst seen: a held robot rocking back after braking,
    # 4 mJ). A drive doing work, or friction doing positive work, would add joules.
    tol = 0.05 * o["contact_energy"].max()
    assert np.diff(energy).max() <= tol
    assert energy.max() <= energy[0] + 1e-6  # never above the start, to round-off
    assert energy[-1] < energy[0] - 1.0  # and it really dissipated (4–5 J of push)


def test_steady_turns_agree_with_slip_friction_circle(p3at):
    # issue 9: MuJoCo and slip (friction circle) agree on steady yaw rate and radius within
    # 10 % over speed ratios; three ratios (spin-ish, inner wheel stopped, wide) on short runs.
    from skidsteer.workflows.compare import steady_turns

    rows = steady_turns(p3at, (-0.5, 0.0, 3.0), duration=3.0, discard=1.5)
    for row in rows:
        assert row.unsteady < 0.02 * abs(row.yaw_rate["slip"])  # the kept part is steady
        # 10 %: the agreement claim (measured: under 3 %)
        assert abs(row.yaw_rate_error) < 0.10
        assert abs(row.radius_error) < 0.10
        for k in ("slip", "mujoco"):  # both carry the weight
            assert row.loads[k].sum() == pytest.approx(p3at.weight, rel=0.01)


def test_sensitivity_band_brackets_the_documented_run(p3at):
    import dataclasses

    from skidsteer.scenarios import resolve
    from skidsteer.workflows.compare import BAND_VARIANTS, sensitivity_band

    sc = dataclasses.replace(resolve("curve"), duration=1.5)  # short: the test stays fast
    band = sensitivity_band(p3at, sc)
    assert tuple(band.values["distance"]) == BAND_VARIANTS
    for q, per in band.values.items():
        lo, hi = band.band(q)
        assert lo <= per["documented"] <= hi
        # 10 %: settings moved by 2× must not move an answer by a tenth (docs/mujoco.md
        # reports 2–5 % on the full curve); an unconverged setting would move it more
        assert hi - lo < 0.10 * abs(per["documented"])
    assert "timestep/2" in band.format_report()


def test_rollout_baseline_runs_the_default_model_in_c(p3at):
    from skidsteer.backends.mujoco import rollout_baseline

    res = rollout_baseline(p3at, side_torques=(2.0, 2.0), n_steps=500, nbatch=2)
    assert res.timestep == pytest.approx(0.002)  # MuJoCo's default step
    assert res.states.shape[0] == 2 and np.isfinite(res.states).all()
    assert res.wall_time > 0
    # 1 s of 2 N·m a side from rest: the robot rolls forward (+x; state: time, then qpos)
    assert res.states[0, 1] > 0.05
    assert res.states[0] == pytest.approx(res.states[1])  # identical copies
    with pytest.raises(ParameterError, match="n_steps"):
        rollout_baseline(p3at, n_steps=0)


def test_compare_runs_slip_with_mujocos_isotropic_friction(p3at):
    """Like for like: the analytic side of compare(model='slip') has the friction circle
    (MuJoCo's isotropic cone), not the preset's anisotropic µ_y = 0.588."""
    import dataclasses

    from skidsteer.scenarios import resolve
    from skidsteer.workflows.compare import compare

    assert p3at.contact.law == "anisotropic"
    res = compare(p3at, dataclasses.replace(resolve("curve"), duration=0.3), model="slip")
    assert res.analytic.vehicle.contact.law == "friction-circle"
    assert "slip, friction-circle" in res.format_report()


def _pi_turn_chi(vehicle, model):
    """χ = ψ̇ t / (v_R − v_L) of a PI-driven turn with the right side stopped (v_L = 0.3 m/s),
    mean over 2-4 s (steady from ~1 s)."""
    cmd = ss.SpeedCommand.constant(0.3, 0.0)
    tr = (simulate_mujoco(vehicle, inputs=cmd, duration=4.0) if model == "mujoco" else
          ss.simulate(vehicle.with_changes(**{"contact.law": "friction-circle"}), inputs=cmd,
                      duration=4.0, model="slip"))
    sel = tr.t >= 2.0
    return float(tr.velocity[sel, 2].mean()) * vehicle.geometry.track / -0.3


def _hop_share(monkeypatch, vehicle, rigid):
    """χ of the PI turn of :func:`_pi_turn_chi` and the share of its steady milliseconds
    (t ≥ 2 s) in which some wheel carries less than 1 N; ``rigid``: without the tyre slide
    joints (export.suspension_slides), the wheels rigid on the chassis as before 2026-12-24."""
    import skidsteer.backends.mujoco as backend
    from skidsteer.views import export

    loads = []
    contact_loads = backend._Stepper._contact_loads

    def record(self, elastic=False):
        out = contact_loads(self, elastic)
        if not elastic:
            loads.append(out.copy())
        return out

    monkeypatch.setattr(backend._Stepper, "_contact_loads", record)
    if rigid:
        monkeypatch.setattr(export, "suspension_slides", lambda v, m: [""] * 4)
    chi = _pi_turn_chi(vehicle, "mujoco")
    monkeypatch.undo()
    steady = np.array(loads)[-2000:]  # the last 2 s at 1 ms
    return chi, float((steady < 1.0).any(axis=1).mean()), steady


def test_mujocos_pi_turn_on_tyres_keeps_the_plane_models_chi(p3at, monkeypatch):
    """The drive in the loop like for like (docs/mujoco.md, "The drive in the loop"): with the
    tyre's radial compliance between wheel and chassis, MuJoCo's PI turn gives slip's χ
    (measured 0.702 against 0.701) and keeps it at 10 J (0.712 / 0.702), and no wheel leaves
    the ground for longer than a millisecond (some wheel carries < 1 N in 12 % of the
    milliseconds, each a lone one; 5th percentile of each wheel's load 75-86 N, means
    81-94 N). On rigid wheels the skidding robot hops: some wheel carries < 1 N in 69 % of the
    milliseconds, every wheel's 5th percentile is 0 N, and χ falls to 0.601. The 3 % bound on
    χ lies between MuJoCo's numerical band (0.699-0.711, < 2 %) and the rigid robot's 14 %;
    the 5th percentile's 50 % of the mean between the tyre's 91-93 % and the rigid robot's 0 %.
    The rigid robot's 30 % and 0.9 χ bounds: below its 69 % and 0.86, above the tyre's 12 %
    and 1.00."""
    heavy = p3at.with_changes(**{"motor.side_inertia": 10 * p3at.motor.side_inertia})
    sl, sl_heavy = _pi_turn_chi(p3at, "slip"), _pi_turn_chi(heavy, "slip")
    mj, _, steady = _hop_share(monkeypatch, p3at, rigid=False)
    mj_heavy = _pi_turn_chi(heavy, "mujoco")
    assert abs(mj - sl) < 0.03 * sl and abs(mj_heavy - sl_heavy) < 0.03 * sl_heavy
    assert (np.percentile(steady, 5, axis=0) > 0.5 * steady.mean(axis=0)).all()
    rigid_chi, rigid_hops, _ = _hop_share(monkeypatch, p3at, rigid=True)
    assert rigid_chi < 0.9 * sl and rigid_hops > 0.3


def test_a_sliding_contact_lifts_its_body_in_mujoco():
    """Why MuJoCo's skidding robot hopped on rigid wheels, and why the export has tyre joints
    (docs/mujoco.md, "The drive in the loop"): at the
    documented contact settings a lone sphere (9 kg, µ 0.5) set sliding at 1 m/s on the plane
    rises 0.60 mm above its resting height within 0.1 s (three times its 0.20 mm static
    sinkage), at up to 0.09 m/s; a Coulomb contact would not move it vertically at all. The
    0.5 mm and 0.05 m/s bounds sit between those and zero."""
    cs = ContactSettings()
    contact = (f'condim="3" friction="0.5 0 0" solref="{cs.solref[0]} {cs.solref[1]}" '
               f'solimp="{" ".join(map(str, cs.solimp))}"')
    xml = (f'<mujoco><option timestep="{cs.timestep}" integrator="{cs.integrator}" '
           f'cone="{cs.cone}" impratio="{cs.impratio}" noslip_iterations='
           f'"{cs.noslip_iterations}"/><worldbody><geom type="plane" size="0 0 1" {contact}/>'
           f'<body pos="0 0 0.1"><freejoint/><geom type="sphere" size="0.1" mass="9" '
           f'{contact}/></body></worldbody></mujoco>')
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    for _ in range(300):  # settle onto the contact
        mujoco.mj_step(m, d)
    rest = d.qpos[2]
    d.qvel[:] = 0.0
    d.qvel[0] = 1.0
    z = []
    for _ in range(100):
        mujoco.mj_step(m, d)
        z.append(d.qpos[2])
    assert max(z) - rest > 0.5e-3
    assert np.max(np.abs(np.diff(z))) / cs.timestep > 0.05
    assert 0.1 - rest < 0.5e-3  # at rest it sinks less than the rise
