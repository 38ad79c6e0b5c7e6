"""Issue 14: bad input, faults and interruptions. One test (or a few) per numbered item.

Every CLI case runs ``skidsteer.cli.main`` in-process and checks the contract of
:mod:`skidsteer.errors`: the exit code, one ``error: ...`` line naming the file, field, value
and rule, no traceback, and no file left behind. Items 1, 4, 5 and 16 were fixed earlier and
are covered by tests/test_vehicle.py (test_atomic_output_refuses_special_files...),
tests/test_model_runs.py / test_fast.py (backends honour --model), tests/test_integrate.py
(test_evaluation_cap_scales_with_the_run) and tests/test_mujoco.py (log file, warnings); the
CLI side of item 1 is checked here too.
"""

from __future__ import annotations

import errno
import math
import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import skidsteer as ss
from skidsteer import vehicle as vh
from skidsteer.cli import main

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "examples" / "thesis_experiments.toml"


def cli(capsys, *argv):
    """``(exit code, stdout, stderr)`` of one in-process command line."""
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_error(err: str, *parts: str) -> None:
    """The contract of a failure: one line ``error: ...`` with each of ``parts`` in it."""
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    for p in parts:
        assert p in err, (p, err)


def vehicle_file(tmp_path, p3at, changes=None, name="v.toml"):
    d = vh.to_dict(p3at)
    for key, value in (changes or {}).items():
        group, field = key.split(".")
        d[group][field] = value
    path = tmp_path / name
    path.write_text(tomli_w.dumps(d), encoding="utf-8")
    return path


def scenario_file(tmp_path, body: str, name="s.toml"):
    path = tmp_path / name
    path.write_text(body, encoding="utf-8")
    return path


SHORT = 'name = "short"\nduration = 0.2\n[inputs]\ntype = "constant"\nleft = 3.0\nright = 3.0\n'


# 1 ------------------------------------------------------------------------------------------
def test_item1_cli_refuses_a_device_as_output(capsys):
    before = os.stat("/dev/null")
    rc, _, err = cli(capsys, "run", "straight", "--duration", "0.05", "--csv", "/dev/null")
    assert rc == 2
    one_error(err, "'/dev/null'", "special file")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode) and os.stat("/dev/null").st_ino == before.st_ino


# 3 ------------------------------------------------------------------------------------------
def test_item3_solver_failure_before_the_first_sample_is_exit_3(capsys, tmp_path, p3at):
    path = vehicle_file(tmp_path, p3at, {"tyre.friction_coefficient": 1e30})
    rc, _, err = cli(capsys, "run", "straight", "--vehicle", path, "--model", "slip",
                     "--duration", "0.05")
    assert rc == 3
    one_error(err, "simulation failed", "at t = ")


# 6 ------------------------------------------------------------------------------------------
def test_item6_bad_sweep_spec_leaves_no_sidecar(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "curve"\nsamples = 4\nvehicle = "missing.toml"\n'
                    '[parameters."mass.mass"]\ndistribution = "uniform"\nlow = 11\nhigh = 12\n')
    out = tmp_path / "r.csv"
    rc, _, err = cli(capsys, "sweep", spec, "-o", out)
    assert rc == 2
    one_error(err, "missing.toml", "not found")
    # draws outside a field's rule (a normal reaching negative mass) fail before any chunk
    spec.write_text('scenario = "curve"\nsamples = 200\nseed = 1\n[parameters."mass.mass"]\n'
                    'distribution = "normal"\nmean = 1.0\nstd = 1.0\n')
    rc, _, err = cli(capsys, "sweep", spec, "-o", out)
    assert rc == 2
    one_error(err, "parameters.'mass.mass'", "must be positive")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


# 7 ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["vehicle", "scenario", "csv", "experiments", "sweep"])
def test_item7_non_utf8_files_are_one_line_errors(capsys, tmp_path, kind):
    bad = tmp_path / ("bad.csv" if kind == "csv" else "bad.toml")
    bad.write_bytes(b"name = \"x\xff\xfe\"\n")
    out = tmp_path / "o.toml"
    argv = {
        "vehicle": ["run", "straight", "--vehicle", bad],
        "scenario": ["run", bad],
        "csv": ["run", scenario_file(tmp_path, 'name = "c"\nduration = 0.2\n[inputs]\n'
                                               'type = "csv"\npath = "bad.csv"\n')],
        "experiments": ["identify", bad, "-o", out],
        "sweep": ["sweep", bad, "-o", tmp_path / "r.csv"],
    }[kind]
    rc, _, err = cli(capsys, *argv)
    assert rc == 2
    one_error(err, str(bad), r"byte 9 (b'\xff')", "not UTF-8")
    assert not out.exists() and not (tmp_path / "r.csv.parts").exists()


