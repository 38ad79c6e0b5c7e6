"""Outputs name what they hold: command columns by input mode with units, units in the CSV
header and in ``DataFrame.attrs``, current columns NaN exactly where no motor model runs, and
``simulate``'s docstring naming every model and input mode (issue 13, item 3)."""

import csv
import io
import re

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import models
from skidsteer.physics import drive
from skidsteer.simulate import BACKENDS, simulate
from skidsteer.trajectory import COMMAND_COLUMNS

SHORT = 0.1  # s: enough samples (output_dt 0.01 s) to see a column's content


def schedules():
    return {"torque": ss.ConstantTorque(2.0, 3.0), "hold": ss.Hold(),
            "speed": ss.PrescribedSpeed.constant(0.2, 0.4),
            "pid": ss.SpeedCommand.constant(0.2, 0.4)}


def test_simulate_docstring_names_every_model_and_input_mode():
    doc = simulate.__doc__
    modes = {c.mode for c in vars(drive).values()
             if isinstance(c, type) and isinstance(getattr(c, "mode", None), str)}
    assert modes == set(COMMAND_COLUMNS)  # every drive mode has its columns
    for mode in modes:
        assert f'``"{mode}"``' in doc, mode
    for cls in vars(drive).values():
        if isinstance(cls, type) and isinstance(getattr(cls, "mode", None), str):
            assert cls.__name__ in doc, cls.__name__
    for b in BACKENDS:
        assert f'``"{b}"``' in doc
    for name in models.MODELS:
        # the model's bullet names exactly the modes the registry gives it
        bullet = re.search(rf'\* ``"{re.escape(name)}"``:(.*?)(?=\n\s*\*|\n\s*method)', doc,
                           re.DOTALL)
        assert bullet, name
        named = set(re.findall(r'``"(\w+)"``', bullet.group(1))) & modes
        assert named == set(models.get(name).modes), name


@pytest.mark.parametrize("mode", ["torque", "hold", "speed", "pid"])
def test_command_columns_are_named_by_mode_with_units(mode, p3at):
    tr = ss.simulate(p3at, inputs=schedules()[mode], duration=SHORT, model="slip")
    cols, units = tr.to_named(), tr.units()
    names, unit = COMMAND_COLUMNS[mode]
    cmd_cols = [c for c in cols if c.endswith("_cmd")]
    assert cmd_cols == list(names)
    if mode in ("speed", "pid"):
        assert names == ("rim_left_cmd", "rim_right_cmd") and unit == "m/s"
        assert np.all(cols["rim_left_cmd"] == 0.2) and np.all(cols["rim_right_cmd"] == 0.4)
    if mode == "torque":
        assert unit == "N*m" and np.all(cols["tau_right_cmd"] == 3.0)
    assert set(units) == set(cols)
    assert units["t"] == "s" and units["vx"] == "m/s" and units["wz"] == "rad/s"
    assert units["N1"] == "N" and units["tau_left"] == "N*m" and units["current_left"] == "A"
    # the CSV header carries every unit, in column order
    header = next(csv.reader(io.StringIO(tr.to_csv())))
    assert header == [f"{n} [{units[n]}]" for n in cols]


@pytest.mark.parametrize("model, mode, has_current", [
    ("coulomb", "torque", False), ("coulomb", "pid", False),   # the torque envelope: no motor
    ("slip", "torque", True), ("slip", "pid", True),           # the DC motor model runs
    ("slip", "hold", False), ("slip", "speed", False),         # locked or ideal source
])
def test_current_columns_are_nan_exactly_where_no_motor_model_runs(p3at, model, mode,
                                                                   has_current):
    inputs = schedules()[mode]
    if model == "coulomb" and mode == "pid":
        # equal set-points: unequal ones from rest cost the coulomb model ~60,000 evaluations
        # in the first 0.02 s (its PI loop against the exact-stick switch; noted, not fixed)
        inputs = ss.SpeedCommand.constant(0.3, 0.3)
    tr = ss.simulate(p3at, inputs=inputs, duration=SHORT, model=model)
    cur = tr.outputs["current_left"]
    assert (np.isfinite(cur).all() if has_current else np.isnan(cur).all())
    if has_current:
        assert np.abs(cur).max() > 0  # a driven robot draws current
    doc = ss.Trajectory.__doc__  # and the docs say so, for the same cases
    assert "NaN" in doc and "``coulomb``" in doc and '``"hold"``' in doc


def test_pandas_attrs_carry_units_and_mode(p3at):
    pytest.importorskip("pandas")
    tr = ss.simulate(p3at, inputs=schedules()["speed"], duration=SHORT, model="slip")
    df = tr.to_pandas()
    assert df.attrs["input_mode"] == "speed" and df.attrs["model"] == "slip"
    assert df.attrs["units"]["rim_left_cmd"] == "m/s" and df.attrs["units"]["t"] == "s"
    assert set(df.columns) | {"t"} == set(df.attrs["units"])
