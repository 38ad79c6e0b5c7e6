"""The log fit's own numerics (:mod:`skidsteer.logs.fit`) on replays with a known answer.

The replays are stubbed by a surrogate whose yaw rate, torques and loads are known functions
of the grid's µy/µx and tread lag, so that every fitted number has a closed-form truth and
the tests run in a fraction of a second (the replays of the real model, on the compiled
backend, are what ``test_logs.py``'s round trips check; mutation testing cannot compile them,
docs/testing.md). The surrogate is not the physics; it has its structure:

* yaw rate ``ω_k = χ(ρ) (d_k − τ (d_k − d_(k−1))/Δt)``, with ``d = (v_R − v_L)/t`` the ideal
  differential drive of the logged rims: a steering efficiency that falls with
  ``ρ = µy/µx`` (``χ = 0.6 − 0.15 u + 0.01 u²``, ``u = ln ρ``: a quadratic, which the fit's
  not-a-knot cubic spline in ``ln ρ`` reproduces exactly, so the fit's answer is the truth
  up to the noise) and a first-order tread lag ``τ`` to first order in ``τ/Δt`` (linear in
  τ, exact for the spline through the lags); independent of µx, as the steady kinematics are
  (module docstring of :mod:`skidsteer.logs.fit`);
* side torques ``k τ₀ + f_r r N sgn v`` with ``τ₀ = (4 ± 2 d) (1 + 0.1 u)`` N·m,
  ``k = µx/µx0``, and loads ``N = W/2 (1 ± 0.05 u)`` (the rolling-resistance moment additive,
  as the fit's stage 2 takes it); the logged currents ``|torque| / (n K_t G)`` at the truth.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.backends import SimulationError
from skidsteer.logs import DriveLog
from skidsteer.logs import fit as F
from skidsteer.logs.replay import windows
from skidsteer.vehicle import ParameterError

V = ss.load(Path(ss.__file__).parent / "data" / "husky_a200.toml")  # the Husky preset
MU0 = V.tyre.friction_coefficient
MO = V.motor
KT = MO.motors_per_side * MO.torque_constant * MO.gear_ratio
R = V.geometry.wheel_radius
TRACK = V.geometry.track
DT = 0.05


def chi(rho):
    u = np.log(rho)
    return 0.6 - 0.15 * u + 0.01 * u * u


def _surrogate(vehicle, log):
    """``(wz, tau (M, 2), load (M, 2))`` of the surrogate on ticks 1..n-1 of ``log``."""
    mu = vehicle.tyre.friction_coefficient
    rho = vehicle.contact.lateral_friction_coefficient / mu
    lag = vehicle.contact.tread_lag
    u = math.log(rho)
    d = (np.asarray(log.wheel_right) - np.asarray(log.wheel_left)) / TRACK
    wz = chi(rho) * (d[1:] - lag * np.diff(d) / DT)
    scale = mu / MU0 * (1 + 0.1 * u)
    w2 = vehicle.weight / 2
    load = np.column_stack([np.full(len(d) - 1, w2 * (1 - 0.05 * u)),
                            np.full(len(d) - 1, w2 * (1 + 0.05 * u))])
    sg = np.sign(np.column_stack([log.wheel_left[1:], log.wheel_right[1:]]))
    tau = (np.column_stack([(4 - 2 * d[1:]) * scale, (4 + 2 * d[1:]) * scale])
           + vehicle.tyre.rolling_resistance * R * load * sg)
    return wz, tau, load


def stub_replays(vehicle, wins, drive="speed", backend=None, errors="raise"):
    out = []
    for w in wins:
        wz, tau, load = _surrogate(vehicle, w)
        out.append(SimpleNamespace(
            t=np.asarray(w.t[1:], float), wz=wz, vx=0.5 * (w.wheel_left[1:] + w.wheel_right[1:]),
            tau_left=tau[:, 0], tau_right=tau[:, 1], load_left=load[:, 0],
            load_right=load[:, 1],
            currents=lambda veh, tau=tau: (np.abs(tau[:, 0]) / KT, np.abs(tau[:, 1]) / KT)))
    return out


@pytest.fixture
def stubbed(monkeypatch):
    monkeypatch.setattr(F, "replay_windows", stub_replays)


def _log(rho, lag, k, fr, seed, *, currents=True, n=241, noise=0.01, name="run",
         offset=0.0):
    """A 12 s log at 20 Hz: rims that turn both ways at changing rates, the gyro and the
    currents of the surrogate at the truth (ρ, τ, k = µx/µx0, f_r), with white noise of
    ``noise`` rad/s on the gyro and 0.2 A on the currents (and ``offset`` A added to them)."""
    rng = np.random.default_rng(seed)
    t = DT * np.arange(n)
    vl = 0.5 + 0.4 * np.sin(0.7 * t + seed)
    vr = 0.5 + 0.4 * np.sin(1.3 * t + 2 * seed)
    log = DriveLog(t=t, wheel_left=vl, wheel_right=vr, name=name, terrain="synthetic")
    truth = F._with(V, rho, k * MU0, fr, lag)
    wz, tau, _ = _surrogate(truth, log)
    wz = np.concatenate([[0.0], wz + rng.normal(0, noise, n - 1)])
    kw = {}
    if currents:
        i = np.abs(tau) / KT + offset + rng.normal(0, 0.2, (n - 1, 2))
        kw = {"current_left": np.concatenate([[i[0, 0]], i[:, 0]]),
              "current_right": np.concatenate([[i[0, 1]], i[:, 1]])}
    return DriveLog(t=t, wheel_left=vl, wheel_right=vr, wz=wz, name=name,
                    terrain="synthetic", **kw)


LAGS = (0.0, 0.1, 0.2, 0.35)


def test_the_grid_fit_recovers_the_truth_within_its_intervals(stubbed):
    """ρ = 0.8, τ = 0.15 s, µx = 1.2 µx0, f_r = 0.04 (none on a grid point): each fitted
    value is within 3 of its standard errors of the truth (on seeds 1-6 the five values'
    (fit − truth)/σ spread as a standard normal's, largest 2.13, so 3σ fails on a biased
    fit or a σ several times too small, not on a seed), and the interval is informative
    (95 % half-width under 10 % of the value, 0.03 s for τ: 240 ticks at 0.01 rad/s of gyro
    noise and 0.2 A on the currents);
    µy = ρ µx; the model's in-sample RMSE is the gyro noise (0.01 ± 20 %), below the
    differential drive's and the constant-χ baseline's, whose χ is the ticks' least-squares
    slope."""
    log = _log(0.8, 0.15, 1.2, 0.04, seed=1)
    s = F.simulate_grid(V, [log], window=3.0, max_windows=None, lags=LAGS)
    assert s.grid_wz.shape == (len(LAGS), len(F.RHO_GRID), 240) and s.held == []
    fit = F.fit_samples(V, s, names=["run"])
    p = fit.parameters
    truth = {"lateral_ratio": 0.8, "tread_lag": 0.15, "friction_coefficient": 1.2 * MU0,
             "rolling_resistance": 0.04, "lateral_friction_coefficient": 0.96 * MU0}
    for key, true in truth.items():
        e = p[key]
        lo, hi = e.ci95
        assert abs(e.value - true) < 3 * e.stderr, (key, e)
        assert (hi - lo) / 2 < (0.03 if key == "tread_lag" else 0.1 * true), (key, e)
        assert e.determined and not e.given and e.how == "fitted"
    assert p["lateral_friction_coefficient"].value == pytest.approx(
        p["lateral_ratio"].value * p["friction_coefficient"].value, rel=1e-12)
    assert fit.ticks == 240 and fit.runs == ["run"] and not fit.at_bound and fit.notes == []
    assert 0.008 < fit.rmse["model"] < 0.012
    assert fit.rmse["model"] < fit.rmse["constant_icr"] < fit.rmse["differential_drive"]
    dd = s.dd
    assert fit.chi.value == pytest.approx(float(dd @ s.wz) / float(dd @ dd), rel=1e-12)
    v = fit.vehicle
    assert v.contact.tread_lag == pytest.approx(p["tread_lag"].value, rel=1e-12)
    assert v.tyre.rolling_resistance == pytest.approx(p["rolling_resistance"].value, rel=1e-12)
    assert v.contact.lateral_friction_coefficient == pytest.approx(
        p["lateral_friction_coefficient"].value, rel=1e-12)


def test_polishing_on_exact_replays_keeps_the_truth(stubbed):
    """The polish's Gauss–Newton steps replay the vehicle as fitted; the surrogate has no
    interpolation error, so they must land where the grid fit did (within a tenth of its
    interval) and its interval still holds the truth."""
    log = _log(2.0, 0.3, 0.9, 0.02, seed=2)
    s = F.simulate_grid(V, [log], window=3.0, max_windows=None, lags=LAGS)
    plain = F.fit_samples(V, s)
    pol = F.fit_samples(V, s, polish=True)
    for key in ("lateral_ratio", "tread_lag", "friction_coefficient"):
        a, b = plain.parameters[key], pol.parameters[key]
        assert abs(a.value - b.value) < 0.1 * a.stderr * F.Z95, key
    lo, hi = pol.parameters["lateral_ratio"].ci95
    assert lo <= 2.0 <= hi
    assert pol.rmse["model"] == pytest.approx(plain.rmse["model"], rel=1e-3)


def test_a_given_lag_is_used_and_said_and_a_single_lag_is_not_fitted(stubbed):
    """``lag=`` fixes τ (clipped into the grid) and the fit says so; ρ is then fitted at that
    τ. With ``lags=None`` the grid has the start vehicle's τ only: it is kept, not fitted."""
    log = _log(0.5, 0.2, 1.0, 0.03, seed=3)
    s = F.simulate_grid(V, [log], window=3.0, max_windows=None, lags=LAGS)
    fit = F.fit_samples(V, s, lag=0.2)
    e = fit.parameters["tread_lag"]
    assert e.value == 0.2 and math.isnan(e.stderr) and e.how == "chosen: no interval"
    assert any(n.startswith("tread lag τ = 0.2 s given") for n in fit.notes)
    lo, hi = fit.parameters["lateral_ratio"].ci95
    assert lo <= 0.5 <= hi
    assert F.fit_samples(V, s, lag=9.0).parameters["tread_lag"].value == LAGS[-1]
    start = V.with_changes(**{"contact.tread_lag": 0.2})
    one = F.fit_samples(start, F.simulate_grid(start, [log], window=3.0, max_windows=None,
                                               lags=None))
    e = one.parameters["tread_lag"]
    assert e.value == 0.2 and not e.determined and e.how.startswith("not determined")
    lo, hi = one.parameters["lateral_ratio"].ci95
    assert lo <= 0.5 <= hi


