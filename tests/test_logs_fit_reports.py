"""What :mod:`skidsteer.logs.fit` reports, on fit and cross-validation results built by hand
(no fitting, milliseconds a test: mutation testing runs them on every mutant of these
functions, docs/testing.md): the text report line by line as a user reads it, the JSON keys
a user's script reads, and the cross-validation's pooled scores and parameter spread, each
against its closed form (the pooled RMSE over the concatenated held-out ticks, the sample
standard deviation with n − 1)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import skidsteer as ss
from skidsteer.logs import fit as F
from skidsteer.logs.kinematic import Kinematic, KinematicFit, Residual

V = ss.load(Path(ss.__file__).parent / "data" / "husky_a200.toml")  # the Husky preset
NAN = math.nan


def _kinematic(one_run: bool = False) -> KinematicFit:
    """Two baselines, the best chosen by leave-one-run-out, the stacked weight and the
    residual; ``one_run``: what a fit on a single run has (no inner scores)."""
    return KinematicFit(
        baselines={"differential_drive": Kinematic("differential_drive"),
                   "constant_icr": Kinematic("constant_icr", {"chi": 0.8}),
                   "chi_lag": Kinematic("chi_lag", {"chi": 0.81234, "lag_s": 0.15})},
        best="chi_lag", loro_rmse={} if one_run else {"differential_drive": 0.2, "chi_lag": 0.15},
        selection="the only one" if one_run else "leave-one-run-out",
        stack_weight=1.0 if one_run else 0.25,
        stack_inner_rmse={} if one_run else {"model": 0.1, "kinematic": 0.2},
        residual=Residual(coef=(1.0, 0.1, -0.25), lag_s=0.1, kept=not one_run,
                          inner_rmse={} if one_run else {"model": 0.1, "residual": 0.08}))


def _fit(**kw) -> F.TerrainFit:
    args = {
        "vehicle": V, "runs": ["a", "b"], "ticks": 120,
        "parameters": {"friction_coefficient": F.Estimate(0.5, 0.01),
                       "tread_lag": F.Estimate(0.1, NAN, "s")},
        "chi": F.Estimate(0.8, 0.02), "rmse": {"model": 0.1234, "differential_drive": 0.2},
        "notes": ["one note"], "law": "anisotropic",
        "law_rmse": {"anisotropic": 0.1234, "shear-displacement K=0.01 m": 0.2},
        "kinematic": _kinematic()}
    args.update(kw)
    return F.TerrainFit(**args)


def test_the_fit_report_reads_line_by_line():
    """Each parameter on its line (name in a 30-wide column, value to 4 decimals, the 95 %
    interval ``value ± 1.959964 σ`` where σ is finite, the unit, how it was found); the
    in-sample RMSEs; the contact law among the laws tried; the kinematic baselines, the best
    one with its leave-one-run-out RMSEs, the stacked weight and the residual; the notes."""
    lines = _fit().report().splitlines()
    lo, hi = 0.5 - 1.959964 * 0.01, 0.5 + 1.959964 * 0.01  # 0.4804, 0.5196
    clo, chi_ = 0.8 - 1.959964 * 0.02, 0.8 + 1.959964 * 0.02  # 0.7608, 0.8392
    assert (lo, hi, clo, chi_) == pytest.approx((0.4804, 0.5196, 0.7608, 0.8392), abs=5e-5)
    assert lines == [
        "fit of husky_a200 on 2 run(s), 120 ticks",
        "  friction_coefficient             0.5000  95% CI [0.4804, 0.5196] 1   (fitted)",
        "  tread_lag                        0.1000  s   (chosen: no interval)",
        "  constant_icr_chi                 0.8000  95% CI [0.7608, 0.8392] 1   (fitted)",
        "  in-sample yaw-rate RMSE (rad/s): model 0.1234, differential_drive 0.2000",
        ("  contact law anisotropic (in-sample yaw-rate RMSE of each law: anisotropic 0.1234, "
        "shear-displacement K=0.01 m 0.2000)"),
        ("  kinematic baselines (every tick of the runs): constant_icr chi 0.8; chi_lag chi "
        "0.8123, lag_s 0.15"),
        ("  best_kinematic: chi_lag (leave-one-run-out; leave-one-run-out yaw-rate RMSE, "
        "rad/s: differential_drive 0.2000, chi_lag 0.1500)"),
        ("  stacked: 0.250 model + 0.750 chi_lag (leave-one-run-out yaw-rate RMSE, rad/s: "
        "model 0.1000, kinematic 0.2000)"),
        ("  residual: kept, coefficients 1.0000, 0.1000, -0.2500 (leave-one-run-out yaw-rate "
        "RMSE, rad/s: model 0.1000, residual 0.0800)"),
        "  note: one note",
    ]


def test_a_one_run_fit_reports_what_it_could_not_score():
    """A fit on one run has no leave-one-run-out scores: the stacked predictor is the model
    alone and the residual is not kept ("fewer than three runs"); without law scores or
    kinematic baselines those lines are left out."""
    lines = _fit(runs=["a"], kinematic=_kinematic(one_run=True)).report().splitlines()
    assert "  best_kinematic: chi_lag (the only one)" in lines
    assert "  stacked: 1.000 model + 0.000 chi_lag (one run: the model alone)" in lines
    assert ("  residual: not kept, coefficients 1.0000, 0.1000, -0.2500 (fewer than three "
            "runs)") in lines
    bare = _fit(law_rmse={}, kinematic=None, notes=[]).report().splitlines()
    assert len(bare) == 5 and bare[-1].startswith("  in-sample yaw-rate RMSE (rad/s): ")


def test_the_fit_serialises_under_its_documented_keys():
    """``to_dict`` (the JSON of ``logs fit``): every key a script reads, the contact law the
    fit chose or, where it chose none, the vehicle's own."""
    d = _fit(shear_modulus=0.01).to_dict()
    assert d == {
        "vehicle": "husky_a200", "runs": ["a", "b"], "ticks": 120,
        "contact_law": "anisotropic", "shear_modulus": 0.01,
        "in_sample_yaw_rate_rmse_per_law": {"anisotropic": 0.1234,
                                            "shear-displacement K=0.01 m": 0.2},
        "parameters": {
            "friction_coefficient": {"value": 0.5, "stderr": 0.01,
                                     "ci95": [0.5 - 1.959964 * 0.01, 0.5 + 1.959964 * 0.01],
                                     "unit": "1", "determined": True, "given": False},
            "tread_lag": {"value": 0.1, "stderr": d["parameters"]["tread_lag"]["stderr"],
                          "ci95": d["parameters"]["tread_lag"]["ci95"], "unit": "s",
                          "determined": True, "given": False}},
        "constant_icr_chi": {"value": 0.8, "stderr": 0.02,
                             "ci95": [0.8 - 1.959964 * 0.02, 0.8 + 1.959964 * 0.02],
                             "unit": "1", "determined": True, "given": False},
        "in_sample_yaw_rate_rmse": {"model": 0.1234, "differential_drive": 0.2},
        "ratio_at_grid_bound": False, "notes": ["one note"],
        "kinematic": _kinematic().to_dict()}
    assert math.isnan(d["parameters"]["tread_lag"]["stderr"])
    assert _fit(law="").to_dict()["contact_law"] == V.contact.law == "anisotropic"
    assert _fit(law="shear-displacement").to_dict()["contact_law"] == "shear-displacement"
    assert _fit(kinematic=None).to_dict()["kinematic"] is None


