"""Named regressions of issue 25's stalls: runs that used to exhaust the evaluation cap.

Each runs within a stated evaluation budget; the budgets are a few times what the fixed
code needs (measured on 2026-12-23, in the comments), so a stall (100,000 evaluations and
more before the fix) fails them by orders of magnitude while a small change of step
control does not.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import models as _models
from skidsteer.backends import compiled_method
from skidsteer.cli import main

HAS_NUMBA = importlib.util.find_spec("numba") is not None


@pytest.mark.parametrize("speed", [0.002, -0.002])
def test_slip_slow_prescribed_spin_runs_on_a_stiff_method(p3at, fast_backend, speed):
    """A spin in place at ±2 mm/s of prescribed rim speed: no state sticks every contact
    (the sides' rim speeds differ), so the contacts creep inside the band, a stiff mode
    (time constant ε/(µg)). RK45, the default before, needed 138,854 evaluations for 3 s
    (stalled at 2.16 s at the 100,000 cap); the default is now the stiff method (LSODA,
    compiled ROS34PW2: 476 evaluations). Budget 5,000."""
    inputs = ss.PrescribedSpeed((0.0,), (-speed,), (speed,))
    method = _models.get("slip").method_for("speed", p3at, inputs)
    assert method == "LSODA"
    traj = ss.simulate(p3at, inputs=inputs, duration=3.0, model="slip", backend=fast_backend,
                       max_evaluations=5_000)
    assert traj.settings["method"] in ("LSODA", compiled_method("LSODA"))
    # it turns the way the rims do: yaw rate of the sign of the right rim's speed
    assert math.copysign(1.0, traj.states[-1, 5]) == math.copysign(1.0, speed)


def test_slip_equal_prescribed_speeds_keep_rk45(p3at):
    """Equal prescribed speeds stick exactly (the switch LSODA's Jacobian reuse does not
    survive): RK45 stays their default."""
    inputs = ss.PrescribedSpeed((0.0, 1.0), (0.3, 0.0), (0.3, 0.0))
    assert _models.get("slip").method_for("speed", p3at, inputs) == "RK45"


@pytest.mark.skipif(not HAS_NUMBA, reason="the listing's 8 million evaluations need numba")
@pytest.mark.parametrize("run", ["straight", "curve"])
def test_run_runs_the_listing_as_validate_does(run, capsys):
    """`run straight|curve --model thesis-listing` stalled at 100,000 evaluations (compiled)
    or failed (scipy RK45) while `validate` ran the listing through under Octave's ode45
    rules: the listing's default method is now Octave's ode45 with validate's cap."""
    assert main(["run", run, "--model", "thesis-listing", "--backend", "compiled"]) == 0
    out = capsys.readouterr().out
    assert "final pose" in out



@pytest.mark.skipif(not HAS_NUMBA, reason="the compiled backend needs numba")
@pytest.mark.parametrize("left", [0.0, 0.25, 0.5])
def test_coulomb_from_rest_with_one_side_driven_runs_through(p3at, left):
    """The issue's case: ``coulomb`` from rest with side torques (0–0.5, 6.94) N·m stalled at
    t = 25 µs after 100,000 evaluations: the stuck lateral forces put the front-right contact
    at utilisation 1.01–1.04 and, past it, the smoothed law's forces at slips far inside ε
    were nearly zero, so stick and slide alternated at every step. With the stuck lateral
    forces saturated at the limit inside the band (Karnopp) and blended into the kinetic law
    over it, 1,160–1,256 evaluations (2026-12-23). Budget 5,000. The robot drives off
    nearly straight (the right side's 64.6 N against 7.6 N of rolling resistance a side):
    at 3 s it is 2.1–2.3 m ahead and has turned under 0.02 rad, as the smoothed law alone
    (no stick, LSODA) gives 2.15–2.28 m and 0.024–0.036 rad."""
    traj = ss.simulate(p3at, inputs=ss.ConstantTorque(left, 6.94), duration=3.0,
                       model="coulomb", backend="compiled", max_evaluations=5_000)
    assert 2.0 < traj.plane_xy[-1, 0] < 2.4
    assert 0.0 < traj.heading[-1] < 0.05


@pytest.mark.skipif(not HAS_NUMBA, reason="the compiled backend needs numba")
@pytest.mark.parametrize("torques", [(-3.774, 3.105), (2.897, -2.423), (3.014, -3.59)])
def test_coulomb_held_in_a_spin_it_cannot_start_stays_put(p3at, torques):
    """Opposite side torques from rest on the flat whose yaw moment the lateral friction
    holds: the wheels' static rolling resistance holds the small net push too
    (|τ_L + τ_R|/r = 4–6 N < 2 fr N_side ≈ 15 N). The parked
    split of least norm put a side's rolling resistance past fr N, so stick was refused
    there, and the rolling stick's sign test chattered on a rim speed of 1e-8 m/s: 100,000
    evaluations by t = 2–7 ms. The least norm is now taken within the static limits: held,
    50 evaluations (2026-12-23). Budget 1,000; the robot does not move (1e-6 m)."""
    traj = ss.simulate(p3at, inputs=ss.ConstantTorque(*torques), duration=3.0,
                       model="coulomb", backend="compiled", max_evaluations=1_000)
    assert np.abs(traj.plane_xy - traj.plane_xy[0]).max() < 1e-6
    assert abs(traj.heading[-1] - traj.heading[0]) < 1e-6


@pytest.mark.skipif(not HAS_NUMBA, reason="the compiled backend needs numba")
@pytest.mark.parametrize("slope,heading,torques", [
    (26.11, 1.48, (0.6959, -0.738)), (25.80, 2.14, (-4.883, -0.08075))])
def test_coulomb_nearly_stuck_on_a_slope_from_rest_runs_through(p3at, slope, heading,
                                                                 torques):
    """The stall benchmark's two `coulomb` torque stalls: from rest on a slope within 1° of
    the friction angle (26.84°), side torques below and near the rolling threshold. The
    parked wheels cannot hold the robot, and their rolling resistance switched between the
    static limit and the smoothed kinetic value ≈ 0 as the residual rim speed crossed zero
    (±1e-8 m/s): 100,000 evaluations by t = 1.2 ms. With it kept within the range that does
    no positive work on the residual rotation (continuous in it), 3,056 and 3,200
    (2026-12-24). Budget 10,000. The robot slides down the slope (uphill is +x)."""
    traj = ss.simulate(p3at, inputs=ss.ConstantTorque(*torques), duration=3.0,
                       terrain=ss.Plane.from_degrees(slope),
                       initial=ss.InitialState(heading=heading), model="coulomb",
                       backend="compiled", max_evaluations=10_000)
    assert traj.plane_xy[-1, 0] < -1.0


@pytest.mark.skipif(not HAS_NUMBA, reason="the compiled backend needs numba")
@pytest.mark.parametrize("slope,heading,speeds", [
    (26.105539052806986, -0.4047202427845167,
     (0.00032241902883490544, 0.029642095930429744)),
    (26.105539052806986, -0.4047202427845167,
     (-0.00829667313147962, 0.9502574678487684)),
    (26.105539052806986, -0.4047202427845167,
     (0.05505240123341047, 0.36327878050860335)),
    (26.105539052806986, -0.4047202427845167,
     (0.026363760559869776, 0.05670388757610018)),
    (26.105539052806986, -0.4047202427845167,
     (-0.0034990841617206165, -0.017425298417875625)),
    (26.45604054969417, 2.5124219587118786,
     (-0.30803781028489896, -0.00012098138674357086)),
    (26.45604054969417, 2.5124219587118786,
     (-0.7723716623794508, -0.1442345751157336)),
    (26.45604054969417, 2.5124219587118786,
     (-0.003172773502841713, 0.17879373825024109)),
    (25.207734429827347, -2.1080518459147717,
     (-0.000480593382177168, 0.9789336265282367))])
def test_coulomb_pi_nearly_stuck_on_a_slope_from_rest_runs_through(p3at, slope, heading,
                                                                   speeds):
    """The stall benchmark's nine `coulomb` PI stalls (seed 25, its draws to the last digit:
    rounded to the printed 2 decimals of heading, one of them ran): from rest on a slope
    within 1.6° of the friction angle, PI rim-speed commands, one side's torque wound up to
    the envelope against contacts at their limit. Four switches of the right-hand side
    chattered (traces, 2026-12-24): the axle not at its limit, scaled with the one that was,
    drifted until its residual slip left the positive-work test's dead zone
    (``_lateral_box``: each axle stuck or at its limit); a side at its rolling-stick
    threshold jumped from rest to the smoothed balance's root (``_balance``: Coulomb's sign);
    the sliding loads' fixed point alternated and the pass count's parity chose the result
    (backtracking); the not-held parked split met the kinetic law with a jump where a rim
    speed left the band (faded). Main: 100,000 evaluations by t = 0.005–2.8 s; now
    1,958–12,500. Budget 40,000."""
    traj = ss.simulate(p3at, inputs=ss.SpeedCommand((0.0,), (speeds[0],), (speeds[1],)),
                       duration=3.0, terrain=ss.Plane.from_degrees(slope),
                       initial=ss.InitialState(heading=heading), model="coulomb",
                       backend="compiled", max_evaluations=40_000)
    assert np.isfinite(traj.states).all()


@pytest.mark.parametrize("backend", [
    "scipy", pytest.param("compiled", marks=pytest.mark.skipif(
        not HAS_NUMBA, reason="the compiled backend needs numba"))])
def test_coulomb_torque_creep_nearly_stuck_on_a_slope_runs_through(p3at, backend):
    """The `coulomb` torque run of the stall benchmark's draw (seed 25) that stalled under
    RK45 after the PI fixes above: nearly stuck on 26.11°, creeping (|v| ≈ 1e-3 m/s) with
    the contacts at their limit (λ = 0.995) and the right rim held near rest, inside the
    1e-3 ε over which a parked side's rolling range fades its bound against the rotation
    (``_rolling_range``): a stiff mode, the Jacobian's eigenvalue −2.3e4 /s (cap / (δ m)),
    not a switch. RK45 stalled at t = 2.05 s (100,000 evaluations); the stiff default
    (``coulomb.method_for``: LSODA, compiled ROS34PW2) runs it in 643. Budget 20,000: 30
    times that, far under RK45's need."""
    traj = ss.simulate(p3at, inputs=ss.ConstantTorque(-0.052281833827256756, 0.22776878452918847),
                       duration=3.0, terrain=ss.Plane.from_degrees(26.106839236070407),
                       initial=ss.InitialState(heading=1.4801245578512967), model="coulomb",
                       backend=backend, max_evaluations=20_000)
    assert np.isfinite(traj.states).all()


# The four `slip` runs of `benchmarks/batch_10k.py 9e-6 1e-9 --seeds 10` that stalled on
# 2026-12-23 (seed, group, run; slope in degrees, heading in rad, side torques in N·m), to
# the last digit of the benchmark's draw
_SLIP_BATCH_STALLS = [
    pytest.param(12.336844008145619, 2.8192808534643374, -0.8593111185549969,
                 -6.837405458003964, id="seed8-group4-run1603"),
    pytest.param(6.979112582296211, -2.511894216424226, 2.1133121441629292,
                 -5.987273447792866, id="seed9-group1-run420"),
    pytest.param(14.14538779049565, -2.368737873313975, 0.6916585707154272,
                 -7.781354080008629, id="seed9-group2-run1663"),
    pytest.param(11.028703742211874, -3.104226381049904, -0.3962554170118082,
                 -7.038022933890851, id="seed15-group4-run72"),
]


@pytest.mark.parametrize("backend", [
    "scipy", pytest.param("compiled", marks=pytest.mark.skipif(
        not HAS_NUMBA, reason="the compiled backend needs numba"))])
@pytest.mark.parametrize("slope,heading,left,right", _SLIP_BATCH_STALLS)
def test_slip_batch_stalls_are_held_by_the_drive_on_the_slope(p3at, backend, slope, heading,
                                                              left, right):
    """The 10-seed batch benchmark's four `slip` stalls (2026-12-23): from rest, facing
    down a 7–14° slope, the right side driven backwards (uphill) at 6–7.8 N·m, the left
    lightly. The drive holds the robot against gravity (static equilibrium exists: both
    contacts' traction inside their ellipses and the wheels' static rolling resistance
    within ``|ρ| ≤ fr N_side``), but the parked split of least norm put the right side's
    rolling resistance 0.07–5 % past its limit (−6.774 N against 6.756 N on the first), so
    stick was refused, the sliding law's smoothed rolling resistance (≈ 0 at rest) let the
    rim turn, and stick and slide alternated: 200,000 evaluations by t = 2–4 ms (one run
    crept inside the band to t = 4.86 s first). The split is now taken within the static
    limits (Karnopp's stick on the wheels' rotation, the same fix as the `coulomb` spin
    above): held from the start, 39 evaluations (compiled ROS34PW2 at the benchmark's rtol
    9e-6, atol 1e-9) and 4 (scipy's default LSODA), 2026-12-24. Budget 1,000, far under
    a stall. The hold is checked as statics, independently of how the model found it."""
    kw = {"method": "ROS", "rtol": 9e-6, "atol": 1e-9} if backend == "compiled" else {}
    traj = ss.simulate(p3at, inputs=ss.ConstantTorque(left, right), duration=5.0,
                       model="slip", terrain=ss.Plane.from_degrees(slope),
                       initial=ss.InitialState(heading=heading), backend=backend,
                       max_evaluations=1_000, **kw)
    # the robot does not move: 1e-9 m is round-off on a 5 s run at rest
    assert np.abs(traj.plane_xy).max() < 1e-9
    assert abs(traj.heading[-1] - heading) < 1e-9
    o = {k: v[-1] for k, v in traj.outputs.items()}
    assert o["stuck"] == 1.0
    # statics of the held state (thesis 3.1.3 with v̇ = 0, wheels not turning): gravity in
    # body axes on the plane (uphill +x: skidsteer.physics.terrain), m = 35.833 kg
    m, g, a = p3at.mass.mass, 9.80665, math.radians(slope)
    gx, gy = -g * math.sin(a) * math.cos(heading), g * math.sin(a) * math.sin(heading)
    fx = [o[f"Fx{i}"] for i in range(1, 5)]
    fy = [o[f"Fy{i}"] for i in range(1, 5)]
    n = [o[f"N{i}"] for i in range(1, 5)]
    weight = m * g
    # 1e-9 of the weight: the stuck solve's round-off
    assert abs(sum(fx) + m * gx) < 1e-9 * weight
    assert abs(sum(fy) + m * gy) < 1e-9 * weight
    geo = p3at.geometry
    ht, fa, rb = geo.track / 2, geo.cg_to_front_axle, geo.cg_to_rear_axle
    yaw = fa * (fy[0] + fy[1]) - rb * (fy[2] + fy[3]) - ht * (fx[0] + fx[2]) + ht * (fx[1] + fx[3])
    assert abs(yaw) < 1e-9 * weight
    mux, muy = p3at.tyre.friction_coefficient, p3at.contact.lateral_friction_coefficient
    for i in range(4):  # every contact inside its friction ellipse (anisotropic law)
        assert math.hypot(fx[i] / (mux * n[i]), fy[i] / (muy * n[i])) <= 1.0
    # each side's wheels: τ/r = X_side + ρ, the static rolling resistance within fr N_side
    # (1e-9 relative: the clipped split puts it on its limit up to round-off)
    r, fr = geo.wheel_radius, p3at.tyre.rolling_resistance
    for tau, x, load in ((o["tau_left"], fx[0] + fx[2], n[0] + n[2]),
                         (o["tau_right"], fx[1] + fx[3], n[1] + n[3])):
        assert abs(tau / r - x) <= fr * load * (1 + 1e-9)