def test_edges_of_the_grids_and_a_missing_current_are_reported(stubbed):
    """A truth beyond the ρ grid (12 > 8) and the lag grid (0.5 > 0.35 s): both fitted at the
    edge, each with its note. Without currents µx and f_r are kept from the start vehicle
    (not determined) and only ρ is measured; currents that need a negative rolling resistance
    put it at its bound 0 and the fit says it cannot tell it from the friction scale."""
    log = _log(12.0, 0.5, 1.0, 0.03, seed=4)
    fit = F.fit_samples(V, F.simulate_grid(V, [log], window=3.0, max_windows=None,
                                           lags=LAGS))
    assert fit.at_bound and fit.parameters["lateral_ratio"].value == pytest.approx(8.0)
    assert any("is at the edge of the grid [0.1, 8]" in n for n in fit.notes)
    assert any(n.startswith("tread lag τ = ") and "edge of its grid [0, 0.35] s" in n
               for n in fit.notes)
    bare = _log(0.8, 0.1, 1.3, 0.03, seed=5, currents=False)
    fit = F.fit_samples(V, F.simulate_grid(V, [bare], window=3.0, max_windows=None,
                                           lags=LAGS))
    p = fit.parameters
    assert p["friction_coefficient"].value == MU0 and not p["friction_coefficient"].determined
    assert p["rolling_resistance"].value == V.tyre.rolling_resistance
    assert math.isnan(p["friction_coefficient"].stderr)
    lo, hi = p["lateral_ratio"].ci95
    assert lo <= 0.8 <= hi and p["lateral_ratio"].determined
    assert any(n.startswith("no currents in the logs") for n in fit.notes)
    # currents 0.3 A below what the torques need (a sensor offset; the rims all turn forward,
    # so only a negative f_r could follow it): f_r stops at its bound 0
    zero = _log(0.8, 0.1, 1.0, 0.0, seed=6, offset=-0.3)
    fit = F.fit_samples(V, F.simulate_grid(V, [zero], window=3.0, max_windows=None,
                                           lags=LAGS))
    assert fit.parameters["rolling_resistance"].value < 1e-6
    assert any(n.startswith("f_r is at its lower bound 0") for n in fit.notes)


