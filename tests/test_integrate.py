"""Tests of skidsteer.integrate: each method against scipy, exact solutions or its own theory."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import skidsteer as ss
from skidsteer import integrate as I


def vdp(t, y, out, ctx):
    """Van der Pol, y1' = y2, y2' = µ (1 − y1²) y2 − y1 (MATLAB's vdp1000 at µ = 1000)."""
    mu = ctx[0]
    out[0] = y[1]
    out[1] = mu * (1 - y[0] ** 2) * y[1] - y[0]
    return True


def vdp_scipy(mu):
    return lambda t, y: [y[1], mu * (1 - y[0] ** 2) * y[1] - y[0]]


def linear(t, y, out, ctx):
    """y' = A y with A = ctx[0]."""
    a = ctx[0]
    for i in range(y.shape[0]):
        s = 0.0
        for j in range(y.shape[0]):
            s += a[i, j] * y[j]
        out[i] = s
    return True


def smoothed_sign_decay(t, y, out, ctx):
    """y' = −g·tanh(y/ε): exact solution sinh(y/ε) = sinh(y0/ε)·exp(−g t/ε)."""
    g, eps = ctx
    out[0] = -g * math.tanh(y[0] / eps)
    return True


def exact_decay(t, y0, g, eps):
    return eps * np.arcsinh(np.sinh(y0 / eps) * np.exp(-g * np.asarray(t) / eps))


def switched(t, y, out, ctx):
    """y' = u(t) − y with u = 1 before ctx[0], −2 after (a schedule switch)."""
    u = 1.0 if t < ctx[0] else -2.0
    out[0] = u - y[0]
    out[1] = y[0]
    return True


@pytest.mark.parametrize("mu", [1.0, 5.0])
def test_dp45_is_scipy_rk45_step_for_step(mu):
    """dp45 is scipy's RK45: the same evaluations, accepted steps (scipy's dense output's
    intervals) and rejected steps (scipy's 2 starting evaluations and 6 an attempted step
    account for the rest; µ = 5 has rejections), and the same samples up to summation
    order (1e-12)."""
    ts = np.linspace(0, 3, 31)
    sol = I.integrate(vdp, (mu,), [2.0, 0.0], ts, method="dp45", rtol=1e-6, atol=1e-9)
    ref = solve_ivp(vdp_scipy(mu), (0, 3), [2.0, 0.0], rtol=1e-6, atol=1e-9, t_eval=ts,
                    dense_output=True)
    steps = len(ref.sol.ts) - 1
    assert (sol.evaluations, sol.steps) == (ref.nfev, steps)
    assert sol.rejected == (ref.nfev - 2) // 6 - steps
    np.testing.assert_allclose(sol.y, ref.y.T, rtol=0, atol=1e-12)


def test_dp45_on_a_zero_error_problem_grows_as_scipy():
    """y' = 0: every error estimate is exactly 0, so each step grows by scipy's largest
    factor (10) from 1e-6 s: 11 steps to 2,000 s (10 would reach 1,111 s; a factor of 11,
    2,594 s in 10), the same evaluations as scipy's RK45."""
    sol = I.integrate(still, (), [1.0], [0.0, 2000.0], method="dp45", rtol=1e-6, atol=1e-9)
    ref = solve_ivp(lambda t, y: [0.0], (0, 2000), [1.0], rtol=1e-6, atol=1e-9)
    assert sol.evaluations == ref.nfev and sol.steps == ref.t.size - 1


def test_segments_restart_at_each_edge_like_simulate():
    ts = np.linspace(0, 2, 21)
    sol = I.integrate(switched, (0.7,), [0.0, 0.0], ts, edges=[0.0, 0.7, 2.0], method="dp45")
    # reference: scipy per segment, restarted at the switch, as simulate() does
    f = lambda t, y: [(1.0 if t < 0.7 else -2.0) - y[0], y[0]]
    first = ts <= 0.7  # 0.7 itself is 0.7000000000000001 in ts: it falls after the switch
    a = solve_ivp(f, (0, 0.7), [0, 0], rtol=1e-6, atol=1e-9, dense_output=True)
    b = solve_ivp(f, (0.7, 2), a.y[:, -1], rtol=1e-6, atol=1e-9, dense_output=True)
    ref = np.vstack([a.sol(ts[first]).T, b.sol(ts[~first]).T])
    np.testing.assert_allclose(sol.y, ref, atol=1e-12)
    # and the exact solution, to the tolerance (1e-6 relative, errors accumulate ~10×)
    t = ts
    y1 = np.where(t < 0.7, 1 - np.exp(-t), -2 + (3 - np.exp(-0.7)) * np.exp(-(t - 0.7)))
    np.testing.assert_allclose(sol.y[:, 0], y1, atol=1e-5)


def test_evaluation_cap_scales_with_the_run(monkeypatch):
    ts = np.linspace(0, 1, 3)
    with pytest.raises(I.IntegrationError, match="stalled"):
        I.integrate(vdp, (1.0,), [2.0, 0.0], ts, max_evals=50)
    # the default cap is per unit of integrated time: a long run gets a larger budget
    monkeypatch.setattr(I, "EVALS_PER_UNIT_TIME", 20)
    short = I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 1], check=False)
    long = I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 300], check=False)
    assert short.status == I.OK  # 10,020 evaluations allowed, about 80 needed
    # 16,000 allowed, about 80 a unit of time (24,000) needed
    assert long.status == I.STALLED and long.evaluations <= 20 * 300 + 10_000 + 7


