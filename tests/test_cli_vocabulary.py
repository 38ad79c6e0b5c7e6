"""One CLI vocabulary (issue 13, item 4): help on every option, ``-o/--output`` the main output
of every command that writes a file, ``--version``, run's inline inputs and terrain, the
saturation warning, merged lift-off events, ``calibrate --on FILE``, ``[i/n]`` progress."""

import argparse
import io
import types

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.backends.common import liftoff_intervals
from skidsteer.cli import build_parser, main
from skidsteer.progress import Steps
from skidsteer.workflows import calibrate, predict

WRITES_NOTHING = {"scenarios", "vehicle check", "compare"}
"""The commands that write no data file (compare writes only its figure, --plot): every other
command writes one through -o/--output."""


def leaves(parser, path=()):
    """Every runnable (sub)command parser, by its command words."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield " ".join(path), parser
        return
    for name, p in subs[0].choices.items():
        yield from leaves(p, (*path, name))


def run_cli(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_every_option_has_help_and_the_main_output_is_o_output():
    commands = dict(leaves(build_parser()))
    assert {"run", "validate", "calibrate", "vehicle template", "vehicle check",
            "vehicle inertia", "compare", "export", "report", "sweep", "identify",
            "logs fit", "logs predict", "logs crossval", "scenarios"} <= set(commands)
    for name, p in commands.items():
        for a in p._actions:
            if isinstance(a, argparse._HelpAction) or a.help == argparse.SUPPRESS:
                continue
            assert a.help and a.help.strip(), f"{name}: {a.option_strings or a.dest} has no help"
        visible = {s for a in p._actions if a.help != argparse.SUPPRESS
                   for s in a.option_strings}
        outputs = [a for a in p._actions if a.option_strings[:2] == ["-o", "--output"]
                   and a.help != argparse.SUPPRESS]
        if name in WRITES_NOTHING:
            assert not outputs, name
            continue
        assert len(outputs) == 1, f"{name}: its main output is not -o/--output"
        # the other outputs are --plot, --plots (a directory), --csv, --json; no other
        # spelling is shown
        assert not visible & {"--out", "--output-file"}, name
    assert {"--plot"} <= {s for a in commands["run"]._actions for s in a.option_strings}


def test_version(capsys):
    assert main(["--version"]) == 0  # the one error path returns argparse's exit code
    assert capsys.readouterr().out.strip() == f"skidsteer {ss.__version__}"


def test_old_spellings_still_work_as_hidden_aliases(capsys, tmp_path):
    rc, _, _ = run_cli(capsys, "run", "straight", "--duration", "0.1", "--csv",
                       tmp_path / "a.csv")
    assert rc == 0 and (tmp_path / "a.csv").is_file()
    ns = build_parser().parse_args(["validate", "--json", "v.json", "--plots", "d"])
    assert (ns.output, ns.plot) == ("v.json", "d")


def test_run_takes_inputs_terrain_and_duration_on_the_command_line(capsys, tmp_path):
    out_csv = tmp_path / "t.csv"
    rc, out, _ = run_cli(capsys, "run", "--torque", "2", "3", "--slope-deg", "10",
                         "--uphill-deg", "90", "--duration", "0.3", "-o", out_csv)
    assert rc == 0 and "slope 10.00° uphill 90.0°" in out and "duration   0.300 s" in out
    header, *rows = out_csv.read_text().splitlines()
    cols = [h.split(" [")[0] for h in header.split(",")]
    last = dict(zip(cols, map(float, rows[-1].split(","))))
    assert (last["tau_left_cmd"], last["tau_right_cmd"]) == (2.0, 3.0)
    rc, out, _ = run_cli(capsys, "run", "--speed", "0.2", "0.4", "--duration", "0.2",
                         "--model", "slip", "-o", out_csv)
    assert rc == 0 and "rim_left_cmd [m/s]" in out_csv.read_text().splitlines()[0]
    # a built-in scenario with one thing replaced is no longer the thesis's run
    rc, out, _ = run_cli(capsys, "run", "straight", "--slope-deg", "5", "--duration", "0.2")
    assert rc == 0 and "measured 4.620" not in out and "terrain, duration from the command" in out
    rc, _, err = run_cli(capsys, "run", "--torque", "1", "1")
    assert rc == 2 and "--duration is required" in err
    rc, _, err = run_cli(capsys, "run")
    assert rc == 2 and "give a scenario" in err


def test_a_saturated_command_is_warned_about(capsys, p3at):
    rc, _, err = run_cli(capsys, "run", "curve", "--duration", "0.3")
    assert rc == 0
    assert "warning: the right side's command saturated the torque envelope" in err
    assert "left side" not in err  # −5 N·m on the inner side stays inside the envelope
    # the warning means what it says: where it marks saturation the delivered torque is
    # below the 9 N·m asked for, and elsewhere it is the command
    tr = ss.simulate(p3at, "curve", duration=0.3)
    sat = tr.saturation()["right"]
    assert sat.any() and not sat.all()
    assert np.all(tr.outputs["tau_right"][sat] < 9.0 - 1e-6)
    assert np.allclose(tr.outputs["tau_right"][~sat], 9.0, atol=1e-9)
    rc, _, err = run_cli(capsys, "run", "--torque", "1", "1", "--duration", "0.3")
    assert rc == 0 and "warning" not in err


def test_liftoff_intervals_merge_chatter_and_drop_single_samples():
    t = np.round(np.arange(0, 2.0, 0.01), 10)
    ratio = np.ones_like(t)
    ratio[[3, 4, 6, 7, 8]] = -0.1      # off twice, 0.02 s apart: one event
    ratio[[50, 51, 52]] = -0.1         # a second, separate lift-off
    ratio[[150]] = -0.1                # a single sample: no interval, no event
    loads = {f"N{i}": np.where(ratio <= 0, 0.0 if i <= 2 else 100.0, 50.0) for i in (1, 2, 3, 4)}
    events = liftoff_intervals(t, {"min_load_ratio": ratio, **loads})
    assert [e.time for e in events] == [0.03, 0.5]
    assert "(2 times) from 0.030 s to 0.080 s" in events[0].detail
    assert "wheel(s) [1, 2]" in events[0].detail and "from 0.500 s to 0.520 s" in events[1].detail


def test_calibrate_on_accepts_a_scenario_file(tmp_path):
    sc = tmp_path / "my_straight.toml"
    sc.write_text('name = "my-straight"\nduration = 5.0\n[inputs]\ntype = "constant"\n'
                  "left = 3.4362\nright = 3.4362\n[[reference]]\nquantity = \"distance\"\n"
                  "measured = 4.62\nsigma = 0.05\n")
    run = str(sc)
    assert calibrate.is_scenario_file(run)
    assert calibrate.measured_value(run) == calibrate.measured_value("straight")
    assert calibrate.run_sigma(run) == calibrate.SIGMA["straight"]
    p3at = ss.pioneer3at()
    # the file is the built-in straight run: the same simulated figure
    assert calibrate.simulate_quantity(p3at, run, "coulomb") == pytest.approx(
        calibrate.simulate_quantity(p3at, "straight", "coulomb"), abs=1e-12)
    no_sigma = tmp_path / "no_sigma.toml"
    no_sigma.write_text(sc.read_text().replace("sigma = 0.05\n", ""))
    with pytest.raises(ss.ParameterError, match="needs sigma"):
        calibrate.calibrate(p3at, ["stall_torque"], [str(no_sigma)])
    ns = build_parser().parse_args(["calibrate", "--fit", "stall_torque", "--on", run,
                                    "-o", str(tmp_path / "f.toml")])
    assert ns.on == run


def test_progress_shows_counts_rate_elapsed_and_time_left():
    now, out = [100.0], io.StringIO()
    with Steps("work", file=out, clock=lambda: now[0]) as steps:
        for k in range(4):
            steps(k, 4, f"step {k + 1}")
            now[0] += 10.0
        steps(4, 4, "done")
    lines = out.getvalue().splitlines()
    assert len(lines) == 5 and lines[0].startswith("[0/4] step 1")
    # 2 steps in 20 s: rich estimates 10 s a step (0.1 a second), so 2 steps (20 s) left
    assert lines[2].startswith("[2/4] step 3") and "elapsed 0:00:20" in lines[2]
    assert "left 0:00:20" in lines[2] and " 0.1/s " in lines[2]
    assert " -/s " in lines[0]  # no estimate from one update
    assert lines[4].startswith("[4/4] done") and "left 0:00:00" in lines[4]


def test_predictive_reports_its_calibrations_as_i_of_n(monkeypatch):
    """validate --predict and report count the calibrations (fakes stand in for the fits)."""
    fake = types.SimpleNamespace(values={}, residuals_percent={}, at_bound=[], interval={},
                                 correlation=[], local_fits=1, starts_at_best=1)
    monkeypatch.setattr(predict, "calibrate", lambda *a, **k: fake)
    monkeypatch.setattr(predict, "propagate",
                        lambda fit, held: {r: (1.0, 0.1) for r in held})
    calls = []
    preds = predict.predictive(progress=lambda *a: calls.append(a))
    n = len(preds)
    assert n == len(predict.CALIBRATION_SETS) * len(ss.vehicle.CONTACT_LAWS)
    assert [c[:2] for c in calls] == [(k, n) for k in range(n + 1)]
    assert calls[0][2].startswith("calibrating ")