def test_training_runs_select_their_ticks(stubbed):
    """Two runs of different truths (ρ 0.5 and 3): fitting on one run's ticks recovers that
    run's ρ and counts its ticks only; the grid keeps each tick's run."""
    logs = [_log(0.5, 0.1, 1.0, 0.03, seed=7, name="a"),
            _log(3.0, 0.1, 1.0, 0.03, seed=8, name="b")]
    s = F.simulate_grid(V, logs, window=3.0, max_windows=None, lags=LAGS)
    assert np.array_equal(np.bincount(s.run), [240, 240])
    for run, rho in ((0, 0.5), (1, 3.0)):
        fit = F.fit_samples(V, s, train=np.array([run]))
        lo, hi = fit.parameters["lateral_ratio"].ci95
        assert lo <= rho <= hi and fit.ticks == 240 and fit.runs == [str(run)]


def test_a_window_that_fails_is_held_at_the_lower_ratio(monkeypatch):
    """The second window fails above ρ = 2: its ticks keep the values of the last ratio that
    ran, its notes name each held point, the other windows move on; failing at the lowest ρ
    is an error (the surrogate's counterpart of test_logs.py's test on real replays)."""
    log = _log(0.8, 0.1, 1.0, 0.03, seed=9)
    wins = windows(log, 3.0)
    bad = wins[1].t[0]

    def tipping(vehicle, ws, drive="speed", backend=None, errors="raise"):
        assert errors == "return"
        out = stub_replays(vehicle, ws)
        rho = vehicle.contact.lateral_friction_coefficient / vehicle.tyre.friction_coefficient
        return [SimulationError("stalled") if w.t[0] == bad and rho > 2.0 else o
                for w, o in zip(ws, out)]

    monkeypatch.setattr(F, "replay_windows", tipping)
    s = F.simulate_grid(V, [log], window=3.0, max_windows=None, lags=(0.0, 0.2))
    first_bad = int(np.argmax(F.RHO_GRID > 2.0))
    n0 = len(wins[0]) - 1
    n1 = len(wins[1]) - 1
    for g in s.grid_wz:
        held = g[first_bad:, n0:n0 + n1]
        np.testing.assert_array_equal(held, np.broadcast_to(g[first_bad - 1, n0:n0 + n1],
                                                            held.shape))
        assert not np.allclose(g[first_bad, :n0], g[first_bad - 1, :n0])
    np.testing.assert_array_equal(s.grid_tau[:, first_bad:, n0:n0 + n1],
                                  np.broadcast_to(s.grid_tau[:, first_bad - 1:first_bad,
                                                             n0:n0 + n1],
                                                  s.grid_tau[:, first_bad:, n0:n0 + n1].shape))
    assert len(s.held) == 2 * (len(F.RHO_GRID) - first_bad)
    assert s.held[0].startswith("run at t = 3.0 s, µy/µx = ")
    assert f"held at µy/µx = {F.RHO_GRID[first_bad - 1]:.3g}" in s.held[0]
    assert "τ = 0 s, dig length 0 m: stalled" in s.held[0]
    notes = F.fit_samples(V, s).notes
    assert [n for n in notes if n.startswith("grid point not simulated: ")] == [
        f"grid point not simulated: {h}" for h in s.held]
    monkeypatch.setattr(F, "replay_windows", lambda v, ws, **kw: [SimulationError("x")] * len(ws))
    with pytest.raises(SimulationError):
        F.simulate_grid(V, [log], window=3.0, max_windows=1, lags=(0.0,))