def test_ode45_octave_reference_and_chattering_sign():
    # Octave's own test value for ode45 (@fpol, [0 2], [2 0]) at its default tolerances
    fref = [0.32331666704577, -1.83297456798624]
    sol = I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 2], method="ode45", rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose(sol.y[-1], fref, atol=1e-2)  # Octave's assert tolerance

    # Filippov sliding: y' = 1 − 3 sign(y) from y = −1 reaches 0 at t = 1/4 and stays there.
    def chatter(t, y, out, ctx):
        out[0] = 1.0 - 3.0 * np.sign(y[0])
        return True

    # 0.05 s of sliding after the arrival: 84,128 evaluations (2026-12-24; 0.4 s took
    # 251,756); the cap, twice that, stops a variant that chatters harder within seconds
    ts = np.linspace(0, 0.3, 7)
    sol = I.integrate(chatter, (), [-1.0], ts, method="ode45", rtol=1e-3, atol=1e-6,
                      max_evals=170_000)
    exact = np.minimum(-1 + 4 * ts, 0.0)
    # the chatter stays within a few atol of the sliding surface
    np.testing.assert_allclose(sol.y[:, 0], exact, atol=1e-5)


def test_listing_runs_past_the_scipy_collapse_under_ode45():
    from skidsteer.models import thesis_listing as listing
    from skidsteer.vehicle import pioneer3at

    p = listing.make_params(pioneer3at())

    def lderiv(t, y, out, ctx):
        da = listing.diffa1a12(y, ctx[0], ctx[1], ctx[2])[0]
        for i in range(12):
            out[i] = da[i]
        return all(math.isfinite(v) for v in da)

    # The first 0.035 s of the flat straight run (where simulate()'s RK45 stalled at 0.03 s);
    # the whole 5 s takes ~7 M evaluations in Python (measured when this test was written).
    ts = np.linspace(0, 0.035, 8)
    sol = I.integrate(lderiv, (3.4362, 3.4362, p), np.zeros(12), ts, method="ode45",
                      rtol=1e-3, atol=1e-6, max_evals=math.inf, max_step=0.5)
    assert sol.status == I.OK and sol.t_reached == 0.035
    # as printed, 3.44 N·m cannot beat the listing's rolling resistance 4·0.3·Z1 (~80 N
    # against ~31 N of traction): the robot sticks, x stays within chatter of zero
    assert abs(sol.y[-1, 6]) < 1e-6


def test_rk4_guard_fires_beyond_the_bound_and_is_silent_within():
    g, eps, y0 = 10.0, 0.01, 0.05  # sliding contact: τ = ε/g = 1 ms
    ts = np.linspace(0, 0.1, 11)
    exact = exact_decay(ts, y0, g, eps)
    # within the bound: accurate, no complaint
    good = I.integrate(smoothed_sign_decay, (g, eps), [y0], ts, method="rk4", h=1e-4,
                       rtol=1e-6, atol=1e-9, check_every=1)
    np.testing.assert_allclose(good.y[:, 0], exact, atol=1e-8)  # ~10 × atol
    # 3.5 ms = 3.5 τ, past RK4's stability bound 2.785 τ: it chatters, bounded but wrong
    with pytest.raises(I.StepTooLarge) as info:
        I.integrate(smoothed_sign_decay, (g, eps), [y0], ts, method="rk4", h=3.5e-3,
                    rtol=1e-6, atol=1e-9)
    assert info.value.error_ratio > 1 and info.value.max_step < 3.5e-3
    with pytest.warns(I.StepTooLargeWarning):
        bad = I.integrate(smoothed_sign_decay, (g, eps), [y0], ts, method="rk4", h=3.5e-3,
                          rtol=1e-6, atol=1e-9, on_inaccurate="warn")
    assert np.max(np.abs(bad.y[:, 0] - exact)) > 1e-4  # the guard was right: it is wrong
    # the step the guard proposes is accurate; extrapolated by h^5 from a chattering step it
    # is optimistic (this run's own check asks for 10 % less again), hence the warn mode
    ok = I.integrate(smoothed_sign_decay, (g, eps), [y0], ts, method="rk4",
                     h=0.9 * info.value.max_step, rtol=1e-6, atol=1e-9, check_every=1,
                     on_inaccurate="warn")
    assert np.max(np.abs(ok.y[:, 0] - exact)) < 1e-7


def test_ros_order_three_on_a_smooth_problem():
    # fixed-step ROS34PW2 on Van der Pol µ = 1: the error falls as h³
    ts = np.array([0.0, 1.0])
    ref = solve_ivp(vdp_scipy(1.0), (0, 1), [2.0, 0.0], method="DOP853", rtol=1e-13,
                    atol=1e-13).y[:, -1]
    errs = []
    hs = [0.04, 0.02, 0.01]
    for h in hs:
        s = I.integrate(vdp, (1.0,), [2.0, 0.0], ts, method="ros_fixed", h=h, rtol=1,
                        atol=1, on_inaccurate="warn")
        errs.append(np.max(np.abs(s.y[-1] - ref)))
    orders = np.diff(np.log(errs)) / np.diff(np.log(hs))
    assert np.all(np.abs(orders - 3) < 0.3), orders  # asymptotic order 3, ±10 %


