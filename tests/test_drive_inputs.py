"""The drive's input schedules and the envelope (skidsteer.physics.drive): values over time, modes,
descriptions, and bad input named by field, value and what is allowed. Pure functions,
milliseconds: part of the mutation run's selection."""

import math
import re

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.physics.drive import (
    ConstantTorque,
    Hold,
    PiecewiseTorque,
    PrescribedSpeed,
    SampledTorque,
    SpeedCommand,
    envelope_clip,
    read_torque_csv,
)


def test_constant_torque_holds_its_values_and_names_bad_ones():
    c = ConstantTorque(1.5, -2.0)
    assert c(0.0) == c(7.3) == (1.5, -2.0)
    assert c.breakpoints == () and c.mode == "torque" and not c.locked
    assert c.describe() == "constant torque left 1.5 N·m, right -2 N·m"
    for side, args in (("left", (math.nan, 0.0)), ("right", (0.0, math.inf)),
                       ("left", (True, 0.0)), ("right", (0.0, "1"))):
        with pytest.raises(ss.ParameterError, match=rf"^inputs\.{side} = .* N·m: must be a "
                                                    "finite number$"):
            ConstantTorque(*args)


def test_piecewise_torque_steps_at_its_times():
    """``left[k], right[k]`` hold on ``[times[k], times[k+1])``; the last holds on; a time
    before 0 (never asked for by a run) takes the first segment."""
    p = PiecewiseTorque((0.0, 1.0, 2.5), (1.0, 2.0, 3.0), (-1.0, -2.0, -3.0))
    assert p.breakpoints == (1.0, 2.5)
    assert p(0.0) == (1.0, -1.0) and p(0.999) == (1.0, -1.0)
    assert p(1.0) == (2.0, -2.0) and p(2.4) == (2.0, -2.0)
    assert p(2.5) == (3.0, -3.0) and p(100.0) == (3.0, -3.0)
    assert p(-1.0) == (1.0, -1.0)
    assert p.describe() == "piecewise torque, 3 segments"
    assert p.mode == "torque" and not p.locked
    assert PiecewiseTorque((0.0,), (4.0,), (5.0,))(3.0) == (4.0, 5.0)


@pytest.mark.parametrize("args,message", [
    (((), (), ()), r"^inputs\.times: must hold at least one time$"),
    (((0.0, 1.0), (1.0,), (1.0, 2.0)), r"^inputs\.left: has 1 values, times has 2$"),
    (((0.0, 1.0), (1.0, 2.0), (1.0,)), r"^inputs\.right: has 1 values, times has 2$"),
    (((0.0, math.nan), (1.0, 2.0), (1.0, 2.0)), r"^inputs\.times\[1\] = nan: must be a finite"),
    (((0.0, 1.0), (1.0, math.inf), (1.0, 2.0)), r"^inputs\.left\[1\] = inf: must be a finite"),
    (((0.0, 1.0), (1.0, 2.0), (math.nan, 2.0)), r"^inputs\.right\[0\] = nan: must be a finite"),
    (((0.5, 1.0), (1.0, 2.0), (1.0, 2.0)), r"^inputs\.times\[0\] = 0\.5 s: must be 0$"),
    ((5.0, (1.0,), (1.0,)), r"^inputs\.times = 5\.0: must be a list of numbers$"),
    (((0.0,), "1", (1.0,)), r"^inputs\.left = '1': must be a list of numbers$"),
    (((0.0, 1.0), (1.0, "a"), (1.0, 2.0)), r"^inputs\.left\[1\] = 'a': must be a number$"),
    (((0.0, 1.0), (1.0, 2.0), (True, 2.0)), r"^inputs\.right\[0\] = True: must be a number$"),
    (((0.0, 1.0), (1.0, np.complex128(2.0)), (1.0, 2.0)),
     r"^inputs\.left\[1\] = np\.complex128\(2\+0j\): must be a number$"),
    (((0.0, 1.0, 1.0), (1.0, 2.0, 3.0), (1.0, 2.0, 3.0)),
     r"^inputs\.times: must be strictly increasing$"),
    (((0.0, 2.0, 1.0), (1.0, 2.0, 3.0), (1.0, 2.0, 3.0)),
     r"^inputs\.times: must be strictly increasing$"),
])
def test_piecewise_torque_names_bad_input(args, message):
    with pytest.raises(ss.ParameterError, match=message):
        PiecewiseTorque(*args)


def test_integers_past_int64_are_finite_numbers():
    """Any real number that is finite passes, also a Python int beyond numpy's int64
    (1e30 N·m, far past any drive, but finite: the check is only of finiteness)."""
    assert PiecewiseTorque((0, 1), (10**30, 2), (0, np.int64(3))).left == (10**30, 2)


