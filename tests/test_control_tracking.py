"""Issue 12's tracking figure on the slip model of the Pioneer 3-AT: a lemniscate requested
at 0.5 m/s, steady-state RMS position error under 5 cm on flat ground and on a 10° slope with
the best controller (steady state: after the reference's first lap, the rule of
:mod:`skidsteer.control.loop`).

What the requested 0.5 m/s becomes: the slip model's motor cannot hold 0.5 m/s on the outer
wheel while the robot turns (the turning torque, about 6.6 N·m a side on the lab floor, meets
the DC motor's voltage limit at an outer rim speed of 0.41 m/s; on 10°, climbing, 0.16 m/s),
so the speed profile caps the outer wheel at 80 % of what :func:`steady_turn` measured (20 %
left to the feedback) and the robot runs slower than requested wherever it turns. The compiled
backend keeps these 60 s and 150 s runs to about 2 s each.
"""

import pytest

from skidsteer.control import Plant, make, run_closed_loop, time_parametrise
from skidsteer.control import paths as P
from skidsteer.control.plant import steady_turn
from skidsteer.terrain import Plane
from skidsteer.vehicle import pioneer3at

pytest.importorskip("numba")

V = pioneer3at()
HEADROOM = 0.8


@pytest.mark.parametrize("slope_deg, duration, controller",
                         [(0.0, 60.0, "pure-pursuit"), (10.0, 150.0, "kanayama")])
def test_slip_lemniscate_steady_rms_under_5_cm(slope_deg, duration, controller):
    # the uphill direction across the figure-eight's long axis: every lobe climbs and descends
    plant = Plant(V, Plane.from_degrees(slope_deg, 90.0), model="slip", backend="compiled")
    turn = steady_turn(plant)
    ref = time_parametrise(P.lemniscate(2.0), V, 0.5, duration, chi=turn.chi,
                           rim_speed_limit=HEADROOM * turn.outer_rim_speed)
    kw = {"x0": turn.x_icr} if controller == "kozlowski" else {}
    res = run_closed_loop(make(controller, **kw), ref, plant, duration=duration,
                          output_dt=0.05, wheel_separation_multiplier=turn.chi,
                          rim_speed_limit=turn.outer_rim_speed)
    m = res.metrics()
    assert res.t[-1] > m["steady_state_from_s"] + 10.0  # at least 10 s of steady state
    assert m["rms_position_error_m"] < 0.05
