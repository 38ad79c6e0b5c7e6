"""Closed-loop control (issue 12): the zero-order-hold loop, sensors, paths and speed
profiles, the tracking controllers, bad input."""

import math

import numpy as np
import pytest

from skidsteer.control import (
    Kanayama,
    Kozlowski,
    Plant,
    PurePursuit,
    Sensor,
    make,
    run_closed_loop,
    time_parametrise,
)
from skidsteer.control import paths as P
from skidsteer.physics.drive import ConstantTorque, SpeedCommand
from skidsteer.scenarios import InitialState
from skidsteer.simulate import simulate
from skidsteer.vehicle import ParameterError, pioneer3at

V = pioneer3at()


class Constant:
    """A controller that always asks for the same thing, and records when it was called."""

    name = "constant"

    def __init__(self, command, a, b):
        self.command, self.a, self.b, self.calls = command, a, b, []

    def reset(self, reference, vehicle):
        self.calls.clear()

    def __call__(self, obs, ref):
        self.calls.append(obs)
        return self.a, self.b


def _ref(duration=10.0, speed=0.5):
    return time_parametrise(P.circle(1.5), V, speed, duration)


def test_controller_runs_at_its_rate_and_its_output_is_held():
    c = Constant("wheel_speed", 0.3, 0.4)
    res = run_closed_loop(c, _ref(2.0), Plant(model="unicycle"), rate=4.0, output_dt=0.05,
                          duration=2.0)
    assert [o.t for o in c.calls] == pytest.approx([0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75])
    # the unicycle moves at the held mean rim speed, turns at the held difference over t
    assert res.velocity[:, 0] == pytest.approx(0.35)
    assert res.velocity[:, 2] == pytest.approx(0.1 / V.geometry.track)


def test_held_wheel_speed_command_matches_the_open_loop_run():
    """Chopping a run into 10 Hz holds must not change it: the closed loop carries the whole
    state (wheel spin, PI integrals) across holds. Same command, the slip model: the open-loop
    run of simulate() and the closed loop end within 1 mm (both integrate to rtol 1e-6 over
    3 m; restarting the solver every 0.1 s changes only its step sequence)."""
    c = Constant("wheel_speed", 0.3, 0.5)
    model = "slip"
    plant = Plant(V, model=model)
    res = run_closed_loop(c, _ref(3.0), plant, duration=3.0, output_dt=0.05,
                          initial=InitialState())
    tr = simulate(V, inputs=SpeedCommand.constant(0.3, 0.5), duration=3.0, model=model,
                  output_dt=0.05)
    assert np.abs(res.xy[-1] - tr.plane_xy[-1]).max() < 1e-3
    assert abs(res.heading[-1] - tr.heading[-1]) < 1e-3


def test_held_torque_command_matches_the_open_loop_run():
    """Torque mode goes through the model's drive as an open-loop torque run does (1 mm as
    above)."""
    model = "coulomb"
    c = Constant("torque", 4.0, 6.0)
    res = run_closed_loop(c, _ref(2.0), Plant(V, model=model), duration=2.0,
                          output_dt=0.05, initial=InitialState())
    tr = simulate(V, inputs=ConstantTorque(4.0, 6.0), duration=2.0, model=model,
                  output_dt=0.05)
    assert res.mode == "torque"
    assert tr.distance() > 0.01  # it moved
    assert np.abs(res.xy[-1] - tr.plane_xy[-1]).max() < 1e-3
    assert abs(res.heading[-1] - tr.heading[-1]) < 1e-3


def test_sensor_latency_noise_and_quantisation():
    c = Constant("wheel_speed", 0.5, 0.5)
    ref = _ref(3.0)
    run_closed_loop(c, ref, Plant(model="unicycle"), output_dt=0.01,
                    sensor=Sensor(latency=0.2), initial=InitialState(), duration=3.0)
    # moving straight at 0.5 m/s from rest position x = 0: seen 0.2 s late, x = 0.5 (t − 0.2)
    for o in c.calls[3:]:
        assert o.x == pytest.approx(0.5 * (o.t - 0.2), abs=1e-9)
    noisy = Sensor(noise={"x": 0.01}, resolution={"yaw": 0.1}, seed=7)
    runs = []
    for _ in range(2):
        run_closed_loop(c, ref, Plant(model="unicycle"), sensor=noisy, duration=1.0,
                        initial=InitialState(heading=0.26))
        runs.append([(o.x, o.yaw) for o in c.calls])
    assert runs[0] == runs[1]  # seeded: repeats exactly
    xs = np.array([r[0] - 0.5 * o.t * math.cos(0.26) for r, o in zip(runs[0], c.calls)])
    assert 0.003 < xs.std() < 0.03  # σ = 1 cm noise seen on x (10 samples: wide band)
    assert all(abs(r[1] - 0.3) < 1e-12 for r in runs[0])  # 0.26 rad rounded to 0.1 rad


