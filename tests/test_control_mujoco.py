"""The MuJoCo multibody model in the closed loop (issue 12): one MjData stepped hold by hold
(:class:`skidsteer.control.plant.MujocoPlant`). Skipped without mujoco."""

import json

import numpy as np
import pytest

from skidsteer.backends import SimulationError
from skidsteer.control import make, run_closed_loop, time_parametrise
from skidsteer.control import paths as P
from skidsteer.physics.drive import PrescribedSpeed, SpeedCommand
from skidsteer.scenarios import InitialState
from skidsteer.simulate import simulate
from skidsteer.vehicle import ParameterError, pioneer3at

pytest.importorskip("mujoco")

from skidsteer.control.plant import MujocoPlant, make_plant

V = pioneer3at()


class Replay:
    """Sends a fixed sequence of rim-speed commands, one per call (an open-loop input
    replayed through the closed loop)."""

    name, command = "replay", "wheel_speed"

    def __init__(self, seq):
        self.seq, self.k = seq, 0

    def reset(self, reference, vehicle):
        self.k = 0

    def __call__(self, obs, ref):
        self.k += 1
        return self.seq[self.k - 1]


@pytest.mark.parametrize("mode, schedule", [("pid", SpeedCommand), ("speed", PrescribedSpeed)])
def test_replayed_open_loop_input_gives_the_open_loop_run(mode, schedule):
    """Twenty random 0.1 s holds of rim speeds, once through the closed loop (the MuJoCo
    plant stepped hold by hold, the command held) and once as the same piecewise-constant
    schedule through simulate(backend="mujoco"): the same MuJoCo steps in the same order, so
    the trajectories agree to round-off (1e-9 m, 1e-9 rad; a plant that rebuilt or re-settled
    its MjData at a hold, lost the PI integrals or advanced a wheel lock twice at a boundary
    would be off by millimetres to centimetres)."""
    seq = [tuple(c) for c in np.random.default_rng(3).uniform(0.1, 0.5, (20, 2))]
    times = tuple(round(0.1 * k, 9) for k in range(20))
    res = run_closed_loop(Replay(seq), time_parametrise(P.line(3.0), V, 0.4, 2.0),
                          MujocoPlant(V), duration=2.0, output_dt=0.05, wheel_mode=mode,
                          initial=InitialState())
    tr = simulate(V, inputs=schedule(times, tuple(a for a, _ in seq), tuple(b for _, b in seq)),
                  duration=2.0, model="slip", backend="mujoco", output_dt=0.05)
    assert res.mode == mode and res.model == "mujoco"
    assert tr.distance() > 0.4  # it drove
    assert res.t == pytest.approx(tr.t, abs=1e-12)
    assert np.abs(res.xy - tr.plane_xy).max() < 1e-9
    assert np.abs(res.heading - tr.heading).max() < 1e-9


def test_mujoco_closed_loop_converges_to_a_line():
    """Kanayama on the MuJoCo robot with imposed rim speeds (the unicycle-like case: an
    ideal speed source, no motor limit), starting 10 cm beside a straight line and 0.2 rad
    off it: the position error falls from 10 cm to under 1 cm by 5 s (the law's linearised
    time constant 1/(ζ ω_n) is about 1 s at 0.4 m/s, ω_n = v √K_y, and the profile starts
    from rest, which slows the first seconds; the remaining millimetres are the skid of the
    four wheels while the heading is corrected and the 10 Hz hold)."""
    ref = time_parametrise(P.line(3.0), V, 0.4, 8.0)
    res = run_closed_loop(make("kanayama"), ref, MujocoPlant(V), duration=6.0, output_dt=0.05,
                          wheel_mode="speed", initial=InitialState(y=0.1, heading=0.2))
    err = res.position_error
    assert err[0] == pytest.approx(0.1, abs=1e-3)
    assert err[res.t >= 5.0].max() < 0.01


def test_mujoco_plant_bad_input():
    with pytest.raises(ParameterError, match="model = 'unicycle' with backend = 'mujoco'"):
        make_plant(model="unicycle", backend="mujoco")
    with pytest.raises(ParameterError, match="model = 'thesis-listing'"):
        MujocoPlant(model="thesis-listing")
    with pytest.raises(ParameterError, match="command mode 'pid': the MuJoCo plant"):
        run_closed_loop(make("kanayama"), time_parametrise(P.line(1.0), V, 0.3, 2.0),
                        MujocoPlant(V, model="coulomb"), duration=0.2)
    plant = MujocoPlant(V)
    x = plant.start(InitialState(), "speed")
    with pytest.raises(SimulationError, match="cannot restart from a given state"):
        plant.advance(x + 1.0, (0.1, 0.1), "speed", 0.0, 0.1, 0.05)


def test_cli_track_on_mujoco(tmp_path, capsys):
    from skidsteer.cli import main

    out = tmp_path / "t.json"
    assert main(["track", "line", "--backend", "mujoco", "--controller", "caracciolo",
                 "--duration", "3", "--imposed", "--json", str(out)]) == 0
    assert "rim speeds imposed" in capsys.readouterr().out
    m = json.loads(out.read_text())
    assert m["settings"]["backend"] == "mujoco"
    # starting on the line at rest with imposed rims, the robot follows it to millimetres
    # (0.65 cm at most when written); 5 cm, the figure, leaves room for contact
    # settings, while a CLI that drove a different plant or path would miss by metres
    assert m["max_position_error_m"] < 0.05