def test_ros_on_a_stiff_linear_problem_vs_exact():
    # eigenvalues −1 and −10⁴: exact solution by the matrix exponential
    lam = np.array([-1.0, -1e4])
    q = np.array([[1.0, 1.0], [1.0, -1.0]]) / math.sqrt(2)
    a = q @ np.diag(lam) @ q.T
    y0 = np.array([1.0, 0.0])
    ts = np.linspace(0, 2, 11)
    exact = np.array([q @ (np.exp(lam * t) * (q.T @ y0)) for t in ts])
    sol = I.integrate(linear, (a,), y0, ts, method="ros", rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(sol.y, exact, atol=1e-5)  # 1e-6 local, ~10 × accumulated
    dp = I.integrate(linear, (a,), y0, ts, method="dp45", rtol=1e-6, atol=1e-9)
    # dp45 is stability-bound (h ≲ 3.3/10⁴ over 2 s ≈ 6000 steps); ROS34PW2 is not
    assert sol.steps * 20 < dp.steps


def linear_jacobian(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp):
    """The exact Jacobian of :func:`linear` (its columns jlo..jhi, the others zero), no
    evaluation."""
    a = ctx[0]
    for i in range(y.shape[0]):
        for j in range(y.shape[0]):
            jac[i, j] = a[i, j] if jlo <= j < jhi else 0.0
    return True, 0


def failing_jacobian(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp):
    """A Jacobian whose evaluation failed (a non-finite column)."""
    return False, 1


@pytest.mark.parametrize("compiled", [False, True])
def test_ros_takes_a_models_own_jacobian(compiled):
    """``jacobian=``: ROS34PW2 calls the model's Jacobian instead of its finite differences.
    On the stiff linear problem the exact Jacobian is what the differences approximate (to
    ~1e-8 relative), so the run is as accurate, and it evaluates the derivative
    ``n`` = 2 times fewer per Jacobian; a Jacobian that fails fails the run."""
    if compiled:
        nb = pytest.importorskip("numba")
        deriv, jac, bad = (nb.njit(cache=True)(f) for f in (linear, linear_jacobian,
                                                             failing_jacobian))
    else:
        deriv, jac, bad = linear, linear_jacobian, failing_jacobian
    lam = np.array([-1.0, -1e4])
    q = np.array([[1.0, 1.0], [1.0, -1.0]]) / math.sqrt(2)
    a = q @ np.diag(lam) @ q.T
    y0, ts = np.array([1.0, 0.0]), np.linspace(0, 2, 11)
    exact = np.array([q @ (np.exp(lam * t) * (q.T @ y0)) for t in ts])
    kw = {"method": "ros", "rtol": 1e-6, "atol": 1e-9, "compiled": compiled}
    fd = I.integrate(deriv, (a,), y0, ts, **kw)
    own = I.integrate(deriv, (a,), y0, ts, jacobian=jac, **kw)
    np.testing.assert_allclose(own.y, exact, atol=1e-5)  # as the FD run's bound above
    assert own.steps == fd.steps and own.jacobians == fd.jacobians  # J to 1e-8: same steps
    assert fd.evaluations - own.evaluations == 2 * fd.jacobians
    with pytest.raises(I.IntegrationError, match="non-finite"):
        I.integrate(deriv, (a,), y0, ts, jacobian=bad, **kw)


def test_ros_van_der_pol_stiff_vs_radau():
    mu = 1000.0
    ts = np.linspace(0, 1000, 11)  # includes the fast jump near t ≈ 807
    # Radau at 1e-8 is within 5.5e-9 of Radau at 1e-10 here (measured 2026-12-24), five
    # orders under the 1e-3 compared, at a quarter of the cost
    ref = solve_ivp(vdp_scipy(mu), (0, 1000), [2.0, 0.0], method="Radau", rtol=1e-8,
                    atol=1e-8, t_eval=ts)
    sol = I.integrate(vdp, (mu,), [2.0, 0.0], ts, method="ros", rtol=1e-6, atol=1e-6)
    # y1 is O(1): rtol 1e-6 per step, accumulated over the run and the jump → 1e-3
    np.testing.assert_allclose(sol.y[:, 0], ref.y[0], atol=1e-3)
    # the Jacobian on the second state only (the stiff one) is a legitimate W-method
    part = I.integrate(vdp, (mu,), [2.0, 0.0], ts, method="ros", rtol=1e-6, atol=1e-6,
                       jac_range=(1, 2))
    np.testing.assert_allclose(part.y[:, 0], ref.y[0], atol=1e-3)


def test_ros_autonomous_skips_only_the_time_derivative():
    """van der Pol does not depend on t: its forward-difference ∂f/∂t is zero to round-off,
    so ``autonomous=True`` must take the same steps and save exactly one evaluation per
    Jacobian (the one the time difference costs), with the same solution to round-off."""
    ts = np.linspace(0, 2, 5)
    full = I.integrate(vdp, (1.0,), [2.0, 0.0], ts, method="ros", rtol=1e-6, atol=1e-9)
    auto = I.integrate(vdp, (1.0,), [2.0, 0.0], ts, method="ros", rtol=1e-6, atol=1e-9,
                       autonomous=True)
    assert auto.steps == full.steps and auto.jacobians == full.jacobians
    assert full.evaluations - auto.evaluations == full.jacobians
    np.testing.assert_allclose(auto.y, full.y, atol=1e-9)  # ∂f/∂t differs by FD round-off


def test_lu_against_numpy():
    rng = np.random.default_rng(1)
    for n in (1, 3, 12):
        a = rng.normal(size=(n, n))
        b = rng.normal(size=n)
        lu, piv, x = a.copy(), np.zeros(n, np.int64), b.copy()
        assert I.lu_factor(lu, piv)
        I.lu_solve(lu, piv, x)
        np.testing.assert_allclose(x, np.linalg.solve(a, b), rtol=1e-10)
    assert not I.lu_factor(np.zeros((2, 2)), np.zeros(2, np.int64))


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="method"):
        I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 1], method="euler")
    with pytest.raises(ValueError, match="h = None"):
        I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 1], method="rk4")
    with pytest.raises(ValueError, match="edges"):
        I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 1], edges=[0, 0.5])
    with pytest.raises(ValueError, match="jac_range"):
        I.integrate(vdp, (1.0,), [2.0, 0.0], [0, 1], method="ros", jac_range=(1, 5))


