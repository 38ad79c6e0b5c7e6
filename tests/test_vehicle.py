import math

import pytest

import skidsteer as ss
from skidsteer import vehicle as vh


def test_preset_holds_the_thesis_values():
    v = ss.pioneer3at()
    g = v.geometry
    assert (g.cg_to_front_axle, g.cg_to_rear_axle, g.track) == (0.138, 0.122, 0.395)
    assert (g.cg_height, g.wheel_radius) == (0.2413, 0.1075)
    assert v.mass.mass == pytest.approx(79 * 0.45359237, abs=0.01)  # 79 lb
    assert (v.mass.ixx, v.mass.iyy, v.mass.izz) == (0.1961, 0.1924, 0.4101)
    assert (v.tyre.friction_coefficient, v.tyre.rolling_resistance) == (0.506, 0.043)


def test_toml_round_trip(tmp_path, p3at):
    path = tmp_path / "v.toml"
    ss.save(p3at, path)
    assert ss.load(path) == p3at
    no_limit = p3at.with_changes(**{"drive.no_load_speed": math.inf,
                                    "drive.max_side_torque": math.inf})
    ss.save(no_limit, path)
    assert ss.load(path).drive.no_load_speed == math.inf


def edit(p3at, group, key, value):
    d = vh.to_dict(p3at)
    d[group][key] = value
    return d


@pytest.mark.parametrize("group,key,value,match", [
    ("mass", "mass", -35.8, r"mass\.mass = -35\.8: must be positive"),
    ("mass", "izz", 0.0, r"mass\.izz = 0\.0: must be positive"),
    ("geometry", "wheel_radius", -0.1, r"geometry\.wheel_radius = -0\.1"),
    ("geometry", "track", 0.0, r"geometry\.track"),
    ("geometry", "cg_height", -0.2, r"geometry\.cg_height"),
    ("geometry", "cg_to_rear_axle", -0.05, r"cg_to_rear_axle = -0\.05.*behind the rear axle"),
    ("geometry", "cg_to_front_axle", -0.01, r"cg_to_front_axle.*ahead of the front axle"),
    ("tyre", "friction_coefficient", -0.1, r"tyre\.friction_coefficient = -0\.1: must be pos"),
    ("tyre", "friction_coefficient", 0.0, r"friction_coefficient = 0\.0: must be pos.*traction"),
    ("tyre", "rolling_resistance", -0.01, r"tyre\.rolling_resistance = -0\.01: must be non"),
    ("contact", "slip_velocity", 0.0, r"contact\.slip_velocity = 0\.0: must be positive"),
    ("contact", "slip_velocity", -0.01, r"contact\.slip_velocity = -0\.01: must be positive"),
    ("contact", "lateral_friction_coefficient", 0.0,
     r"contact\.lateral_friction_coefficient = 0\.0: must be positive"),
    ("contact", "shear_modulus", 0.0, r"contact\.shear_modulus = 0\.0: must be positive"),
    ("contact", "patch_length", -0.04, r"contact\.patch_length = -0\.04: must be positive"),
    ("contact", "law", "rubber", r"contact\.law = 'rubber': must be one of"),
    ("motor", "gear_efficiency", 0.0, r"motor\.gear_efficiency = 0\.0: must be in \(0, 1\]"),
    ("motor", "gear_efficiency", 1.2, r"motor\.gear_efficiency = 1\.2: must be in \(0, 1\]"),
    ("motor", "friction_torque", -0.001, r"motor\.friction_torque = -0\.001: must be non"),
    ("motor", "battery_voltage", 0.0, r"motor\.battery_voltage = 0\.0: must be positive"),
    ("motor", "torque_constant", -0.023, r"motor\.torque_constant = -0\.023: must be pos"),
    ("motor", "winding_resistance", 0.0, r"motor\.winding_resistance = 0\.0: must be pos"),
    ("motor", "gear_ratio", 0.0, r"motor\.gear_ratio = 0\.0: must be positive"),
    ("motor", "current_limit", 0.0, r"motor\.current_limit = 0\.0: must be positive"),
    ("motor", "side_inertia", 0.0, r"motor\.side_inertia = 0\.0: must be positive"),
    ("motor", "motors_per_side", 0, r"motor\.motors_per_side = 0: must be a whole number"),
    ("motor", "speed_kp", -1.0, r"motor\.speed_kp = -1\.0: must be non-negative"),
    ("drive", "max_side_torque", 0.0, r"drive\.max_side_torque = 0\.0: must be positive"),
    ("tyre", "rolling_resistance", float("nan"), r"tyre\.rolling_resistance = nan"),
    ("mass", "mass", "heavy", r"mass\.mass = 'heavy': must be a number"),
    ("mass", "mass", math.inf, r"mass\.mass = inf: must be finite"),
])
def test_validation_names_field_value_and_rule(p3at, group, key, value, match):
    with pytest.raises(ss.ParameterError, match=match):
        vh.from_dict(edit(p3at, group, key, value))