def test_item7_a_utf8_byte_order_mark_is_accepted(capsys, tmp_path, p3at):
    path = vehicle_file(tmp_path, p3at)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    rc, out, _ = cli(capsys, "run", "straight", "--vehicle", path, "--duration", "0.05")
    assert rc == 0 and "distance" in out


# 8 ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("argv, parts", [
    (["run", "straight", "--duration", "1e12"], ["duration = 1e+12 s", "exceed the limit",
                                                  "GB"]),
    (["identify", EXPERIMENTS, "-o", "{tmp}/v.toml", "--monte-carlo", "100000000"],
     ["monte carlo draws = 100,000,000", "limit of 1,000,000", "GB"]),
])
def test_item8_sizes_are_checked_before_allocation(capsys, tmp_path, argv, parts):
    rc, _, err = cli(capsys, *[str(a).format(tmp=tmp_path) for a in argv])
    assert rc == 2
    one_error(err, *parts)
    assert list(tmp_path.iterdir()) == []


def test_item8_tiny_output_step_and_rk4_step_are_refused_fast():
    with pytest.raises(ss.ParameterError, match=r"output_dt = 1e-09 s: 2e\+08 output samples"):
        ss.simulate(scenario="straight", duration=0.2, output_dt=1e-9)
    with pytest.raises(ss.ParameterError, match=r"dt = 1e-09 s over duration = 5 s: 5e\+09 RK4"):
        ss.simulate(scenario="straight", method="RK4", dt=1e-9)


def test_item8_sweep_samples_and_rk4_step_are_checked(capsys, tmp_path):
    spec = tmp_path / "spec.toml"
    table = '[parameters."mass.mass"]\ndistribution = "uniform"\nlow = 11\nhigh = 12\n'
    spec.write_text('scenario = "curve"\nsamples = 1000000000\n' + table)
    rc, _, err = cli(capsys, "sweep", spec, "-o", tmp_path / "r.csv")
    assert rc == 2
    one_error(err, str(spec), "samples = 1,000,000,000", "limit of 10,000,000")
    spec.write_text('scenario = "curve"\nsamples = 2\nmethod = "RK4"\ndt = 1e-9\n' + table)
    rc, _, err = cli(capsys, "sweep", spec, "-o", tmp_path / "r.csv")
    assert rc == 2
    one_error(err, "dt = 1e-09 s", "RK4 steps per run exceed the limit")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


# 9 ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("inputs, parts", [
    ('type = "piecewise"\ntimes = ["a", "b"]\nleft = [1, 2]\nright = [1, 2]',
     ["inputs.times[0] = 'a'", "must be a number"]),
    ('type = "piecewise"\ntimes = 1\nleft = [1]\nright = [1]',
     ["inputs.times = 1", "must be an array of numbers"]),
    ('type = "csv"\npath = 5', ["inputs.path = 5", "must be a file name"]),
    ('type = "constant"\nleft = 1\nright = 1\n[[reference]]\nmeasured = 1',
     ["reference[0]", "missing key 'quantity'"]),
    (('type = "constant"\nleft = 1\nright = 1\n[[reference]]\nquantity = "distance"\n'
     'measured = "x"'), ["reference.measured = 'x'", "must be a finite number"]),
    (('type = "constant"\nleft = 1\nright = 1\n[[reference]]\nquantity = "distance"\n'
     'measured = nan'), ["reference.measured = nan", "must be a finite number"]),
])
def test_item9_scenario_type_errors(capsys, tmp_path, inputs, parts):
    path = scenario_file(tmp_path, f'name = "x"\nduration = 0.2\n[inputs]\n{inputs}\n')
    rc, out, err = cli(capsys, "run", path, "--csv", tmp_path / "o.csv")
    assert rc == 2 and out == ""  # refused before the run, not after it
    one_error(err, f"scenario file {str(path)!r}", *parts)
    assert not (tmp_path / "o.csv").exists()


