"""The first hour of a new user (issue 26, item 6), each as a check of what the command line
prints: turns that do not turn say why, words instead of NaN, the thesis's marker on its own
robot only, vehicle files that say what they need, fitted values called fitted, progress that
says how long, every figure announced, and the default install's headline command without a
"stalled" it cannot act on."""

import importlib.util
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import cli
from skidsteer.logs.fit import Estimate
from skidsteer.progress import Steps
from skidsteer.views import plots
from skidsteer.workflows import compare, validate

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def run_cli(capsys, *argv):
    rc = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_a_commanded_turn_that_does_not_turn_says_why(capsys):
    # the case: the Husky across a 10° ramp, 5 and 9 N*m: both sides saturate, and the
    # torque difference never overcomes the turning resistance; the heading does not move
    rc, out, err = run_cli(capsys, "run", EXAMPLES / "ramp_turn.toml", "--vehicle",
                           "husky_a200", "--torque", "5", "9", "--slope-deg", "10")
    assert rc == 0 and "yaw 90.00°" in out
    line, = [ln for ln in err.splitlines() if "(a turn)" in ln]
    assert line.startswith("warning: the sides were commanded 5 and 9 N*m (a turn)")
    assert "both sides saturated" in line and "never overcame the turning resistance" in line
    assert "warning" not in out  # warnings on stderr only
    # a turn that turns: no such warning (the thesis's curve, shortened)
    rc, _, err = run_cli(capsys, "run", "curve", "--duration", "1")
    assert rc == 0 and "(a turn)" not in err


def test_turning_resistance_bound_is_the_static_lateral_friction_moment():
    """M_res = µ m g cos α · 2ab/(a+b): with a = b = L/2 it is µ m g cos α · L/2, the moment
    of the axles' full lateral friction µ m g cos α/2 each at arm L/2."""
    v = ss.pioneer3at().with_changes(**{"geometry.cg_to_front_axle": 0.2,
                                        "geometry.cg_to_rear_axle": 0.2})
    traj = ss.simulate(v, inputs=ss.ConstantTorque(0.3, 0.6), duration=0.3)
    warning, = cli.turn_warnings(traj)  # 0.3 N*m apart: far too little to turn it
    bound = float(re.search(r"up to ([\d.]+) N\*m", warning).group(1))
    mu, m = v.tyre.friction_coefficient, v.mass.mass
    # printed to 3 significant figures: within half a unit of the third (0.05 in 35.6)
    assert bound == pytest.approx(mu * m * 9.80665 * 0.2, abs=0.05)


def test_words_not_nan():
    # compare's report of a quantity a run has no figure for (no steady circle): words
    assert compare._figure(math.nan, 10) == " no circle"
    assert compare._figure(0.7261, 10) == "     0.726"
    traj = ss.simulate(ss.pioneer3at(), "curve", duration=0.5)  # too short to settle
    summary = cli._summary(traj, ss.SCENARIOS["curve"], thesis_robot=True)
    assert "nan" not in summary.lower()
    assert "this run no steady circle" in summary


def test_the_thesis_marker_is_the_p3ats_only():
    p3at = ss.simulate(ss.pioneer3at(), "curve", duration=0.3)
    husky = ss.simulate(ss.vehicle.load_or_preset("husky_a200"), "curve", duration=0.3)
    assert plots.thesis_marker(p3at) == ss.MARKER
    assert plots.thesis_marker(husky) is None
    ax = plots.top_view(husky)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert not any("behind the CG" in t for t in labels), labels
    ax = plots.top_view(p3at)
    assert any("0.23 m behind the CG" in t.get_text() for t in ax.get_legend().get_texts())
    summary = cli._summary(husky, ss.SCENARIOS["curve"], thesis_robot=False)
    assert "marker" not in summary


def test_vehicle_check_lists_what_is_needed_and_never_a_key_with_a_default(tmp_path, capsys):
    bad = tmp_path / "v.toml"
    bad.write_text('name = "r"\n[geometry]\ntrack = 0.4\n[mass]\nmass = 30\n')
    rc, out, err = run_cli(capsys, "vehicle", "check", bad)
    assert rc == 2
    assert ("drive: missing table [drive], which needs max_side_torque (N*m), no_load_speed "
            "(m/s)") in out
    assert "tyre: missing table [tyre], which needs friction_coefficient" in out
    for has_default in ("wheel_width", "body_length", "body_width", "body_height"):
        assert has_default not in out
    assert "geometry.wheel_radius: missing" in out  # what the defaults are computed from
    assert "src/" not in out + err


