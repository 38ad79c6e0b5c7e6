"""Writing a vehicle file: template, check (every problem at once), the wheelbase form,
documented defaults, the inertia estimate (issue 13)."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer import vehicle as vh
from skidsteer.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run_cli(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def test_template_has_every_key_with_its_unit_and_run_accepts_it(capsys, tmp_path):
    path = tmp_path / "my_robot.toml"
    rc, _, _ = run_cli(capsys, "vehicle", "template", "--like", "pioneer3at", "-o", path)
    assert rc == 0
    text = path.read_text()
    for k in vh.KEYS:  # each key on a line of its own, with its unit in the comment
        line = next((ln for ln in text.splitlines()
                     if re.match(rf"^#? ?{k.name} = ", ln)), None)
        assert line is not None and "#" in line.split("=", 1)[1], k.name
        if k.unit not in ("", "1"):
            assert f"[{k.unit}]" in line, (k.name, line)
    rc, out, err = run_cli(capsys, "run", "straight", "--vehicle", path, "--duration", "0.2")
    assert rc == 0, err
    assert "pioneer3at_copy" in out
    rc, out, _ = run_cli(capsys, "run", "straight", "--vehicle", path, "--duration", "0.2",
                         "--model", "slip")
    assert rc == 0  # [contact] and [motor] are in the template too


def test_check_lists_every_problem_in_one_run(capsys, tmp_path):
    path = tmp_path / "v.toml"
    assert run_cli(capsys, "vehicle", "template", "-o", path)[0] == 0
    text = path.read_text()
    for key in ("track", "mass", "rolling_resistance"):  # three missing fields
        text = re.sub(rf"(?m)^{key} = .*$", "", text)
    text = re.sub(r"(?m)^izz = .*$", "izz = -0.4", text)  # one bad value
    path.write_text(text)
    rc, out, err = run_cli(capsys, "vehicle", "check", path)
    assert rc == 2 and "4 problems" in err
    for expected in ("geometry.track: missing", "mass.mass: missing",
                     "tyre.rolling_resistance: missing", "mass.izz = -0.4: must be positive"):
        assert expected in out
    rc, _, err = run_cli(capsys, "run", "straight", "--vehicle", path)  # run names all four
    assert rc == 2 and err.count("\n") == 1 and "4 problems" in err and "mass.izz" in err


def test_check_accepts_the_shipped_files_and_lists_defaults(capsys):
    for path in (ROOT / "examples" / "my_robot.toml",
                 ROOT / "src" / "skidsteer" / "data" / "husky_a200.toml"):
        rc, out, _ = run_cli(capsys, "vehicle", "check", path)
        assert rc == 0 and ": ok" in out
    rc, out, _ = run_cli(capsys, "vehicle", "check", ROOT / "examples" / "my_robot.toml")
    assert "geometry.body_width = 0.33 m (default" in out  # track 0.40 − 0.7 × 0.10


def test_wheelbase_form_equals_the_two_distances(p3at):
    d = vh.to_dict(p3at)
    g = d["geometry"]
    a, b = g.pop("cg_to_front_axle"), g.pop("cg_to_rear_axle")
    g["wheelbase"], g["cg_ahead_of_centre"] = a + b, (b - a) / 2  # a = L/2 − c
    geo = vh.from_dict(d).geometry
    assert (geo.cg_to_front_axle, geo.cg_to_rear_axle) == pytest.approx((a, b), abs=1e-15)
    g["cg_ahead_of_centre"] = 0.05  # ahead of the midpoint: nearer the front axle
    geo = vh.from_dict(d).geometry
    assert geo.cg_to_front_axle < geo.cg_to_rear_axle and geo.wheelbase == pytest.approx(a + b)
    g["cg_to_rear_axle"] = b
    with pytest.raises(ss.ParameterError, match="not both"):
        vh.from_dict(d)
    del g["cg_to_rear_axle"]
    g["cg_ahead_of_centre"] = 0.2  # beyond L/2 = 0.13: ahead of the front axle
    with pytest.raises(ss.ParameterError, match=r"cg_ahead_of_centre = 0\.2: must be within"):
        vh.from_dict(d)
    del g["cg_ahead_of_centre"]
    with pytest.raises(ss.ParameterError, match="cg_ahead_of_centre: missing"):
        vh.from_dict(d)


def test_drawing_and_unused_law_keys_are_optional_with_their_documented_defaults(p3at):
    d = vh.to_dict(p3at)
    for k in ("wheel_width", "body_length", "body_width", "body_height"):
        del d["geometry"][k]
    d["contact"] = {"law": "friction-circle"}
    v = vh.from_dict(d)
    g, r = v.geometry, p3at.geometry.wheel_radius
    assert g.wheel_width == pytest.approx(0.7 * r)
    assert g.body_length == pytest.approx(g.wheelbase + 2 * r)
    assert g.body_width == pytest.approx(g.track - 0.7 * r)
    assert g.body_height == pytest.approx(2 * r)
    assert v.contact.lateral_friction_coefficient == p3at.tyre.friction_coefficient
    assert v.contact.slip_velocity == 0.001
    assert "shear_modulus" not in vh.to_dict(v)["contact"]  # unset: not written back
    # the laws that use µ_y or K require them
    d["contact"] = {"law": "anisotropic"}
    with pytest.raises(ss.ParameterError, match=r"contact\.lateral_friction_coefficient: "
                                                r"missing"):
        vh.from_dict(d)
    with pytest.raises(ss.ParameterError, match=r"contact\.shear_modulus: missing"):
        v.with_changes(**{"contact.law": "shear-displacement"})
    sheared = v.with_changes(**{"contact.law": "shear-displacement",
                                "contact.shear_modulus": 0.01, "contact.patch_length": 0.04})
    assert sheared.contact.shear_modulus == 0.01
    tr = ss.simulate(v, "straight", model="slip", duration=0.2)  # the short file runs
    assert tr.distance() > 0


def _cloud_inertia(mass, g, mw, n=60):
    """Inertia about the combined centre of mass by summing point masses on a grid over the
    box and the four cylinders (an independent numerical check of the closed form)."""
    r, w = g.wheel_radius, g.wheel_width
    mb = mass - 4 * mw
    u = (np.arange(n) + 0.5) / n - 0.5
    bx, by, bz = np.meshgrid(u * g.body_length, u * g.body_width, u * g.body_height)
    box = np.column_stack([bx.ravel(), by.ravel(), bz.ravel()])
    cx, cy, cz = np.meshgrid(u * 2 * r, u * w, u * 2 * r)
    cyl = np.column_stack([cx.ravel(), cy.ravel(), cz.ravel()])
    cyl = cyl[cyl[:, 0] ** 2 + cyl[:, 2] ** 2 <= r ** 2]
    centres = [(g.cg_to_front_axle, s * g.track / 2, r - g.cg_height) for s in (1, -1)]
    centres += [(-g.cg_to_rear_axle, s * g.track / 2, r - g.cg_height) for s in (1, -1)]
    wheels = np.vstack([cyl + c for c in centres])
    wm = np.full(len(wheels), mw * 4 / len(wheels))
    # the box goes where the combined centre of mass is the origin
    shift = -(wm[:, None] * wheels).sum(axis=0) / mb
    pts = np.vstack([box + shift, wheels])
    ms = np.concatenate([np.full(len(box), mb / len(box)), wm])
    assert np.allclose((ms[:, None] * pts).sum(axis=0), 0, atol=1e-12)
    return tuple(float((ms * (pts[:, i] ** 2 + pts[:, j] ** 2)).sum())
                 for i, j in ((1, 2), (0, 2), (0, 1)))


@pytest.mark.parametrize("name, wheel_mass", [("pioneer3at", 1.2), ("husky_a200", 2.64)])
def test_inertia_estimate_matches_a_point_cloud_of_the_same_bodies(name, wheel_mass):
    v = vh.preset(name)
    est = vh.estimate_inertia(v.mass.mass, v.geometry, wheel_mass)
    cloud = _cloud_inertia(v.mass.mass, v.geometry, wheel_mass)
    # 1 %: a 60-point grid per axis (midpoint rule) is within ~0.1 % on the box and the
    # cylinders' staircase edge adds < 1 % on their small share
    assert est == pytest.approx(cloud, rel=0.01)
    docs = (ROOT / "docs" / "vehicle.md").read_text()  # the figures docs/vehicle.md quotes
    assert {"pioneer3at": "1.55 kg·m²", "husky_a200": "8.7 kg·m²"}[name] in docs
    assert f"{est[2]:.3g}" in ("1.55", "8.71")


def test_inertia_command_writes_estimates_into_a_file_without_moments(capsys, tmp_path):
    src = (ROOT / "examples" / "my_robot.toml").read_text()
    bare = re.sub(r"(?m)^(ixx|iyy|izz) = .*\n", "", src)
    assert "izz" not in bare.split("[tyre]")[0].split("[mass]")[1]
    path = tmp_path / "r.toml"
    path.write_text(bare)
    rc, _out, _ = run_cli(capsys, "vehicle", "inertia", path, "--wheel-mass", "1.0")
    assert rc == 0
    text = path.read_text()
    mass_table = text.split("[mass]")[1].split("[")[0]
    assert mass_table.count("# estimate: box plus 4 wheels") == 3
    v = vh.load(path)
    assert (v.mass.ixx, v.mass.iyy, v.mass.izz) == pytest.approx(
        vh.estimate_inertia(25.0, v.geometry, 1.0), rel=1e-3)  # 4 significant digits written
    rc, _, err = run_cli(capsys, "vehicle", "inertia", path, "--wheel-mass", "7")
    assert rc == 2 and "wheel_mass = 7.0" in err


def test_docs_table_lists_every_key_with_its_unit():
    rows = {}
    for line in (ROOT / "docs" / "vehicle.md").read_text().splitlines():
        m = re.match(r"^\| `\[(\w+)\]` \| `(\w+)` \| ([^|]+) \|", line)
        if m:
            rows[m.group(1), m.group(2)] = m.group(3).strip()
    assert rows == {(k.group, k.name): (k.unit or "—") for k in vh.KEYS}
    template_keys = set(re.findall(r"(?m)^#? ?(\w+) = ", vh.template(vh.pioneer3at())))
    assert {k.name for k in vh.KEYS} <= template_keys


def test_summary_compares_only_the_thesis_robot_with_the_thesis(capsys):
    rc, out, _ = run_cli(capsys, "run", "straight")  # the thesis's run, as the thesis ran it
    assert rc == 0 and "measured 4.620" in out
    rc, out, _ = run_cli(capsys, "run", "straight", "--vehicle", "husky_a200")
    assert rc == 0 and "measured" not in out and "reference  none" in out
    assert tomllib.loads((ROOT / "examples" / "my_robot.toml").read_text())["name"]