def _prediction(name, wz, model, dd, icr, turning, current=None, model_current=None):
    wz = np.asarray(wz, float)
    t = 0.1 * np.arange(1, len(wz) + 1)
    return F.Prediction(name=name, terrain="synthetic", t=t, dt=0.1, wz=wz,
                        predictions={"model": np.asarray(model, float),
                                     "differential_drive": np.asarray(dd, float),
                                     "constant_icr": np.asarray(icr, float)},
                        vx=np.zeros(len(wz)), current=current, model_current=model_current,
                        turning_fraction=turning)


def _rms(*pairs):
    """The RMS of every (prediction − truth) over the concatenated ticks of ``pairs``."""
    d = np.concatenate([np.asarray(p, float) - np.asarray(y, float) for p, y in pairs])
    return math.sqrt(float(np.mean(d * d)))


def test_pooled_scores_are_over_every_held_out_tick():
    """The pooled RMSE of each predictor is over the concatenated held-out ticks (not a mean
    of the runs' RMSEs: the runs here have 2 and 3 ticks), the model's ratios to the two
    baselines, the currents' RMSE where every run has currents, and the turning runs (a run
    turns with at least 10 % of its ticks turning: 0.1 counts, 0.05 does not) scored alone."""
    wz_a, wz_b = [0.0, 1.0], [1.0, 2.0, 0.0]
    a = _prediction("a", wz_a, [0.1, 0.9], [0.5, 1.5], [0.2, 1.2], turning=0.1,
                    current=np.ones((2, 2)), model_current=np.full((2, 2), 1.5))
    b = _prediction("b", wz_b, [1.0, 2.0, 0.3], [0.0, 3.0, 1.0], [1.1, 1.6, 0.4],
                    turning=0.05, current=np.ones((3, 2)), model_current=np.ones((3, 2)))
    cv = F.CrossValidation(terrain="synthetic", folds=[], fits=[], predictions=[a, b])
    out = cv.pooled()
    model = _rms(([0.1, 0.9], wz_a), ([1.0, 2.0, 0.3], wz_b))
    dd = _rms(([0.5, 1.5], wz_a), ([0.0, 3.0, 1.0], wz_b))
    icr = _rms(([0.2, 1.2], wz_a), ([1.1, 1.6, 0.4], wz_b))
    assert out["model"] == pytest.approx(model, rel=1e-12)
    assert out["differential_drive"] == pytest.approx(dd, rel=1e-12)
    assert out["constant_icr"] == pytest.approx(icr, rel=1e-12)
    assert out["ratio_to_constant_icr"] == pytest.approx(model / icr, rel=1e-12)
    assert out["ratio_to_differential_drive"] == pytest.approx(model / dd, rel=1e-12)
    # currents: 4 of 10 values off by 0.5 A
    assert out["current_rmse"] == pytest.approx(math.sqrt(4 * 0.25 / 10), rel=1e-12)
    assert out["turning_runs"] == 1
    assert out["turning_model"] == pytest.approx(_rms(([0.1, 0.9], wz_a)), rel=1e-12)
    assert out["turning_constant_icr"] == pytest.approx(_rms(([0.2, 1.2], wz_a)), rel=1e-12)
    b.current = None  # one run without currents: no current score
    assert "current_rmse" not in cv.pooled()
    b.turning_fraction = a.turning_fraction = 0.0
    assert cv.pooled()["turning_runs"] == 0 and "turning_model" not in cv.pooled()


def _fold_fit(rho, chi, law="anisotropic", extra=None):
    params = {"lateral_ratio": F.Estimate(rho, 0.01), **(extra or {})}
    return _fit(parameters=params, chi=F.Estimate(chi, 0.01), law=law)


def test_the_spread_of_the_folds_parameters():
    """Per parameter over the folds: mean, the sample standard deviation (n − 1), min and
    max, the constant-χ baseline's χ among them; the contact law each fold chose, counted.
    One fold: a standard deviation of 0, not NaN."""
    fits = [_fold_fit(0.7, 0.80), _fold_fit(0.8, 0.90, "shear"), _fold_fit(0.9, 0.85)]
    cv = F.CrossValidation(terrain="t", folds=[], fits=fits, predictions=[])
    out = cv.spread()
    assert out["lateral_ratio"]["mean"] == pytest.approx(0.8, rel=1e-12)
    # deviations −0.1, 0, 0.1: Σ d² = 0.02 over n − 1 = 2
    assert out["lateral_ratio"]["std"] == pytest.approx(0.1, rel=1e-12)
    assert (out["lateral_ratio"]["min"], out["lateral_ratio"]["max"]) == (0.7, 0.9)
    assert out["constant_icr_chi"]["mean"] == pytest.approx(0.85, rel=1e-12)
    assert out["constant_icr_chi"]["std"] == pytest.approx(0.05, rel=1e-12)
    assert out["contact_law"] == {"anisotropic": 2, "shear": 1}
    assert set(out) == {"lateral_ratio", "constant_icr_chi", "contact_law"}
    two = F.CrossValidation(terrain="t", folds=[], fits=fits[::2], predictions=[]).spread()
    assert two["lateral_ratio"]["std"] == pytest.approx(math.sqrt(0.02), rel=1e-12)
    one = F.CrossValidation(terrain="t", folds=[], fits=fits[:1], predictions=[]).spread()
    assert one["lateral_ratio"] == {"mean": 0.7, "std": 0.0, "min": 0.7, "max": 0.7}


