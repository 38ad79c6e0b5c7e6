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
    (26.11, -0.40, (0.0003224, 0.02964)), (26.11, -0.40, (-0.008297, 0.9503)),
    (26.11, -0.40, (0.05505, 0.3633)), (26.11, -0.40, (0.02636, 0.0567)),
    (26.11, -0.40, (-0.003499, -0.01743)), (26.46, 2.51, (-0.308, -0.000121)),
    (26.46, 2.51, (-0.7724, -0.1442)), (26.46, 2.51, (-0.003173, 0.1788)),
    (25.21, -2.11, (-0.0004806, 0.9789))])
def test_coulomb_pi_nearly_stuck_on_a_slope_from_rest_runs_through(p3at, slope, heading,
                                                                   speeds):
    """The stall benchmark's nine `coulomb` PI stalls (seed 25): from rest on a slope within
    1.6° of the friction angle, PI rim-speed commands, one side's torque wound up to the
    envelope against contacts at their limit. Two switches chattered (2026-12-24 traces):
    the axle not at its limit, scaled with the one that was, drifted until its residual slip
    left the positive-work test's dead zone (now each axle stuck or at its limit, a box
    problem, ``_lateral_box``); and a side at its rolling-stick threshold jumped from rest to
    the smoothed balance's root, so the loads' fixed point alternated between the two (now
    Coulomb's sign in the balance). Main: 100,000 evaluations by t = 0.005–2.8 s; now
    TODO evaluations. Budget 25,000."""
    traj = ss.simulate(p3at, inputs=ss.SpeedCommand((0.0,), (speeds[0],), (speeds[1],)),
                       duration=3.0, terrain=ss.Plane.from_degrees(slope),
                       initial=ss.InitialState(heading=heading), model="coulomb",
                       backend="compiled", max_evaluations=25_000)
    assert np.isfinite(traj.states).all()