def test_integers_past_the_float_range_are_refused_by_their_size():
    """10**400 has no float value (float() overflows): refused as not finite, the message
    giving its size in bits, not 401 digits (a Python int's repr can be thousands long)."""
    big = 10**400
    with pytest.raises(ss.ParameterError, match=r"^inputs\.right\[1\] = an integer of 1329 "
                                                r"bits: must be a finite number$"):
        PiecewiseTorque((0, 1), (0, 0), (0, big))
    with pytest.raises(ss.ParameterError, match=r"^inputs\.left = an integer of 1329 bits "
                                                r"N·m: must be a finite number$"):
        ss.ConstantTorque(big, 0.0)


def test_sampled_torque_interpolates_linearly_and_holds_after_the_last_sample():
    s = SampledTorque(np.array([0.0, 1.0, 3.0]), np.array([0.0, 2.0, 4.0]),
                      np.array([1.0, -1.0, -1.0]), source="run.csv")
    assert s(0.5) == (1.0, 0.0)
    assert s(2.0) == (3.0, -1.0)
    assert s(10.0) == (4.0, -1.0)
    assert s.breakpoints == () and s.mode == "torque"
    assert s.describe() == "sampled torque, 3 samples run.csv"
    assert SampledTorque(np.array([0.0]), np.array([1.0]), np.array([2.0])).describe() == (
        "sampled torque, 1 samples")


@pytest.mark.parametrize("t,left,right,message", [
    ([], [], [], r"^inputs \(x\.csv\): no samples$"),
    ([0.0, math.nan], [0, 0], [0, 0], r"^inputs \(x\.csv\)\.t\[1\] = nan: must be a finite"),
    ([0.0, 1.0], [0, math.inf], [0, 0], r"^inputs \(x\.csv\)\.tau_left\[1\] = inf"),
    ([0.0, 1.0], [0, 0], [math.nan, 0], r"^inputs \(x\.csv\)\.tau_right\[0\] = nan"),
    ([0.0, 0.0], [0, 0], [0, 0], r"^inputs \(x\.csv\)\.t: times must be strictly increasing$"),
])
def test_sampled_torque_names_bad_input(t, left, right, message):
    with pytest.raises(ss.ParameterError, match=message):
        SampledTorque(np.array(t, float), np.array(left, float), np.array(right, float),
                      source="x.csv")
    if t:
        with pytest.raises(ss.ParameterError, match=message.replace(r" \(x\.csv\)", "")):
            SampledTorque(np.array(t, float), np.array(left, float), np.array(right, float))


def test_sampled_torque_needs_lists_of_numbers():
    with pytest.raises(ss.ParameterError, match=r"^inputs\.t = '01': must be a list of numbers$"):
        SampledTorque("01", np.zeros(2), np.zeros(2))


def test_torque_csv_reads_its_columns(tmp_path):
    f = tmp_path / "tau.csv"
    f.write_text("t,tau_left,tau_right,extra\n0,1.5,2\n1,2.5,3\n", encoding="utf-8")
    s = read_torque_csv(f)
    np.testing.assert_array_equal(s.times, [0.0, 1.0])
    np.testing.assert_array_equal(s.left, [1.5, 2.5])
    np.testing.assert_array_equal(s.right, [2.0, 3.0])
    assert s.source == str(f)
    assert s(0.5) == (2.0, 2.5)


def test_torque_csv_names_what_is_wrong(tmp_path):
    missing = tmp_path / "none.csv"
    with pytest.raises(ss.ParameterError, match=rf"^torque CSV {str(missing)!r}: not found$"):
        read_torque_csv(missing)
    f = tmp_path / "bad.csv"
    f.write_text("t,tau_left\n0,1\n", encoding="utf-8")
    with pytest.raises(ss.ParameterError, match=rf"^torque CSV {re.escape(repr(str(f)))}: header "
                                                r"must have columns \['t', 'tau_left', "
                                                r"'tau_right'\], got \['t', 'tau_left'\]$"):
        read_torque_csv(f)
    f.write_text("", encoding="utf-8")
    with pytest.raises(ss.ParameterError, match=r"got None$"):
        read_torque_csv(f)
    f.write_text("t,tau_left,tau_right\n0,1,2\n1,x,2\n", encoding="utf-8")
    with pytest.raises(ss.ParameterError,
                       match=rf"^torque CSV {str(f)!r} line 3: tau_left = 'x' is not a number$"):
        read_torque_csv(f)
    f.write_text("t,tau_left,tau_right\n0,1\n", encoding="utf-8")
    with pytest.raises(ss.ParameterError, match=r"line 2: tau_right = None is not a number$"):
        read_torque_csv(f)