def test_compiled_integrate_of_a_user_function_matches_plain_python():
    """``integrate(..., compiled=True)`` of a plain function: numba compiles it and the
    kernel; the same code takes the same steps."""
    nb = pytest.importorskip("numba")
    dv = nb.njit(cache=True)(vdp)
    ts = np.linspace(0, 2, 5)
    plain = I.integrate(vdp, (1.0,), [2.0, 0.0], ts, method="dp45")
    fast = I.integrate(dv, (1.0,), [2.0, 0.0], ts, method="dp45", compiled=True)
    assert fast.evaluations == plain.evaluations
    np.testing.assert_allclose(fast.y, plain.y, atol=1e-12)  # same code, same steps


@pytest.mark.parametrize("model,method,inputs,vx", [
    ("slip", "ROS", ss.ConstantTorque(6.0, -7.0), 0.0),  # a spin: stiff in the friction band
    ("slip", "RK45", ss.PrescribedSpeed((0.0,), (0.3,), (0.5,)), 0.3),  # its method, rims set
    ("coulomb", "RK4", ss.ConstantTorque(4.0, 9.0), 0.0),
    ("thesis-listing", "ode45", ss.ConstantTorque(4.0, 9.0), 0.3),  # at rest its sign chatters
])
def test_every_compiled_kernel_matches_its_plain_python_run(p3at, model, method, inputs, vx):
    """Each integrator, compiled, against the same integrator run as plain Python with the
    same (compiled) model derivative: the kernels the compiled backend runs, so nothing is
    compiled for this test alone. Same code, same steps: equal evaluation counts and states
    equal to round-off (1e-12 in SI units, far below any tolerance used)."""
    pytest.importorskip("numba")
    from skidsteer import models
    from skidsteer.backends import compiled as C

    m = models.get(model)
    k = C.kernels(m)
    ctx = C.context(inputs, m.params(p3at, ss.FLAT))
    x0 = m.initial_state(ss.InitialState(vx=vx), ss.FLAT, p3at)
    edges, ts = np.array([0.0, 0.2]), np.linspace(0.0, 0.2, 3)
    runs = []
    for kernel in (C.integrator(m, method), I.bind(C.METHODS[method], k.derivative)):
        out, stats = np.empty((len(ts), len(x0))), np.zeros(I.N_STATS)
        rtol, atol = m.tolerances  # the listing's are Octave's defaults, as it ran
        assert C.run_kernel(m, method, ctx, x0, edges, ts, out, stats, rtol=rtol, atol=atol,
                            cap=1e6, dt=1e-3, kernel=kernel) == I.OK
        runs.append((out, stats[I.EVALS]))
    (fast, n_fast), (plain, n_plain) = runs
    assert n_fast == n_plain > 20
    np.testing.assert_allclose(fast, plain, rtol=0, atol=1e-12)


def quadrature(t, y, out, ctx):
    """y' = (2 cos 2t, cos t): y = (sin 2t, sin t) from 0; RK4 on it is Simpson's rule."""
    out[0] = 2.0 * math.cos(2.0 * t)
    out[1] = math.cos(t)
    return True


def still(t, y, out, ctx):
    """y' = 0."""
    out[:] = 0.0
    return True


def cosines(t, y, out, ctx):
    """y' = (cos t, …, cos t), as many components as y."""
    for i in range(y.shape[0]):
        out[i] = math.cos(t)
    return True


def test_rk4_lands_on_samples_and_edges_and_counts_its_work():
    """Steps of at most h = 0.05 s landing on every sample (0.1 s apart) and on the edge at
    0.33 s: per segment [0, 0.33] 2 + 2 + 2 + 1 steps, [0.33, 1] 2 + 6 × 2, 21 in all, each
    4 evaluations; the guard checks steps 0, 4, 8, … of each segment (2 + 4 checks, 7
    evaluations each: a half step, f at the midpoint, another half step), so 21·4 + 6·7 =
    126. The guard's ratio is under 1 there, and the step it proposes longer than h. The samples are the exact solution to Simpson's composite bound
    ``T h⁴/2880 max|f⁗|`` = 1·0.05⁴/2880·32 = 7e-8 (Atkinson, *An Introduction to Numerical
    Analysis*, 1989, 5.1), restarted at the edge without loss."""
    ts = np.linspace(0, 1, 11)
    sol = I.integrate(quadrature, (), [0.0, 0.0], ts, edges=[0.0, 0.33, 1.0], method="rk4",
                      h=0.05, rtol=1e-3, atol=1e-6, check_every=4)
    assert sol.steps == 21 and sol.evaluations == 126 and sol.t_reached == 1.0
    assert sol.error_ratio < 1 and sol.max_step > 0.05
    np.testing.assert_array_equal(sol.t, ts)
    np.testing.assert_allclose(sol.y, np.column_stack([np.sin(2 * ts), np.sin(ts)]),
                               rtol=0, atol=7e-8)
    ros = I.integrate(quadrature, (), [0.0, 0.0], ts, edges=[0.0, 0.33, 1.0],
                      method="ros_fixed", h=0.05, rtol=1e-3, atol=1e-6)
    assert ros.steps == 21 and ros.jacobians == 21 and ros.t_reached == 1.0
    assert ros.error_ratio < 1 and ros.max_step > 0.05
    # order 3: the error at 0.05 s is about (0.05)³ × the problem's scale, under 1e-3
    np.testing.assert_allclose(ros.y, np.column_stack([np.sin(2 * ts), np.sin(ts)]),
                               rtol=0, atol=1e-3)
    # no truncation error at all (y' = 0): the ratio is 0 and no step is proposed
    for method in ("rk4", "ros_fixed"):
        rest = I.integrate(still, (), [1.0], [0.0, 1.0], method=method, h=0.1)
        assert rest.error_ratio == 0.0 and math.isnan(rest.max_step)


