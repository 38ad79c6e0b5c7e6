"""The kinematic baselines (skidsteer.logs.kinematic) and the scoring (skidsteer.logs.score):
fits that recover known parameters, a choice of best_kinematic that follows the data,
every tick scored, heading drift and bootstrap intervals checked against hand computations."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from skidsteer.logs import DriveLog, score
from skidsteer.logs import kinematic as kin
from skidsteer.logs.replay import windows

TRACK = 0.555  # m, the Husky's
DT = 0.154  # s, BorealTC's log interval


def _rims(rng, n):
    """Rim speeds (m/s) held for 1-3 s at random levels: straight runs, turns and spins."""
    vl, vr = np.empty(n), np.empty(n)
    k = 0
    while k < n:
        m = int(rng.integers(7, 20))
        a, b = rng.uniform(-0.8, 0.8, 2)
        vl[k:k + m], vr[k:k + m] = a, b
        k += m
    return vl, vr


def _log(rng, truth, n=300, noise=0.01, name="run"):
    """A log whose gyro is ``truth``'s prediction plus white noise (rad/s)."""
    vl, vr = _rims(rng, n)
    t = DT * np.arange(n)
    log = DriveLog(t=t, wheel_left=vl, wheel_right=vr, wz=np.zeros(n), name=name)
    wz = np.concatenate([[0.0], truth.predict(log, TRACK)]) + rng.normal(0, noise, n)
    return DriveLog(t=t, wheel_left=vl, wheel_right=vr, wz=wz, name=name)


def test_lag_interval_means_match_a_fine_integration_of_the_lag():
    """x̄_k against the ODE ẋ = (d − x)/τ stepped exactly over 1000 substeps of each interval
    and averaged by the trapezoid rule (error O(h²) of the jump, about 1e-7 here): the
    closed-form interval mean must agree to that."""
    rng = np.random.default_rng(0)
    d = rng.normal(0, 1, 40)
    t = DT * np.arange(40)
    tau, sub = 0.3, 1000
    x, want = d[0], []
    e = np.exp(-DT / sub / tau)
    for k in range(1, 40):
        xs = [x]
        for _ in range(sub):
            xs.append(d[k] + (xs[-1] - d[k]) * e)
        xs = np.array(xs)
        want.append((xs.sum() - 0.5 * (xs[0] + xs[-1])) / sub)
        x = xs[-1]
    np.testing.assert_allclose(kin.lagged(d, t, tau), want, atol=1e-6)
    np.testing.assert_array_equal(kin.lagged(d, t, 0.0), d[1:])


@pytest.mark.parametrize("truth", [
    kin.Kinematic("constant_icr", {"chi": 0.62}),
    kin.Kinematic("chi_lag", {"chi": 0.7, "lag_s": 0.25}),
    kin.Kinematic("extended_dd", {"chi": 0.55, "alpha_left": 0.9, "alpha_right": 1.1}),
    kin.Kinematic("chi_turn", {"chi": 0.5, "chi_turn": 0.25, "lag_s": 0.25}),
])
def test_each_fit_recovers_known_parameters(truth):
    rng = np.random.default_rng(3)
    logs = [_log(rng, truth) for _ in range(3)]
    got = kin.fit_one(truth.name, logs, TRACK)
    for k, v in truth.params.items():
        # 900 ticks with 0.01 rad/s of noise: χ to a few 1e-4, τ and α to 1e-2 (a tenth of
        # the distance to the other baselines' values, 0 s and α = 1)
        assert got.params[k] == pytest.approx(v, abs=0.01), (k, got)


def test_chi_lag_fits_no_lag_where_there_is_none_and_extended_dd_equal_sides():
    """Each richer fit can fail: on data of a constant χ the lag comes back near 0 and the
    side factors near 1 (so a fit that always returned its start would fail above)."""
    rng = np.random.default_rng(5)
    truth = kin.Kinematic("constant_icr", {"chi": 0.6})
    logs = [_log(rng, truth) for _ in range(3)]
    assert kin.fit_one("chi_lag", logs, TRACK).params["lag_s"] < 0.02  # an eighth of a tick
    e = kin.fit_one("extended_dd", logs, TRACK).params
    assert e["alpha_left"] == pytest.approx(1.0, abs=0.01)
    assert e["alpha_right"] == pytest.approx(1.0, abs=0.01)


