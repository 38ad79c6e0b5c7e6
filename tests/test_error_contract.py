"""Issue 25's remaining bad inputs, each a named case of the command line's contract
(:mod:`skidsteer.errors`): exit 2, one ``error: ...`` line naming the field or option and
its value, no traceback, refused before the work it would have started."""

from __future__ import annotations

import importlib.util
import math
import time

import pytest

import skidsteer as ss
from skidsteer import vehicle as vh
from skidsteer.cli import main

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def _exit_2(capsys, argv, *needles, within=None):
    t = time.perf_counter()
    rc = main([str(a) for a in argv])
    took = time.perf_counter() - t
    out, err = capsys.readouterr()
    assert rc == 2, (rc, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err + out
    for n in needles:  # `vehicle check` lists the problems on stdout
        assert n in err + out, err + out
    if within is not None:  # refused before the run: far below the run's own time
        assert took < within, took
    return err


@pytest.mark.parametrize("argv, needle", [
    (["--rate", "1e9"], "controller calls"),
    (["--duration", "1e9"], "controller calls"),
    (["--rate", "nan"], "rate = nan"),
    (["--rate", "-1"], "rate = -1"),
    (["--plot", "p.xyz"], "p.xyz"),
])
def test_track_sizes_and_suffix_are_checked_first(capsys, tmp_path, argv, needle):
    """`track line --rate 1e9` and `--duration 1e9` hung; `--plot p.xyz` ran the whole run and
    then failed with exit 1. Each is now refused before the plant is built (the steady-turn
    measurement and the run take seconds; 30 s is the bound of a loaded machine's imports
    and the default duration's computation, far below the hang)."""
    err = _exit_2(capsys, ["track", "line", *argv], needle, within=30.0)
    if "controller calls" in err:
        assert "allowed" in err  # it says what is allowed
    assert not (tmp_path / "p.xyz").exists()


def test_initial_yaw_rate_beyond_any_robot_is_refused():
    """`run` with `initial.yaw_rate = 1e6` ran past 120 s."""
    with pytest.raises(ss.ParameterError, match=r"initial\.yaw_rate = 1e\+06 rad/s"):
        ss.InitialState(yaw_rate=1e6)
    with pytest.raises(ss.ParameterError, match=r"initial\.vx"):
        ss.InitialState(vx=-1e3)
    ss.InitialState(vx=99.0, yaw_rate=-99.0)  # within the bound: accepted


def test_max_side_torque_beyond_any_tyre_is_refused(p3at):
    """`drive.max_side_torque = 1e30` ran past 120 s: refused above 100 m g r (the robot's
    weight at the rim times a µ of 100); inf (no limit) and the thesis's 10 N·m stay."""
    with pytest.raises(ss.ParameterError, match=r"drive\.max_side_torque = 1e\+30"):
        p3at.with_changes(**{"drive.max_side_torque": 1e30, "drive.no_load_speed": math.inf})
    cap = 100 * p3at.mass.mass * vh.STANDARD_GRAVITY * p3at.geometry.wheel_radius
    p3at.with_changes(**{"drive.max_side_torque": 0.99 * cap})
    p3at.with_changes(**{"drive.max_side_torque": math.inf, "drive.no_load_speed": math.inf})


def test_battery_voltage_beyond_any_battery_is_refused(p3at):
    """`battery_voltage = 1e30` was accepted and printed "CG ⌀ nan"."""
    with pytest.raises(ss.ParameterError, match=r"motor\.battery_voltage = 1e\+30 V"):
        p3at.with_changes(**{"motor.battery_voltage": 1e30})


def test_a_nan_written_for_an_unused_field_is_refused(p3at, tmp_path):
    """`shear_modulus = nan` was accepted where the law (friction circle) does not use it:
    NaN is the reader's mark of "unset", but one written in the file is a bad value."""
    d = vh.to_dict(p3at)
    d["contact"]["shear_modulus"] = math.nan
    problems = vh.parse(d)[1]
    assert any("contact.shear_modulus = nan" in p for p in problems), problems
    del d["contact"]["shear_modulus"]  # left out: unset, as before
    assert vh.parse(d)[1] == []


def test_validate_with_no_models_is_refused(capsys):
    """`validate --models ''` ran every model."""
    _exit_2(capsys, ["validate", "--models", ""], "model variant ''")


def test_a_fifo_or_a_device_is_refused_not_read(capsys, tmp_path):
    """A FIFO with no writer blocked forever, `/dev/zero` as a vehicle file or as a
    scenario's torque CSV read without end: inputs must be regular files."""
    import os

    fifo = tmp_path / "vehicle.toml"
    os.mkfifo(fifo)
    _exit_2(capsys, ["vehicle", "check", fifo], "not a regular file", within=30.0)
    _exit_2(capsys, ["vehicle", "check", "/dev/zero"], "not a regular file", within=30.0)
    sc = tmp_path / "s.toml"
    sc.write_text('name = "z"\nduration = 0.05\n[inputs]\ntype = "csv"\npath = "/dev/zero"\n')
    _exit_2(capsys, ["run", sc], "/dev/zero", within=30.0)


def test_an_input_file_over_the_size_cap_is_refused(tmp_path, monkeypatch):
    big = tmp_path / "v.toml"
    big.write_bytes(b"#" * 2048)
    monkeypatch.setattr("skidsteer.vehicle.files.MAX_INPUT_BYTES", 1024)
    with pytest.raises(ss.ParameterError, match="larger than"):
        vh.read_text(big, "vehicle file")


@pytest.mark.parametrize("content, needle", [
    (b"x,y\n\x00\x9f\xff\xfe,\x81\n", "not UTF-8"),
    (b"x,y\n0,0\n1e300,0\n", "within"),
    (b"x,y\n0,0\n1,inf\n", "within"),
])
def test_a_bad_waypoint_csv_is_exit_2(capsys, tmp_path, content, needle):
    """A binary waypoint CSV or a point at 1e300 ended in exit 1 (internal error)."""
    p = tmp_path / "w.csv"
    p.write_bytes(content)
    _exit_2(capsys, ["track", p], needle, within=30.0)


def _ended(proc, timeout: float) -> str:
    """The stderr of ``proc`` once it ends; past ``timeout`` s it is killed (so that a failed
    interrupt test leaves no command running on) and the test fails."""
    import subprocess

    try:
        return proc.communicate(timeout=timeout)[1]
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise


def test_sigterm_is_handled_as_sigint_with_exit_143(tmp_path):
    """SIGTERM was not handled (the process died by the signal, -15, without clean-up).
    A long run (coulomb on scipy's RK45, whose right-hand side is Python) is sent SIGTERM
    once it is running: exit 143, one error line, no traceback."""
    import os
    import signal
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-c", ("import sys; from skidsteer.cli import main; "
                                "print('ready', flush=True); sys.exit(main(['run', "
                                "'--torque', '3', '3', '--duration', '600']))")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(2.0)  # inside main: parsing done, the run going
    proc.send_signal(signal.SIGTERM)
    err = _ended(proc, 60)
    assert proc.returncode == 143, (proc.returncode, err)
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "error: terminated (SIGTERM)"


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="needs numba")
@pytest.mark.parametrize("sig, code", [("SIGINT", 130), ("SIGTERM", 143)])
def test_ctrl_c_ends_a_compiled_run_within_2_s(tmp_path, sig, code):
    """A compiled kernel does not return to Python until it ends, so Ctrl-C used to wait
    for the whole run (here the listing over 500 s with a cap of 400 million evaluations:
    minutes). The kernel now runs on a worker thread and the signal ends the command
    within the issue's 2 s (measured 1.5-1.6 s on the loaded 2-core machine), exit 130 or
    143, no traceback."""
    import os
    import signal
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-c", ("import sys; from skidsteer.cli import main; "
                                "import skidsteer.models.thesis_listing as listing; "
                                "listing.max_evaluations = 400_000_000; "
                                "print('ready', flush=True); sys.exit(main(['run', 'straight', "
                                "'--model', 'thesis-listing', '--backend', 'compiled', "
                                "'--duration', '500']))")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(4.0)  # the kernel loaded from numba's cache and running
    t = time.perf_counter()
    proc.send_signal(getattr(signal, sig))
    err = _ended(proc, 120)
    took = time.perf_counter() - t
    assert proc.returncode == code, (proc.returncode, err)
    assert "Traceback" not in err
    assert took < 2.0, took


