"""Validation against measurements only (issue 9): target bases, steady-part circle fits with
residuals, and the marker/CG circle geometry, on synthetic paths whose answer is known by
construction."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

import skidsteer as ss
from skidsteer import metrics, scenarios
from skidsteer.vehicle import CONTACT_LAWS
from skidsteer.workflows import validate
from skidsteer.workflows.validate import Row

D = 0.23  # the thesis's marker offset behind the CG, m
MARKER = (-D, 0.0)


def synthetic_turn(vx, vy, wz, duration, dt=0.01, sub=10, noise=0.0, seed=0):
    """Plane path of a rigid body driven by a body-axis twist ``(vx, vy, wz)(t)``.

    Heading ψ = ∫ wz dt, CG velocity in plane axes R(ψ)(vx, vy), both integrated by the
    trapezoidal rule on a grid ``sub`` times finer than the output's ``dt``: on a circle of
    radius R that rule's error is about (wz h)² R / 12, under 1e-7 R here. Returns
    ``(t, xy, heading, velocity)`` sampled at ``dt``; ``noise`` (m, standard deviation) is
    added to the CG positions only, as a position measurement's error would be.
    """
    tf = np.linspace(0.0, duration, round(duration / dt) * sub + 1)
    u, v, w = (np.broadcast_to(np.asarray(f(tf), dtype=float), tf.shape) for f in (vx, vy, wz))
    psi = cumulative_trapezoid(w, tf, initial=0.0)
    xdot = np.cos(psi) * u - np.sin(psi) * v
    ydot = np.sin(psi) * u + np.cos(psi) * v
    xy = np.column_stack([cumulative_trapezoid(xdot, tf, initial=0.0),
                          cumulative_trapezoid(ydot, tf, initial=0.0)])
    k = slice(None, None, sub)
    xy = xy[k] + noise * np.random.default_rng(seed).standard_normal(xy[k].shape)
    return tf[k], xy, psi[k], np.column_stack([u, v, w])[k]


def ramp(start, final, t_end):
    """Linear from ``start`` at t = 0 to ``final`` at ``t_end``, then constant."""
    return lambda t: np.where(t < t_end, start + (final - start) * t / t_end, final)


# A start-up transient that ends exactly at T_RAMP: speed from rest, yaw rate from three times
# its final value; steady afterwards, a turn about a centre abeam the CG (vy = 0).
V, W, T_RAMP, T_END = 0.25, 0.8, 1.5, 5.0  # 160° of steady turn, as in the curve run
R_CG = V / W  # steady CG radius, m (vy = 0: |v| = wz R)


def abeam_turn(**kw):
    return synthetic_turn(ramp(0.0, V, T_RAMP), lambda t: 0.0, ramp(3 * W, W, T_RAMP),
                          T_END, **kw)


def test_the_steady_window_starts_where_the_transient_ends():
    t, xy, psi, vel = abeam_turn()
    cg = metrics.steady_circle(t, xy, psi, vel)
    # the ramps come within 2 % of their final values from 0.98 T_RAMP (speed) and 0.99 T_RAMP
    # (yaw rate): the rule must start the window there, not earlier, not later
    assert 0.99 * T_RAMP <= cg.t_from <= T_RAMP
    # by construction the CG circle has radius V/W; the 0.01 s of ramp inside the window moves
    # the fit by ~1e-5 relative, the integration error 1e-7
    assert cg.diameter == pytest.approx(2 * R_CG, rel=1e-4)
    assert cg.residual < 1e-4 * R_CG
    assert cg.turn == pytest.approx(W * (T_END - cg.t_from), rel=1e-2)
    # the transient matters: fitted over the whole run, the same path is off by several
    # percent (4.6 % here), a hundred times the steady window's error bound above
    whole = metrics.steady_circle(t, xy, psi, vel, t_from=0.0)
    assert abs(whole.fit_diameter - 2 * R_CG) > 0.02 * 2 * R_CG


def test_a_turn_about_a_centre_abeam_the_cg_obeys_the_abeam_relation():
    """Marker and CG circles of one steady turn: R_m² = R_cg² + d² (centre abeam the CG)."""
    t, xy, psi, vel = abeam_turn()
    cg = metrics.steady_circle(t, xy, psi, vel)
    mk = metrics.steady_circle(t, xy, psi, vel, point=MARKER)
    assert mk.diameter == pytest.approx(2 * math.hypot(R_CG, D), rel=1e-4)
    assert metrics.cg_circle_abeam(mk.diameter, D) == pytest.approx(cg.diameter, rel=1e-4)
    # the thesis's relation (centre on the centreline) is far off for this turn
    assert abs(metrics.cg_circle_on_centreline(mk.diameter, D) - cg.diameter) > 0.1 * cg.diameter
    # the fitted centre sits abeam the CG, to the left (a left turn), at R_cg
    np.testing.assert_allclose(cg.centre_body, [0.0, R_CG], atol=1e-4 * R_CG)


def test_a_turn_about_a_centre_ahead_on_the_centreline_obeys_the_thesis_relation():
    """The thesis's assumption: centre at (x_c, 0) ahead of the CG. Then the CG moves
    sideways (velocity ω(0, −x_c)) and R_m = R_cg + d."""
    xc, w = 0.16, 1.0
    t, xy, psi, vel = synthetic_turn(lambda t: 0.0, lambda t: -w * xc, lambda t: w, 5.0)
    cg = metrics.steady_circle(t, xy, psi, vel)
    mk = metrics.steady_circle(t, xy, psi, vel, point=MARKER)
    assert cg.diameter == pytest.approx(2 * xc, rel=1e-5)
    assert metrics.cg_circle_on_centreline(mk.diameter, D) == pytest.approx(cg.diameter,
                                                                           rel=1e-5)
    np.testing.assert_allclose(cg.centre_body, [xc, 0.0], atol=1e-5)


def test_the_curve_run_figures_derive_from_the_measured_marker_circle():
    refs = {r.quantity: r for r in ss.SCENARIOS["curve"].references}
    marker, cg = refs["marker_circle_diameter"], refs["cg_circle_diameter"]
    assert marker.basis == "measured" and cg.basis == "inferred" and cg.measured is None
    # the thesis's 0.32 m is the centreline relation applied to the measured 0.78 m
    assert cg.inferred == pytest.approx(metrics.cg_circle_on_centreline(marker.measured, D))
    # the abeam relation gives 2·√(0.39² − 0.23²) = 0.62992 m
    assert metrics.cg_circle_abeam(marker.measured, D) == pytest.approx(0.62992, abs=1e-5)
    with pytest.raises(ValueError, match="at least twice the marker offset"):
        metrics.cg_circle_abeam(0.4, D)


def test_position_noise_leaves_the_diameter_and_shows_in_the_residual():
    sigma = 0.002  # m
    t, xy, psi, vel = abeam_turn(noise=sigma, seed=3)
    cg = metrics.steady_circle(t, xy, psi, vel)
    n = np.count_nonzero(t >= cg.t_from)
    # a least-squares circle's radius has standard deviation about σ/√N (N points spread
    # round the circle): 4 standard deviations of the diameter
    assert cg.diameter == pytest.approx(2 * R_CG, abs=4 * 2 * sigma / math.sqrt(n))
    # the RMS residual estimates σ, with relative standard deviation 1/√(2N) ≈ 3 %: 10 %
    assert cg.residual == pytest.approx(sigma, rel=0.10)


def test_a_path_that_turns_too_little_gives_no_circle_but_a_reason():
    t, xy, psi, vel = synthetic_turn(ramp(0.0, 0.3, 0.5), lambda t: 0.0, ramp(0.0, 0.2, 0.5),
                                     4.0)  # steady 3.5 s at 0.2 rad/s: 40°
    c = metrics.steady_circle(t, xy, psi, vel)
    assert c.diameter is None and "90°" in c.reason and "40°" in c.reason
    assert c.fit_diameter == pytest.approx(2 * 0.3 / 0.2, rel=1e-3)  # the arc is still fitted


def test_a_path_too_noisy_for_its_radius_is_no_circle():
    t, xy, psi, vel = abeam_turn(noise=0.1 * R_CG, seed=1)  # noise at 10 % of the radius
    c = metrics.steady_circle(t, xy, psi, vel)
    assert c.diameter is None and c.reason.startswith("not a circle")


def test_a_turn_that_never_settles_has_no_steady_part():
    # yaw rate oscillating ±20 % to the end: never within 2 % of its final value for long
    t, xy, psi, vel = synthetic_turn(lambda t: 0.3, lambda t: 0.0,
                                     lambda t: 1.0 + 0.2 * np.sin(7.0 * t), 5.0)
    c = metrics.steady_circle(t, xy, psi, vel)
    assert c.diameter is None and c.t_from > 4.5


def test_the_diameter_does_not_depend_on_the_steady_band():
    """An exponentially settling turn (time constant 0.3 s) has no sharp end: the diameter
    must move by under 1 % (the bound for published figures, issue 9) between bands of 5, 2
    and 1 %, and be within 1 % of the known V/W."""
    tau = 0.3
    t, xy, psi, vel = synthetic_turn(lambda t: V * (1 - np.exp(-t / tau)), lambda t: 0.0,
                                     lambda t: W * (1 + 2 * np.exp(-t / tau)), T_END)
    d = {tol: metrics.steady_circle(t, xy, psi, vel, tol=tol).diameter
         for tol in (0.05, 0.02, 0.01)}
    for v in d.values():
        assert v == pytest.approx(2 * R_CG, rel=0.01)


@pytest.fixture(scope="module")
def slip_rows():
    trajectories: dict = {}
    rows = validate.validation_rows(ss.pioneer3at(), models=("slip:friction-circle",),
                                    runs=("curve", "listing-incline"), trajectories=trajectories)
    return rows, trajectories


def test_curve_circles_do_not_depend_on_the_steady_band(slip_rows):
    """The same 1 % bound on the model's own curve run, marker and CG circle."""
    _, trajectories = slip_rows
    tr = trajectories["curve"]["slip:friction-circle"]
    for point in (MARKER, (0.0, 0.0)):
        d = [tr.circle(point, tol=tol).diameter for tol in (0.05, 0.02, 0.01)]
        assert None not in d
        assert max(d) / min(d) - 1 < 0.01