def test_chi_turn_fits_no_turn_dependence_where_there_is_none():
    """On data of a lagged constant χ, chi_turn's slope in the turn ratio comes back near 0
    and its χ₀ and lag near chi_lag's (so a fit that always found a slope would fail)."""
    rng = np.random.default_rng(6)
    truth = kin.Kinematic("chi_lag", {"chi": 0.65, "lag_s": 0.3})
    got = kin.fit_one("chi_turn", [_log(rng, truth) for _ in range(3)], TRACK).params
    # 900 ticks, 0.01 rad/s of noise: the slope to ±0.01 (the FLOORING slope is 0.2)
    assert got["chi_turn"] == pytest.approx(0.0, abs=0.01)
    assert got["chi"] == pytest.approx(0.65, abs=0.01)
    assert got["lag_s"] == pytest.approx(0.3, abs=0.01)


def test_turn_ratio_is_zero_straight_one_spinning_and_zero_at_rest():
    t = DT * np.arange(4)
    one = np.ones(4)
    for (vl, vr), want in (((0.5, 0.5), 0.0), ((-0.4, 0.4), 1.0), ((0.0, 0.0), 0.0),
                           ((0.2, 0.6), 1 / 3)):
        log = DriveLog(t=t, wheel_left=vl * one, wheel_right=vr * one, wz=0 * one)
        x, kappa = kin.turn_features(log, TRACK, 0.0)
        np.testing.assert_allclose(x, (vr - vl) / TRACK)
        # κ = |v_R − v_L|/2 / (|v̄| + |v_R − v_L|/2 + 1e-3 m/s): the guard moves it by < 3e-3
        np.testing.assert_allclose(kappa, want, atol=3e-3)


def test_combination_weight_recovers_a_known_blend_and_stays_in_zero_one():
    from skidsteer.logs.fit import combination_weight

    rng = np.random.default_rng(8)
    p, k = rng.normal(0, 1, 500), rng.normal(0, 1, 500)
    assert combination_weight(p, k, 0.3 * p + 0.7 * k) == pytest.approx(0.3, abs=1e-12)
    assert combination_weight(p, k, 2 * p - k) == 1.0  # the optimum 2 is outside [0, 1]
    assert combination_weight(p, k, 2 * k - p) == 0.0  # and -1
    assert combination_weight(p, p, k) == 1.0  # nothing to combine: the model


def test_best_kinematic_follows_the_data_by_leave_one_run_out():
    rng = np.random.default_rng(7)
    lagged = [_log(rng, kin.Kinematic("chi_lag", {"chi": 0.7, "lag_s": 0.3})) for _ in range(4)]
    fit = kin.fit_kinematic(lagged, TRACK)
    assert fit.best == "chi_lag" and set(fit.loro_rmse) == set(kin.NAMES)
    assert fit.loro_rmse["chi_lag"] < fit.loro_rmse["constant_icr"]
    sided = [_log(rng, kin.Kinematic("extended_dd", {"chi": 0.6, "alpha_left": 0.8,
                                                     "alpha_right": 1.2})) for _ in range(4)]
    assert kin.fit_kinematic(sided, TRACK).best == "extended_dd"
    turning = [_log(rng, kin.Kinematic("chi_turn", {"chi": 0.5, "chi_turn": 0.3,
                                                    "lag_s": 0.2})) for _ in range(4)]
    assert kin.fit_kinematic(turning, TRACK).best == "chi_turn"
    # the inner leave-one-run-out never sees a run it predicts: its error for a baseline is
    # above the in-sample error of the same baseline fitted on every run
    res = np.concatenate([r.wz[1:] - fit.baselines["chi_lag"].predict(r, TRACK) for r in lagged])
    assert fit.loro_rmse["chi_lag"] > np.sqrt(np.mean(res ** 2))
    # a single run: nothing to hold out, constant χ, and the reason is recorded
    one = kin.fit_kinematic(lagged[:1], TRACK)
    assert one.best == "constant_icr" and "one run" in one.selection
    back = kin.KinematicFit.from_dict(fit.to_dict())
    np.testing.assert_array_equal(back.predictions(lagged[0], TRACK)["best_kinematic"],
                                  fit.predictions(lagged[0], TRACK)["chi_lag"])