def test_the_law_with_the_smallest_training_error_is_kept(monkeypatch):
    """Two contact laws, of which the surrogate makes the shear-displacement one turn at
    0.05 rad/s more than the logs at every tick (an offset no ρ or τ can absorb):
    the anisotropic law is kept and both laws' errors are reported. One law at one dig
    length: the dig length is given, not fitted; with two dig lengths it is chosen.
    ``progress`` names each law and ``count`` counts every replay once."""

    def lawful(vehicle, ws, drive="speed", backend=None, errors="raise"):
        out = stub_replays(vehicle, ws)
        if vehicle.contact.law != "anisotropic":
            for o in out:
                o.wz = o.wz + 0.05
        return out

    monkeypatch.setattr(F, "replay_windows", lawful)
    log = _log(0.8, 0.1, 1.0, 0.03, seed=10)
    laws = (("shear-displacement", 0.01), ("anisotropic", None))
    said, calls = [], []
    total = F.grid_simulations([log], window=3.0, max_windows=2, lags=(0.0, 0.2), laws=laws,
                               digs=(0.0,))
    assert total == 2 * 2 * len(F.RHO_GRID) * 2 * 1
    count = F.GridCount(lambda d, t, what: calls.append((d, t, what)), total)
    grids = F.simulate_laws(V, [log], laws=laws, window=3.0, max_windows=2, lags=(0.0, 0.2),
                            digs=(0.0,), progress=said.append, count=count)
    assert list(grids) == [("shear-displacement", 0.01, 0.0), ("anisotropic", None, 0.0)]
    assert said == ["  contact law shear-displacement K=0.01 m", "  contact law anisotropic"]
    assert [d for d, _, _ in calls] == list(range(2, total + 1, 2))  # 2 windows a point
    assert {t for _, t, _ in calls} == {total}
    assert calls[0][2] == "grid simulations, shear-displacement K=0.01 m"
    assert calls[-1][2] == "grid simulations, anisotropic"
    fit = F.fit_laws(V, grids, names=["run"])
    assert fit.law == "anisotropic" and fit.shear_modulus is None
    assert set(fit.law_rmse) == {"shear-displacement K=0.01 m", "anisotropic"}
    assert fit.law_rmse["anisotropic"] < fit.law_rmse["shear-displacement K=0.01 m"]
    one = F.simulate_laws(V, [log], laws=laws[1:], window=3.0, max_windows=1, lags=(0.0,),
                          digs=(0.0,))
    e = F.fit_laws(V, one).parameters["dig_length"]
    assert e.value == 0.0 and e.given and not e.determined and e.unit == "m"
    assert e.how == "given, not fitted"
    two = F.simulate_laws(V, [log], laws=laws[1:], window=3.0, max_windows=1, lags=(0.0,),
                          digs=(0.0, 0.5))
    assert list(two) == [("anisotropic", None, 0.0), ("anisotropic", None, 0.5)]
    e = F.fit_laws(V, two).parameters["dig_length"]
    assert e.determined and not e.given and math.isnan(e.stderr)