def test_item9_a_very_short_duration_runs(capsys, tmp_path):
    path = scenario_file(tmp_path, SHORT.replace("0.2", "1e-9"))
    rc, out, _ = cli(capsys, "run", path)
    assert rc == 0 and "duration   0.000 s" in out


# 10 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", ["-1", '"abc"', "1.5", "true"])
def test_item10_spec_seeds_are_validated(capsys, tmp_path, seed):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "curve"\nsamples = 2\nseed = {seed}\n[parameters."mass.mass"]\n'
                    'distribution = "uniform"\nlow = 11\nhigh = 12\n')
    rc, _, err = cli(capsys, "sweep", spec, "-o", tmp_path / "r.csv")
    assert rc == 2
    one_error(err, str(spec), "seed = ", "must be a whole number >= 0")


def test_item10_cli_seeds_are_validated(capsys, tmp_path):
    rc, _, err = cli(capsys, "identify", EXPERIMENTS, "-o", tmp_path / "v.toml", "--monte-carlo",
                     "10", "--seed", "-1")
    assert rc == 2
    one_error(err, "--seed = -1", "whole number >= 0")
    rc, _, err = cli(capsys, "identify", EXPERIMENTS, "-o", tmp_path / "v.toml", "--seed", "abc")
    assert rc == 2
    one_error(err, "--seed", "invalid int value: 'abc'")
    assert list(tmp_path.iterdir()) == []


# 11 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("field", ["no_load_speed", "sigma"])
def test_item11_identify_refuses_infinite_readings(capsys, tmp_path, field):
    text = EXPERIMENTS.read_text(encoding="utf-8")
    lines = text.splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("no_load_speed"))
    lines[i] = ("no_load_speed = { value = inf, unit = \"m/s\" }" if field == "no_load_speed"
                else "no_load_speed = { value = 0.7, unit = \"m/s\", sigma = inf }")
    bad = tmp_path / "e.toml"
    bad.write_text("\n".join(lines) + "\n", encoding="utf-8")
    rc, _, err = cli(capsys, "identify", bad, "-o", tmp_path / "v.toml")
    assert rc == 2
    one_error(err, str(bad), "drive.no_load_speed." + ("value" if field == "no_load_speed"
                                                       else "sigma"), "= inf", "finite")
    assert not (tmp_path / "v.toml").exists()


# 12 -----------------------------------------------------------------------------------------
def test_item12_every_output_is_checked_before_the_work(capsys, tmp_path):
    csv, fig = tmp_path / "o.csv", tmp_path / "o.xyz"
    rc, out, err = cli(capsys, "run", "straight", "--csv", csv, "--plot", fig)
    assert rc == 2 and out == ""
    one_error(err, "--plot", "'.png', '.pdf', '.svg'")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_item12_an_unwritable_directory_is_found_first(capsys, tmp_path):  # pragma: no cover
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    rc, out, err = cli(capsys, "run", "straight", "--csv", ro / "o.csv")
    assert rc == 4 and out == ""
    one_error(err, "cannot write in")


# 13 -----------------------------------------------------------------------------------------
def test_item13_a_second_sweep_on_one_output_is_refused(tmp_path):
    pytest.importorskip("numba")
    from skidsteer.workflows import sweep

    spec = sweep.check_spec({"scenario": "curve", "samples": 2, "parameters": {
        "mass.mass": {"distribution": "uniform", "low": 11.0, "high": 12.0}}})
    parts = tmp_path / "r.csv.parts"
    parts.mkdir()
    (parts / "lock").write_text(str(os.getppid()))  # a live process holds it
    with pytest.raises(ss.ParameterError, match=rf"another sweep \(process {os.getppid()}\)"):
        sweep.run_sweep(spec, tmp_path / "r.csv")
    assert sorted(p.name for p in parts.iterdir()) == ["lock"]  # nothing of it touched


