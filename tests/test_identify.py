"""Parameter identification (issue 3): units, CG, pendulums, uncertainty, file checks, CLI."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from skidsteer import units
from skidsteer.physics import lab
from skidsteer.vehicle import STANDARD_GRAVITY as G
from skidsteer.vehicle import ParameterError, load
from skidsteer.workflows import identify as ident

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "thesis_experiments.toml"
SHIPPED = ROOT / "src" / "skidsteer" / "data" / "pioneer3at_identified.toml"
LB = 0.45359237
AMPLITUDE = math.radians(15.0)


def example_data() -> dict:
    return tomllib.loads(EXAMPLE.read_text(encoding="utf-8"))


# --------------------------------------------------------------------------------------------
# units: against independently known values (exact definitions, NIST SP 811 appendix B)


def test_named_conversions_match_definitions():
    # exact definitions: only float rounding may differ
    assert units.lb_to_kg(79) == pytest.approx(35.83379723, rel=1e-12)
    assert units.lbf_to_n(1) == pytest.approx(4.4482216152605, rel=1e-12)
    assert units.in_to_m(9.5) == pytest.approx(0.2413, rel=1e-12)  # thesis h = 9.5 in
    assert units.cm_to_m(39.5) == pytest.approx(0.395, rel=1e-12)
    assert units.ft_to_m(1) == pytest.approx(0.3048, rel=1e-12)
    assert units.deg_to_rad(180) == pytest.approx(math.pi, rel=1e-12)
    # the brief quotes 0.0421401101 (10 digits): tolerance is its last digit
    assert units.lb_ft2_to_kg_m2(1) == pytest.approx(0.0421401101, abs=1e-10)


def test_table_2_3_converts_to_the_thesis_si_values():
    # Table 2.3 (lb*ft^2) vs SPEC's kg*m^2, which are rounded to 4 decimals: half a unit
    for lb_ft2, si in ((4.6539, 0.1961), (4.5658, 0.1924), (9.7323, 0.4101)):
        assert units.to_si(lb_ft2, "lb*ft^2", "x", "inertia") == pytest.approx(si, abs=5e-5)


def test_to_si_dispatches_and_refuses_unknown_or_wrong_kind():
    assert units.to_si(2, "in", "geometry.track") == pytest.approx(0.0508, rel=1e-12)
    assert units.to_si(10, "lbf", "f", "force") == pytest.approx(44.482216152605, rel=1e-12)
    with pytest.raises(ParameterError, match=r"geometry\.track.*'furlong'.*allowed.*'cm'"):
        units.to_si(1, "furlong", "geometry.track", "length")
    # a pull in "lb" (mass) is refused where a force is expected, with the force units listed
    with pytest.raises(ParameterError, match=r"tyre\.rolling_pull.*'lb'.*\['N', 'kgf', 'lbf'\]"):
        units.to_si(3, "lb", "tyre.rolling_pull", "force")


# --------------------------------------------------------------------------------------------
# centre of gravity


def test_thesis_cg_from_its_scale_readings():
    # thesis 2.1.1 rounds to the millimetre, so half a millimetre
    a, b = lab.cg_longitudinal(0.26, 37.0, 42.0)
    assert a == pytest.approx(0.138, abs=5e-4)
    assert b == pytest.approx(0.122, abs=5e-4)
    y_left, y_right, y = lab.cg_lateral(0.395, 38.0, 41.0)
    assert y_left == pytest.approx(0.205, abs=5e-4)
    assert y_right == pytest.approx(0.19, abs=5e-4)
    assert y < 0  # heavier on the right: CG right of the centreline (REP-103 y left)
    # the thesis's own balance equations, X1 * 37 = X2 * 42 and Y1 * 38 = Y2 * 41
    assert a * 37 == pytest.approx(b * 42, rel=1e-12)
    assert y_left * 38 == pytest.approx(y_right * 41, rel=1e-12)


def _rotate(point, angle):
    c, s = math.cos(angle), math.sin(angle)
    return (c * point[0] - s * point[1], s * point[0] + c * point[1])


def test_tilt_height_matches_rotated_geometry():
    # independent of the formula: roll a body about its pivot with a rotation matrix, find the
    # angle where the CG passes over the pivot, and recover h from that angle.
    h, d = 0.2413, 0.205
    cg_from_pivot = (-d, h)  # (horizontal, vertical), pivot at the origin
    angle = brentq(lambda th: _rotate(cg_from_pivot, -th)[0], 1e-6, math.pi / 2 - 1e-6)
    # brentq's default xtol is 2e-12 rad; h follows to ~1e-11 m
    assert lab.cg_height_tilt(d, angle) == pytest.approx(h, abs=1e-9)


def test_axle_raise_height_matches_rigid_body_statics():
    # independent statics: place the rigid body with the rear wheels on a block Δz high, get
    # the front reaction from moments about the rear contact, then recover h.
    L, r, a, h, m = 0.26, 0.1075, 0.138, 0.2413, 35.8
    dz = 0.10
    theta = math.asin(dz / L)
    # body points relative to the front wheel centre (x back, z up), pitched nose-down
    front_c, rear_c, cg = (0.0, 0.0), _rotate((L, 0.0), theta), _rotate((a, h - r), theta)
    rear_contact_x = rear_c[0]  # round wheel: contact directly below the centre
    front_raised = m * (rear_contact_x - cg[0]) / (rear_contact_x - front_c[0])
    front_level = m * (L - a) / L
    got = lab.cg_height_axle_raise(L, r, dz, front_level, front_raised, m)
    assert got == pytest.approx(h, rel=1e-12)  # exact algebra: float rounding only


# --------------------------------------------------------------------------------------------
# pendulums: simulate the nonlinear equation of motion, measure the period from the signal


def measured_period(rhs, amplitude, t_end):
    """Period from the upward zero crossings of a simulated swing released at rest."""
    def crossing(t, s):
        return s[0]
    crossing.direction = 1.0
    sol = solve_ivp(rhs, (0.0, t_end), [amplitude, 0.0], events=crossing, rtol=1e-11,
                    atol=1e-13, method="DOP853")
    times = sol.t_events[0]
    assert len(times) >= 4
    return float(np.mean(np.diff(times)))


def pendulum_period(inertia_about_pivot, mass_times_distance, amplitude):
    """Period of I_A θ'' + m g d sin θ = 0 at the given amplitude, measured."""
    k = mass_times_distance * G / inertia_about_pivot
    t_small = 2 * math.pi / math.sqrt(k)
    return measured_period(lambda t, s: [s[1], -k * math.sin(s[0])], amplitude, 8 * t_small)


def trifilar_period(inertia, mass, radius, length, amplitude):
    """Period of the trifilar's full Lagrangian equation (platform lift and its kinetic energy).

    z(θ) = L − sqrt(L² − 2R²(1 − cos θ)); (I + m z'²) θ'' + m z' z'' θ'² + m g z' = 0.
    """
    def rhs(t, s):
        th, om = s
        root = math.sqrt(length**2 - 2 * radius**2 * (1 - math.cos(th)))
        z1 = radius**2 * math.sin(th) / root
        z2 = radius**2 * math.cos(th) / root + radius**4 * math.sin(th) ** 2 / root**3
        return [om, -(mass * z1 * z2 * om**2 + mass * G * z1) / (inertia + mass * z1**2)]
    t_small = 2 * math.pi * math.sqrt(inertia * length / (mass * G * radius**2))
    return measured_period(rhs, amplitude, 8 * t_small)


def test_compound_pendulum_round_trip_and_amplitude_correction():
    m, d, i_cg = 12.0, 0.35, 0.45
    period = pendulum_period(i_cg + m * d**2, m * d, AMPLITUDE)
    naive = lab.compound_pendulum_inertia(period, m, d)
    corrected = lab.compound_pendulum_inertia(lab.small_angle_period(period, AMPLITUDE),
                                                m, d)
    # small-angle formula at 15°: I_A is 0.86 % high (2 θ0²/16) and I_A/I_cg = 4.3 here, so
    # the error is ~3.7 %; asserting > 2 % shows it, < 0.5 % (the brief's bound) shows the fix.
    assert naive / i_cg - 1 > 0.02
    assert corrected == pytest.approx(i_cg, rel=5e-3)


def test_swing_platform_round_trip():
    # a well-conditioned 4-wire setup: body CG 0.25 m below the pivot, empty assembly 0.4 m
    m, d, i_body = 30.0, 0.25, 1.2
    me, de, i_empty_cg = 15.0, 0.4, 0.8
    i_empty_pivot = i_empty_cg + me * de**2
    t_empty = pendulum_period(i_empty_pivot, me * de, AMPLITUDE)
    t_loaded = pendulum_period(i_empty_pivot + i_body + m * d**2, me * de + m * d, AMPLITUDE)
    naive = lab.swing_platform_inertia(t_loaded, t_empty, m, me, d, de)
    corrected = lab.swing_platform_inertia(lab.small_angle_period(t_loaded, AMPLITUDE),
                                             lab.small_angle_period(t_empty, AMPLITUDE),
                                             m, me, d, de)
    assert abs(naive / i_body - 1) > 0.01  # the uncorrected periods are visibly off
    assert corrected == pytest.approx(i_body, rel=5e-3)  # the brief's 0.5 %


def test_trifilar_round_trip_with_platform_lift():
    m, i_body, mf, i_frame, radius, length = 20.0, 0.6, 6.0, 0.25, 0.3, 1.2
    t_empty = trifilar_period(i_frame, mf, radius, length, AMPLITUDE)
    t_loaded = trifilar_period(i_frame + i_body, mf + m, radius, length, AMPLITUDE)
    naive = lab.trifilar_body_inertia(t_loaded, t_empty, m, mf, radius, length)
    corrected = lab.trifilar_body_inertia(
        lab.trifilar_small_angle_period(t_loaded, AMPLITUDE, radius, length),
        lab.trifilar_small_angle_period(t_empty, AMPLITUDE, radius, length),
        m, mf, radius, length)
    assert abs(naive / i_body - 1) > 0.01
    assert corrected == pytest.approx(i_body, rel=5e-3)  # the brief's 0.5 %
    # the pendulum-only correction (no platform lift terms) is not enough for a trifilar
    pendulum_only = lab.trifilar_body_inertia(
        lab.small_angle_period(t_loaded, AMPLITUDE),
        lab.small_angle_period(t_empty, AMPLITUDE), m, mf, radius, length)
    assert abs(pendulum_only / i_body - 1) > abs(corrected / i_body - 1)


def test_amplitude_factor_matches_elliptic_integral():
    from scipy.special import ellipk
    for deg in (5.0, 15.0, 30.0):
        th = math.radians(deg)
        exact = 2 * ellipk(math.sin(th / 2) ** 2) / math.pi
        # the first omitted series term is 22931 θ0⁸/1321205760 < 1e-6 at 30°
        assert lab.amplitude_factor(th) == pytest.approx(exact, rel=1e-6)


# --------------------------------------------------------------------------------------------
# uncertainty


def test_first_order_propagation_of_a_known_linear_function():
    def model(x):
        return {"f": 2 * x["a"] - 3 * x["b"] + 5.0}
    nominal, sigma = ident.propagate(model, {"a": 1.0, "b": 2.0}, {"a": 0.1, "b": 0.2})
    assert nominal["f"] == pytest.approx(1.0, rel=1e-12)
    # σ_f = sqrt((2·0.1)² + (3·0.2)²); central differences are exact for a linear model
    assert sigma["f"] == pytest.approx(math.hypot(0.2, 0.6), rel=1e-9)


def test_propagated_inertia_uncertainty_matches_monte_carlo():
    _, rows, _ = ident.identify(example_data(), monte_carlo_draws=20000, seed=3)
    by_name = {r.name: r for r in rows}
    for name in ("mass.izz", "mass.ixx", "geometry.cg_height"):
        row = by_name[name]
        # 20000 draws estimate σ to ~0.5 % (1/sqrt(2N)); the rest of the 10 % allowance is
        # for the models' curvature over ±σ, which first-order propagation ignores
        assert row.sigma_mc == pytest.approx(row.sigma, rel=0.10), name
    assert by_name["mass.izz"].sigma > 0


def test_monte_carlo_is_reproducible_with_a_seed():
    def model(x):
        return {"f": x["a"] ** 2}
    first = ident.monte_carlo(model, {"a": 1.0}, {"a": 0.1}, 500, seed=7)
    again = ident.monte_carlo(model, {"a": 1.0}, {"a": 0.1}, 500, seed=7)
    other = ident.monte_carlo(model, {"a": 1.0}, {"a": 0.1}, 500, seed=8)
    assert first == again
    assert first != other


# --------------------------------------------------------------------------------------------
# the thesis example, end to end


def test_thesis_example_reproduces_chapter_2():
    """Regression, not identification: the example's tilt angles, pendulum geometry and pulls
    were back-solved from the thesis's results (see the file), so this pins that the thesis's
    chapter 2 is reproduced. Recovery from data not derived from the answer is tested in
    tests/test_identify_synthetic.py."""
    vehicle, rows, warnings = ident.identify(ident.read_experiments(EXAMPLE))
    g, mp, ty = vehicle.geometry, vehicle.mass, vehicle.tyre
    # thesis values as published (rounded to the digits it gives: half a unit of the last)
    assert mp.mass == pytest.approx(units.lb_to_kg(79), rel=1e-9)
    assert g.cg_to_front_axle == pytest.approx(0.138, abs=5e-4)
    assert g.cg_to_rear_axle == pytest.approx(0.122, abs=5e-4)
    assert g.cg_height == pytest.approx(0.2413, abs=5e-5)
    assert g.track == pytest.approx(0.395)
    # Table 2.3: the assumed pendulum geometry was fitted to it to ~1e-4 relative
    assert mp.ixx == pytest.approx(units.lb_ft2_to_kg_m2(4.6539), rel=1e-3)
    assert mp.iyy == pytest.approx(units.lb_ft2_to_kg_m2(4.5658), rel=1e-3)
    assert mp.izz == pytest.approx(units.lb_ft2_to_kg_m2(9.7323), rel=1e-3)
    assert ty.friction_coefficient == pytest.approx(0.506, abs=5e-4)
    assert ty.rolling_resistance == pytest.approx(0.043, abs=5e-4)
    # the thesis's Izz exceeds Ixx + Iyy, and its CG is off the centreline: both flagged
    assert any("mass.izz exceeds" in w for w in warnings)
    assert any("off the centreline" in w for w in warnings)
    assert not any(w.startswith("mass.mass:") for w in warnings)  # 79 = 37 + 42 = 38 + 41
    assert {r.name for r in rows} >= {"mass.mass", "mass.izz", "tyre.rolling_resistance"}


def test_shipped_identified_vehicle_is_current():
    shipped = load(SHIPPED)
    vehicle, _, _ = ident.identify(ident.read_experiments(EXAMPLE))
    assert shipped == vehicle  # regenerate the data file when the example changes


def test_mass_disagreement_is_warned():
    data = example_data()
    data["mass"]["hanging_scale"]["value"] = 81  # 2 lb off; 2 sqrt(0.5² + 0.5² + 0.5²) = 1.7 lb
    _, _, warnings = ident.identify(data)
    assert any(w.startswith("mass.mass: mass (hanging scale) gives") for w in warnings)


def test_per_wheel_readings_give_the_same_cg():
    data = example_data()
    data["wheel_scales"] = {  # 37 front, 42 rear, 38 left, 41 right
        "front_left": {"value": 18, "unit": "lb"}, "front_right": {"value": 19, "unit": "lb"},
        "rear_left": {"value": 20, "unit": "lb"}, "rear_right": {"value": 22, "unit": "lb"},
    }
    vehicle, _, _ = ident.identify(data)
    assert vehicle.geometry.cg_to_front_axle == pytest.approx(0.26 * 42 / 79, rel=1e-12)


# --------------------------------------------------------------------------------------------
# bad input: each names the field


def _set(data, path, **changes):
    node = data
    for key in path.split("."):
        node = node[key]
    node.update(changes)
    return data


@pytest.mark.parametrize(("path", "changes", "pattern"), [
    ("inertia.izz.period", {"value": -0.9533},
     r"inertia\.izz\.period = -0\.9533 s: must be positive"),
    ("inertia.ixx.pivot_distance", {"value": 0},
     r"inertia\.ixx\.pivot_distance = 0 m: must be positive"),
    ("wheel_scales.front_axle", {"unit": "stone"},
     r"wheel_scales\.front_axle: unit 'stone'.*allowed: \['g', 'kg', 'lb'\]"),
    ("inertia.izz.empty_period", {"value": 2.5},
     r"inertia\.izz\.empty_period = 2\.5 s: physically impossible.*below"),
    ("inertia.ixx.empty_period", {"value": 2.4},
     r"inertia\.ixx\.empty_period = 2\.4 s: physically impossible"),
    ("inertia.ixx.empty_period", {"value": 1.5},
     r"inertia\.ixx\.empty_period = 1\.5 s: impossible for a pendulum"),
    ("geometry.track", {"sigma": -1}, r"geometry\.track\.sigma = -1"),
    ("tyre.breakaway_pull", {"colour": "red"}, r"tyre\.breakaway_pull\.colour: unknown key"),
])
def test_bad_input_names_the_field(path, changes, pattern):
    data = _set(example_data(), path, **changes)
    with pytest.raises(ParameterError, match=pattern):
        ident.identify(data)


def test_unknown_and_missing_keys_are_errors():
    data = example_data()
    data["geometry"]["wheelbse"] = {"value": 26, "unit": "cm"}
    with pytest.raises(ParameterError, match=r"geometry\.wheelbse: unknown key"):
        ident.identify(data)
    data = example_data()
    del data["drive"]["no_load_speed"]  # not measured: required, no silent default
    with pytest.raises(ParameterError, match=r"drive\.no_load_speed: missing"):
        ident.identify(data)
    data = example_data()
    data["inertia"]["ixx"]["method"] = "bifilar"
    with pytest.raises(ParameterError, match=r"inertia\.ixx\.method = 'bifilar'"):
        ident.identify(data)


def test_empty_period_rule_is_the_inertia_balance():
    # the rule is exactly "the body adds positive inertia": just inside the bound the body's
    # inertia is small and positive, just outside identify refuses
    data = example_data()
    izz = data["inertia"]["izz"]
    m, mf = 79.0, izz["frame_mass"]["value"]
    bound = izz["period"]["value"] * math.sqrt((m + mf) / mf)
    izz["empty_period"]["value"] = bound * (1 - 1e-6)
    vehicle, _, _ = ident.identify(data)
    assert 0 < vehicle.mass.izz < 1e-4
    izz["empty_period"]["value"] = bound * (1 + 1e-6)
    with pytest.raises(ParameterError, match=r"inertia\.izz\.empty_period"):
        ident.identify(data)


# --------------------------------------------------------------------------------------------
# command line


def _run(argv):
    from skidsteer.cli import build_parser

    args = build_parser(argv).parse_args(argv)
    return args.func(args)


def test_cli_prints_table_and_writes_vehicle(tmp_path, capsys):
    out = tmp_path / "v.toml"
    assert _run(["identify", str(EXAMPLE), "-o", str(out), "--monte-carlo", "200",
                 "--seed", "1"]) == 0
    text, err = capsys.readouterr()
    assert "mass.izz" in text and "± sigma (MC)" in text
    # warnings on stderr, as every command's (issue 26), none on stdout
    assert "warning:" in err and "warning:" not in text
    assert load(out).mass.mass == pytest.approx(units.lb_to_kg(79))


def test_cli_error_writes_nothing(tmp_path, capsys):
    data = EXAMPLE.read_text(encoding="utf-8").replace('unit = "lbf"', 'unit = "lb"', 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(data, encoding="utf-8")
    out = tmp_path / "v.toml"
    from skidsteer.cli import main

    assert main(["identify", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: experiments file {str(bad)!r}: tyre.breakaway_pull: unit "
                          "'lb'") and err.count("\n") == 1
    assert not out.exists()


def test_parse_does_not_mutate_input():
    data = example_data()
    before = copy.deepcopy(data)
    ident.parse_experiments(data)
    assert data == before