def test_every_model_turns_about_a_centre_abeam_the_cg(p3at):
    """docs/validation.md: the abeam inference is the one consistent with the models. Each
    contact law's steady curve circle has its centre within 1 cm of abeam the CG (x_c, body
    axes); the thesis's inference needs x_c = 0.16 m, and at 1 cm the abeam and the exact
    relation R_cg² = R_m² − 2 x_c d − d² differ by under 2 % in D_cg."""
    circles = 0
    for law in CONTACT_LAWS:
        tr = ss.simulate(p3at.with_changes(**{"contact.law": law}), "curve", model="slip")
        c = tr.circle(MARKER)
        if c.diameter is not None:
            circles += 1
            assert abs(c.centre_body[0]) < 0.01, law
    assert circles > 0  # the claim is about the models that turn circles: some must


def test_rows_carry_their_basis_and_no_error_against_an_inference(slip_rows):
    rows, _ = slip_rows
    by = {(r.run, r.quantity): r for r in rows}
    marker = by["curve", "marker_circle_diameter"]
    cg = by["curve", "cg_circle_diameter"]
    listing = by["listing-incline", "distance"]
    assert (marker.basis, cg.basis, listing.basis) == ("measured", "inferred", "published-model")
    v = marker.models["slip:friction-circle"]
    assert marker.error(v) == pytest.approx(100 * (v - 0.78) / 0.78)
    assert marker.residuals["slip:friction-circle"] is not None
    # the CG circle: the model's own value shown, the abeam inference beside the thesis's,
    # and no percentage against either
    assert cg.target == 0.32 and cg.models["slip:friction-circle"] is not None
    assert cg.implied[validate.ABEAM] == pytest.approx(metrics.cg_circle_abeam(0.78, D))
    assert cg.error(cg.models["slip:friction-circle"]) is None and cg.error(0.5) is None
    assert cg.thesis_error("matlab") is None
    data = json.loads(validate.to_json(rows))
    for d in data["rows"]:
        assert d["basis"] in scenarios.BASES
        if d["basis"] == "inferred":
            assert all(e is None for e in d["errors_percent"].values())
        if d["basis"] != "measured":  # a thesis model is compared with measurements only
            assert d["errors_percent"]["matlab"] is None
    assert data["circle_fit"]["min_turn_deg"] == pytest.approx(90.0)
    text = validate.format_table(rows)
    assert "| inferred |" in text and "centre abeam the CG 0.630" in text and "rms" in text