_SWEEP_SPEC = ('scenario = "sc.toml"\nsamples = 100000\nseed = 7\n'
               '[parameters."tyre.friction_coefficient"]\n'
               'distribution = "normal"\nmean = 0.506\nstd = 0.02\n')
_SWEEP_SCENARIO = ('name = "long"\nduration = 30.0\n[inputs]\ntype = "constant"\n'
                   'left = -5.0\nright = 9.0\n')


@pytest.mark.parametrize("argv", [
    # the thesis's curve torques for 3,000 s on scipy's RK45 (its right-hand side Python):
    # about 300,000 evaluations, minutes (straight at 3 / 3 N·m RK45 strides: 2.5 s)
    ["run", "--torque", "9", "-5", "--duration", "3000", "--backend", "scipy"],
    ["track", "circle", "--duration", "20000", "--backend", "scipy"],
    ["validate", "--plots", "figs"],
    ["logs", "fit", str(ROOT / "tests/data/borealtc/ICE/pro_04.csv"), "-o", "fit.toml"],
    ["sweep", "spec.toml", "-o", "out.csv"],
], ids=["run", "track", "validate", "logs-fit", "sweep"])
def test_ctrl_c_ends_any_long_command_within_2_s(tmp_path, argv):
    """Ctrl-C (SIGINT) sent to each long command while it works: exit 130 within the issue's
    2 s, the last line ``error: interrupted``, no traceback. Each is started well past its
    start-up (5 s) and would run minutes on; a command that had already finished would exit
    0 and fail here, so each is sized to be still working then."""
    import os
    import signal
    import subprocess
    import sys

    (tmp_path / "spec.toml").write_text(_SWEEP_SPEC, encoding="utf-8")
    (tmp_path / "sc.toml").write_text(_SWEEP_SCENARIO, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-c", ("import sys; from skidsteer.cli import main; "
                                f"print('ready', flush=True); sys.exit(main({argv!r}))")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(5.0)  # parsing and loading done, the work going
    assert proc.poll() is None, proc.communicate()
    t = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    err = _ended(proc, 120)
    took = time.perf_counter() - t
    assert proc.returncode == 130, (proc.returncode, err)
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "error: interrupted"
    assert took < 2.0, took