def test_rk4_guard_estimates_the_local_error_of_simpsons_rule():
    """Every step checked (check_every = 1), 8 steps of 0.1 s on the quadrature above. One
    RK4 step of h from t has the local error of Simpson's rule, ``E = −h⁵/2880 f⁗(t + h/2)``
    (f⁗ = 32 cos 2t and cos t; Atkinson 5.1), and the Richardson estimate
    ``(y_h − y_(2×h/2))·16/15`` is E to leading order; the ratio is the RMS over the two
    components of ``E / atol`` (rtol 1e-15: the scale is atol). So the largest ratio over the
    steps is that of E's closed form, and ``max_step`` is ``h·ratio^(−1/5)`` (the error
    law). Within 5 %: the estimate's next term is O(h²) relative (1 %)."""
    h, atol = 0.1, 1e-10
    ts = np.array([0.0, 0.8])
    with pytest.warns(I.StepTooLargeWarning):
        sol = I.integrate(quadrature, (), [0.0, 0.0], ts, method="rk4", h=h, rtol=1e-15,
                          atol=atol, check_every=1, on_inaccurate="warn")
    mid = h * np.arange(8) + h / 2
    e1 = h ** 5 / 2880 * 32 * np.cos(2 * mid)
    e2 = h ** 5 / 2880 * np.cos(mid)
    want = np.max(np.sqrt((e1 ** 2 + e2 ** 2) / 2)) / atol
    assert sol.error_ratio == pytest.approx(want, rel=0.05)
    assert sol.max_step == pytest.approx(h * want ** -0.2, rel=0.05)
    assert sol.evaluations == 8 * (4 + 7)
    with pytest.raises(I.StepTooLarge, match=r"rk4: step h = 0.1 is beyond the accuracy bound"):
        I.integrate(quadrature, (), [0.0, 0.0], ts, method="rk4", h=h, rtol=1e-15, atol=atol)



