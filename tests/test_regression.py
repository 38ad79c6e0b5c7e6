"""Tier 4: regression against the thesis numbers (SPEC.md), tolerances stated."""

import math

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.models import thesis_listing as listing


def test_listing_reproduces_its_published_incline_figure(p3at):
    """Appendix A as printed, its own settings: about 2.5 m (issue 2: within 2%)."""
    tr = ss.simulate(p3at, "listing-incline", model="thesis-listing")
    assert tr.settings["rtol"] == 1e-3 and tr.settings["atol"] == 1e-6  # ode45 defaults
    assert tr.distance() == pytest.approx(2.5, rel=0.02)
    x = tr.state("X")
    assert x[-1] - x[0] == pytest.approx(2.5, rel=0.02)  # along the listing's own X axis


def test_listing_straight_branch_by_hand(p3at):
    """One evaluation of the listing at rest on its 10° pitch, checked against the printed
    arithmetic: stuck branch, Fx = trac/2 per wheel, gravity +w sinθ, Rx from Z1."""
    p = listing.make_params(p3at)
    x = np.zeros(12)
    x[10] = 10.0
    x[3] = 0.5  # moving forward: sign(long_vel) = 1
    d, out = listing.diffa1a12(x, 8.2, 8.2, p)
    w, m = 35.833 * 9.8, 35.833
    s10, c10 = math.sin(math.radians(10)), math.cos(math.radians(10))
    front = 0.122 / 0.26 + 0.2413 * s10 / (0.26 * c10 + 0.01)
    z1 = w * c10 * front * 0.5
    fx = 4 * 8.2 / (2 * 0.1075) / 2
    assert d[3] == pytest.approx((fx - 4 * 0.3 * z1 + w * s10) / m, rel=1e-12)
    assert d[8] == pytest.approx(-0.5 * s10, rel=1e-12)  # Z decreases: the path climbs (SAE)
    assert out[0] == pytest.approx(-z1, rel=1e-12)


def test_corrected_model_straight_run_within_ten_percent_of_measured(p3at):
    """The straight run is where the thesis says Coulomb works. Our corrected model with the
    thesis's own drive limits (10 N·m, 1 m/s) is 8% short of the measured 4.62 m; the bound
    is 10%, the spread the thesis reports between its figures (4.62–4.79 m, 3.7%) plus the
    speed plateau uncertainty (0.9–1 m/s, SPEC.md)."""
    tr = ss.simulate(p3at, "straight")
    assert tr.distance() == pytest.approx(4.62, rel=0.10)
    assert 0.85 < tr.velocity[-1, 0] < 1.0  # the plateau the thesis reports (about 0.9 m/s)


def test_incline_plateau_is_lower_than_on_the_flat(p3at):
    """The DC-motor envelope makes the speed plateau load dependent, as measured: 4.62 m in
    5 s on the flat (≈1 m/s) but 2.54 m in 4 s up 10° (≈0.7 m/s)."""
    flat = ss.simulate(p3at, "straight")
    up = ss.simulate(p3at, "incline")
    assert up.velocity[-1, 0] < 0.8 * flat.velocity[-1, 0]


def test_curve_run_predicts_the_measured_marker_circle(p3at):
    """The thesis's verdict overturned: with one friction circle per contact, the traction a
    side passes leaves less for the lateral force, so the robot's skid costs less than the
    thesis's separate budgets made it, and the Coulomb model with the measured µ and fr (no
    fitted parameter) turns on a marker circle of 0.726 m against the measured 0.78 m
    (−6.9 %, the figure README publishes). ±2 % pins that figure: it moves by under 0.01 %
    at ε/10 or tolerances/100 (tests/test_contact_physics.py), so 2 % catches any physics change
    to the turn, while the thesis's own model drew 2.59 m."""
    tr = ss.simulate(p3at, "curve")
    assert tr.state("yaw")[-1] > 0.5  # turned left (right side pushes forward)
    marker = tr.circle(ss.MARKER)
    assert marker.diameter == pytest.approx(0.726, rel=0.02)


def test_validation_rows_cover_the_three_measured_runs(p3at):
    from skidsteer.workflows.validate import format_table, validation_rows

    rows = validation_rows(p3at, models=("coulomb",), runs=("straight", "curve", "incline"))
    assert [(r.run, r.basis) for r in rows] == [
        ("straight", "measured"), ("curve", "measured"), ("curve", "inferred"),
        ("incline", "measured")]
    for r in rows:
        assert r.target is not None
        # every variant gives a figure, or says why it gives none (and no circle's figures)
        assert r.models["coulomb"] is not None or "coulomb" in r.no_circle
        if "coulomb" in r.no_circle:
            assert r.residuals["coulomb"] is None and r.centres["coulomb"] is None
    assert rows[0].error(4.62 * 1.1) == pytest.approx(10.0)
    assert rows[2].error(0.32 * 1.1) is None  # the CG circle is inferred, not measured
    text = format_table(rows)
    assert "4.620" in text and "coulomb" in text
