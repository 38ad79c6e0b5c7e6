"""Current-driven replay (skidsteer.logs.current): the drive model and the ARX baseline each
recover known parameters from logs simulated with them, and the replay of such a log recovers
its wheel speeds."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import skidsteer as ss
from skidsteer.logs import DriveLog
from skidsteer.logs.current import (
    DriveModel,
    Hold,
    crossval_fold,
    drive_gains,
    fit_arx,
    fit_drive_model,
    lag_yaw,
)
from skidsteer.logs.replay import windows

PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"
DT = 0.154  # s: BorealTC's log interval
FINE = 200  # ODE samples a log interval for the interval means (trapezoid, error ~1e-6)
TRUTH = {"e_v": 0.3, "c_v": 0.2, "b_v": 1.5, "e_d": 0.5, "c_d": 0.8, "b_d": 2.5}
CHI = 0.7


def _interval(x0, f, c, b, h, stick):
    """RK45 over one log interval of ``ẋ = f − c σ − b x``, independent of the model's closed
    forms. Without ``stick``, ``c`` is the Coulomb force itself (``σ = 1``); with it, ``σ``
    is the sign of the motion and the motion stops at ``x = 0`` (an event) while ``|f| ≤ c``
    (Karnopp). Returns the end value and the interval mean (trapezoid on ``FINE`` samples)."""
    ts = np.linspace(0, h, FINE + 1)
    xs = np.zeros_like(ts)
    t0, x = 0.0, x0
    while True:
        if stick:
            sig = np.sign(x) if x != 0 else (np.sign(f) if abs(f) > c else 0.0)
        else:
            sig = 1.0
        if sig == 0:  # stuck for the rest of the interval (xs stays 0 there)
            break
        g = f - c * sig

        def zero(_, y):
            return y[0]

        zero.terminal = True
        idx = np.flatnonzero(ts >= t0)
        sol = solve_ivp(lambda _, y, g=g: [g - b * y[0]], (t0, h), [x], t_eval=ts[idx],
                        rtol=1e-11, atol=1e-13, events=zero if (stick and x != 0) else None)
        xs[idx[: len(sol.t)]] = sol.y[0]
        if sol.t_events is not None and sol.t_events[0].size:
            t0, x = float(sol.t_events[0][0]), 0.0
            continue
        break
    return xs[-1], np.trapezoid(xs, ts) / h


def _simulate(vehicle, amps_l, amps_r):
    """A log of the drive model's continuous equations (module docstring of
    skidsteer.logs.current) integrated by :func:`_interval`: signed currents held over each
    interval, the logged rim speeds the interval means, the logged currents their
    magnitudes, the gyro 2χ d/t. The caller chooses currents whose signs are those of the
    speeds they cause."""
    a_v, a_d = drive_gains(vehicle, CHI, 1.0)
    n = len(amps_l)
    t = DT * np.arange(n + 1)
    v = d = 0.0
    ul, ur = [0.0], [0.0]
    for k in range(n):
        il, ir = amps_l[k], amps_r[k]
        s_sum = (np.sign(il) + np.sign(ir)) / 2
        v, vm = _interval(v, TRUTH["e_v"] * a_v * (il + ir) / 2, TRUTH["c_v"] * s_sum,
                          TRUTH["b_v"], DT, stick=False)
        d, dm = _interval(d, TRUTH["e_d"] * a_d * (ir - il) / 2, TRUTH["c_d"], TRUTH["b_d"],
                          DT, stick=True)
        ul.append(vm - dm)
        ur.append(vm + dm)
    ul, ur = np.array(ul), np.array(ur)
    track = vehicle.geometry.track
    cur_l = np.abs(np.concatenate([[amps_l[0]], amps_l]))
    cur_r = np.abs(np.concatenate([[amps_r[0]], amps_r]))
    return DriveLog(t=t, wheel_left=ul, wheel_right=ur, current_left=cur_l,
                    current_right=cur_r, wz=CHI * (ur - ul) / track, name="simulated")


def _runs(vehicle):
    """Forward runs with turns both ways (every speed positive) and spins in place both
    ways from rest (the sides' signs opposite), 1 s current steps drawn at random."""
    rng = np.random.default_rng(7)
    runs = []
    for _ in range(3):  # forward, turning: 6.5 ticks a step
        base = np.repeat(rng.uniform(5, 10, 8), 7)
        turn = np.repeat(rng.uniform(-5, 5, 8), 7)
        runs.append(_simulate(vehicle, base - turn, base + turn))
    for sign in (1, -1):  # spins in place
        mag = np.repeat(rng.uniform(5, 10, 6), 7)
        runs.append(_simulate(vehicle, -sign * mag, sign * mag))
    return runs


def test_drive_model_fit_recovers_the_parameters_of_a_simulated_log():
    vehicle = ss.load(PRESET)
    runs = _runs(vehicle)
    for r in runs[:3]:
        assert np.all(r.wheel_left[1:] > 0) and np.all(r.wheel_right[1:] > 0)
    # the forward runs turn, and stop turning (stick) where the torque difference falls
    # below the skid's resisting moment: both branches of the stick-slip friction are used
    d = np.concatenate([r.wheel_right - r.wheel_left for r in runs[:3]])
    assert np.sum(d == 0) > 20 and np.sum(np.abs(d) > 0.05) > 20
    for r in runs[3:]:
        assert np.all(r.wheel_left[1:] * r.wheel_right[1:] < 0)
    m = fit_drive_model(vehicle, runs, start=False)  # the logs' truth has no start terms
    got = {"e_v": m.efficiency_sum, "c_v": m.coulomb_sum, "b_v": m.viscous_sum,
           "e_d": m.efficiency_diff, "c_d": m.coulomb_diff, "b_d": m.viscous_diff}
    # noiseless: the only error is the trapezoid's interval means (~1e-6 m/s); a parameter
    # off by 1 % changes the speeds by millimetres per second, a thousand times that
    for k, want in TRUTH.items():
        assert got[k] == pytest.approx(want, rel=1e-3), k
    assert m.chi == pytest.approx(CHI, rel=1e-9)  # the gyro is exactly χ's


def test_current_driven_replay_recovers_the_wheel_speeds_of_a_simulated_log():
    """Replayed open loop from its first tick with the true parameters, a simulated log comes
    back tick for tick: the per-interval exact solution against RK45 (rtol 1e-11) and the
    trapezoid's interval means, both far below a millimetre per second; a one-tick shift of
    the current hold would be off by about A_v·Δi·Δt ≈ 0.1 m/s."""
    vehicle = ss.load(PRESET)
    a_v, a_d = drive_gains(vehicle, CHI, 1.0)
    truth = DriveModel(TRUTH["e_v"], TRUTH["e_d"], TRUTH["e_v"] * a_v, TRUTH["e_d"] * a_d,
                       TRUTH["c_v"], TRUTH["b_v"], TRUTH["c_d"], TRUTH["b_d"], CHI,
                       vehicle.geometry.track)
    for log in _runs(vehicle):
        ul, ur, wz = truth.predict(log)
        assert np.abs(ul - log.wheel_left[1:]).max() < 1e-5
        assert np.abs(ur - log.wheel_right[1:]).max() < 1e-5
        assert np.abs(wz - log.wz[1:]).max() < 1e-5
        assert np.ptp(log.wheel_right) > 0.3  # the currents really move the wheels


START = {"l_v": 0.6, "l_d": 0.4, "k_v": 2.0, "k_d": 3.0}  # λ_v, λ_d; k_v, k_d (1/s)


def _simulate_start(vehicle, amps_l, amps_r, ul0, ur0, cur0):
    """One window of the drive model with the start's load and the speed loop (module
    docstring of skidsteer.logs.current) from rim speeds ``ul0, ur0`` (both > 0, turning:
    ``d0 ≠ 0``) and the start tick's currents ``cur0 = (i_L0, i_R0)``: the load ``L =
    λ (A I0 − c σ0 − b x0)`` of each mode and the pull ``−k (x − x0)`` held over the
    window, integrated by :func:`_interval` (RK45) like :func:`_simulate`."""
    a_v, a_d = drive_gains(vehicle, CHI, 1.0)
    T = {**TRUTH, **START}
    av, ad = T["e_v"] * a_v, T["e_d"] * a_d
    v0, d0 = (ul0 + ur0) / 2, (ur0 - ul0) / 2
    assert d0 != 0
    load_v = T["l_v"] * (av * sum(cur0) / 2 - T["c_v"] - T["b_v"] * v0)
    load_d = T["l_d"] * (ad * (cur0[1] - cur0[0]) / 2 - T["c_d"] * np.sign(d0) - T["b_d"] * d0)
    v, d = v0, d0
    ul, ur = [ul0], [ur0]
    for il, ir in zip(amps_l, amps_r):
        v, vm = _interval(v, av * (il + ir) / 2 - load_v + T["k_v"] * v0, T["c_v"],
                          T["b_v"] + T["k_v"], DT, stick=False)
        d, dm = _interval(d, ad * (ir - il) / 2 - load_d + T["k_d"] * d0, T["c_d"],
                          T["b_d"] + T["k_d"], DT, stick=True)
        ul.append(vm - dm)
        ur.append(vm + dm)
    ul, ur = np.array(ul), np.array(ur)
    assert ul.min() > 0 and ur.min() > 0  # the currents' signs are the speeds'
    return DriveLog(t=DT * np.arange(len(ul)), wheel_left=ul, wheel_right=ur,
                    current_left=np.concatenate([[cur0[0]], amps_l]),
                    current_right=np.concatenate([[cur0[1]], amps_r]),
                    wz=CHI * (ur - ul) / vehicle.geometry.track, name="start")


def test_drive_model_with_the_start_load_and_speed_loop_recovers_its_parameters():
    """Windows that each start at their own speeds and currents (a load and a commanded
    speed of their own): the fit recovers all ten parameters. Noiseless, so the only error
    is the trapezoid's interval means (~1e-6 m/s), as in the fit without the start."""
    vehicle = ss.load(PRESET)
    rng = np.random.default_rng(11)
    wins = []
    for _ in range(24):
        v0, d0 = rng.uniform(0.4, 0.8), rng.choice([-1, 1]) * rng.uniform(0.05, 0.2)
        base, turn = rng.uniform(5, 10), rng.uniform(-4, 4)
        amps_l = np.repeat(base - turn + rng.uniform(-2, 2, 3), 13)
        amps_r = np.repeat(base + turn + rng.uniform(-2, 2, 3), 13)
        cur0 = (rng.uniform(3, 12), rng.uniform(3, 12))
        wins.append(_simulate_start(vehicle, amps_l, amps_r, v0 - d0, v0 + d0, cur0))
    m = fit_drive_model(vehicle, wins)
    got = {"e_v": m.efficiency_sum, "c_v": m.coulomb_sum, "b_v": m.viscous_sum,
           "e_d": m.efficiency_diff, "c_d": m.coulomb_diff, "b_d": m.viscous_diff,
           "l_v": m.load_sum, "l_d": m.load_diff, "k_v": m.servo_sum, "k_d": m.servo_diff}
    for k, want in {**TRUTH, **START}.items():
        # the trapezoid's error (1e-6 m/s) against a change of millimetres per second for
        # a parameter off by 1 %
        assert got[k] == pytest.approx(want, rel=1e-3), k


def test_start_load_and_speed_loop_in_closed_form():
    """Straight (equal sides: the turning mode stays stuck at 0), all of the start's load
    held (λ = 1): currents that stay at the start tick's keep the start speed exactly, and a
    step ΔI in both sides' currents moves it as ``v0 + A ΔI/β (1 − e^{−βt})``, ``β = b +
    k`` (the Coulomb loss cancels against the load's share of it); the interval means of
    that closed form, tick for tick, to round-off."""
    vehicle = ss.load(PRESET)
    a_v, a_d = drive_gains(vehicle, CHI, 1.0)
    b, k, c, e = 1.5, 2.0, 0.2, 0.3
    m = DriveModel(e, 0.5, e * a_v, 0.5 * a_d, c, b, 0.8, 2.5, CHI, vehicle.geometry.track,
                   1.0, 1.0, k, 3.0)
    n, v0, i0, di = 40, 0.5, 6.0, 4.0
    t = DT * np.arange(n)
    flat = DriveLog(t=t, wheel_left=np.full(n, v0), wheel_right=np.full(n, v0),
                    current_left=np.full(n, i0), current_right=np.full(n, i0), wz=np.zeros(n))
    ul, ur, wz = m.predict(flat)
    np.testing.assert_allclose(ul, v0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ur, v0, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(wz, 0.0)
    amps = np.concatenate([[i0], np.full(n - 1, i0 + di)])
    step = DriveLog(t=t, wheel_left=np.full(n, v0), wheel_right=np.full(n, v0),
                    current_left=amps, current_right=amps, wz=np.zeros(n))
    ul, ur, wz = m.predict(step)
    beta = b + k
    ea, eb = np.exp(-beta * t[:-1]), np.exp(-beta * t[1:])
    want = v0 + e * a_v * di / beta * (1 - (ea - eb) / (beta * DT))
    np.testing.assert_allclose(ul, want, rtol=1e-12)
    np.testing.assert_allclose(ur, want, rtol=1e-12)
    np.testing.assert_array_equal(wz, 0.0)
    assert want[-1] - v0 > 0.1  # the step moves the speed far beyond round-off


def test_yaw_lag_in_closed_form_and_recovered_by_the_fit():
    """The yaw rate's first-order lag: a step of the ideal yaw rate from the start's
    ``χ (u_R − u_L)/t`` comes out as the closed form ``x + (y0 − x) e^{−t/τ}`` (interval
    means, to round-off); and a log whose gyro is the drive model's yaw rate through RK45's
    lag of τ = 0.4 s gives that τ back from the fit (the trapezoid's 1e-6 rad/s error
    against the minimiser's 1e-3 s tolerance)."""
    n, tau, chi, track = 30, 0.4, 0.7, 0.55
    t = DT * np.arange(n)
    w = DriveLog(t=t, wheel_left=np.full(n, 0.3), wheel_right=np.full(n, 0.5),
                 wz=np.zeros(n))
    y0, x = chi * 0.2 / track, 0.8
    got = lag_yaw(w, np.full(n - 1, x), chi, track, tau)
    ea, eb = np.exp(-t[:-1] / tau), np.exp(-t[1:] / tau)
    np.testing.assert_allclose(got, x + (y0 - x) * tau * (ea - eb) / DT, rtol=1e-12)
    vehicle = ss.load(PRESET)
    runs = _runs(vehicle)[:3]  # turning runs: the yaw rate moves
    lagged = []
    for r in runs:
        y, wz = r.wz[0], [r.wz[0]]
        for xk in r.wz[1:]:  # the interval mean of the ideal yaw rate, held
            y, ym = _interval(y, xk / tau, 0.0, 1 / tau, DT, stick=False)
            wz.append(ym)
        lagged.append(replace(r, wz=np.array(wz)))
    # χ given: fitted on the lagged gyro's ticks it would absorb part of the lag
    m = fit_drive_model(vehicle, lagged, chi=CHI, start=False)
    assert m.yaw_lag == pytest.approx(tau, abs=3e-3)


def test_arx_fit_recovers_known_coefficients_and_replays_its_own_log():
    rng = np.random.default_rng(3)
    coef = ((0.8, 0.05, 0.02, -0.005, 0.01), (0.75, 0.03, 0.025, 0.004, 0.02))
    n, track = 400, 0.57
    # positive currents and coefficients keep every speed positive, so the signs that
    # signed_currents takes from the rim speeds are the currents' own
    il, ir = rng.uniform(1, 10, n), rng.uniform(1, 10, n)
    ul, ur = np.full(n, 0.5), np.full(n, 0.5)
    (a0, x0, b0, y0, c0), (a1, x1, b1, y1, c1) = coef
    for k in range(1, n):
        ul[k] = a0 * ul[k - 1] + x0 * ur[k - 1] + b0 * il[k] + y0 * ir[k] + c0
        ur[k] = a1 * ur[k - 1] + x1 * ul[k - 1] + b1 * ir[k] + y1 * il[k] + c1
    assert ul.min() > 0 and ur.min() > 0
    logs = [DriveLog(t=DT * np.arange(40), wheel_left=ul[s], wheel_right=ur[s],
                     current_left=il[s], current_right=ir[s], wz=0.6 * (ur[s] - ul[s]) / track)
            for s in (slice(j, j + 40) for j in range(0, n, 40))]
    m = fit_arx(logs, track)
    # exact data, a linear least-squares fit: round-off only
    assert np.allclose(np.array(m.coef), np.array(coef), atol=1e-9)
    assert m.chi == pytest.approx(0.6, rel=1e-9)
    for g in logs:  # open loop from each window's first tick
        pl, pr, wz = m.predict(g)
        assert np.allclose(pl, g.wheel_left[1:], atol=1e-9)
        assert np.allclose(pr, g.wheel_right[1:], atol=1e-9)
        assert np.allclose(wz, g.wz[1:], atol=1e-9)


def test_arx_with_the_start_recovers_its_coefficients():
    """Windows of an ARX whose constant depends on each window's first speeds and currents
    (the drive model's start load, in ARX form): the fit with the start recovers all nine
    coefficients a side and replays the windows (exact data: round-off); the plain ARX
    cannot."""
    rng = np.random.default_rng(4)
    coef = ((0.8, 0.05, 0.02, -0.005, 0.01, 0.1, 0.02, -0.015, 0.003),
            (0.75, 0.03, 0.025, 0.004, 0.02, 0.12, 0.01, -0.02, 0.002))
    wins = []
    for _ in range(6):
        n = 30
        il, ir = rng.uniform(1, 10, n), rng.uniform(1, 10, n)
        ul, ur = np.empty(n), np.empty(n)
        ul[0], ur[0] = rng.uniform(0.3, 0.8, 2)
        start = ((ul[0], ur[0], il[0], ir[0]), (ur[0], ul[0], ir[0], il[0]))
        c = [co[4] + np.dot(co[5:], st) for co, st in zip(coef, start)]
        (a0, x0, b0, y0), (a1, x1, b1, y1) = coef[0][:4], coef[1][:4]
        for k in range(1, n):
            ul[k] = a0 * ul[k - 1] + x0 * ur[k - 1] + b0 * il[k] + y0 * ir[k] + c[0]
            ur[k] = a1 * ur[k - 1] + x1 * ul[k - 1] + b1 * ir[k] + y1 * il[k] + c[1]
        assert ul.min() > 0 and ur.min() > 0  # the currents' signs are the speeds'
        wins.append(DriveLog(t=DT * np.arange(n), wheel_left=ul, wheel_right=ur,
                             current_left=il, current_right=ir, wz=0.6 * (ur - ul) / 0.57))
    m = fit_arx(wins, 0.57, start=True)
    assert np.allclose(np.array(m.coef), np.array(coef), atol=1e-9)
    plain = fit_arx(wins, 0.57)
    for w in wins:
        pl, pr, _ = m.predict(w)
        assert np.allclose(pl, w.wheel_left[1:], atol=1e-9)
        assert np.allclose(pr, w.wheel_right[1:], atol=1e-9)
    # the start's constants move the speeds by centimetres per second: without them, no fit
    err = np.concatenate([plain.predict(w)[0] - w.wheel_left[1:] for w in wins])
    assert np.sqrt(np.mean(err**2)) > 1e-3


def test_current_driven_fits_name_the_missing_currents():
    log = DriveLog(t=DT * np.arange(5), wheel_left=np.ones(5), wheel_right=np.ones(5),
                   wz=np.zeros(5), name="no-currents")
    with pytest.raises(ss.ParameterError, match="no-currents.*current_left is missing"):
        fit_arx([log], 0.57)
    with pytest.raises(ss.ParameterError, match="no-currents.*current_left is missing"):
        fit_drive_model(ss.load(PRESET), [log])


def test_drive_model_learns_the_hold_where_currents_carry_nothing():
    """Speeds that step at random and currents drawn apart from them: the fit with the
    window's start (which has the hold as its limit, module docstring) must not lose to
    holding the first speeds on a run it did not see."""
    vehicle = ss.load(PRESET)
    rng = np.random.default_rng(5)
    noise = []
    for i in range(5):
        n = 80
        speed = np.repeat(rng.uniform(0.1, 0.8, 8), 10)
        noise.append(DriveLog(t=DT * np.arange(n), wheel_left=speed, wheel_right=speed * 1.1,
                              current_left=rng.uniform(2, 12, n),
                              current_right=rng.uniform(2, 12, n),
                              wz=0.1 * speed, name=f"noise{i}"))
    train = [w for g in noise[:4] for w in windows(g)]
    m = fit_drive_model(vehicle, train)
    hold = Hold(m.chi, m.track)
    sse = {"fit": 0.0, "hold": 0.0}
    for w in windows(noise[4]):
        for who, pr in (("fit", m), ("hold", hold)):
            ul, ur, _ = pr.predict(w)
            sse[who] += float(np.sum((ul - w.wheel_left[1:]) ** 2 + (ur - w.wheel_right[1:]) ** 2))
    # within 5 % of the hold's error (a fit of the noise that kept its currents would be
    # worse by the currents' 10 A spread through A_v, several times the speed's steps)
    assert sse["fit"] <= 1.05**2 * sse["hold"], sse


def test_crossval_fold_scores_every_tick_of_a_held_out_borealtc_run():
    """The fold of skidsteer.logs.score.current_hook on the shipped sample: every tick
    1 .. n−1 of the held-out run, each predictor beside the logged signals, scored under
    current_driven like the yaw rate."""
    from skidsteer.logs import read_borealtc, score

    data = Path(__file__).parent / "data" / "borealtc" / "ICE"
    # the two short runs
    logs = [read_borealtc(data / f"pro_{n}.csv") for n in ("04", "07")]
    vehicle = ss.load(PRESET)
    folds = [crossval_fold(vehicle, logs[1 - i:2 - i], logs[i]) for i in range(2)]
    for f, log in zip(folds, logs):
        np.testing.assert_array_equal(f["t"], log.t[1:])
        np.testing.assert_array_equal(f["wheel_speed"]["logged"][:, 0], log.wheel_left[1:])
        np.testing.assert_array_equal(f["yaw_rate"]["logged"], log.wz[1:])
        for k in ("model", "arx", "arx_start", "hold"):
            assert f["wheel_speed"][k].shape == (len(log) - 1, 2)
            assert np.all(np.isfinite(f["yaw_rate"][k]))
    out = score.current_driven_scores(folds)
    for key in ("wheel_speed_rmse", "yaw_rate_rmse"):
        assert set(out[key]["ci95"]) == {"model", "arx", "arx_start", "hold"}
        assert out[key]["ci95"]["model"][0] <= out[key]["model"] <= out[key]["ci95"]["model"][1]