@pytest.mark.parametrize("n", [3, 40, 41, 79, 80, 81, 116])
def test_windows_cover_every_tick_once_the_tail_included(n):
    log = DriveLog(t=DT * np.arange(n), wheel_left=np.zeros(n), wheel_right=np.zeros(n),
                   name="w")
    wins = windows(log, 6.0)
    scored = np.concatenate([w.t[1:] for w in wins])
    np.testing.assert_array_equal(scored, log.t[1:])
    for a, b in itertools.pairwise(wins):
        assert b.t[0] == a.t[-1]  # each window starts from the previous one's last tick
    # a subset for a quick fit: at most that many, full windows only
    sub = windows(log, 6.0, 2)
    assert len(sub) <= 2 and all(len(w) == len(wins[0]) for w in sub)


def test_heading_errors_by_hand():
    dts = np.full(20, 0.1)
    err = np.full(20, 0.1)  # rad/s
    h = score.heading_errors(dts, err, window=1.0)
    # every start tick with 10 ticks after it: 11 windows, each 0.1 rad/s × 1 s
    assert len(h) == 11
    np.testing.assert_allclose(h, 0.1, rtol=1e-12)
    # an error that changes sign within the window cancels in the heading
    err2 = np.tile([0.2, -0.2], 10)
    np.testing.assert_allclose(score.heading_errors(dts, err2, window=1.0), 0.0, atol=1e-15)
    # a run shorter than the window: one window, the whole run
    np.testing.assert_allclose(score.heading_errors(dts[:5], err[:5], window=1.0), [0.05])


def _series(name, wz, preds, dt=0.1):
    return score.RunSeries(name, dt * np.arange(1, len(wz) + 1), dt, np.asarray(wz, float),
                           {k: np.asarray(v, float) for k, v in preds.items()})


def test_summary_run_mean_pooled_and_paired_ratio_intervals():
    rng = np.random.default_rng(11)
    runs = []
    for i, n in enumerate((50, 200, 80, 120)):
        wz = rng.normal(0, 1, n)
        e = rng.normal(0, 0.1 * (i + 1), n)
        runs.append(_series(f"r{i}", wz, {"model": wz + e, "best_kinematic": wz + 2 * e,
                                          "differential_drive": wz + 3 * e}))
    s = score.summarize(runs)
    y = s["yaw_rate_rmse"]
    per_run = [np.sqrt(np.mean((r.predictions["model"] - r.wz) ** 2)) for r in runs]
    assert y["run_mean"]["model"] == pytest.approx(np.mean(per_run), rel=1e-12)
    sse = sum(float(np.sum((r.predictions["model"] - r.wz) ** 2)) for r in runs)
    assert y["model"] == pytest.approx(np.sqrt(sse / sum(len(r.wz) for r in runs)), rel=1e-12)
    # long, noisy runs weigh more in the pooled figure than in the run mean here
    assert y["model"] > y["run_mean"]["model"]
    # the intervals hold the estimate, and the ratio of errors that are 2x on every tick is 0.5
    # in every resample: the draws are paired (unpaired draws would spread it)
    lo, hi = y["ci95"]["model"]
    assert lo < y["model"] < hi
    r = y["ratios"]["model/best_kinematic"]
    assert r["value"] == pytest.approx(0.5) and r["ci95"] == pytest.approx([0.5, 0.5])
    assert y["run_mean"]["ratios"]["model/differential_drive"]["ci95"] == pytest.approx(
        [1 / 3, 1 / 3])
    # deterministic: the stated seed and resamples give the same intervals again
    assert score.summarize(runs) == s
    assert s["bootstrap"]["resamples"] == score.BOOTSTRAP_RESAMPLES
    assert s["heading_drift_5s_deg"]["ratios"]["model/best_kinematic"]["value"] == (
        pytest.approx(0.5))