def test_unknown_and_missing_keys_are_errors(p3at):
    d = vh.to_dict(p3at)
    d["tyre"]["mu_lateral"] = 0.3
    with pytest.raises(ss.ParameterError, match=r"tyre\.mu_lateral: unknown key"):
        vh.from_dict(d)
    d = vh.to_dict(p3at)
    d["colour"] = "red"
    with pytest.raises(ss.ParameterError, match="unknown key 'colour'"):
        vh.from_dict(d)
    d = vh.to_dict(p3at)
    del d["geometry"]["track"]
    with pytest.raises(ss.ParameterError, match=r"geometry\.track: missing"):
        vh.from_dict(d)


def test_infinite_torque_limit_needs_infinite_no_load_speed(p3at):
    with pytest.raises(ss.ParameterError, match="drive.max_side_torque = inf"):
        p3at.with_changes(**{"drive.max_side_torque": math.inf})


def test_load_reports_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(ss.ParameterError, match="not found"):
        ss.load(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("mass = = 3")
    with pytest.raises(ss.ParameterError, match="not valid TOML"):
        ss.load(bad)


def test_integers_past_tomls_64_bit_range_are_refused_naming_the_key(tmp_path):
    """TOML 1.0: integers are 64-bit and one that cannot be held losslessly must be an error;
    tomllib reads any size, which float() then fails on deep inside a run."""
    f = tmp_path / "big.toml"
    f.write_text("[drive]\nmax_side_torque = 9223372036854775808\n")  # 2**63
    with pytest.raises(ss.ParameterError, match=r"big.toml.*drive\.max_side_torque: an "
                                                r"integer of 64 bits, past TOML's 64-bit"):
        ss.load(f)
    f.write_text("[drive]\nmax_side_torque = [-9223372036854775808, 9223372036854775807]\n")
    assert vh.read_toml(f, "vehicle")["drive"]["max_side_torque"] == [-2**63, 2**63 - 1]  # TOML's
    f.write_text("a = [1, " + "1" * 5000 + "]\n")  # past Python's 4300-digit int() limit
    with pytest.raises(ss.ParameterError, match="big.toml': an integer too long to read"):
        vh.read_toml(f, "vehicle")


def test_wheel_positions_follow_the_thesis_numbering(p3at):
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = p3at.wheel_positions()
    assert x1 == x2 == 0.138 and x3 == x4 == -0.122
    assert y1 == y3 == 0.1975 and y2 == y4 == -0.1975  # REP-103: left is +y


@pytest.mark.parametrize("key", ["gear_efficiency", "friction_torque"])
def test_motor_losses_must_be_written_out(p3at, key):
    """No silent defaults: a vehicle file without the motor's loss fields is rejected (η = 1
    and τ_f = 0 are valid, but must be written)."""
    d = vh.to_dict(p3at)
    del d["motor"][key]
    with pytest.raises(ss.ParameterError, match=rf"motor\.{key}: missing"):
        vh.from_dict(d)


def test_lossless_motor_values_are_valid_and_round_trip(tmp_path, p3at):
    v = p3at.with_changes(**{"motor.gear_efficiency": 1.0, "motor.friction_torque": 0.0})
    lossy = p3at.with_changes(**{"motor.gear_efficiency": 0.75, "motor.friction_torque": 0.01})
    for veh in (v, lossy):
        ss.save(veh, tmp_path / "v.toml")
        assert ss.load(tmp_path / "v.toml") == veh


def test_outputs_never_replace_special_files(tmp_path):
    """Issue 14, item 1: an atomic rename onto a device or FIFO would replace the special
    file itself (run as root, `--csv /dev/null` made /dev/null a regular file). A FIFO stands
    in for the device here: it is refused, before any work and at the write, and stays a
    FIFO; a directory is refused too; a regular file is still replaced atomically."""
    import os
    import stat

    from skidsteer.vehicle import ParameterError, atomic_write_text, check_output

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match="special file"):
        check_output(fifo, "--csv")
    with pytest.raises(ParameterError, match="special file"):
        atomic_write_text(fifo, "x")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    with pytest.raises(ParameterError, match="a directory"):
        check_output(tmp_path, "--csv")
    f = tmp_path / "out.txt"
    f.write_text("old")
    atomic_write_text(f, "new")
    assert f.read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == [
        "out.txt", "pipe"]
