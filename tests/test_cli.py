"""CLI: exit codes, one-line errors, nothing half-written."""

import json

import pytest
import tomli_w

from skidsteer import vehicle as vh
from skidsteer.cli import main


def write_vehicle(tmp_path, p3at, group, key, value):
    """The preset as a vehicle file with one entry set (or added) to ``value``."""
    d = vh.to_dict(p3at)
    d[group][key] = value
    path = tmp_path / "v.toml"
    path.write_text(tomli_w.dumps(d))
    return path


def run_cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_scenarios_lists_the_registry(capsys):
    rc, out, _ = run_cli(capsys, "scenarios")
    assert rc == 0
    for name in ("straight", "curve", "incline", "circle-flat", "circle-uphill",
                 "circle-downhill"):
        assert name in out


def test_run_prints_a_summary_and_writes_csv_and_plot(capsys, tmp_path):
    csv_path, png = tmp_path / "s.csv", tmp_path / "s.png"
    rc, out, _ = run_cli(capsys, "run", "straight", "-o", str(csv_path), "--plot", str(png))
    assert rc == 0
    assert "distance" in out and "measured 4.620" in out
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:7] == ["t [s]", "x [m]", "y [m]", "yaw [rad]", "vx [m/s]", "vy [m/s]",
                          "wz [rad/s]"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("case", ["negative_mass", "unknown_key", "cg_behind_rear"])
def test_bad_vehicle_file_fails_cleanly(capsys, tmp_path, p3at, case):
    path = {
        "negative_mass": lambda: write_vehicle(tmp_path, p3at, "mass", "mass", -1.0),
        "unknown_key": lambda: write_vehicle(tmp_path, p3at, "tyre", "grip", 1.0),
        "cg_behind_rear": lambda: write_vehicle(tmp_path, p3at, "geometry", "cg_to_rear_axle",
                                                -0.03),
    }[case]()
    out_csv = tmp_path / "out.csv"
    rc, _out, err = run_cli(capsys, "run", "straight", "--vehicle", str(path), "-o",
                           str(out_csv))
    assert rc == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    assert {"negative_mass": "mass.mass = -1.0", "unknown_key": "tyre.grip: unknown key",
            "cg_behind_rear": "behind the rear axle"}[case] in err
    assert not out_csv.exists()
    assert list(tmp_path.iterdir()) == [path]  # nothing else, no temporary left behind


def test_nan_torque_in_a_scenario_file_fails_cleanly(capsys, tmp_path):
    sc = tmp_path / "nan.toml"
    sc.write_text('name = "bad"\nduration = 1.0\n[inputs]\ntype = "constant"\n'
                  "left = nan\nright = 1.0\n")
    out_csv = tmp_path / "out.csv"
    rc, _, err = run_cli(capsys, "run", str(sc), "-o", str(out_csv))
    assert rc == 2 and "inputs.left = nan" in err
    assert not out_csv.exists()


def test_missing_torque_csv_fails_cleanly(capsys, tmp_path):
    sc = tmp_path / "csvrun.toml"
    sc.write_text('name = "csvrun"\nduration = 1.0\n[inputs]\ntype = "csv"\n'
                  'path = "missing.csv"\n')
    rc, _, err = run_cli(capsys, "run", str(sc), "--plot", str(tmp_path / "p.png"))
    assert rc == 2 and "missing.csv" in err and "not found" in err
    assert not (tmp_path / "p.png").exists()


def test_unknown_scenario_and_missing_output_directory(capsys, tmp_path):
    rc, _, err = run_cli(capsys, "run", "figure-eight")
    assert rc == 2 and "unknown" in err
    rc, _, err = run_cli(capsys, "run", "straight", "-o", str(tmp_path / "no" / "x.csv"))
    assert rc == 2 and "does not exist" in err


def test_validate_table_and_json(capsys, tmp_path):
    out_json = tmp_path / "v.json"
    rc, out, _ = run_cli(capsys, "validate", "--models", "coulomb", "-o", str(out_json))
    assert rc == 0
    assert "| straight | distance | 4.620" in out
    rows = json.loads(out_json.read_text())["rows"]
    assert {r["run"] for r in rows} >= {"straight", "curve", "incline"}
    straight = next(r for r in rows if r["run"] == "straight")
    assert straight["errors_percent"]["matlab"] == pytest.approx(100 * (4.79 - 4.62) / 4.62)


def test_validate_rejects_unknown_model(capsys):
    rc, _, err = run_cli(capsys, "validate", "--models", "adams")
    assert rc == 2 and "'adams'" in err and "must be one of" in err


def test_validate_plot_naming_a_file_is_refused_before_any_run(capsys, tmp_path):
    f = tmp_path / "figures"
    f.write_text("mine")
    rc, out, err = run_cli(capsys, "validate", "--plot", str(f))
    assert rc == 2 and "--plot" in err and "is a file" in err
    assert f.read_text() == "mine" and "straight" not in out  # untouched, nothing simulated


def test_a_backend_that_is_not_installed_shows_as_not_run():
    from skidsteer.workflows.validate import Row, format_table

    row = Row("straight", "distance", "measured", 4.62, None, None, models={"mujoco": None},
              failures={"mujoco": "not run: the MuJoCo backend needs mujoco"})
    text = format_table([row])
    assert "| not run |" in text and "stalled" not in text