def test_fit_logs_passes_its_choices_on(monkeypatch):
    """``fit_logs`` hands every choice to the stages it names (the log fit's stubbed
    replays of ``test_logs_fit_samples.py``): the window (2 s, not the default 6 s) to the
    grid count, the grid and the extras; the laws to both; its messages to ``progress``; it
    polishes by default, and the extras' inner fits use the tread lag it fitted."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    seen = {}
    real_laws, real_extras = F.fit_laws, F.fit_extras

    def fit_laws(*a, **kw):  # the first call is fit_logs' own (then the extras' inner fits)
        seen.setdefault("polish", kw.get("polish"))
        return real_laws(*a, **kw)

    def fit_extras(*a, **kw):
        seen["extras"] = kw
        return real_extras(*a, **kw)

    monkeypatch.setattr(F, "fit_laws", fit_laws)
    monkeypatch.setattr(F, "fit_extras", fit_extras)
    logs = [_log(1.5, 0.1, 1.0, 0.03, seed=40 + i, name=f"r{i}", n=101) for i in range(2)]
    laws = (("anisotropic", None), ("shear-displacement", 0.01))
    said, calls = [], []
    fit = F.fit_logs(V, logs, window=2.0, laws=laws, digs=(0.0,), progress=said.append,
                     steps=lambda d, t, w: calls.append((d, t)))
    # two 5 s logs at 20 Hz: two 2 s windows and the 1 s tail each, × 5 lags × 16 ratios
    # × 2 laws
    total = 2 * 3 * len(F.LAG_GRID) * len(F.RHO_GRID) * 2
    assert F.grid_simulations(logs, window=2.0, laws=laws, digs=(0.0,)) == total
    assert calls[-1] == (total, total)
    assert said == ["  contact law anisotropic", "  contact law shear-displacement K=0.01 m"]
    assert set(fit.law_rmse) == {"anisotropic", "shear-displacement K=0.01 m"}
    assert seen["polish"] is True
    assert seen["extras"] == {"lag": fit.parameters["tread_lag"].value, "window": 2.0}
    # without a step count or a polish: one 2 s window (41 ticks)
    one = F.fit_logs(V, [_log(1.5, 0.1, 1.0, 0.03, seed=3, n=41)], window=2.0, digs=(0.0,),
                     polish=False)
    assert one.ticks == 40


def test_a_small_cross_validation_of_two_terrains(monkeypatch):
    """Two terrains of two 2 s runs each (one 2 s window a run), the log fit's stubbed
    replays: each run is held out once and fitted on the other run of its terrain only (the
    current-driven replay called with that run and the fold's vehicle); with a lag grid the
    fold's tread lag is :func:`shared_lag` of the fold's own training run and the other
    terrain's whole profile, given to the fit (its note says so); the progress names each
    terrain (as its first run names it) and fold; a terrain without a name is ``"?"``; one step
    count over both."""
    from test_logs_fit_samples import FakeCurrentDriven, _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    monkeypatch.setattr(F, "current_hook", lambda: FakeCurrentDriven)
    FakeCurrentDriven.calls = []
    a = [_log(0.8, 0.1, 1.0, 0.03, seed=60 + i, name=f"a{i}", n=41) for i in range(2)]
    a[1] = dataclasses.replace(a[1], terrain="")  # the first run names the terrain
    b = [dataclasses.replace(_log(2.0, 0.2, 1.0, 0.03, seed=70 + i, name=f"b{i}", n=41),
                             terrain="") for i in range(2)]
    kw = {"window": 2.0, "max_windows": 1, "lags": (0.0, 0.35), "digs": (0.0,),
          "polish": False}
    said, calls = [], []
    cvs = F.crossval_terrains(V, [a, b], progress=said.append,
                              steps=lambda d, t, w: calls.append((d, t)), **kw)
    assert [cv.terrain for cv in cvs] == ["synthetic", "?"]
    total = 2 * 2 * len(kw["lags"]) * len(F.RHO_GRID)  # 4 windows × 2 lags × 16 ratios
    assert calls[-1] == (total, total) and len(calls) == total // 2
    assert [(c[1], c[2]) for c in FakeCurrentDriven.calls] == [
        (["a1"], "a0"), (["a0"], "a1"), (["b1"], "b0"), (["b0"], "b1")]
    assert [c[0] for c in FakeCurrentDriven.calls] == [f.vehicle for cv in cvs for f in cv.fits]
    grids = [F.simulate_laws(V, logs, window=2.0, max_windows=1, lags=kw["lags"],
                             digs=(0.0,)) for logs in (a, b)]
    profile = [next(iter(g.values())) for g in grids]
    whole = [F.lag_profile(s, range(2)) for s in profile]
    for t, cv in enumerate(cvs):
        assert len(cv.folds) == len(cv.fits) == len(cv.predictions) == len(cv.current_driven)
        for i, (fold, fit) in enumerate(zip(cv.folds, cv.fits)):
            lag = F.shared_lag([F.lag_profile(profile[t], [1 - i]), whole[1 - t]])
            assert fit.parameters["tread_lag"].value == pytest.approx(lag, abs=1e-12)
            assert any(n.startswith("tread lag τ = ") and "given" in n for n in fit.notes)
            assert fold["run"] == [a, b][t][i].name and fold["contact_law"] == "anisotropic"
            # (assert_equal: NaN equals NaN in the intervals not fitted)
            np.testing.assert_equal(fold["parameters"],
                                    {k: v.to_dict() for k, v in fit.parameters.items()})
            np.testing.assert_equal(fold["constant_icr_chi"], fit.chi.to_dict())
            np.testing.assert_equal(fold["kinematic"], fit.kinematic.to_dict())
            assert fit.runs == [[a, b][t][1 - i].name]
    assert said[0] == (f"synthetic: 2 runs, simulating the (τ, µy/µx) grid of 1 contact "
                       f"law(s) × 1 dig length(s) (backend {F.default_backend()})")
    assert said.count("  contact law anisotropic") == 2
    assert any(m.startswith("?: 2 runs, simulating") for m in said)
    folds = [m for m in said if m.startswith("  fold ")]
    assert [m.split(" (")[0] for m in folds] == [
        "  fold 1/2 held out a0", "  fold 2/2 held out a1", "  fold 1/2 held out b0",
        "  fold 2/2 held out b1"]
    y = cvs[0].folds[0]["yaw_rate_rmse"]
    assert folds[0] == (
        f"  fold 1/2 held out a0 (40 ticks): yaw-rate RMSE model {y['model']:.4f}, best "
        f"kinematic {y['best_kinematic']:.4f} ({cvs[0].fits[0].kinematic.best}), "
        f"differential drive {y['differential_drive']:.4f} rad/s (anisotropic, τ = "
        f"{cvs[0].fits[0].parameters['tread_lag'].value:.3f} s)")
    # the JSON of ``logs crossval``: the scores at the top, the folds, pooled figures, spread
    from skidsteer.logs.score import current_driven_scores

    d = cvs[0].to_dict()
    assert {"terrain", "runs", "best_kinematic_choice", "folds", "pooled",
            "parameter_spread", "current_driven"} <= set(d)
    np.testing.assert_equal(d["parameter_spread"], cvs[0].spread())
    np.testing.assert_equal(d["current_driven"],
                            current_driven_scores(cvs[0].current_driven))
    # without sharing (or with one lag) each fold fits its own lag: no note of a given one
    own = F.crossval_terrains(V, [a], share_lag=False, **kw)[0]
    assert not any("given" in n for f in own.fits for n in f.notes)
    one = F.crossval_terrains(V, [a, b], **{**kw, "lags": (0.2,)})
    assert not any("given" in n for cv in one for f in cv.fits for n in f.notes)
    with pytest.raises(ss.ParameterError, match="cross-validation needs at least two runs, "
                                                "got 1"):
        F.crossval_terrains(V, [a, b[:1]], **kw)


def test_crossval_is_one_terrain_without_a_shared_lag(monkeypatch):
    """:func:`crossval` is :func:`crossval_terrains` of one terrain with every choice passed
    on as given (defaults: polished, the default window, every window, the lag grid, every dig
    length) and the lag not shared (one terrain has no other runs to share it with)."""
    seen = []

    def terrains(vehicle, groups, **kw):
        seen.append((vehicle, groups, kw))
        return ["the terrain's cross-validation"]

    monkeypatch.setattr(F, "crossval_terrains", terrains)
    logs = ["run 1", "run 2"]
    assert F.crossval(V, logs) == "the terrain's cross-validation"
    vehicle, groups, kw = seen[-1]
    assert vehicle is V and groups == [logs] and not kw.pop("share_lag")
    assert kw == {"window": F.DEFAULT_WINDOW, "max_windows": F.DEFAULT_MAX_WINDOWS,
                  "polish": True, "laws": F.LAWS, "progress": None, "lags": F.LAG_GRID,
                  "digs": F.DIG_LENGTHS}
    say = [].append
    given = {"window": 2.0, "max_windows": 3, "polish": False,
             "laws": (("shear-displacement", 0.01),), "progress": say, "lags": (0.0,),
             "digs": (0.0, 0.5)}
    F.crossval(V, logs, **given)
    kw = seen[-1][2]
    assert not kw.pop("share_lag") and kw == given


class _Stop(Exception):
    """Raised by a spy once it has seen what it checks (the rest of the work is not run)."""


def test_crossval_terrains_hands_its_choices_to_the_grid_and_the_fits(monkeypatch):
    """Every choice reaches the grid simulations (window, windows, laws, lags, dig lengths,
    progress, and a step count whose total is :func:`grid_simulations` over every terrain
    with the same choices: 2 s windows of 5 s logs, 3 a run, not the default 6 s's 1) and
    the folds' fits (polished by default). A spy stops each call once it has seen them."""
    from test_logs_fit_samples import _log

    logs = [_log(0.8, 0.1, 1.0, 0.03, seed=80 + i, name=f"r{i}", n=101) for i in range(2)]
    laws = (("anisotropic", None), ("shear-displacement", 0.01))
    seen = {}

    def simulate_laws(vehicle, lg, **kw):
        seen.update(kw)
        raise _Stop

    monkeypatch.setattr(F, "simulate_laws", simulate_laws)
    say = [].append
    with pytest.raises(_Stop):
        F.crossval_terrains(V, [logs, logs], window=2.0, max_windows=None, laws=laws,
                            progress=say, lags=(0.0, 0.2), digs=(0.0, 0.5),
                            steps=lambda d, t, w: None)
    total = F.grid_simulations(logs, window=2.0, max_windows=None, lags=(0.0, 0.2),
                               laws=laws, digs=(0.0, 0.5))
    assert total == 2 * 3 * 2 * len(F.RHO_GRID) * 2 * 2
    count = seen.pop("count")
    assert count.total == 2 * total and count.done == 0
    assert seen == {"laws": laws, "window": 2.0, "max_windows": None, "progress": say,
                    "lags": (0.0, 0.2), "digs": (0.0, 0.5)}
    monkeypatch.undo()
    from test_logs_fit_samples import stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)

    def fit_laws(*a, **kw):
        seen["polish"] = kw.get("polish")
        raise _Stop

    monkeypatch.setattr(F, "fit_laws", fit_laws)
    with pytest.raises(_Stop):
        F.crossval_terrains(V, [logs[:2]], window=2.0, max_windows=1, lags=(0.0,),
                            digs=(0.0,))
    assert seen["polish"] is True


def test_each_fold_is_fitted_and_scored_as_given(monkeypatch):
    """Each fold's fit is :func:`fit_laws` on the grid of its terrain with the other runs
    as training runs, the shared lag and the fit's choices (the same numbers as that call
    made directly); the extras and the held-out prediction get the fold's lag and the
    window (2 s, not the default). Spies stop the first fold once they have seen it."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    monkeypatch.setattr(F, "current_hook", lambda: None)
    two = [[_log(0.8, 0.1, 1.0, 0.03, seed=90 + 2 * t + i, name=f"t{t}r{i}", n=41)
            for i in range(2)] for t in range(2)]
    kw = {"window": 2.0, "max_windows": 1, "lags": (0.0, 0.35), "digs": (0.0,),
          "polish": False}
    seen = {}
    real_laws, real_extras = F.fit_laws, F.fit_extras

    def fit_laws(vehicle, grids, **k):
        fit = real_laws(vehicle, grids, **k)
        seen.setdefault("fit", (grids, k, fit))
        return fit

    def fit_extras(*a, **k):
        seen.setdefault("extras", k)
        return real_extras(*a, **k)

    real_predict = F.predict

    def predict(vehicle, log, kinematic=None, **k):  # the residual's replays pass through
        if kinematic is None:
            return real_predict(vehicle, log, **k)
        seen["predict"] = (vehicle, log, kinematic, k)
        raise _Stop

    monkeypatch.setattr(F, "fit_laws", fit_laws)
    monkeypatch.setattr(F, "fit_extras", fit_extras)
    monkeypatch.setattr(F, "predict", predict)
    with pytest.raises(_Stop):
        F.crossval_terrains(V, two, **kw)
    grids, k, fit = seen["fit"]
    lag = k["lag"]
    assert k == {"train": [1], "names": ["t0r1"], "polish": False, "lag": lag}
    assert lag is not None and fit.parameters["tread_lag"].value == lag
    ref = real_laws(V, grids, train=[1], lag=lag)
    assert fit.parameters["lateral_ratio"].value == ref.parameters["lateral_ratio"].value
    assert seen["extras"] == {"lag": lag, "window": 2.0}
    vehicle, log, kinematic, k = seen["predict"]
    assert vehicle is fit.vehicle and log is two[0][0] and kinematic is fit.kinematic
    assert k == {"window": 2.0}


def _parabola(t, a, b, c):
    """``a + b (t − c)²``: an SSE profile with its minimum ``a`` at τ = c."""
    return a + b * (t - c) ** 2


def test_shared_lag_weights_each_terrain_by_its_ticks_over_its_least_sse():
    """``Σ_T SSE_T(τ) / (min SSE_T / n_T)`` on a grid from 0.1 s, 0.02 s apart (so its step
    is ``t₁ − t₀``, not ``t₁ + t₀``): for parabolas ``a_T + b_T (τ − c_T)²`` with their minima
    on the grid the sum is a parabola with its vertex at ``Σ w b c / Σ w b``, ``w = n/a``, which
    the refinement through the best point and its neighbours gives exactly (to round-off,
    1e-12 s): terrains of 100 ticks (a = 2, b = 10, c = 0.2) and 10 ticks (a = 1, b = 20,
    c = 0.4) give (50·10·0.2 + 10·20·0.4)/(50·10 + 10·20) = 0.2571 s. The refinement is made
    next to either end of the grid (best point second or last but one) and on a flat sum
    (curvature 0.08 per step², under 1)."""
    t = 0.1 + 0.02 * np.arange(26)
    two = [(t, _parabola(t, 2.0, 10.0, 0.2), 100), (t, _parabola(t, 1.0, 20.0, 0.4), 10)]
    assert F.shared_lag(two) == pytest.approx(180 / 700, abs=1e-12)
    for c in (0.125, 0.585, 0.305):  # best point index 1, 24 (= 26 − 2), 10
        assert F.shared_lag([(t, _parabola(t, 1.0, 10.0, c), 10)]) == pytest.approx(
            c, abs=1e-12)


def test_a_predictions_series_and_scores_name_it():
    """A prediction's series carries its run's name and ticks; its scores name the run,
    the terrain, the baseline chosen as best (where one was) and the currents' RMSE."""
    wz = np.array([0.0, 0.1, 0.2, 0.1])
    p = _prediction("run 7", wz, wz + 0.1, wz, wz, turning=0.5, current=np.ones((4, 2)),
                    model_current=np.full((4, 2), 1.25))
    s = p.series()
    assert s.name == "run 7" and s.dt == 0.1
    np.testing.assert_array_equal(s.t, p.t)
    np.testing.assert_array_equal(s.wz, wz)
    assert set(s.predictions) == {"model", "differential_drive", "constant_icr"}
    sc = p.scores()
    assert (sc["run"], sc["terrain"], sc["turning_fraction"]) == ("run 7", "synthetic", 0.5)
    assert "best_kinematic" not in sc
    assert sc["current_rmse"] == {"model": pytest.approx(0.25, rel=1e-12)}
    assert sc["yaw_rate_rmse"]["model"] == pytest.approx(0.1, rel=1e-12)
    p.best_kinematic = "chi_lag"
    assert p.scores()["best_kinematic"] == "chi_lag"


def test_stack_weight_is_the_clipped_least_squares_weight_over_inner_held_out_runs():
    """Breiman's stacking over an inner leave-one-run-out of the training runs: for each run
    j the baseline (here ``constant_icr``: χ = Σ d y / Σ d², d the side difference over the
    track, by least squares on the *other* runs' ticks) and the physics' prediction of j by a
    fit on the others (given here: 0.8 of the gyro plus 0.02 rad/s) are pooled, and ``w``
    minimises ``Σ (w p + (1 − w) k − y)²``: ``Σ (p − k)(y − k) / Σ (p − k)²`` clipped to
    [0, 1]; the inner RMSEs of the model, the baseline and the stacked predictor come with
    it. Two runs are enough; one run gives the model alone, ``w = 1``."""
    from test_logs_fit_samples import TRACK, _log

    logs = [_log(rho, 0.0, 1.0, 0.03, seed=50 + i, name=f"r{i}", n=61)
            for i, rho in enumerate((0.5, 1.0, 2.0))]
    d = [(lg.wheel_right[1:] - lg.wheel_left[1:]) / TRACK for lg in logs]
    y = [np.asarray(lg.wz[1:], float) for lg in logs]
    for train in ([0, 1, 2], [0, 2]):
        inner = {j: _prediction(f"r{j}", y[j], 0.8 * y[j] + 0.02, d[j], d[j], turning=0.5)
                 for j in train}
        p_all, k_all, y_all = [], [], []
        for j in train:
            others = [i for i in train if i != j]
            chi = (sum(float(d[i] @ y[i]) for i in others)
                   / sum(float(d[i] @ d[i]) for i in others))
            p_all.append(0.8 * y[j] + 0.02)
            k_all.append(chi * d[j])
            y_all.append(y[j])
        p, k, yy = (np.concatenate(a) for a in (p_all, k_all, y_all))
        w_expected = float(np.clip((p - k) @ (yy - k) / ((p - k) @ (p - k)), 0, 1))
        assert 0 < w_expected < 1  # the clip is not what is tested here
        w, scores = F.stack_weight(V, logs, train, "constant_icr", inner)
        assert w == pytest.approx(w_expected, rel=1e-12)
        assert scores == {"model": pytest.approx(_rms((p, yy)), rel=1e-12),
                          "kinematic": pytest.approx(_rms((k, yy)), rel=1e-12),
                          "stacked": pytest.approx(_rms((w * p + (1 - w) * k, yy)),
                                                   rel=1e-12)}
    assert F.stack_weight(V, logs, [1], "constant_icr", {}) == (1.0, {})


def test_inner_predictions_fit_each_run_on_the_others(monkeypatch):
    """For each training run j: the slip model fitted on the other training runs (at the
    tread lag given, not fitted) replays every tick of j at the window given (2 s, not the
    default): the same numbers as that fit and prediction made directly."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    logs = [_log(rho, 0.1, 1.0, 0.03, seed=30 + i, name=f"r{i}", n=101)
            for i, rho in enumerate((0.6, 0.8, 1.2))]
    grids = F.simulate_laws(V, logs, window=2.0, max_windows=1, lags=(0.0, 0.35),
                            digs=(0.0,))
    real_predict, windows_asked = F.predict, []

    def predict(*a, **kw):  # the stubbed replays do not depend on the window: asked for it
        windows_asked.append(kw.get("window"))
        return real_predict(*a, **kw)

    monkeypatch.setattr(F, "predict", predict)
    out = F.inner_predictions(V, grids, logs, [0, 1, 2], lag=0.1, window=2.0)
    assert sorted(out) == [0, 1, 2] and windows_asked == [2.0, 2.0, 2.0]
    for j in range(3):
        others = [i for i in range(3) if i != j]
        fit = F.fit_laws(V, grids, train=others, lag=0.1)
        assert fit.parameters["tread_lag"].value == 0.1
        ref = F.predict(fit.vehicle, logs[j], window=2.0)
        np.testing.assert_array_equal(out[j].model, ref.model)
        np.testing.assert_array_equal(out[j].t, logs[j].t[1:])
    # on two training runs each is fitted on the other alone
    two = F.inner_predictions(V, grids, logs, [0, 2], lag=0.1, window=2.0)
    ref = F.predict(F.fit_laws(V, grids, train=[2], lag=0.1).vehicle, logs[0], window=2.0)
    np.testing.assert_array_equal(two[0].model, ref.model)


def _kt(vehicle):
    """N·m per A of one side: motors × torque constant × gear ratio."""
    mo = vehicle.motor
    return mo.motors_per_side * mo.torque_constant * mo.gear_ratio


def test_a_prediction_with_baselines_stacks_corrects_and_replays_its_windows(monkeypatch):
    """``predict`` with a fitted :class:`KinematicFit`: the replay runs on the log's 2 s
    windows (41, 41 and the 21-tick tail of a 5 s log at 20 Hz); every baseline's prediction
    (``constant_icr`` χ d), the best one, the stacked ``w p + (1 − w) k_best`` and the
    residual's correction (coefficients (1.1, 0, 0): 1.1 p) beside the model's p; the model's
    currents are the replayed torques over the predicting vehicle's n K_t G; both rims are
    kept. Without a stacked weight or a residual those predictors are left out; a log with
    one side's current only has no currents; replays that miss a tick are an error naming the
    log."""
    from test_logs_fit_samples import TRACK, _log, _surrogate, stub_replays

    lens = []

    def replays(vehicle, wins, **kw):
        lens.extend(len(w) for w in wins)
        out = stub_replays(vehicle, wins, **kw)
        for rp in out:  # currents through the vehicle asked for (the stub's ignore it)
            rp.currents = (lambda veh, a=rp.tau_left, b=rp.tau_right:
                           (np.abs(a) / _kt(veh), np.abs(b) / _kt(veh)))
        return out

    monkeypatch.setattr(F, "replay_windows", replays)
    log = _log(0.8, 0.1, 1.0, 0.03, seed=5, n=101)
    kin = KinematicFit({"differential_drive": Kinematic("differential_drive"),
                        "constant_icr": Kinematic("constant_icr", {"chi": 0.7})},
                       best="constant_icr", loro_rmse={}, selection="", stack_weight=0.25,
                       residual=Residual(coef=(1.1, 0.0, 0.0), lag_s=0.0, kept=True))
    pred = F.predict(V, log, kin, window=2.0)
    assert lens == [41, 41, 21]
    d = (log.wheel_right[1:] - log.wheel_left[1:]) / TRACK
    p = pred.model
    assert set(pred.predictions) == {"model", "differential_drive", "constant_icr",
                                     "best_kinematic", "stacked", "residual"}
    np.testing.assert_allclose(pred.predictions["best_kinematic"], 0.7 * d, rtol=1e-14)
    np.testing.assert_allclose(pred.predictions["stacked"], 0.25 * p + 0.75 * 0.7 * d,
                               rtol=1e-14, atol=1e-17)
    np.testing.assert_allclose(pred.predictions["residual"], 1.1 * p, rtol=1e-14)
    np.testing.assert_allclose(pred.model_current, np.abs(_surrogate(V, log)[1]) / _kt(V),
                               rtol=1e-14)
    np.testing.assert_array_equal(pred.wheel_right, log.wheel_right[1:])
    bare = dataclasses.replace(kin, stack_weight=None, residual=None)
    assert set(F.predict(V, log, bare, window=2.0).predictions) == {
        "model", "differential_drive", "constant_icr", "best_kinematic"}
    one = F.predict(V, dataclasses.replace(log, current_right=None), window=2.0)
    assert one.current is None and one.model_current is None

    def missing(vehicle, wins, **kw):
        out = replays(vehicle, wins, **kw)
        out[-1].t = out[-1].t[:-1]
        return out

    monkeypatch.setattr(F, "replay_windows", missing)
    with pytest.raises(AssertionError, match="^run: the replay windows do not cover every "
                                             "tick once$"):
        F.predict(V, log, window=2.0)


def test_fit_extras_fits_the_stack_on_inner_fits_and_the_residual_on_the_fitted(monkeypatch):
    """``fit_extras`` on three training runs: the stacked weight is :func:`stack_weight` on
    :func:`inner_predictions` made at the lag and window given (0.1 s, 2 s), the residual is
    fitted on the predictions of the vehicle fitted on all of them at that window, with
    ``chi_turn``'s lag (the same numbers as those calls made directly)."""
    from test_logs_fit_samples import TRACK, _log, stub_replays

    from skidsteer.logs.kinematic import fit_kinematic, fit_residual

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    logs = [_log(rho, 0.1, 1.0, 0.03, seed=20 + i, name=f"r{i}", n=101)
            for i, rho in enumerate((0.6, 0.8, 1.2))]
    grids = F.simulate_laws(V, logs, window=2.0, max_windows=1, lags=(0.0, 0.35),
                            digs=(0.0,))
    fitted = F.fit_laws(V, grids, lag=0.1).vehicle
    kin = fit_kinematic(logs, TRACK)
    asked = []
    real_predict = F.predict

    def predict(*a, **kw):  # the stub does not depend on the window: asked for it
        asked.append(kw.get("window"))
        return real_predict(*a, **kw)

    monkeypatch.setattr(F, "predict", predict)
    F.fit_extras(V, grids, logs, [0, 1, 2], kin, fitted, lag=0.1, window=2.0)
    assert asked == [2.0] * 6  # three inner predictions, three of the fitted vehicle
    monkeypatch.setattr(F, "predict", real_predict)
    inner = F.inner_predictions(V, grids, logs, [0, 1, 2], lag=0.1, window=2.0)
    w, scores = F.stack_weight(V, logs, [0, 1, 2], kin.best, inner)
    assert (kin.stack_weight, kin.stack_inner_rmse) == (w, scores)
    res = fit_residual([(lg, F.predict(fitted, lg, window=2.0).model) for lg in logs], TRACK,
                       kin.baselines["chi_turn"].params["lag_s"])
    assert kin.residual == res


def test_law_labels_vehicles_and_the_grid_count():
    """The label of a law names its K and, for a dig-in, its L (none by default); the law's
    vehicle has no dig-in by default; a grid count says what it counts ("grid simulations"
    until a law names it); without a lag grid each window is replayed once per ratio."""
    from test_logs_fit_samples import _log

    assert F.law_label("anisotropic", None) == "anisotropic"
    assert F.law_label("shear-displacement", 0.01, 0.25) == (
        "shear-displacement K=0.01 m, dig-in L=0.25 m")
    assert F.law_label("anisotropic", None, 0.5) == "anisotropic, dig-in L=0.5 m"
    v = F.law_vehicle(V, "shear-displacement", 0.01)
    assert (v.contact.law, v.contact.shear_modulus, v.contact.dig_length) == (
        "shear-displacement", 0.01, 0.0)
    seen = []
    count = F.GridCount(lambda d, t, w: seen.append((d, t, w)), 10)
    count.add(3)
    assert seen == [(3, 10, "grid simulations")]
    logs = [_log(0.8, 0.1, 1.0, 0.03, seed=1, n=101)]
    assert F.grid_simulations(logs, window=2.0, lags=None, digs=(0.0,)) == 3 * len(F.RHO_GRID)


def test_fit_laws_keeps_the_law_of_least_training_error_fitted_on_the_training_runs(
        monkeypatch):
    """Two laws' grids, the shear-displacement one (K = 0.01 m) the surrogate's own and the
    anisotropic one's yaw rates 0.3 rad/s off: the shear-displacement law is kept (by its training
    RMSE, not by its name: "anisotropic" sorts first), with its K and every law's RMSE; the
    fits are on the training runs given, and polished at the lag given where asked (the same
    numbers as :func:`fit_samples` on those runs)."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    logs = [_log(rho, 0.1, 1.0, 0.03, seed=10 + i, name=f"r{i}", n=101)
            for i, rho in enumerate((0.7, 1.4))]
    s = F.simulate_grid(V, logs, window=2.0, max_windows=1, lags=(0.0, 0.35))
    bad = dataclasses.replace(s, grid_wz=s.grid_wz + 0.3)  # no ratio or lag undoes an offset
    good_key, bad_key = ("shear-displacement", 0.01, 0.0), ("anisotropic", None, 0.0)
    grids = {bad_key: bad, good_key: s}
    fit = F.fit_laws(V, grids, train=[1])
    assert fit.law == "shear-displacement K=0.01 m" and fit.shear_modulus == 0.01
    assert fit.law_rmse["anisotropic"] > fit.law_rmse["shear-displacement K=0.01 m"]
    assert fit.parameters["dig_length"].value == 0.0
    ref = F.fit_samples(F.law_vehicle(V, *good_key), s, train=[1])
    assert fit.parameters["lateral_ratio"].value == ref.parameters["lateral_ratio"].value
    assert fit.ticks == ref.ticks == 40
    polished = F.fit_laws(V, grids, train=[1], polish=True, lag=0.1)
    ref = F.fit_samples(F.law_vehicle(V, *good_key), s, train=[1], polish=True, lag=0.1)
    assert polished.parameters["tread_lag"].value == 0.1
    assert (polished.parameters["lateral_ratio"].value
            == ref.parameters["lateral_ratio"].value
            != fit.parameters["lateral_ratio"].value)


def test_a_prediction_keeps_the_logs_interval_ticks_and_types(monkeypatch):
    """The interval before the first scored tick is the log's (a log starting at t = 10 s:
    0.05 s, not the sum of the times); a tick turns when its rims differ by more than 0.1
    m/s (exactly 0.1 does not); integer logs give float series."""
    from test_logs_fit_samples import stub_replays

    t = 10.0 + 0.05 * np.arange(41)
    left = np.zeros(41, dtype=int)
    right = np.where(np.arange(41) < 20, 1, 0)  # 1 m/s for the first half: a turn
    log = F.DriveLog(t=t, wheel_left=left, wheel_right=right, wz=np.zeros(41, dtype=int),
                     name="int")
    monkeypatch.setattr(F, "replay_windows", stub_replays)
    pred = F.predict(V, log, window=2.0)
    edge = F.predict(V, dataclasses.replace(log, wheel_right=np.full(41, 0.1)), window=2.0)
    assert pred.dt == pytest.approx(0.05, rel=1e-9)
    assert pred.turning_fraction == pytest.approx(19 / 40, rel=1e-12)  # ticks 1..19 of 1..40
    assert edge.turning_fraction == 0.0
    for a in (pred.wz, pred.wheel_left, pred.wheel_right):
        assert a.dtype == np.float64


def test_simulate_laws_simulates_each_law_and_dig_length_on_its_own_vehicle(monkeypatch):
    """Each (law, K, L) of the laws × dig lengths is simulated on the vehicle with that law,
    K and L, at the window given (2 s windows: 40 scored ticks of a 5 s log's first window),
    its progress and count naming it with its dig length, a held grid point's message
    reaching the progress; the refusals name what is allowed."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)
    real_grid, vehicles = F.simulate_grid, []

    def simulate_grid(vehicle, logs, **kw):
        vehicles.append((vehicle.contact.law, vehicle.contact.shear_modulus,
                         vehicle.contact.dig_length, kw["count"].what))
        return real_grid(vehicle, logs, **kw)

    monkeypatch.setattr(F, "simulate_grid", simulate_grid)
    logs = [_log(0.8, 0.1, 1.0, 0.03, seed=2, n=101)]
    said = []
    count = F.GridCount(lambda d, t, w: None, 10 ** 6)
    out = F.simulate_laws(V, logs, laws=(("shear-displacement", 0.01),), window=2.0,
                          max_windows=1, lags=(0.0,), digs=(0.0, 0.5), progress=said.append,
                          count=count)
    assert list(out) == [("shear-displacement", 0.01, 0.0), ("shear-displacement", 0.01, 0.5)]
    assert vehicles == [
        ("shear-displacement", 0.01, 0.0, "grid simulations, shear-displacement K=0.01 m"),
        ("shear-displacement", 0.01, 0.5,
         "grid simulations, shear-displacement K=0.01 m, dig-in L=0.5 m")]
    assert said == ["  contact law shear-displacement K=0.01 m",
                    "  contact law shear-displacement K=0.01 m, dig-in L=0.5 m"]
    assert all(s.grid_wz.shape[-1] == 40 for s in out.values())

    def failing(vehicle, wins, **kw):  # every window fails above µy/µx = 2
        rho = vehicle.contact.lateral_friction_coefficient / vehicle.tyre.friction_coefficient
        return [F.SimulationError("stalled") if rho > 2 else r
                for r in stub_replays(vehicle, wins, **kw)]

    monkeypatch.setattr(F, "replay_windows", failing)
    monkeypatch.setattr(F, "simulate_grid", real_grid)
    said.clear()
    F.simulate_laws(V, logs, window=2.0, max_windows=1, lags=(0.0,), digs=(0.0,),
                    progress=said.append)
    assert any(m.startswith("  grid point held: ") for m in said)
    with pytest.raises(ss.ParameterError, match="^laws: at least one \\(law, shear_modulus\\) "
                                                "pair is needed$"):
        F.simulate_laws(V, logs, laws=())
    for digs in ((), (-0.5,), (math.nan,)):
        with pytest.raises(ss.ParameterError, match=r"^digs = .*: at least one dig length, each "
                                                    r"a non-negative number of metres \(0: no "
                                                    r"dig-in\)$"):
            F.simulate_laws(V, logs, digs=digs)


def test_the_fit_reaches_the_grids_low_end_and_clips_a_given_lag(monkeypatch):
    """A truth at µy/µx = 0.115, inside the grid's first interval (0.1 to 0.134): the fit
    with a free lag and the one with a given lag both find it within 3 of its standard
    errors, not at the second grid point; a truth below the grid (0.09) with a given lag is
    put at the grid's low end, 0.1, and said to be there. A given lag below the lag grid
    (0.0 s for a grid from 0.1 s) is clipped to the grid, not extrapolated."""
    from test_logs_fit_samples import _log, stub_replays

    monkeypatch.setattr(F, "replay_windows", stub_replays)

    def grid(rho):
        logs = [_log(rho, 0.15, 1.0, 0.03, seed=3 + i, name=f"r{i}", noise=0.002)
                for i in range(2)]
        return F.simulate_grid(V, logs, window=3.0, max_windows=2, lags=(0.1, 0.2, 0.35))

    s = grid(0.115)
    for lag in (None, 0.15):
        e = F.fit_samples(V, s, lag=lag).parameters["lateral_ratio"]
        assert abs(e.value - 0.115) < 3 * e.stderr < 0.01, (lag, e)
    low = F.fit_samples(V, grid(0.09), lag=0.15)
    # to 2e-5: the bounded search in ln ρ stops within its xatol, 1e-5, of the bound
    assert low.parameters["lateral_ratio"].value == pytest.approx(0.1, rel=2e-5)
    assert low.at_bound
    clipped = F.fit_samples(V, s, lag=0.0)
    assert clipped.parameters["tread_lag"].value == 0.1


def test_the_ratios_interval_is_the_gauss_newton_one_of_the_surrogate():
    """With a given lag τ the stubbed replays' yaw rate is ``χ(u) x``, ``u = ln ρ``,
    ``x = d − τ ḋ`` (``test_logs_fit_samples.py``'s surrogate: χ quadratic in u, linear in τ,
    both reproduced exactly by the fit's splines), so the Gauss–Newton interval of u has a
    closed form: ``σ_u² = s² infl / Σ J²`` with ``J = χ'(û) x``, ``χ' = −0.15 + 0.02 u``,
    ``s² = Σ r²/(n − 1)`` and the residuals' AR(1) inflation; the ratio's standard error is
    ``ρ σ_u``. To 1e-9 relative: the splines' round-off."""
    from test_logs_fit_samples import DT, TRACK, _log, chi, stub_replays

    from skidsteer.logs.replay import autocorrelation_inflation

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(F, "replay_windows", stub_replays)
        logs = [_log(0.8, 0.15, 1.0, 0.03, seed=40 + i, name=f"r{i}") for i in range(2)]
        s = F.simulate_grid(V, logs, window=3.0, max_windows=2, lags=(0.0, 0.1, 0.2, 0.35))
        fit = F.fit_samples(V, s, lag=0.15)
    e = fit.parameters["lateral_ratio"]
    u = math.log(e.value)
    xs = []
    for _, w in s.windows:
        d = (np.asarray(w.wheel_right) - np.asarray(w.wheel_left)) / TRACK
        xs.append(d[1:] - 0.15 * np.diff(d) / DT)
    x = np.concatenate(xs)
    r = chi(e.value) * x - s.wz
    jac = (-0.15 + 0.02 * u) * x
    var_u = float(r @ r) / (len(r) - 1) * autocorrelation_inflation(r) / float(jac @ jac)
    assert e.stderr == pytest.approx(e.value * math.sqrt(var_u), rel=1e-9)
    assert fit.rmse["model"] == pytest.approx(math.sqrt(float(r @ r) / len(r)), rel=1e-9)


def _chi_sigmoid(rho):
    """A steering efficiency the fit's cubic spline in ln ρ does not reproduce exactly:
    ``0.3 + 0.3/(1 + e^{3 ln ρ})`` (so polishing by true replays has a bias to remove)."""
    return 0.3 + 0.3 / (1 + np.exp(3 * np.log(rho)))


def _sigmoid_replays(vehicle, wins, drive="speed", backend=None, errors="raise"):
    """The surrogate's yaw rate with :func:`_chi_sigmoid` (torques 1 N·m, loads 100 N)."""
    from types import SimpleNamespace

    from test_logs_fit_samples import DT, TRACK

    rho = vehicle.contact.lateral_friction_coefficient / vehicle.tyre.friction_coefficient
    lag = vehicle.contact.tread_lag
    out = []
    for w in wins:
        d = (np.asarray(w.wheel_right) - np.asarray(w.wheel_left)) / TRACK
        one = np.ones(len(d) - 1)
        out.append(SimpleNamespace(
            t=np.asarray(w.t[1:], float), wz=_chi_sigmoid(rho) * (d[1:] - lag * np.diff(d) / DT),
            vx=0 * one, tau_left=one, tau_right=one, load_left=100 * one, load_right=100 * one,
            currents=lambda veh, one=one: (one, one)))
    return out


@pytest.mark.parametrize("truth", [0.8, 1.7])
def test_polishing_removes_the_splines_bias(monkeypatch, truth):
    """Noise-free logs of a steering efficiency the spline in ln ρ interpolates with an error
    (:func:`_chi_sigmoid`, lag 0.1 s): the grid's fit is off the true ratio by 4e-5 to 5e-4;
    the two Gauss–Newton steps from true replays (``polish``) bring it, and with the lag
    free the lag, to the truth within 1e-7 (the steps converge quadratically: 1e-9 measured),
    the lag given or fitted."""
    from test_logs_fit_samples import DT, TRACK, _log

    monkeypatch.setattr(F, "replay_windows", _sigmoid_replays)
    logs = []
    for i in range(2):
        lg = _log(0.8, 0.1, 1.0, 0.03, seed=40 + i, name=f"r{i}", noise=0.0, currents=False)
        d = (lg.wheel_right - lg.wheel_left) / TRACK
        wz = np.concatenate([[0.0], _chi_sigmoid(truth) * (d[1:] - 0.1 * np.diff(d) / DT)])
        logs.append(dataclasses.replace(lg, wz=wz))
    s = F.simulate_grid(V, logs, window=3.0, max_windows=2, lags=(0.0, 0.1, 0.2, 0.35))
    for lag in (0.1, None):
        grid = F.fit_samples(V, s, lag=lag).parameters
        polished = F.fit_samples(V, s, lag=lag, polish=True).parameters
        assert abs(grid["lateral_ratio"].value - truth) > 1e-5  # the bias is there
        assert polished["lateral_ratio"].value == pytest.approx(truth, rel=1e-7)
        assert polished["tread_lag"].value == pytest.approx(0.1, abs=1e-7)


def test_progress_to_stderr_is_one_line_a_message():
    """``logs fit``'s progress: each message on its own line of stderr, flushed, nothing on
    stdout."""
    import contextlib
    import io

    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        F.stderr_progress("  contact law anisotropic")
        F.stderr_progress("done")
    assert err.getvalue() == "  contact law anisotropic\ndone\n" and out.getvalue() == ""