def test_the_slip_models_error_names_every_missing_table_and_no_repository_path(capsys,
                                                                              tmp_path):
    text = (EXAMPLES / "my_robot.toml").read_text()
    short = tmp_path / "no_slip.toml"
    short.write_text(re.split(r"\n\[contact\]", text)[0] + "\n")
    rc, _, err = run_cli(capsys, "run", "straight", "--model", "slip", "--vehicle", short,
                         "--duration", "0.1")
    assert rc == 2
    assert "[contact]" in err and "[motor]" in err and "skidsteer vehicle template" in err
    assert "src/" not in err and err.count("error:") == 1


def test_fitted_log_parameters_say_fitted():
    assert Estimate(0.5, 0.01).how == "fitted"
    assert Estimate(0.5, math.nan).how == "chosen: no interval"
    assert "measured" not in Estimate(0.5, 0.01).how


def test_progress_off_a_terminal_is_a_line_a_stage_never_cut():
    out = io.StringIO()
    with Steps("runs", file=out) as steps:
        for k in range(101):
            steps(k, 100, "a very long stage name " * 6 if k < 50 else "second stage")
    lines = out.getvalue().splitlines()
    # a line for each of the 2 stages' starts, each tenth of the total, and the end
    assert 10 <= len(lines) <= 14, lines
    assert all("left " in ln for ln in lines)
    assert max(map(len, lines)) > 150  # not cut to 80 columns


def test_validate_without_numba_says_not_run_and_what_to_install(monkeypatch):
    real = validate.simulate

    def no_numba(*args, **kwargs):
        if kwargs.get("backend") == "compiled":
            raise ImportError("backend 'compiled' needs numba: pip install 'skidsteer[fast]'")
        return real(*args, **kwargs)

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(validate, "simulate", no_numba)
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "numba" else find_spec(name, *a))
    rows = validate.validation_rows(models=["thesis-listing"], runs=["straight"])
    text = validate.format_table(rows) + "\n".join(validate.row_notes(rows))
    assert "not run" in text and "skidsteer[fast]" in text
    assert "stalled" not in text and "max_evaluations" not in text


def test_validate_announces_every_figure_it_writes(tmp_path, capsys):
    out_dir = tmp_path / "figs"
    rc, out, _ = run_cli(capsys, "validate", "--models", "slip:friction-circle", "--plots",
                         out_dir)
    assert rc == 0
    written = {str(p) for p in out_dir.iterdir()}
    announced = set(re.findall(r"^wrote (.+)$", out, re.MULTILINE))
    assert written == announced and len(written) >= 5


def test_pick_backend_and_every_long_command_show_time_left(capsys):
    # track's closed loop reports progress with the time left on stderr
    rc, _, err = run_cli(capsys, "track", "line", "--model", "unicycle", "--backend", "scipy")
    assert rc == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("[")]
    assert lines and all(" left " in ln for ln in lines) and len(lines) <= 14
    assert np.all(np.diff([int(ln[1:ln.index("/")]) for ln in lines]) > 0)


@pytest.mark.parametrize("order", ["skidsteer first", "gymnasium first", "probed first"])
def test_gymnasium_make_works_after_import_skidsteer(order):
    """gymnasium.make("skidsteer/SkidSteer-v0") after `import skidsteer`, in either order of
    import (and after a find_spec probe of gymnasium), without `import skidsteer` importing
    gymnasium itself (a fresh interpreter each)."""
    pytest.importorskip("gymnasium")
    import subprocess
    import sys

    ENV_ID = ss.GYM_ENV_ID

    first = {"skidsteer first": "import skidsteer, sys; assert 'gymnasium' not in sys.modules;"
                                " import gymnasium",
             "gymnasium first": "import gymnasium, skidsteer",
             "probed first": "import importlib.util, skidsteer; "
                             "importlib.util.find_spec('gymnasium'); import gymnasium"}[order]
    code = f"{first}; env = gymnasium.make({ENV_ID!r}); print(type(env.unwrapped).__name__)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False, timeout=300,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT / "src")})
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "SkidSteerEnv"