def test_shared_lag_minimises_the_variance_weighted_profiles():
    """Two terrains' SSE profiles, parabolas in τ with minima at 0.12 and 0.2 s and residual
    variances (minimum SSE over ticks) 1e-4 and 4e-4: the likelihood of one τ is
    ``Σ SSE_T(τ)/s²_T``, a parabola whose vertex is the curvature-weighted mean of the two
    minima; the refinement by a parabola through the best grid point and its neighbours is
    exact on it. A profile falling to the grid's end gives that end."""
    t = np.linspace(0.0, 0.5, 26)
    p1 = 100 * 1e-4 * (1 + 50 * (t - 0.12) ** 2)
    p2 = 100 * 4e-4 * (1 + 20 * (t - 0.2) ** 2)
    # Σ p/s²: 100 (1 + 50 (t − 0.12)²) + 100 (1 + 20 (t − 0.2)²): vertex at (50·0.12 + 20·0.2)/70
    got = F.shared_lag([(t, p1, 100), (t, p2, 100)])
    assert got == pytest.approx((50 * 0.12 + 20 * 0.2) / 70, abs=1e-12)
    falling = 1 + (0.6 - t) ** 2
    assert F.shared_lag([(t, falling, 10)]) == 0.5
    rising = 1 + t
    assert F.shared_lag([(t, rising, 10)]) == 0.0


def test_lag_profile_is_the_best_ratio_at_each_lag(stubbed):
    """The profile's minimum is at the truth's τ (on the 0.02 s fine grid, to one step),
    counts the training ticks, and at its minimum is the residual sum of squares of the
    noise (240 ticks × 1e-4, within 25 %)."""
    log = _log(0.8, 0.2, 1.0, 0.03, seed=11)
    s = F.simulate_grid(V, [log], window=3.0, max_windows=None, lags=LAGS)
    t, prof, n = F.lag_profile(s, [0])
    assert n == 240 and len(t) == 26 and t[0] == 0.0 and t[-1] == LAGS[-1]
    assert abs(t[int(np.argmin(prof))] - 0.2) <= t[1] - t[0]
    assert 0.75 * 240e-4 < prof.min() < 1.25 * 240e-4


def test_steering_efficiency_of_ticks_is_the_least_squares_slope():
    """χ = Σ d ω / Σ d² (regression through the origin); its standard error
    ``sqrt(s²/Σd²)`` for white residuals (here alternating ±0.1 about an exact line, whose
    lag-1 autocorrelation is negative, clipped to 0: no inflation). No drive: χ = 1 with no
    interval."""
    d = np.array([1.0, -2.0, 3.0, 0.5, -1.5, 2.5])
    e = np.array([0.1, -0.1, 0.1, -0.1, 0.1, -0.1])
    w = 0.7 * d + e
    c, se = F.fit_steering_efficiency_ticks(d, w)
    assert c == pytest.approx(float(d @ w) / float(d @ d), rel=1e-14)
    res = w - c * d
    assert se == pytest.approx(math.sqrt(float(res @ res) / 5 / float(d @ d)), rel=1e-12)
    assert F.fit_steering_efficiency_ticks(np.zeros(4), np.ones(4)) == (1.0, math.inf)