def test_item13_a_truncated_chunk_is_dropped(tmp_path):
    from skidsteer.workflows import sweep

    good = tmp_path / "good.npz"
    sweep._save_part(good, {"end_x": np.arange(3.0)})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.npz"]  # no .tmp left
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[:40])
    assert sweep._load_part(cut, 3) is None and not cut.exists()
    assert sweep._load_part(good, 4) is None  # the wrong number of rows: not this chunk
    sweep._save_part(good, {"end_x": np.arange(3.0)})
    np.testing.assert_array_equal(sweep._load_part(good, 3)["end_x"], np.arange(3.0))


# 14 -----------------------------------------------------------------------------------------
def test_item14_disk_full_is_exit_4_naming_the_output(capsys, tmp_path, monkeypatch):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("skidsteer.vehicle.files.os.fsync", full)
    out = tmp_path / "o.csv"
    rc, _, err = cli(capsys, "run", "straight", "--duration", "0.05", "--csv", out)
    assert rc == 4
    one_error(err, f"cannot write {str(out)!r}", "No space left on device")
    assert ".o.csv." not in err  # not the temporary file
    assert list(tmp_path.iterdir()) == []


def test_item14_dev_full_is_refused_not_replaced(capsys):
    if not os.path.exists("/dev/full"):  # pragma: no cover
        pytest.skip("no /dev/full")
    rc, _, err = cli(capsys, "run", "straight", "--duration", "0.05", "--csv", "/dev/full")
    assert rc == 2
    one_error(err, "'/dev/full'", "special file")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


# 15 -----------------------------------------------------------------------------------------
def test_item15_current_columns_are_nan_exactly_where_documented():
    from skidsteer.physics.drive import Hold, PrescribedSpeed

    doc = ss.Trajectory.to_csv.__doc__
    assert "current_left" in doc and "hold" in doc and "speed" in doc
    for inputs in (Hold(), PrescribedSpeed.constant(0.2, 0.2)):
        t = ss.simulate(inputs=inputs, model="slip", duration=0.05)
        assert np.isnan(t.outputs["current_left"]).all()
    t = ss.simulate(scenario="straight", model="slip", duration=0.05)
    assert np.isfinite(t.outputs["current_left"]).all()  # the motor model drives torque runs


# 17 -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("key, value, parts", [
    ("tyre.friction_coefficient", 0.0, ["tyre.friction_coefficient = 0.0", "no traction"]),
    ("geometry.cg_height", 1e30, ["geometry.cg_height = 1e+30 m", "at most 100 m"]),
])
def test_item17_meaningless_vehicles_are_refused(capsys, tmp_path, p3at, key, value, parts):
    path = vehicle_file(tmp_path, p3at, {key: value})
    rc, _, err = cli(capsys, "run", "straight", "--vehicle", path, "--model", "slip")
    assert rc == 2
    one_error(err, str(path), *parts)


def test_item17_overflowing_torques_never_return_inf(capsys, tmp_path):
    """1e300 N·m a side: the run either fails (exit 3, one line, nothing written) or returns
    finite results. The coulomb model's massless wheels give the second: traction is
    friction-limited, so the CG moves at most µ g t²/2 in t = 0.2 s (0.1 m for µ = 0.506)."""
    path = scenario_file(tmp_path, SHORT.replace("3.0", "1e300") + "[drive]\n"
                         "max_side_torque = 1e300\n")
    rc, _, err = cli(capsys, "run", path, "-o", tmp_path / "o.csv")
    if rc == 2:  # issue 25: a stall torque past 100 m g r is refused up front, by name
        one_error(err, "drive.max_side_torque")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
        return
    if rc == 3:
        one_error(err, "simulation failed", "non-finite")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
        return
    assert rc == 0
    data = np.genfromtxt(tmp_path / "o.csv", delimiter=",", names=True)
    cols = [c for c in data.dtype.names if not c.startswith("current")]  # NaN by definition
    assert all(np.all(np.isfinite(data[c])) for c in cols)
    x = data[next(c for c in data.dtype.names if c.startswith("x_"))]
    assert abs(x[-1]) <= 0.506 * 9.80665 * 0.2**2 / 2 * (1 + 1e-6)


# 18 -----------------------------------------------------------------------------------------
def test_item18_usage_errors_are_one_line(capsys):
    rc, _, err = cli(capsys, "run", "straight", "--model", "nope")
    assert rc == 2
    one_error(err, "argument --model", "'nope'", "skidsteer run --help")