def test_fixed_step_work_counts_and_guard_scale():
    """ROS34PW2 at a fixed step (Rang & Angermann 2005: 4 stages, the first on ``f(t, y)``):
    each step costs 1 evaluation, a forward-difference Jacobian of n = 2 columns plus one
    for ``∂f/∂t`` (none when ``autonomous``) and 3 stage evaluations, so 7 (6) a step, 20
    steps on the schedule of the test above; the ratio is an RMS (two equal components give
    the ratio of one). Its guard's ratio is the RMS of the embedded
    error over ``atol + rtol·max(|y|, |y_new|)``: on states near 10 (y0 = (10, 10)), atol
    10·r alone and rtol r alone give nearly the same ratio (|y| in [9, 11]: within 10 %),
    both together half of it (the scale doubles), and ten times the atol a tenth; the step it
    proposes is ``h·ratio^(−1/3)`` (every step the same h here, so the largest ratio and the
    smallest step are the same step's)."""
    ts = np.linspace(0, 1, 11)
    kw = {"edges": [0.0, 0.33, 1.0], "method": "ros_fixed", "h": 0.05,
          "on_inaccurate": "warn"}
    full = I.integrate(quadrature, (), [0.0, 0.0], ts, rtol=1e-3, atol=1e-6, **kw)
    auto = I.integrate(quadrature, (), [0.0, 0.0], ts, rtol=1e-3, atol=1e-6, autonomous=True,
                       **kw)
    assert full.evaluations == 21 * 7 and auto.evaluations == 21 * 6
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", I.StepTooLargeWarning)
        one_c, two_c = (I.integrate(cosines, (), np.zeros(n), [0.0, 1.0], method="ros_fixed",
                                    h=0.1, rtol=1e-6, atol=1e-9,
                                    on_inaccurate="warn").error_ratio for n in (1, 2))
    assert two_c == pytest.approx(one_c, rel=1e-12) and one_c > 0

    def ratio(rtol, atol):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", I.StepTooLargeWarning)
            return I.integrate(quadrature, (), [10.0, 10.0], [0.0, 1.0], method="ros_fixed",
                               h=0.1, rtol=rtol, atol=atol, on_inaccurate="warn").error_ratio

    r = 1e-9
    by_atol, by_rtol, both = ratio(1e-300, 10 * r), ratio(r, 1e-300), ratio(r, 10 * r)
    assert by_rtol == pytest.approx(by_atol, rel=0.1)
    assert both == pytest.approx(by_atol / 2, rel=0.1)
    assert ratio(1e-300, 100 * r) == pytest.approx(by_atol / 10, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", I.StepTooLargeWarning)
        one = I.integrate(quadrature, (), [0.0, 0.0], [0.0, 1.0], method="ros_fixed", h=0.1,
                          rtol=1e-9, atol=1e-9, on_inaccurate="warn")
    assert one.max_step == pytest.approx(0.1 * one.error_ratio ** (-1 / 3), rel=1e-12)


def test_a_failed_derivative_stops_a_fixed_step_run_where_it_was():
    """A derivative that reports failure (returns False, as a model does on a non-finite
    value) between t = 0.21 and 0.24 s, inside the step from 0.2 to 0.25 s (h = 0.05): its
    midpoint stages fail, the end stage does not, and the run stops NON_FINITE at the last
    sample it reached, 0.2 s (samples 0.05 s apart), for both fixed-step methods; one that
    fails at once stops at the start."""

    def gap(t, y, out, ctx):
        quadrature(t, y, out, ctx)
        return not (ctx[0] < t < ctx[1])

    ts = np.linspace(0, 1, 21)
    for method in ("rk4", "ros_fixed"):
        for window, reached in (((0.21, 0.24), 0.2), ((-1.0, 0.01), 0.0)):
            sol = I.integrate(gap, window, [0.0, 0.0], ts, method=method, h=0.05, rtol=1e-3,
                              atol=1e-6, check=False, on_inaccurate="warn")
            assert sol.status == I.NON_FINITE and sol.t_reached == reached, (method, window)


def test_a_kernel_not_obtained_through_bind_says_so():
    """The module's kernels call a placeholder derivative until :func:`bind` gives them the
    model's: called directly, one says how to get a working kernel."""
    with pytest.raises(RuntimeError, match=r"^integrate: kernels must be obtained through "
                                           r"bind\(\)$"):
        I.dp45((), np.zeros(1), np.array([0.0, 1.0]), np.array([0.0, 1.0]), np.zeros((2, 1)),
               np.zeros(I.N_STATS), 1e-6, 1e-9, 1e4)


def test_edges_past_the_last_sample_run_on_to_the_last_edge():
    """The edges may end after the last sample (``simulate`` passes a schedule's last switch
    that way): every method integrates on to the last edge, 1 s, with the one sample at
    0.5 s written, and reads no sample past the last one on the way. The samples are the
    quadrature's exact ``(sin 2t, sin t)``: the fixed steps' error at h = 0.05 is under
    1.5e-6 (ROS34PW2, order 3) and 3e-8 (RK4, Simpson's bound 0.5·h⁴/2880·32 = 3.5e-8),
    the adaptive methods' under 1e-8 at rtol 1e-6, so 1e-5 bounds them all."""
    for method in I.METHODS:
        kw = {"h": 0.05, "on_inaccurate": "warn"} if method in ("rk4", "ros_fixed") else {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", I.StepTooLargeWarning)
            sol = I.integrate(quadrature, (), [0.0, 0.0], [0.0, 0.5], edges=[0.0, 0.5, 1.0],
                              method=method, rtol=1e-6, atol=1e-9, **kw)
        assert sol.status == I.OK and sol.t_reached == 1.0, method
        np.testing.assert_allclose(sol.y, [[0.0, 0.0], [math.sin(1.0), math.sin(0.5)]],
                                   rtol=0, atol=1e-5, err_msg=method)


class FailsAtCall:
    """The quadrature's derivative, reporting failure on its ``k``-th call only."""

    def __init__(self, k):
        self.k, self.calls = k, 0

    def __call__(self, t, y, out, ctx):
        self.calls += 1
        quadrature(t, y, out, ctx)
        return self.calls != self.k


# RK4 with every step checked: f(t, y) (call 1), the full step's stages (2–4), the first
# half step's (5–7), f at the midpoint (8), the second half step's (9–11); a failed step is
# abandoned after its stages, the check after the first half step and the midpoint.
# ROS34PW2 (n = 2): f (1), the Jacobian's two columns (2, 3) and ∂f/∂t (4), then its three
# stages (5–7); it stops at the failing call.
RK4_EVALUATIONS = {1: 1, 2: 4, 3: 4, 4: 4, 5: 8, 6: 8, 7: 8, 8: 8, 9: 11, 10: 11, 11: 11}


@pytest.mark.parametrize("method,k", [("rk4", k) for k in range(1, 12)]
                         + [("ros_fixed", k) for k in range(1, 8)])
def test_a_failure_at_any_stage_stops_the_first_fixed_step(method, k):
    """A derivative that fails at one stage of the first step, and at no other call, ends
    the run NON_FINITE at t = 0 with only the first sample written, whichever stage it is
    (a failure at one stage must not be forgotten when the next succeeds), after the
    evaluations the step's schedule has made by then."""
    fn = FailsAtCall(k)
    ts = np.linspace(0, 1, 21)
    sol = I.integrate(fn, (), [0.0, 0.0], ts, method=method, h=0.05, rtol=1e-3, atol=1e-6,
                      check_every=1, check=False, on_inaccurate="warn")
    assert sol.status == I.NON_FINITE and sol.t_reached == 0.0 and sol.steps == 0
    assert sol.evaluations == (RK4_EVALUATIONS[k] if method == "rk4" else k)
    np.testing.assert_array_equal(sol.y[0], [0.0, 0.0])
    assert np.all(np.isnan(sol.y[1:]))


@pytest.mark.parametrize("method", ["ros", "ros_fixed"])
def test_the_stage_solve_swaps_rows(method):
    """y₁' = 0, y₂' = −1000 y₁ − y₂ from (1e-3, 0): the exact solution is y₁ = 1e-3,
    y₂ = −(1 − e^(−t)). The stage matrix ``W = I − γ h J`` has ``|W₂₁| = 1000 γ h`` over
    ``W₁₁ = 1`` once h > 2.3 ms (γ = 0.436), so its LU factorisation swaps the rows (partial
    pivoting), and the pivot indices must index. y₁ stays 1e-3 to round-off (its stages
    are 0 but for the solve's round-off, 6.5e-19 measured); y₂ within
    1e-5: the fixed step's error at h = 0.05 is 1.2e-6 (order 3), the adaptive run's 1.7e-7
    at rtol 1e-6."""
    a = np.array([[0.0, 0.0], [-1000.0, -1.0]])
    ts = np.linspace(0, 1, 11)
    kw = {"h": 0.05, "on_inaccurate": "warn"} if method == "ros_fixed" else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", I.StepTooLargeWarning)
        sol = I.integrate(linear, (a,), [1e-3, 0.0], ts, method=method, rtol=1e-6, atol=1e-9,
                          **kw)
    assert sol.status == I.OK and sol.t_reached == 1.0
    np.testing.assert_allclose(sol.y[:, 0], 1e-3, rtol=1e-12, atol=0)
    np.testing.assert_allclose(sol.y[:, 1], -(1 - np.exp(-ts)), rtol=0, atol=1e-5)


# GNU Octave 6's ode45 (scripts/ode/ode45.m, private/starting_stepsize.m, integrate_adaptive.m,
# runge_kutta_45_dorpri.m, AbsRel_norm.m, kahan.m), one segment, written from those sources
OCT_A = np.array([[0, 0, 0, 0, 0, 0],
                  [1 / 5, 0, 0, 0, 0, 0],
                  [3 / 40, 9 / 40, 0, 0, 0, 0],
                  [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
                  [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
                  [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0]])
OCT_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0])
OCT_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
OCT_BHAT = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100,
                     1 / 40])