class _InterruptedInCallback:
    """An object whose finaliser raises KeyboardInterrupt: Python sends that to
    ``sys.unraisablehook`` and goes on, as it does with Ctrl-C inside a ctypes callback
    (numba compiling through llvmlite)."""

    def __del__(self):
        raise KeyboardInterrupt


def _command(after):
    import argparse

    from skidsteer import errors

    def func(args):
        _InterruptedInCallback()  # finalised at once: the interrupt goes to the hook
        return after()

    def build():
        parser = argparse.ArgumentParser(prog="skidsteer")
        parser.set_defaults(func=func)
        return parser

    return lambda: errors.run(build, [])


def test_ctrl_c_swallowed_by_a_c_callback_still_ends_the_command_as_interrupted(capsys):
    """The cold CI's `validate` under Ctrl-C (2026-12-24): the interrupt arrived in numba's
    compile, inside an llvmlite ctypes callback, was printed as a traceback there, and numba
    then failed with "no compiled object yet": exit 1, "internal error". The interrupt is
    raised again before that error: exit 130, no traceback."""
    reached = []

    def fail():
        reached.append("fail")
        raise RuntimeError("no compiled object yet for <Library 'rhs'>")

    assert _command(fail)() == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "error: interrupted"
    assert reached == []  # ended at the first call after the callback, not by numba's error


def test_ctrl_c_swallowed_where_the_work_goes_on_still_ends_the_command(capsys):
    """A fresh clone's `validate` (2026-12-24): the interrupt swallowed in numba's compile,
    the compile went on without an error, and the command ran on to exit 0 after 23 s. The
    work after the callback (here a loop of 2,000 steps of 1 ms) is cut at its first
    call: exit 130 at once, `error: interrupted`, no traceback."""
    steps = []

    def work():
        for i in range(2000):
            steps.append(i)
            time.sleep(1e-3)
        return 0

    assert _command(work)() == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "error: interrupted"
    assert steps == []  # the loop's first call (append) was where it ended


_COMPILE_INTERRUPTED = """
import argparse, sys
from numba.core import codegen
original = codegen.CPUCodeLibrary._object_compiled_hook.__func__
def compiled(cls, ll_module, buf):  # llvmlite calls it through ctypes as the object is built
    if not hasattr(compiled, "fired"):
        compiled.fired = True
        raise KeyboardInterrupt  # Ctrl-C arriving inside that callback
    return original(cls, ll_module, buf)
codegen.CPUCodeLibrary._object_compiled_hook = classmethod(compiled)
import numba
from skidsteer import errors
def work(args):
    f = numba.njit(lambda x: x + 1)
    print("compiled", f(1), flush=True)
    return 0
def build():
    parser = argparse.ArgumentParser(prog="skidsteer")
    parser.set_defaults(func=work)
    return parser
sys.exit(errors.run(build, []))
"""


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="needs numba")
def test_ctrl_c_inside_numbas_compile_callback_ends_the_command():
    """The real callback: Ctrl-C raised inside llvmlite's ctypes callback that hands numba
    the compiled object (`CPUCodeLibrary._object_compiled_hook`). numba goes on and the
    function runs (before the fix the command printed "compiled 2" and exited 0); now it
    ends as interrupted before the compiled function runs."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run([sys.executable, "-c", _COMPILE_INTERRUPTED], check=False,
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 130, (done.returncode, done.stdout, done.stderr)
    assert "compiled" not in done.stdout
    assert "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines()[-1] == "error: interrupted"


def test_a_redelivered_ctrl_c_leaves_nothing_armed_and_the_users_profiler_back():
    """After the command ends as interrupted, no second interrupt is pending (the code after
    it runs), the profiler the user had set is back, and a later command that a swallowed
    interrupt does not touch runs to its end."""
    import sys

    events = []

    def profiler(frame, event, arg):
        events.append(event)

    sys.setprofile(profiler)
    try:
        assert _command(lambda: 0)() == 130
        after = sys.getprofile()
    finally:
        sys.setprofile(None)
    assert after is profiler
    assert sum(i for i in range(1000)) == 499500  # Python runs on, nothing raised

    from skidsteer import errors

    def quiet(args):
        return 0

    def build():
        import argparse
        parser = argparse.ArgumentParser(prog="skidsteer")
        parser.set_defaults(func=quiet)
        return parser

    assert errors.run(build, []) == 0
