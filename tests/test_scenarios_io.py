import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import metrics, scenarios


def test_registry_holds_the_thesis_runs():
    assert set(ss.SCENARIOS) >= {"straight", "curve", "incline", "circle-flat",
                                 "circle-uphill", "circle-downhill"}
    curve = ss.SCENARIOS["curve"]
    assert curve.inputs(0.0) == (-5.0, 9.0)
    refs = {r.quantity: r for r in curve.references}
    assert refs["marker_circle_diameter"].measured == 0.78
    assert ss.SCENARIOS["incline"].terrain.slope_deg == pytest.approx(10.0)
    assert ss.SCENARIOS["circle-downhill"].terrain.slope_deg == pytest.approx(-10.0)


def test_user_scenario_from_toml_with_piecewise_and_csv(tmp_path, p3at):
    (tmp_path / "tau.csv").write_text("t,tau_left,tau_right\n0,0,0\n1,4,4\n2,4,4\n")
    (tmp_path / "a.toml").write_text(
        'name = "ramp"\nduration = 2.0\n[terrain]\nslope_deg = 5.0\n[initial]\n'
        'heading_deg = 90.0\n[inputs]\ntype = "csv"\npath = "tau.csv"\n'
        '[[reference]]\nquantity = "distance"\nmeasured = 1.0\n')
    sc = scenarios.load(tmp_path / "a.toml")
    assert sc.inputs(0.5) == (2.0, 2.0)  # linear interpolation between samples
    assert sc.initial.heading == pytest.approx(math.pi / 2)
    tr = ss.simulate(p3at, sc)
    assert tr.scenario == "ramp" and tr.distance() > 0.1

    (tmp_path / "b.toml").write_text(
        'name = "steps"\nduration = 2.0\n[inputs]\ntype = "piecewise"\n'
        'times = [0.0, 1.0]\nleft = [3.0, 0.0]\nright = [3.0, 0.0]\n')
    tr = ss.simulate(p3at, scenarios.load(tmp_path / "b.toml"))
    v = tr.state("vx")
    assert v[np.searchsorted(tr.t, 1.0)] > v[-1]  # coasts down after the switch


@pytest.mark.parametrize("text,match", [
    ('name="x"\nduration=1\n[inputs]\ntype="warp"\n', "inputs.type = 'warp'"),
    ('name="x"\nduration=-1\n[inputs]\ntype="hold"\n', "duration = -1"),
    ('name="x"\nduration=1\nspeed=3\n[inputs]\ntype="hold"\n', "unknown key 'speed'"),
    (('name="x"\nduration=1\n[inputs]\ntype="piecewise"\ntimes=[0,2,1]\nleft=[1,1,1]\n'
     'right=[1,1,1]\n'), "strictly increasing"),
    ('name="x"\nduration=1\n[terrain]\nslope_deg=100\n[inputs]\ntype="hold"\n',
     "terrain.slope"),
])
def test_bad_scenario_files(tmp_path, text, match):
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(ss.ParameterError, match=match):
        scenarios.load(tmp_path / "s.toml")


def test_fit_circle_recovers_a_known_circle():
    th = np.linspace(0, 1.5 * np.pi, 50)
    pts = np.column_stack([1.0 + 0.39 * np.cos(th), -2.0 + 0.39 * np.sin(th)])
    c, r, rms = metrics.fit_circle(pts)
    np.testing.assert_allclose(c, [1.0, -2.0], atol=1e-9)
    assert r == pytest.approx(0.39, abs=1e-9) and rms < 1e-9


def test_marker_track_is_behind_the_cg():
    xy = np.zeros((2, 2))
    yaw = np.array([0.0, np.pi / 2])
    np.testing.assert_allclose(metrics.body_point_track(xy, yaw, ss.MARKER),
                               [[-0.23, 0.0], [0.0, -0.23]], atol=1e-15)


def test_spinning_robot_marker_circle_is_twice_the_offset(p3at):
    """A symmetric robot spinning in place draws a marker circle of diameter 2·0.23 m."""
    v = p3at.with_changes(**{"geometry.cg_to_front_axle": 0.13,
                             "geometry.cg_to_rear_axle": 0.13})
    tr = ss.simulate(v, inputs=ss.ConstantTorque(-9.0, 9.0), duration=2.0,
                     initial=ss.InitialState(yaw_rate=2.0))
    assert tr.circle_diameter(ss.MARKER) == pytest.approx(0.46, abs=1e-6)


def test_trajectory_exports(tmp_path, p3at):
    tr = ss.simulate(p3at, "straight", duration=1.0)
    df = tr.to_pandas()
    assert list(df.columns[:6]) == ["x", "y", "yaw", "vx", "vy", "wz"]
    assert df.index.name == "t" and len(df) == len(tr.t)
    path = tmp_path / "t.csv"
    text = tr.to_csv(path)
    assert path.read_text() == text and text.count("\n") == len(tr.t) + 1
    assert tr.final["x"] == pytest.approx(tr.state("x")[-1])
    with pytest.raises(KeyError, match="no state 'z'"):
        tr.state("z")


def test_pid_scenario_from_toml(tmp_path, p3at):
    (tmp_path / "p.toml").write_text('name = "pi"\nduration = 3.0\n[inputs]\ntype = "pid"\n'
                                     "left = 0.3\nright = 0.3\n")
    sc = scenarios.load(tmp_path / "p.toml")
    assert sc.inputs.mode == "pid"
    tr = ss.simulate(p3at, sc, model="slip")
    assert tr.velocity[-1, 0] == pytest.approx(0.3, abs=1e-3)  # the PI loop's steady state