def octave_ode45(f, t0, t1, x, rtol, atol, max_step):
    """``(x at t1, steps, rejected, evaluations)``: Octave's ode45 on [t0, t1]."""
    x = np.asarray(x, float)

    def norm(v, v_old, ref=0.0):  # AbsRel_norm, normcontrol off
        sc = np.maximum(atol, rtol * np.maximum(np.abs(v), np.abs(v_old)))
        return np.max(np.abs(v - ref) / sc)

    fx = f(t0, x)
    d0, d1 = norm(x, x), norm(fx, fx)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * (d0 / d1)
    dd = f(t0 + h0, x + h0 * fx) - fx
    d2 = norm(dd, dd) / h0
    h1 = max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15 else (1e-2 / max(d1, d2)) ** (1 / 6)
    dt = min(min(100 * h0, h1), max_step)
    evals, steps, rejected, ireject = 2, 0, 0, 0
    t_old, comp = t0, 0.0
    fac = 0.38 ** (1 / 6)
    while t_old < t1:
        y_ = dt - comp  # kahan
        t_new = t_old + y_
        comp = (t_new - t_old) - y_
        k = np.zeros((7, x.size))
        k[0] = fx
        for s in range(1, 6):
            k[s] = f(t_old + OCT_C[s] * dt, x + dt * (OCT_A[s, :s] @ k[:s]))
        x_new = x + dt * (OCT_B[:6] @ k[:6])
        k[6] = f(t_old + dt, x_new)
        evals += 6
        err = norm(x_new, x, x + dt * (OCT_BHAT @ k))
        if err <= 1:
            t_old, x, fx, steps, ireject = t_new, x_new, k[6], steps + 1, 0
        else:
            rejected, ireject = rejected + 1, ireject + 1
        err += np.finfo(float).eps
        dt *= min(1.5, max(0.8, fac * (1 / err) ** (1 / 6)))
        dt = min(dt, max_step)
        if t_old >= t1 or t1 - t_old <= 4 * np.spacing(t1):
            break
        dt = min(dt, t1 - t_old)
    return x, steps, rejected, evals


def riccati(t, y, out, ctx):
    """y' = −y² (y = 1/(1 + t) from 1)."""
    out[0] = -y[0] * y[0]
    return True


def _as_f(fn, ctx):
    def f(t, y):
        out = np.empty(len(y))
        fn(t, np.asarray(y, float), out, ctx)
        return out
    return f