def test_a_variant_without_a_circle_says_why_in_the_table():
    row = Row("curve", "marker_circle_diameter", "measured", 0.78, None, 0.72,
              models={"coulomb": None}, no_circle={"coulomb": "turns only 6° ..."})
    assert row.error(None) is None
    text = validate.format_table([row])
    assert "| no circle |" in text and "turns only 6°" in text


def test_bad_bases_and_references():
    with pytest.raises(ss.ParameterError, match="row basis = 'matlab'"):
        Row("straight", "distance", "matlab", 4.62, None, None)
    with pytest.raises(ss.ParameterError, match="not both"):
        scenarios.Reference("cg_circle_diameter", measured=0.3, inferred=0.3, inference="x")
    with pytest.raises(ss.ParameterError, match="needs its inference"):
        scenarios.Reference("cg_circle_diameter", inferred=0.3)
    with pytest.raises(ss.ParameterError, match="reference.measured = 'a'"):
        scenarios.Reference("distance", measured="a")


def test_an_inferred_reference_from_toml(tmp_path):
    (tmp_path / "s.toml").write_text(
        'name = "x"\nduration = 1.0\n[inputs]\ntype = "hold"\n[[reference]]\n'
        'quantity = "cg_circle_diameter"\ninferred = 0.5\ninference = "from a marker"\n')
    (ref,) = scenarios.load(tmp_path / "s.toml").references
    assert ref.basis == "inferred" and ref.target == 0.5