def test_a_predictor_on_other_ticks_is_refused():
    with pytest.raises(score.ParameterError, match="predictor 'model' has"):
        _series("x", np.zeros(5), {"model": np.zeros(4)})


def test_current_driven_hook_shape():
    """The hook the current-driven replay plugs into: per run the logged and predicted
    wheel speeds and yaw rates, scored like the yaw rate (run mean, pooled, intervals)."""
    rng = np.random.default_rng(2)
    series = []
    for n in (30, 60):
        v = rng.normal(0, 1, (n, 2))
        w = rng.normal(0, 1, n)
        series.append({"t": np.arange(n) * 0.1,
                       "wheel_speed": {"logged": v, "model": v + 0.1, "arx": v + 0.2},
                       "yaw_rate": {"logged": w, "model": w + 0.05, "arx": w - 0.1}})
    out = score.current_driven_scores(series)
    assert out["wheel_speed_rmse"]["model"] == pytest.approx(0.1)
    assert out["wheel_speed_rmse"]["arx"] == pytest.approx(0.2)
    assert out["yaw_rate_rmse"]["run_mean"]["arx"] == pytest.approx(0.1)
    assert set(out["yaw_rate_rmse"]["ci95"]) == {"model", "arx"}


def test_the_tables_in_docs_logs_are_the_stored_crossvalidation():
    """docs/logs.md's tables are `skidsteer logs crossval`'s output for the cv.json stored
    beside the docs (docs/data/logs-crossval.json, written by the command that section 4
    names): a change to the scoring or the table that moves a figure must move the docs."""
    from skidsteer.logs.cli import format_parameters

    root = Path(__file__).resolve().parents[1]
    terrains = json.loads((root / "docs/data/logs-crossval.json").read_text("utf-8"))["terrains"]
    doc = (root / "docs/logs.md").read_text("utf-8").splitlines()
    for table in (score.format_targets(terrains), score.format_table(terrains),
                  format_parameters(terrains)):
        want = table.splitlines()
        i = doc.index(want[0])
        assert doc[i:i + len(want)] == want
    # the terrain figures are over the folds' ticks, each fold a whole held-out run
    for t in terrains:
        assert t["runs"] == len(t["folds"])
        assert t["ticks"] == sum(f["ticks"] for f in t["folds"])


def _terrain_for_targets(kin, dd, drift, cur):
    """A terrain dict with only what :func:`score.format_targets` reads: the model's ratios
    ``kin`` and ``dd`` (run mean, pooled), its 5 s drift and best_kinematic's (``drift``),
    and the current-driven RMSEs ``cur`` = {figure: (model, arx, arx_start)} (pooled and run
    mean the same)."""
    def ratios(m):
        return {"model/best_kinematic": {"value": kin[m]},
                "model/differential_drive": {"value": dd[m]}}
    current = {}
    for f, (model, arx, arx_start) in cur.items():
        s = {"model": model, "arx": arx, "arx_start": arx_start}
        current[f] = {**s, "run_mean": dict(s)}
    return {"terrain": "T",
            "yaw_rate_rmse": {"ratios": ratios(1), "run_mean": {"ratios": ratios(0)}},
            "heading_drift_5s_deg": {"model": drift[0], "best_kinematic": drift[1]},
            "current_driven": current}