def test_estimate_reports_how_it_was_found():
    e = F.Estimate(0.5, 0.01)
    assert e.ci95 == pytest.approx((0.5 - 1.959964 * 0.01, 0.5 + 1.959964 * 0.01), rel=1e-15)
    assert e.how == "fitted" and e.unit == "1" and e.determined and not e.given
    assert e.to_dict() == {"value": 0.5, "stderr": 0.01, "ci95": list(e.ci95), "unit": "1",
                           "determined": True, "given": False}
    assert F.Estimate(1.0, math.nan).how == "chosen: no interval"
    assert F.Estimate(1.0, 0.1, determined=False).how.startswith("not determined")
    assert F.Estimate(1.0, math.nan, "m", False, given=True).how == "given, not fitted"


def test_the_fit_reports_every_parameter_and_serialises(stubbed):
    log = _log(0.8, 0.1, 1.0, 0.03, seed=12)
    fit = F.fit_laws(V, F.simulate_laws(V, [log], window=3.0, max_windows=2,
                                        lags=(0.0, 0.2), digs=(0.0,)), names=["r1"])
    text = fit.report()
    assert text.startswith(f"fit of {V.name} on 1 run(s), {fit.ticks} ticks")
    for k, e in fit.parameters.items():
        assert f"  {k:30s} {e.value:8.4f}  " in text
    lo, hi = fit.parameters["lateral_ratio"].ci95
    assert f"95% CI [{lo:.4f}, {hi:.4f}] 1   (fitted)" in text
    assert "  dig_length" in text and "(given, not fitted)" in text
    assert f"model {fit.rmse['model']:.4f}" in text
    assert "contact law anisotropic (in-sample yaw-rate RMSE of each law: anisotropic" in text
    d = fit.to_dict()
    assert d["vehicle"] == V.name and d["runs"] == ["r1"] and d["ticks"] == fit.ticks
    assert d["contact_law"] == "anisotropic" and d["kinematic"] is None
    assert d["parameters"]["lateral_ratio"] == fit.parameters["lateral_ratio"].to_dict()
    assert d["constant_icr_chi"] == fit.chi.to_dict()
    assert d["ratio_at_grid_bound"] is False and d["notes"] == fit.notes


def test_bad_fit_inputs_are_named():
    log = _log(0.8, 0.1, 1.0, 0.03, seed=13)
    for bare in (dataclasses.replace(V, motor=None), dataclasses.replace(V, contact=None)):
        with pytest.raises(ParameterError, match=r"fitting logs needs the slip model's "
                                                 r"\[contact\] and \[motor\] tables"):
            F.simulate_grid(bare, [log])
    with pytest.raises(ParameterError, match="laws: at least one"):
        F.simulate_laws(V, [log], laws=())
    for digs in ((), (-0.1,), (math.nan,)):
        with pytest.raises(ParameterError, match=r"digs = .*non-negative number of metres"):
            F.simulate_laws(V, [log], digs=digs)
    nogyro = DriveLog(t=log.t, wheel_left=log.wheel_left, wheel_right=log.wheel_right,
                      name="nogyro")
    with pytest.raises(ParameterError, match=r"nogyro: fitting needs the gyro's yaw rate"):
        F.simulate_grid(V, [nogyro])
    short = DriveLog(t=log.t[:2], wheel_left=log.wheel_left[:2],
                     wheel_right=log.wheel_right[:2], wz=log.wz[:2], name="short")
    with pytest.raises(ParameterError, match="no log is long enough for one window"):
        F.simulate_grid(V, [short])


def test_combination_weight_is_the_clipped_least_squares_weight():
    """``w`` minimising ``Σ (w p + (1 − w) k − y)²``: y made of 0.3 p + 0.7 k exactly gives
    0.3; a y beyond p (or beyond k) gives the clipped 1 (or 0); p = k gives 1."""
    rng = np.random.default_rng(0)
    p, k = rng.normal(size=50), rng.normal(size=50)
    assert F.combination_weight(p, k, 0.3 * p + 0.7 * k) == pytest.approx(0.3, abs=1e-12)
    assert F.combination_weight(p, k, 1.5 * p - 0.5 * k) == 1.0
    assert F.combination_weight(p, k, -0.5 * p + 1.5 * k) == 0.0
    assert F.combination_weight(p, p, k) == 1.0


