"""Issue 12's tracking figure on the slip model of the Pioneer 3-AT: a lemniscate requested
at 0.5 m/s, steady-state RMS position error under 5 cm on flat ground and on a 10° slope
(uphill across the figure-eight) with the best controller that runs fast enough for a test
(the table of docs/control.md has them all). Runs exactly as ``skidsteer track`` and
benchmarks/bench_control.py do (:func:`skidsteer.control.track.track`): two laps' time,
steady state everything after the first lap (the rule of :mod:`skidsteer.control.loop`).

What the requested 0.5 m/s becomes: the slip model's motor cannot hold 0.5 m/s on the outer
wheel while the robot turns (turning takes about 6.6 N·m on the outer side on the lab floor,
and the DC motor's voltage limit leaves that torque only up to a rim speed of 0.41 m/s; on
10°, turning while climbing, 0.16 m/s), so the speed profile keeps the outer wheel under 80 %
of what :func:`~skidsteer.control.plant.steady_turn` measured and the robot runs slower than
requested wherever it turns. The compiled backend keeps these 90 s and 240 s runs to a few
seconds.
"""

import numpy as np
import pytest

from skidsteer.control.track import track

pytest.importorskip("numba")


@pytest.mark.parametrize("slope_deg, controller", [(0.0, "kanayama"), (10.0, "pure-pursuit")])
def test_slip_lemniscate_steady_rms_under_5_cm(slope_deg, controller):
    res = track("lemniscate", controller, model="slip", slope_deg=slope_deg, speed=0.5,
                backend="compiled")
    m = res.metrics()
    assert res.t[-1] > m["steady_state_from_s"] + 0.9 * (m["steady_state_from_s"] - 5.0)
    assert m["rms_position_error_m"] < 0.05


@pytest.mark.parametrize("slope_deg, wheel_mode, bound", [(0.0, "pid", 0.02),
                                                           (10.0, "speed", 0.05)])
def test_caracciolo_tracks_the_lemniscate_on_the_slip_plant(slope_deg, wheel_mode, bound):
    """Caracciolo–De Luca–Iannitti's dynamic feedback linearisation on the slip model, as the
    benchmark runs it. Under the PI loop on flat ground: under 2 cm steady RMS (it measured
    1.0 cm; 2 cm is below the kinematic laws' 2.2–2.4 cm, and the failures met while building
    it, a turn into reverse driving and integrator wind-up at the figure's crossing, gave 1.6 cm
    to metres). With the rim speeds imposed (the thesis's ADAMS drive) at the requested
    0.5 m/s on the 10° slope: under the issue's 5 cm (measured 2.9 cm)."""
    res = track("lemniscate", "caracciolo", model="slip", slope_deg=slope_deg, speed=0.5,
                backend="compiled", wheel_mode=wheel_mode)
    if wheel_mode == "speed":
        assert res.reference[:, 3].max() == pytest.approx(0.5, abs=0.01)  # really at 0.5 m/s
    assert res.metrics()["rms_position_error_m"] < bound


def test_imposed_rim_speeds_are_reported_as_delivered():
    """With the rims imposed (``wheel_mode="speed"``), the slip model's wheel states do not
    follow the commands (the rims are prescribed in the contact), so the loop's delivered
    wheel speeds come from the contacts' rim speeds: they equal the held commands, to
    round-off (they used to read 0 rad/s all along)."""
    res = track("lemniscate", "kanayama", model="slip", speed=0.3, duration=2.0,
                backend="compiled", wheel_mode="speed")
    r = res.vehicle.geometry.wheel_radius
    assert np.abs(res.inputs).max() > 0.1  # the wheels really turned
    np.testing.assert_allclose(res.wheel_speeds * r, res.inputs, atol=1e-12)