def test_targets_table_judges_each_target_at_its_boundary():
    """Issue 22's wording: "below" best_kinematic (a tie at 1.00 is not met), "at or below half"
    of ideal DD (0.5 is met), drift "below", current-driven "below ARX" (the lower of the two
    forms is the one to beat, so beating only the worse one is not met)."""
    ok = {"wheel_speed_rmse": (1.0, 2.0, 3.0), "yaw_rate_rmse": (1.0, 2.0, 2.0)}
    row = score.format_targets([_terrain_for_targets((0.9, 0.99), (0.5, 0.4), (1.0, 2.0), ok)])
    assert row.splitlines()[-1].endswith("| 4 of 4: below best kinematic, ≤ ½ ideal DD, "
                                         "5 s drift, current-driven |")
    tie = score.format_targets([_terrain_for_targets((0.9, 1.0), (0.51, 0.4), (2.0, 2.0), {
        "wheel_speed_rmse": (1.0, 0.9, 3.0), "yaw_rate_rmse": (1.0, 2.0, 2.0)})])
    # 1.0 pooled ties, 0.51 > 0.5, equal drift, and the model loses to arx (1.0 / 0.9)
    assert tie.splitlines()[-1].endswith("| 1.11 | 0 of 4: none |")


def test_the_stored_current_driven_replay_is_below_both_arx_forms_on_every_terrain():
    """docs/logs.md and docs/logs-current.md claim it of the stored cross-validation: the
    current-driven replay's wheel-speed and yaw-rate RMSEs below ARX's, with and without the
    window's start, pooled and run mean, on each of the five terrains."""
    root = Path(__file__).resolve().parents[1]
    terrains = json.loads((root / "docs/data/logs-crossval.json").read_text("utf-8"))["terrains"]
    assert len(terrains) == 5
    for t in terrains:
        for figure in ("wheel_speed_rmse", "yaw_rate_rmse"):
            for scores in (t["current_driven"][figure], t["current_driven"][figure]["run_mean"]):
                for arx in ("arx", "arx_start"):
                    assert scores["model"] < scores[arx], (t["terrain"], figure, arx)


def test_a_folds_fit_does_not_see_its_held_out_run():
    """Every fit choice of a fold (the vehicle's parameters, contact law, the kinematic
    baselines and the choice of best_kinematic) is made on its training runs: scrambling the
    held-out run's gyro leaves them unchanged to the bit, and moves its scores."""
    from skidsteer.logs import read_borealtc
    from skidsteer.logs.fit import crossval
    from skidsteer.vehicle import preset

    data = Path(__file__).resolve().parent / "data" / "borealtc" / "ICE"
    logs = [read_borealtc(data / f"pro_{n}.csv") for n in ("04", "06", "07")]
    logs[1] = logs[1].slice(0, 150)  # 23 s of its 91 s: the test's cost
    rng = np.random.default_rng(4)
    bad = replace(logs[0], wz=logs[0].wz[::-1] + rng.normal(0, 0.3, len(logs[0])))
    # every window, the tail ones included, as by default; no lag grid, no dig-in (cost)
    kw = {"max_windows": None, "lags": None, "digs": (0.0,)}
    a = crossval(preset("husky_a200"), logs, **kw).folds[0]
    b = crossval(preset("husky_a200"), [bad, *logs[1:]], **kw).folds[0]
    for key in ("parameters", "kinematic", "contact_law", "constant_icr_chi"):
        # as JSON text: the unfitted parameters' NaN intervals compare equal there
        assert json.dumps(a[key], sort_keys=True) == json.dumps(b[key], sort_keys=True), key
    assert a["yaw_rate_rmse"]["best_kinematic"] != b["yaw_rate_rmse"]["best_kinematic"]


def _physics_runs(rng, factors, coef=(1.0, 0.0, 0.0), lag=0.25, noise=0.01):
    """Runs with a stand-in physics prediction p (a lagged χ = 0.7 yaw rate, rad/s) and a gyro
    ``f (c₀ + c₁ κ + c₂ |v̄|) p`` plus white noise, ``f`` one factor per run."""
    phys = kin.Kinematic("chi_lag", {"chi": 0.7, "lag_s": lag})
    runs = []
    for f in factors:
        log = _log(rng, phys, noise=0.0)
        p = phys.predict(log, TRACK)
        wz = f * (kin.residual_design(p, log, TRACK, lag) @ np.asarray(coef))
        wz = np.concatenate([[0.0], wz]) + rng.normal(0, noise, len(log))
        runs.append((replace(log, wz=wz), p))
    return runs


