"""Stick pinned at its limit (issue 25): stuck states accepted right at the friction limit
and refused just past it, constructed analytically.

Every other stick test puts the state well inside or well outside the limit; these sit on
it, so a ``<=`` turned ``<``, a box put for the ellipse, or an axle's load put for a side's,
fails them. Relative margins of 1e-9 are far above round-off (1e-16 a value, a few
operations deep) and far below any physical change.
"""

from __future__ import annotations

import math

import pytest

import skidsteer as ss
from skidsteer import models as _models
from skidsteer.physics import contact

MARGIN = 1e-9


def _params(p3at, mu_y=None, slope_deg=0.0):
    p = _models.get("coulomb").params(p3at, ss.Plane.from_degrees(slope_deg), None)
    return p if mu_y is None else p._replace(mu_y=mu_y)


@pytest.mark.parametrize("ux", [0.6, 0.8, 1.0 / math.sqrt(2)])
def test_each_contact_is_held_inside_its_ellipse_not_a_box(p3at, ux):
    """Equal loads N on the four contacts, side sums X = ux µ (2N) and axle sums
    Y = uy µy (2N), so every contact's utilisation is exactly √(ux² + uy²) (thesis 3.1.1's
    split of each sum like the loads). On the ellipse (uy = √(1 − ux²)) the state is held;
    scaled by 1 + 1e-9 it is refused, though each component stays below 1, where a box
    (|ux| ≤ 1 and |uy| ≤ 1) would hold it. µy ≠ µx (0.4 against 0.506) so a swapped
    coefficient fails too."""
    p = _params(p3at, mu_y=0.4)
    n = (50.0, 50.0, 50.0, 50.0)
    uy = math.sqrt(1.0 - ux * ux)
    for scale, held in ((1.0 - MARGIN, True), (1.0 + MARGIN, False)):
        x = scale * ux * p.mu * 100.0
        y = scale * uy * p.mu_y * 100.0
        assert contact._feasible(n, x, x, y, y, p) is held
        assert contact._feasible(n, -x, x, -y, y, p) is held  # any signs: an ellipse


def test_each_contact_uses_its_own_sides_and_axles_load(p3at):
    """Unequal loads (front-left 80 N, front-right 20 N, rear-left 40 N, rear-right 60 N):
    the left side carries N_L = 120 N, the front axle N_f = 100 N. A left-side sum at
    exactly µ N_L (no lateral force) is held by every left contact's share
    (X n_i/N_L ≤ µ n_i); 1e-9 more is refused. With the front axle's load (100 N) in place
    of the side's, 0.99 µ N_L would already be refused: the test below holds it."""
    p = _params(p3at)
    n = (80.0, 20.0, 40.0, 60.0)
    cap = p.mu * (n[0] + n[2])
    assert contact._feasible(n, cap * (1 - MARGIN), 0.0, 0.0, 0.0, p)
    assert not contact._feasible(n, cap * (1 + MARGIN), 0.0, 0.0, 0.0, p)
    assert contact._feasible(n, 0.99 * cap, 0.0, 0.0, 0.0, p)
    # a lateral front sum at µ N_f, likewise, on the front axle's own load
    cap_f = p.mu_y * (n[0] + n[1])
    assert contact._feasible(n, 0.0, 0.0, cap_f * (1 - MARGIN), 0.0, p)
    assert not contact._feasible(n, 0.0, 0.0, cap_f * (1 + MARGIN), 0.0, p)


@pytest.mark.parametrize("heading", [0.0, math.pi])  # facing up or down the slope
def test_held_wheels_stick_up_to_the_friction_angle_and_no_further(p3at, heading):
    """Coulomb model, wheels held, at rest on a slope, facing straight up (or down) it:
    by symmetry the sides share the slope's pull equally and no lateral force acts, so
    every contact's utilisation is ``m g sin α / (µ m g cos α) = tan α / µ`` whatever the
    load transfer (it moves load between the axles, but the side sums stay each side's own
    ``µ N_side`` share: thesis 3.1.1). Held at ``tan α = µ (1 − 1e-9)``; just past it the
    robot slides (``stuck`` 0, accelerating down the slope)."""
    m = _models.get("coulomb")
    mu = p3at.tyre.friction_coefficient
    for factor, held in ((1.0 - MARGIN, True), (1.0 + 1e-6, False)):
        slope = math.degrees(math.atan(mu * factor))
        p = _params(p3at, slope_deg=slope)
        d, out = m.rhs([0.0, 0.0, heading, 0.0, 0.0, 0.0, 0.0, 0.0], 0.0, 0.0,
                       contact.MODE_HOLD, p)
        assert out[contact.OUTPUT_NAMES.index("stuck")] == (1.0 if held else 0.0)
        if held:
            assert abs(d[3]) < 1e-9 and abs(d[5]) < 1e-9
        else:
            assert d[3] * math.cos(heading) < 0  # down the slope


def test_stuck_forces_that_would_do_positive_work_are_refused(p3at):
    """The guard against static friction adding energy: held wheels on the flat, the robot
    creeping forward at half the band (σ = vx = ε/2, within stick's reach). The stuck forces
    make the slip decay (they point backward: power ``F·s < 0``), so stick is accepted. The
    same force sums against a residual slip of the other sign would push along it
    (``F·s > 0``): ``_powers`` reports a positive power for every contact."""
    p = _params(p3at)
    eps = p.eps
    n = (44.0, 44.0, 44.0, 44.0)
    x = -10.0  # backward force sums on each side
    w_against = contact._powers(n, x, x, 0.0, 0.0, eps / 2, eps / 2, 0.0, 0.0, p)
    w_along = contact._powers(n, x, x, 0.0, 0.0, -eps / 2, -eps / 2, 0.0, 0.0, p)
    assert all(w < 0 for w in w_against)
    assert all(w > 0 for w in w_along)
    # the model at that state: held wheels creeping at ε/2 decay in stick
    m = _models.get("coulomb")
    d, out = m.rhs([0.0, 0.0, 0.0, eps / 2, 0.0, 0.0, 0.0, 0.0], 0.0, 0.0,
                   contact.MODE_HOLD, p)
    assert out[contact.OUTPUT_NAMES.index("stuck")] == 1.0
    assert d[3] == pytest.approx(-p.k_stick * eps / 2, rel=1e-9)  # σ̇ = −σ/τ_s