def test_torque_csv_reads_every_line_ending_and_quotes_fields_as_written(tmp_path):
    """The csv module's rule (its docs: open with ``newline=""``): old-Mac CR line ends read
    as lines, and a quoted field keeps its own CR LF, so a refusal quotes the field as the
    file has it."""
    f = tmp_path / "tau.csv"
    f.write_bytes(b"t,tau_left,tau_right\r0,1,2\r1,3,4\r")
    s = read_torque_csv(f)
    np.testing.assert_array_equal(np.c_[s.times, s.left, s.right], [[0, 1, 2], [1, 3, 4]])
    f.write_bytes(b't,tau_left,tau_right\r\n0,"1\r\n2",3\r\n')
    with pytest.raises(ss.ParameterError, match=re.escape("tau_left = '1\\r\\n2' is not")):
        read_torque_csv(f)


def test_hold_prescribed_and_commanded_speeds_carry_their_mode():
    h = Hold()
    assert h(3.0) == (0.0, 0.0) and h.locked and h.mode == "hold" and h.breakpoints == ()
    assert h.describe() == "wheels held (locked)"
    p = PrescribedSpeed.constant(0.4, 0.6)
    assert (p.times, p.left, p.right) == ((0.0,), (0.4,), (0.6,))
    assert p(5.0) == (0.4, 0.6) and p.mode == "speed" and not p.locked
    assert p.describe() == "prescribed rim speed left 0.4 m/s, right 0.6 m/s"
    assert PrescribedSpeed((0.0, 1.0), (0.1, 0.2), (0.1, 0.2)).describe() == (
        "prescribed rim speed, 2 segments")
    c = SpeedCommand.constant(0.3, 0.5)
    assert isinstance(c, SpeedCommand) and c.mode == "pid" and c(1.0) == (0.3, 0.5)
    assert c.describe() == "PI speed control: prescribed rim speed left 0.3 m/s, right 0.5 m/s"


@pytest.mark.parametrize("command,v,expected", [
    (5.0, 0.0, 5.0), (15.0, 0.0, 10.0), (-15.0, 0.0, -10.0),
    (15.0, 0.4, 6.0), (-15.0, 0.4, -10.0),      # forward: the top falls, the bottom holds
    (15.0, -0.4, 10.0), (-15.0, -0.4, -6.0),    # backward: mirrored
    (6.0, 0.4, 6.0), (-10.0, 0.4, -10.0),       # on the edges: passed
    (0.0, 1.5, -5.0), (0.0, -1.5, 5.0),         # beyond v0 the envelope brakes
])
def test_envelope_is_the_dc_motor_line_with_a_current_limit(command, v, expected):
    """``τ_hi = min(τ_max, τ_max (1 − v/v₀))``, ``τ_lo = max(−τ_max, −τ_max (1 + v/v₀))``
    (thesis 1.5.1), τ_max = 10 N·m, v₀ = 1 m/s; with v₀ = ∞ just ±τ_max."""
    assert envelope_clip(command, v, 10.0, 1.0) == pytest.approx(expected, rel=1e-15)
    assert envelope_clip(command, v, 10.0, math.inf) == min(max(command, -10.0), 10.0)


@pytest.mark.parametrize("inputs", [
    ss.ConstantTorque(1.0, -2.0), ss.PiecewiseTorque((0.0, 1.0, 2.5), (1.0, 2.0, 3.0),
                                                     (4.0, 5.0, -6.0)),
    SampledTorque(np.array([0.0, 1.0, 2.5]), np.array([1.0, 2.0, 3.0]),
                  np.array([4.0, 5.0, -6.0])),
    ss.Hold(), ss.SpeedCommand.constant(0.2, 0.3), ss.PrescribedSpeed.constant(-0.1, 0.4)])
def test_compiled_backend_samples_the_commands_as_the_schedule_does(inputs):
    """The compiled backend's command columns (``commands_along``, vectorised) are the
    schedule's own ``inputs(t)`` at every sample, before, at and after each switch: exactly
    (the same values are selected or interpolated the same way)."""
    from skidsteer.backends import compiled

    ts = np.unique(np.concatenate([np.linspace(-0.5, 4.0, 997), [0.0, 1.0, 2.5]]))
    expected = np.array([inputs(t) for t in ts], dtype=float).reshape(-1, 2)
    got = compiled.commands_along(compiled.schedule_arrays(inputs), ts)
    np.testing.assert_array_equal(got, expected)


def test_sample_times_never_pass_the_end_and_merge_a_switch_with_its_grid_point():
    from skidsteer.backends.common import sample_times, time_grid

    assert time_grid(0.0, 0.7, 0.01)[-1] == 0.7  # 0.01 · 70 rounds to 0.7000000000000001
    assert len(time_grid(0.0, 0.7, 0.01)) == 71
    ts = sample_times(2.0, 0.01, np.array([0.0, 0.7, 1.234, 2.0]))
    # the grid's 201 samples, 0.7000000000000001 replaced by the switch, 1.234 added
    assert len(ts) == 202 and 0.7 in ts and 1.234 in ts and np.all(np.diff(ts) > 0.003)
