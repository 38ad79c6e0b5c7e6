"""Instant start-up (issue 26, item 5) and one help vocabulary (item 6), as the parser builds.

The CPU times are measured by ``benchmarks/bench_startup.py``; here, what makes them small:
``skidsteer --help`` and ``--version`` build no sub-command, and no sub-command's parser
imports numpy, matplotlib, scipy, numba or the control package (numpy alone costs about
0.14 s of CPU, half the 0.3 s budget). Each check runs
in a fresh interpreter, since this one has imported everything already.
"""

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from skidsteer import cli

SRC = str(Path(__file__).resolve().parents[1] / "src")
HEAVY = ("scipy", "matplotlib", "numba", "control", "casadi", "mujoco", "rich")


def imported_by(argv):
    code = (f"import sys; from skidsteer.cli import build_parser; build_parser({argv!r}); "
            "print(' '.join(sorted(m.split('.')[0] for m in sys.modules)))")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         check=True).stdout
    return set(out.split())


def test_help_and_version_build_no_sub_command_and_import_no_numpy():
    for argv in (["--help"], ["--version"], []):
        mods = imported_by(argv)
        assert "numpy" not in mods and not mods & set(HEAVY), (argv, mods & {"numpy", *HEAVY})


@pytest.mark.parametrize("command", sorted(cli.COMMANDS))
def test_no_sub_command_parser_imports_numpy_or_a_heavy_package(command):
    mods = imported_by([command, "--help"])
    assert not mods & {"numpy", *HEAVY}, mods & {"numpy", *HEAVY}


def leaves(parser, path=()):
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    yield " ".join(path), parser
    for action in subs:
        for name, p in action.choices.items():
            yield from leaves(p, (*path, name))


def test_the_listing_says_what_each_sub_command_says_of_itself():
    full = cli.build_parser()
    action, = (a for a in full._actions if isinstance(a, argparse._SubParsersAction))
    own = {a.dest: a.help for a in action._choices_actions}
    assert own == cli.COMMANDS


def test_every_command_has_a_description_and_plain_help_text():
    """Every sub-command says what it does; no help text shows reST markup or a doubled
    percent sign (argparse formats help strings, not descriptions)."""
    for name, p in leaves(cli.build_parser()):
        assert p.description, f"skidsteer {name}: no description"
        text = p.format_help()
        assert "``" not in text and not re.search(r":(func|class|mod):", text), name
        assert "%%" not in text, name


def test_one_output_vocabulary():
    """-o/--output is a command's data file, never a figure; figures are --plot FILE (or
    --plots DIR); the spellings the docs use (validate --plots, track --json, compare
    --plot, run --csv) are shown by --help."""
    parsers = dict(leaves(cli.build_parser()))
    for name, p in parsers.items():
        for a in p._actions:
            if "-o" in a.option_strings and a.help != argparse.SUPPRESS:
                assert "figure" not in a.help, f"{name}: -o is a figure"
            if "--plot" in a.option_strings and a.help != argparse.SUPPRESS:
                assert a.metavar in ("FILE", "DIR", None), name

    def shown(cmd):
        return parsers[cmd].format_help()

    assert "--plots DIR" in shown("validate") and "--json FILE" in shown("track")
    assert "--plot FILE" in shown("compare") and "--csv FILE" in shown("run")
    assert "-o FILE, --output FILE" in shown("run")
    # one metavar per kind of value: degrees DEG, seconds S, files FILE, counts N
    for cmd in ("run", "track"):
        assert "--slope-deg DEG" in shown(cmd) and "--duration S" in shown(cmd)
    for name, p in parsers.items():
        for a in p._actions:
            if a.help == argparse.SUPPRESS or a.nargs == 0 or a.choices is not None:
                continue
            for option, metavar in cli.METAVARS.items():
                if option in a.option_strings and option != "--plot":  # --plots takes DIR
                    assert a.metavar == metavar, (name, option, a.metavar)


def test_run_and_track_default_to_auto_and_say_what_they_picked(capsys):
    ns = cli.build_parser().parse_args(["track", "circle"])
    assert ns.backend == "auto"
    assert cli.pick_backend("scipy", "track") == "scipy"  # asked for: no word
    assert capsys.readouterr() == ("", "")
    picked = cli.pick_backend("auto", "track")
    err = capsys.readouterr().out  # part of the summary, not a warning
    import importlib.util

    numba = importlib.util.find_spec("numba") is not None
    assert picked == ("compiled" if numba else "scipy")
    assert ("backend    compiled (auto" in err) == numba
    assert cli.pick_backend("auto", "run") == "scipy"
    assert ("costs less than numba's one-off compilation" in capsys.readouterr().out) == numba