def test_item18_ctrl_c_is_exit_130_without_a_traceback(capsys, monkeypatch):
    import skidsteer.simulate  # noqa: F401 (cmd_run imports simulate from it when it runs)

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(sys.modules["skidsteer.simulate"], "simulate", interrupted)
    rc, _, err = cli(capsys, "run", "straight")
    assert rc == 130
    one_error(err, "interrupted")
    with pytest.raises(KeyboardInterrupt):  # --debug lets Python show it
        main(["run", "straight", "--debug"])


def test_item18_internal_errors_are_one_line_unless_debug(capsys, monkeypatch):
    import skidsteer.simulate  # noqa: F401 (cmd_run imports simulate from it when it runs)

    def broken(*a, **k):
        raise AttributeError("'list' object has no attribute 'size'")

    monkeypatch.setattr(sys.modules["skidsteer.simulate"], "simulate", broken)
    rc, _, err = cli(capsys, "run", "straight")
    assert rc == 1
    one_error(err, "internal error: AttributeError", "--debug")


def test_item18_progress_line_is_ended_before_an_error():
    """The sweep's progress (skidsteer.progress.Steps): off a terminal every update is a line
    of its own, so an error printed after it starts on a fresh line; on a terminal the
    context manager stops the live display (ending its line) when an error leaves it."""
    import io

    from skidsteer.progress import Steps

    buf = io.StringIO()
    with pytest.raises(RuntimeError), Steps("sweep runs", file=buf) as steps:
        steps(1, 4)
        raise RuntimeError("boom")
    assert buf.getvalue().endswith("\n")
    assert "[1/4]" in buf.getvalue()


def test_item18_a_directory_given_as_a_file(capsys, tmp_path):
    rc, _, err = cli(capsys, "run", "straight", "--vehicle", tmp_path)
    assert rc == 2
    one_error(err, str(tmp_path), "is a directory")


@pytest.mark.parametrize("kwargs, parts", [
    ({"method": 5}, "method = 5: must be a method name"),
    ({"vehicle": "robot.toml"}, "vehicle = 'robot.toml': must be a skidsteer.Vehicle"),
    ({"atol": -1e-9}, "atol = -1e-09: must be a positive finite number"),
    ({"rtol": math.nan}, "rtol = nan: must be a positive finite number"),
    ({"model": ["slip"]}, "model = ['slip']"),
    ({"scenario": 5}, "scenario = 5: must be a Scenario"),
])
def test_item18_api_arguments_are_parameter_errors(kwargs, parts):
    kwargs = {"scenario": "straight", "duration": 0.05, **kwargs}
    with pytest.raises(ss.ParameterError) as e:
        ss.simulate(**kwargs)
    assert parts in str(e.value)


def test_system_errors_name_the_file_and_are_exit_4(capsys, monkeypatch):
    import skidsteer.simulate  # noqa: F401 (cmd_run imports simulate from it when it runs)

    def denied(*a, **k):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), "/srv/robot.toml")

    monkeypatch.setattr(sys.modules["skidsteer.simulate"], "simulate", denied)
    rc, _, err = cli(capsys, "run", "straight")
    assert rc == 4
    one_error(err, "'/srv/robot.toml'", "Permission denied")


# 4 (fixed earlier; the CLI side) --------------------------------------------------------------
@pytest.mark.parametrize("option", [["--method", "RK45"], ["--stop-on-liftoff"]])
def test_item4_mujoco_refuses_what_it_cannot_honour(capsys, option):
    rc, out, err = cli(capsys, "run", "straight", "--backend", "mujoco", *option)
    assert rc == 2 and out == ""
    one_error(err, "backend = 'mujoco'", "scipy and compiled backends only")


@pytest.mark.parametrize("reader", ["scenarios.from_dict", "workflows.sweep.check_spec",
                                    "vehicle.from_dict"])
def test_item18_api_readers_refuse_a_non_table(reader):
    import importlib

    module, fn = reader.rsplit(".", 1)
    f = getattr(importlib.import_module(f"skidsteer.{module}"), fn)
    with pytest.raises(ss.ParameterError, match="expected a table, got list"):
        f([1, 2])