def test_residual_recovers_a_known_turn_and_speed_dependence_and_is_kept():
    rng = np.random.default_rng(11)
    truth = (0.9, 0.3, -0.2)
    r = kin.fit_residual(_physics_runs(rng, (1, 1, 1), truth), TRACK, 0.25)
    assert r.kept
    # 900 ticks, 0.01 rad/s of noise on a yaw rate of about 1 rad/s: each coefficient to
    # ±0.01, a thirtieth of the smallest dependence put in
    np.testing.assert_allclose(r.coef, truth, atol=0.01)
    assert r.inner_rmse["residual"] < r.inner_rmse["model"]


def test_residual_stays_the_identity_where_the_physics_is_right():
    """Gyro = physics + noise: the correction comes back within the noise of (1, 0, 0), so a
    fit that always found a dependence would fail; whether it is kept is the inner
    leave-one-run-out's call, and either way it moves the prediction by less than 1 %."""
    rng = np.random.default_rng(12)
    runs = _physics_runs(rng, (1, 1, 1))
    r = kin.fit_residual(runs, TRACK, 0.25)
    if r.kept:
        # the same tolerance as the recovery test: ±0.01 a coefficient
        np.testing.assert_allclose(r.coef, (1.0, 0.0, 0.0), atol=0.01)
    log, p = runs[0]
    assert np.max(np.abs(r.predict(p, log, TRACK) - p)) < 0.01 * np.max(np.abs(p))


def test_residual_is_not_kept_where_it_does_not_carry_from_run_to_run():
    """Runs whose gyro is 1.1, 0.9 and 1.0 times the physics: a correction fitted on two of
    them misses the third by more than the physics does (0.15 against 0.1 of p for the
    first two, 0 against 0 for the last), so the inner leave-one-run-out leaves it out and
    the prediction is the physics'."""
    rng = np.random.default_rng(13)
    runs = _physics_runs(rng, (1.1, 0.9, 1.0))
    r = kin.fit_residual(runs, TRACK, 0.25)
    assert not r.kept
    assert r.inner_rmse["residual"] > r.inner_rmse["model"]
    log, p = runs[0]
    np.testing.assert_array_equal(r.predict(p, log, TRACK), p)
    assert kin.Residual.from_dict(r.to_dict()) == r
    assert not kin.fit_residual(runs[:2], TRACK, 0.25).kept  # two runs: too few to judge


def test_residual_gives_no_coefficient_to_round_off_speeds():
    """Spins in place whose mean rim speed is round-off (1e-15 m/s, random sign): the speed
    column is below TURN_EPS, so it is zero and its coefficient 0, not the 1e9 that a least
    squares on round-off returns (SANDY_LOAM, 2026-12-24)."""
    rng = np.random.default_rng(14)
    runs = []
    for _ in range(3):
        n = 200
        v = np.repeat(rng.uniform(0.1, 0.5, n // 10), 10) * np.sign(rng.normal(size=n))
        off = rng.normal(0, 1e-15, n)
        log = DriveLog(t=DT * np.arange(n), wheel_left=-v + off, wheel_right=v + off,
                       wz=np.concatenate([[0.0], 0.7 * 2 * v[1:] / TRACK])
                       + rng.normal(0, 0.01, n))
        runs.append((log, 0.6 * 2 * v[1:] / TRACK))
    r = kin.fit_residual(runs, TRACK, 0.0)
    assert r.coef[2] == 0.0
    # what the data fixes is the correction 0.7/0.6 (κ ≈ 1 in every tick): within 1 %. Its
    # mean to 4e-4 (600 ticks of 0.01 rad/s noise on about 1 rad/s), but κ spans under 0.01
    # here (1e-3 m/s over rim speeds of 0.1-0.5 m/s), so the slope c₁ is loose and the factor
    # moves by a few 1e-3 between speed levels
    log, p = runs[0]
    np.testing.assert_allclose(r.predict(p, log, TRACK) / p, 0.7 / 0.6, rtol=0.01)