@pytest.mark.parametrize("fn,ctx,y0,edges,rtol,atol,max_step", [
    (vdp, (1.0,), [2.0, 0.0], [0.0, 2.0], 1e-3, 1e-6, None),  # Octave's own test problem
    (vdp, (5.0,), [2.0, 0.0], [0.0, 3.0], 1e-6, 1e-9, None),  # with rejected steps
    (vdp, (1.0,), [2.0, 0.0], [0.0, 0.7, 2.0], 1e-6, 1e-9, None),  # a restart at an edge
    (quadrature, (), [0.0, 0.0], [0.0, 1.0], 1e-6, 1e-9, None),  # y0 = 0: h0 = 1e-6
    (still, (), [1.0], [0.0, 1.0], 1e-6, 1e-9, None),  # f = 0: h1 = max(1e-6, h0/1000)
    # the norms atol-dominated (|y|, |f| under atol/rtol), so the starting step's d0, d1,
    # d2 are the values' own, not 1/rtol: on vdP, and on a problem of t from t0 = 0.3
    # (the trial point t0 + h0 matters), and with d0, d1 under 1 but over 1e-5
    (vdp, (1.0,), [2.0, 0.0], [0.0, 20.0], 1e-3, 1e-2, None),
    (quadrature, (), [1.0, 1.0], [0.3, 10.0], 1e-4, 1e-3, None),
    (linear, (np.array([[-1e-3]]),), [1.0], [0.0, 100.0], 1e-3, 1.0, None),
    (vdp, (1.0,), [2.0, 0.0], [0.0, 2.0], 1e-3, 1e-6, 0.01),  # a MaxStep that binds at once
    # y' = −y²: the trial point's f(y0 + h0 f0) − f0 = −2 h0 − h0² is not that of y0 − h0 f0
    (riccati, (), [1.0], [0.0, 20.0], 1e-3, 10.0, None),
])
def test_ode45_is_octaves_ode45_step_for_step(fn, ctx, y0, edges, rtol, atol, max_step):
    """``ode45`` takes Octave's steps: its starting step, step-size law (safety factor
    0.38^(1/6), growth within [0.8, 1.5]), error norm, Kahan-summed time and MaxStep (0.1 of
    the whole span), as the transcription above of Octave's scripts (one segment at a time,
    restarted at each edge as ``integrate`` does) takes them: the same accepted and rejected
    steps and evaluations, and the end state equal but for the summation order (1e-12)."""
    given = max_step
    max_step = 0.1 * (edges[-1] - edges[0]) if given is None else given
    x, steps, rejected, evals = np.asarray(y0, float), 0, 0, 0
    for a, b in itertools.pairwise(edges):
        x, s, r, e = octave_ode45(_as_f(fn, ctx), a, b, x, rtol, atol, max_step)
        steps, rejected, evals = steps + s, rejected + r, evals + e
    sol = I.integrate(fn, ctx, y0, [edges[0], edges[-1]], edges=edges, method="ode45",
                      rtol=rtol, atol=atol, max_step=given)
    assert (sol.steps, sol.rejected, sol.evaluations) == (steps, rejected, evals)
    np.testing.assert_allclose(sol.y[-1], x, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("method", ["dp45", "ode45", "ros"])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_a_failure_before_the_first_adaptive_step_stops_at_the_start(method, k):
    """An adaptive method whose derivative fails at one of its first three calls (f at the
    start, the starting step's trial, the first stage: before any step is accepted) ends
    NON_FINITE at the start, t = 0, with only the first sample written."""
    sol = I.integrate(FailsAtCall(k), (), [0.0, 0.0], np.linspace(0, 1, 5), method=method,
                      check=False)
    assert sol.status == I.NON_FINITE and sol.t_reached == 0.0 and sol.steps == 0
    np.testing.assert_array_equal(sol.y[0], [0.0, 0.0])
    assert np.all(np.isnan(sol.y[1:]))


def test_ode45_dense_output_is_exact_on_a_quartic():
    """y' = (4t³, 3t², 2t, 1) from 0: y = (t⁴, t³, t², t). A Dormand–Prince step is exact on
    a polynomial solution of degree ≤ 5, and Octave's order-5 interpolation (the Hermite
    quartic through both ends, their slopes and Shampine's midpoint) reproduces a quartic, so
    every one of 41 samples between the steps is exact to round-off (8.9e-15 measured on
    values up to 16: 1e-12)."""
    def poly(t, y, out, ctx):
        out[0], out[1], out[2], out[3] = 4 * t ** 3, 3 * t ** 2, 2 * t, 1.0
        return True

    ts = np.linspace(0, 2, 41)
    sol = I.integrate(poly, (), np.zeros(4), ts, method="ode45", rtol=1e-6, atol=1e-9)
    assert sol.steps < 40  # samples between the steps, not on them
    np.testing.assert_allclose(sol.y, np.column_stack([ts ** 4, ts ** 3, ts ** 2, ts]),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", ["dp45", "ode45"])
@pytest.mark.parametrize("cap", [20, 21, 22])
def test_the_evaluation_cap_stops_at_the_cap(method, cap):
    """The cap is checked before each stage's evaluation: a run that needs more stops
    STALLED with exactly the cap's evaluations (here each cap falls on a checked stage; the
    last stage of a Dormand–Prince step, reused as the next step's first, is taken with its
    step)."""
    sol = I.integrate(quadrature, (), [0.0, 0.0], [0.0, 10.0], method=method, rtol=1e-9,
                      atol=1e-12, max_evals=cap, check=False)
    assert sol.status == I.STALLED and sol.evaluations == cap


@pytest.mark.parametrize("fn,ctx,t1,atol,autonomous", [
    (vdp, (1.0,), 2.0, 1e-9, False), (vdp, (1.0,), 2.0, 1e-9, True),
    (quadrature, (), 3.0, 1e-9, False), (vdp, (1000.0,), 1000.0, 1e-6, False)])
def test_ros_costs_what_its_schedule_says(fn, ctx, t1, atol, autonomous):
    """The adaptive ROS34PW2's evaluations are its schedule's (n = 2): f at the start and
    the starting step's trial (2), each Jacobian's n columns and ∂f/∂t (n + 1, n when
    autonomous), three stages per attempted step (the first is on f) and f at the end of
    each accepted one; a Jacobian serves at most JAC_REUSE = 10 accepted steps and is
    refreshed after a rejection on a reused one only, so there are between ⌈steps/10⌉ and
    ⌈steps/10⌉ + rejected of them (vdP at µ = 1000 has 71 rejections and µ = 1 two; the
    quadrature none, so exactly ⌈steps/10⌉)."""
    sol = I.integrate(fn, ctx, [2.0, 0.0], np.linspace(0, t1, 5), method="ros", rtol=1e-6,
                      atol=atol, autonomous=autonomous)
    per_jacobian = 2 + (0 if autonomous else 1)
    attempted = sol.steps + sol.rejected
    assert sol.evaluations == 2 + per_jacobian * sol.jacobians + 3 * attempted + sol.steps
    least = math.ceil(sol.steps / I.JAC_REUSE)
    assert least <= sol.jacobians <= least + sol.rejected
    assert (sol.rejected == 0) == (fn is quadrature)