def test_a_prediction_replays_every_tick_and_scores_it(stubbed):
    """``predict`` with the truth's vehicle: the model's yaw rate is the surrogate's on every
    tick 1..n−1 (so its RMSE is the gyro noise, 0.01 rad/s ± 20 %), the differential drive
    ``(v_R − v_L)/t``, the currents the logged ones and the model's ``|τ|/(n K_t G)``; the
    turning fraction counts the ticks whose rims differ by more than 0.1 m/s. A log of one
    of two ticks is too short for a window."""
    log = _log(0.8, 0.1, 1.0, 0.0, seed=14)
    truth = F._with(V, 0.8, MU0, 0.0, 0.1)
    pred = F.predict(truth, log, window=3.0)
    np.testing.assert_array_equal(pred.t, log.t[1:])
    assert pred.dt == pytest.approx(DT) and pred.name == "run" and pred.terrain == "synthetic"
    np.testing.assert_allclose(pred.model, _surrogate(truth, log)[0], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(pred.predictions["differential_drive"],
                               (log.wheel_right[1:] - log.wheel_left[1:]) / TRACK, rtol=1e-14)
    assert set(pred.predictions) == {"model", "differential_drive"}
    assert pred.best_kinematic is None
    sc = pred.scores()
    assert 0.008 < sc["yaw_rate_rmse"]["model"] < 0.012
    assert sc["run"] == "run" and sc["turning_fraction"] == pred.turning_fraction
    frac = float(np.mean(np.abs(log.wheel_right[1:] - log.wheel_left[1:]) > 0.1))
    assert 0.2 < pred.turning_fraction == frac < 1.0
    np.testing.assert_array_equal(pred.current[:, 0], np.abs(log.current_left[1:]))
    tau = _surrogate(truth, log)[1]
    np.testing.assert_allclose(pred.model_current, np.abs(tau) / KT, rtol=1e-14)
    # currents made with f_r = 0 and 0.2 A of noise: the model's current is off by the noise
    assert 0.16 < sc["current_rmse"]["model"] < 0.24
    np.testing.assert_array_equal(pred.wheel_left, log.wheel_left[1:])
    np.testing.assert_array_equal(pred.vx, 0.5 * (log.wheel_left[1:] + log.wheel_right[1:]))
    bare = _log(0.8, 0.1, 1.0, 0.0, seed=14, currents=False)
    p2 = F.predict(truth, bare, window=3.0)
    assert p2.current is None and p2.model_current is None
    assert "current_rmse" not in p2.scores()
    one = DriveLog(t=log.t[:2], wheel_left=log.wheel_left[:2], wheel_right=log.wheel_right[:2],
                   wz=log.wz[:2], name="one")
    with pytest.raises(ParameterError, match=r"one: 2 ticks, too short to replay"):
        F.predict(truth, one)


class FakeCurrentDriven:
    """Stands in for :mod:`skidsteer.logs.current` (its replays need the compiled backend;
    its own tests are in test_logs_current*.py): the contract of
    :func:`skidsteer.logs.score.current_hook`, each series the held-out log's own."""

    calls: typing.ClassVar[list] = []

    @classmethod
    def crossval_fold(cls, vehicle, train, log):
        cls.calls.append((vehicle, [t.name for t in train], log.name))
        ws = np.column_stack([log.wheel_left[1:], log.wheel_right[1:]])
        return {"t": log.t[1:], "wheel_speed": {"logged": ws, "model": ws, "arx": ws},
                "yaw_rate": {"logged": log.wz[1:], "model": log.wz[1:], "arx": log.wz[1:]}}


def test_cross_validation_of_runs_of_one_truth(stubbed, monkeypatch):
    """Four runs of one truth (ρ 0.8, τ 0.1 s, µx = µx0, f_r 0.03): every fold, fitted on the
    other three, recovers ρ within 3 of its standard errors, the held-out predictions beat
    the differential drive and the constant-χ baseline on the pooled ticks (a surrogate whose
    χ falls with ρ and lags: a constant χ cannot follow it), and the folds' spread of ρ is
    within 5 % of it. With two terrains the tread lag is shared: every fold's τ then comes
    from every other run, within 0.02 s of the truth."""
    logs = [_log(0.8, 0.1, 1.0, 0.03, seed=20 + i, name=f"r{i}") for i in range(4)]
    FakeCurrentDriven.calls = []
    monkeypatch.setattr(F, "current_hook", lambda: FakeCurrentDriven)
    said = []
    cv = F.crossval(V, logs, window=3.0, max_windows=2, lags=(0.0, 0.2), digs=(0.0,),
                    polish=False, progress=said.append)
    assert len(cv.folds) == 4 and cv.terrain == "synthetic"
    for f in cv.fits:
        e = f.parameters["lateral_ratio"]
        assert abs(e.value - 0.8) < 3 * e.stderr, e
        assert f.kinematic is not None and f.kinematic.residual is not None
    pooled = cv.pooled()
    assert pooled["ratio_to_differential_drive"] < 1 and pooled["ratio_to_constant_icr"] < 1
    assert pooled["turning_runs"] == 4 and "turning_model" in pooled
    assert 0.16 < pooled["current_rmse"] < 0.3  # the noise (0.2 A) and the fitted f_r's error
    spread = cv.spread()
    assert abs(spread["lateral_ratio"]["mean"] - 0.8) < 0.04
    assert spread["lateral_ratio"]["min"] <= spread["lateral_ratio"]["mean"] <= spread[
        "lateral_ratio"]["max"]
    assert spread["contact_law"] == {"anisotropic": 4}
    d = cv.to_dict()
    assert d["terrain"] == "synthetic" and d["folds"] == cv.folds and d["pooled"] == pooled
    assert sum(d["best_kinematic_choice"].values()) == 4
    assert said[0].startswith("synthetic: 4 runs, simulating the (τ, µy/µx) grid of 1 "
                              "contact law(s) × 1 dig length(s)")
    assert sum(m.startswith("  fold ") for m in said) == 4
    # the current-driven replay is called once a fold, with the fold's fitted vehicle and
    # its training runs only
    assert [(c[1], c[2]) for c in FakeCurrentDriven.calls] == [
        ([f"r{j}" for j in range(4) if j != i], f"r{i}") for i in range(4)]
    assert [c[0] for c in FakeCurrentDriven.calls] == [f.vehicle for f in cv.fits]
    assert len(cv.current_driven) == 4 and "current_driven" in d
    with pytest.raises(ParameterError, match="cross-validation needs at least two runs, got 1"):
        F.crossval(V, logs[:1], window=3.0, max_windows=1, lags=(0.0,), digs=(0.0,))
    other = [_log(0.8, 0.1, 1.0, 0.03, seed=30 + i, name=f"s{i}") for i in range(2)]
    calls = []
    two = F.crossval_terrains(V, [logs[:2], other], window=3.0, max_windows=2,
                              lags=(0.0, 0.2), digs=(0.0,), polish=False,
                              steps=lambda d, t, w: calls.append((d, t)))
    total = sum(F.grid_simulations(g, window=3.0, max_windows=2, lags=(0.0, 0.2),
                                   digs=(0.0,)) for g in (logs[:2], other))
    assert calls[-1] == (total, total)
    for c in two:
        for f in c.fits:
            assert any(n.startswith("tread lag τ = ") and "given" in n for n in f.notes)
            assert abs(f.parameters["tread_lag"].value - 0.1) < 0.02


def test_fit_logs_end_to_end(stubbed):
    """``fit_logs`` on two runs of one truth: the grid fit, the polish, the kinematic
    baselines and the extras; ρ within 3 of its standard errors, the grid counted once."""
    logs = [_log(1.5, 0.1, 1.0, 0.03, seed=40 + i, name=f"r{i}") for i in range(2)]
    calls = []
    fit = F.fit_logs(V, logs, window=3.0, max_windows=2, digs=(0.0,),
                     steps=lambda d, t, w: calls.append((d, t)))
    e = fit.parameters["lateral_ratio"]
    assert abs(e.value - 1.5) < 3 * e.stderr, e
    assert fit.runs == ["r0", "r1"] and fit.kinematic is not None
    assert fit.kinematic.stack_weight is not None
    total = F.grid_simulations(logs, window=3.0, max_windows=2, digs=(0.0,))
    assert calls[-1] == (total, total) and len(calls) == total // 4
    # the report names what was fitted beside the physics: every kinematic baseline's
    # parameters, the choice of the best one, the stacked weight and the residual
    text = fit.report().splitlines()
    k = fit.kinematic
    line = next(x for x in text if x.startswith("  kinematic baselines (every tick of the "
                                                "runs): "))
    for n, b in k.baselines.items():
        for p_, v in b.params.items():
            assert f"{p_} {v:.4g}" in line and f"{n} " in line
    assert any(x.startswith(f"  best_kinematic: {k.best} ({k.selection}") for x in text)
    assert any(x.startswith(f"  stacked: {k.stack_weight:.3f} model + "
                            f"{1 - k.stack_weight:.3f} {k.best}") for x in text)
    r = k.residual
    res = next(x for x in text if x.startswith("  residual: "))
    assert res.startswith(f"  residual: {'kept' if r.kept else 'not kept'}, coefficients ")
    assert all(f"{v:.4f}" in res for v in r.coef) and "(fewer than three runs)" in res
    assert [x for x in text if x.startswith("  note: ")] == [f"  note: {n}" for n in fit.notes]
    assert fit.to_dict()["kinematic"] == k.to_dict()