@pytest.mark.parametrize("name", ["pure-pursuit", "kanayama", "kozlowski", "caracciolo"])
def test_every_controller_converges_on_a_rolling_plant(name):
    """From 0.3 m behind, 0.2 m beside and 0.3 rad off the start of a circle, on the perfect
    rolling unicycle at 10 Hz: the error falls below 3 cm over the last 3 s (pure pursuit
    cuts inside the arc by about L²/(2R) ≈ 1 cm with its 0.3 + 0.25 m look-ahead on R = 1.5 m;
    the zero-order hold adds millimetres) from 0.36 m at the start."""
    ref = _ref(12.0)
    res = run_closed_loop(make(name), ref, Plant(model="unicycle"), output_dt=0.05,
                          initial=InitialState(x=-0.3, y=0.2, heading=0.3))
    err = res.position_error
    assert err[0] > 0.3
    assert err[res.t > 9.0].max() < 0.03


def test_paths_geometry():
    # arc lengths of the built-in shapes against closed forms (sampling error < 1e-5 m)
    assert P.circle(1.5).length == pytest.approx(2 * math.pi * 1.5, abs=1e-5)
    assert P.rounded_square(3.0, 0.5).length == pytest.approx(4 * 2.0 + 2 * math.pi * 0.5,
                                                              abs=1e-5)
    sq = P.rounded_square(3.0, 0.5)
    assert np.ptp(sq.xy, axis=0) == pytest.approx([3.0, 3.0], abs=1e-6)
    lem = P.lemniscate(2.0)
    # Gerono: curvature 1/A at the lobe tips (x = ±A), zero at the crossing
    tip = int(np.argmax(lem.xy[:, 0]))
    assert abs(lem.curvature[tip]) == pytest.approx(1 / 2.0, rel=1e-3)
    assert lem.curvature[0] == pytest.approx(0.0, abs=1e-9)
    wp = P.from_waypoints([[0, 0], [1, 0], [2, 1], [3, 1]])
    assert wp.xy[0] == pytest.approx([0, 0]) and wp.xy[-1] == pytest.approx([3, 1])


def test_speed_profile_respects_the_limits():
    chi, u_rim, a = 1.5, 0.4, 0.3
    ref = time_parametrise(P.lemniscate(2.0), V, 0.5, 60.0, chi=chi, rim_speed_limit=u_rim,
                           acceleration=a)
    k = np.abs(ref.path.at(ref.s)[3])
    assert np.all(ref.v * (1 + chi * k * V.geometry.track / 2) <= u_rim + 1e-9)
    dv = np.diff(ref.v) / np.diff(ref.t)
    assert np.all(np.abs(dv) <= a * 1.001)  # the forward pass's bound (0.1 % round-off)
    assert ref.v[0] == 0.0 and ref.duration >= 60.0
    line = time_parametrise(P.line(2.0), V, 0.5, 20.0)
    assert line.at(19.0).v == 0.0 and line.at(19.0).x == pytest.approx(2.0)


def test_bad_input(tmp_path):
    with pytest.raises(ParameterError, match="1 waypoint"):
        P.from_waypoints([[1.0, 2.0]])
    with pytest.raises(ParameterError, match="speed = 1.5 m/s: above the vehicle's limit"):
        time_parametrise(P.line(), V, 1.5, 10.0)
    with pytest.raises(ParameterError, match="rate = 200 Hz: above the output rate"):
        run_closed_loop(Kanayama(), _ref(), Plant(model="unicycle"), rate=200.0,
                        output_dt=0.01)
    csv = tmp_path / "wp.csv"
    csv.write_text("x,y\n0,0\n1,nan\n2,1\n")
    with pytest.raises(ParameterError, match="line 3: y = 'nan'"):
        P.read_waypoints(csv)
    with pytest.raises(ParameterError, match="controller = 'pid'"):
        make("pid")
    with pytest.raises(ParameterError, match="kozlowski.x0 = 0.5 m: must lie within"):
        run_closed_loop(Kozlowski(x0=0.5), _ref(), Plant(model="unicycle"))
    with pytest.raises(ParameterError, match="caracciolo.v_min = 0 m/s: must be positive"):
        make("caracciolo", v_min=0.0)
    with pytest.raises(ParameterError, match="backend = 'mujoco'"):
        Plant(backend="mujoco")
    assert isinstance(make("pure-pursuit"), PurePursuit)


def test_cli_track_writes_the_figures(tmp_path, capsys):
    import json

    from skidsteer.cli import main

    out, fig = tmp_path / "t.json", tmp_path / "t.png"
    assert main(["track", "circle", "--model", "unicycle", "--controller", "pure-pursuit",
                 "--duration", "24", "--json", str(out), "--plot", str(fig)]) == 0
    m = json.loads(out.read_text())
    for k in ("rms_position_error_m", "max_position_error_m", "rms_heading_error_rad"):
        assert 0 <= m[k] < 0.05  # pure pursuit on a rolling plant: centimetres (see above)
    assert m["steady_state_from_s"] > 15.0  # the first lap, 9.4 m at 0.5 m/s from rest
    assert fig.stat().st_size > 10_000
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n0,0\nnan,1\n")
    assert main(["track", str(bad), "--model", "unicycle"]) == 2
    assert "line 3: x = 'nan'" in capsys.readouterr().err
    assert main(["track", "circle", "--controller", "kanayama", "--internal-model", "icr",
                 "--model", "unicycle"]) == 2
