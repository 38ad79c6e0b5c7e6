"""Integrators, each written once: plain Python for reference and tests, numba-compiled for speed.

Every method integrates ``dy/dt = f(t, y)`` given by a *model derivative*::

    deriv(t, y, out, ctx) -> bool

which writes ``f(t, y)`` into the preallocated array ``out`` and returns False when a
component is not finite; ``ctx`` is an opaque tuple of arrays and floats (schedules,
parameters) passed through untouched. Nothing here knows a model.

Methods (:data:`METHODS`)
-------------------------
``"dp45"``
    Dormand–Prince 5(4) with scipy's ``RK45`` step control, step for step (tableau, RMS error
    norm with ``atol + rtol·max(|y|, |y_new|)``, safety 0.9, factor in [0.2, 10], no growth
    right after a rejection, initial step of ``select_initial_step``, 4th-order dense
    output). Dormand & Prince, J. Comput. Appl. Math. 6 (1980) 19–26; scipy
    ``scipy/integrate/_ivp/rk.py``.
``"ode45"``
    The same pair under GNU Octave's ``ode45`` rules (``scripts/ode/ode45.m``,
    ``private/integrate_adaptive.m``, ``AbsRel_norm.m``, ``starting_stepsize.m``,
    ``runge_kutta_45_dorpri.m``, ``runge_kutta_interpolate.m``), for running the thesis's
    MATLAB listing as it was run: error ``max_i |y_new − y_est|_i / max(atol, rtol·max(|y_new|,
    |y_old|)_i)`` (infinity norm, the larger of the two tolerances, not their sum), accept when
    ``err ≤ 1``, new step ``h·min(1.5, max(0.8, 0.38^(1/6)·err^(−1/6)))`` after accepted *and*
    rejected steps, ``MaxStep = 0.1·|t_end − t0|``, times summed with Kahan compensation,
    Hermite quartic dense output through Shampine's mid-point value. Octave gives up only
    after 5000 rejections in a row (an error) or when the step falls to ``eps(t)``; there is
    no minimum step of 10 ulp and no evaluation cap. Because the step shrinks by at most 0.8
    per rejection and grows by at most 1.5, a right-hand side whose sign chatters (the
    listing's ``sign`` of a wheel speed crossing zero) is stepped through with small steps
    where scipy's factor-of-5 cuts drive its step to 10 ulp and stop.
``"rk4"``
    Classic fixed-step fourth-order Runge–Kutta, steps of at most ``h`` landing on every
    sample time and segment edge, with an accuracy guard: every ``check_every``-th step is
    repeated as two half steps (sharing the first stage) and the full step's local error is
    estimated by Richardson extrapolation, ``e ≈ (y_h − y_{h/2,h/2})·2⁴/(2⁴ − 1)`` (Hairer,
    Nørsett & Wanner, *Solving ODEs I*, §II.4). The largest such error (RMS over components
    of ``e / (atol + rtol·max(|y|, |y_new|))``) and the step it implies,
    ``h·ratio^(−1/5)``, are returned; :func:`integrate` raises :class:`StepTooLarge` (or
    warns) when the ratio exceeds 1. Beyond RK4's stability bound (``|λ h| > 2.785`` on the
    negative real axis) a smoothed sign does not blow up, it chatters in its band: the
    half-step solution then differs from the full step by the chatter's size, which the guard
    sees.
``"ros"``
    Adaptive Rosenbrock–W method ROS34PW2 (Rang & Angermann, BIT Numer. Math. 45 (2005)
    761–787, table of ROS34PW2): 4 stages, order 3 with an embedded order-2 solution,
    L-stable (``R(∞) = 0``) and stiffly accurate, and a *W*-method: it keeps order 3 with any
    approximation of the Jacobian, so a Jacobian on a subset of the states (the velocity
    states, where the friction smoothing makes the stiffness) is legitimate. One step,
    in Hairer & Wanner's form (*Solving ODEs II*, §IV.7, eq. 7.4'), with ``W = I − hγJ``::

        W k_i = h f(t + c_i h, y + Σ_{j<i} α_ij k_j) + h J Σ_{j<i} γ_ij k_j + h² γ_i ∂f/∂t
        y_new = y + Σ b_i k_i,     err = Σ (b_i − b̂_i) k_i,
        c_i = Σ_j α_ij,   γ_i = γ + Σ_j γ_ij.

    ``J`` is a forward-difference Jacobian of the columns ``jac_lo ≤ j < jac_hi`` (others
    zero), step ``√eps·max(|y_j|, 1)`` (or the model's own Jacobian function, :func:`bind`),
    refreshed every :data:`JAC_REUSE` accepted steps
    and after a rejection on a reused one (``"ros"``; every step in ``"ros_fixed"``);
    ``∂f/∂t`` by a
    forward difference in t. ``W`` is factored by Gaussian elimination with partial
    pivoting (:func:`lu_factor`) on the Jacobian's columns only: with ``T`` the columns
    ``[jac_lo, jac_hi)`` and ``S`` the others (``J[:, S] = 0``), row ``i`` of ``W x = b`` is
    ``x_i − hγ Σ_{j∈T} J_ij x_j = b_i``, so the rows in ``T`` close on ``x_T``,
    ``(I − hγJ_TT) x_T = b_T``, and ``x_S = b_S + hγ J_ST x_T`` follows (exact algebra: a
    5×5 factorisation instead of 10×10 for the ``slip`` model). Step control as ``"dp45"`` with the
    embedded order 2: factor ``0.9·err^(−1/3)`` in [0.2, 10]. Samples by cubic Hermite
    interpolation between ``(y, f)`` at the step's ends (``f(t_new, y_new)`` is the next
    step's first stage, so it is free).
``"ros_fixed"``
    The same ROS34PW2 step at a fixed step ``h`` (landing on samples and edges, as
    ``"rk4"``), its embedded estimate computed on every step at no extra cost; the largest
    error ratio and the step it implies (``h·ratio^(−1/3)``) are checked as for ``"rk4"``.

Every method integrates segment by segment between ``edges`` (schedule switches) and
restarts at each (adaptive methods choose a fresh initial step), as
:func:`skidsteer.simulate.simulate` does; samples are returned at the requested times.

Compiling (one source)
----------------------
:func:`bind` returns a method's kernel with ``deriv`` bound, either as plain Python or
compiled with ``numba.njit(cache=True)``. numba can take a jitted function as an *argument*
to a jitted function, but such kernels do not load from the disk cache: the cache key holds
the argument's dispatcher type, which is new in every process (measured with numba 0.61:
every process misses and appends a new cache entry). So :func:`bind` uses the pattern of
:mod:`skidsteer.backends.compiled`: the kernel's code object is cloned with the global name ``deriv``
bound to the compiled derivative, and the clone's qualified name (the cache key) carries the
derivative's name, a digest of this file and of the derivative's source file, and the
caller's ``key`` (for code the derivative calls in other files).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import math
import re
import types
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

OK, STALLED, NON_FINITE, TOO_SMALL = 0, 1, 2, 3
"""Kernel status codes: done; evaluation cap (or Octave's 5000 rejections) reached; a
non-finite derivative; the step fell below the smallest allowed."""

STATUS_NAMES = ("ok", "stalled", "non-finite", "step too small")

EVALS, STEPS, REJECTED, JACOBIANS, T_REACHED, ERR_RATIO, H_OK, CHECKED = range(8)
"""Indices into a kernel's ``stats`` array (float64, length :data:`N_STATS`): right-hand-side
evaluations, accepted steps, rejected steps, Jacobians, time reached, largest estimated
error ratio of a fixed-step method, the largest acceptable fixed step it implies, steps
checked by the guard."""
N_STATS = 8

METHODS = ("dp45", "ode45", "rk4", "ros", "ros_fixed")

JAC_REUSE = 10
"""Accepted ``"ros"`` steps between Jacobian refreshes (and after any rejection on a reused
one). ROS34PW2 is a W-method: it keeps order 3 with any Jacobian approximation, so a Jacobian
a few steps old costs accuracy only through the error estimate, which still controls the
step; refreshing it every step spends most evaluations on finite differences."""

EVALS_PER_UNIT_TIME = 100_000
"""Default evaluation cap per unit of integrated time (per simulated second): the cap of a
run scales with its length, ``cap = EVALS_PER_UNIT_TIME · (t_end − t0) + 10_000``."""

# ---- tableaus ------------------------------------------------------------------------------

# Dormand–Prince 5(4) as scipy.integrate.RK45 (C, A, B, E = b̂ − b with the FSAL stage, P)
_DP_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_DP_A = np.array([
    [0, 0, 0, 0, 0],
    [1 / 5, 0, 0, 0, 0],
    [3 / 40, 9 / 40, 0, 0, 0],
    [44 / 45, -56 / 15, 32 / 9, 0, 0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
_DP_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_DP_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_DP_P = np.array([
    [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0, 0, 0, 0],
    [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0, 127303824393 / 49829197408, -318862633887 / 49829197408,
     701980252875 / 199316789632],
    [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])
# Octave's runge_kutta_45_dorpri: the 4th-order x_est weights (c_prime, 7 stages) and
# runge_kutta_interpolate's Shampine mid-point weights (Lawrence & Shampine 1986)
_OCT_CPRIME = np.array([5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200,
                        187 / 2100, 1 / 40])
_OCT_UHALF = np.array([6025192743 / 30085553152, 0, 51252292925 / 65400821598,
                       -2691868925 / 45128329728, 187940372067 / 1594534317056,
                       -1776094331 / 19743644256, 11237099 / 235043384])

# ROS34PW2, Rang & Angermann (2005), Hairer–Wanner form (α, γ_ij below the diagonal)
_RW_GAMMA = 4.3586652150845900e-01
_RW_A = np.array([
    [0.0, 0.0, 0.0],
    [8.7173304301691801e-01, 0.0, 0.0],
    [8.4457060015369423e-01, -1.1299064236484185e-01, 0.0],
    [0.0, 0.0, 1.0]])
_RW_G = np.array([
    [0.0, 0.0, 0.0],
    [-8.7173304301691801e-01, 0.0, 0.0],
    [-9.0338057013044082e-01, 5.4180672388095326e-02, 0.0],
    [2.4212380706095346e-01, -1.2232505839045147e+00, 5.4526025533510214e-01]])
_RW_B = np.array([2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00,
                  4.3586652150845900e-01])
_RW_BHAT = np.array([3.7810903145819369e-01, -9.6042292212423178e-02, 0.5,
                     2.1793326075422950e-01])
_RW_C = np.array([0.0, _RW_A[1, 0], _RW_A[2, 0] + _RW_A[2, 1], 1.0])
_RW_GI = np.array([_RW_GAMMA, _RW_GAMMA + _RW_G[1, 0], _RW_GAMMA + _RW_G[2, 0] + _RW_G[2, 1],
                   _RW_GAMMA + _RW_G[3, 0] + _RW_G[3, 1] + _RW_G[3, 2]])

_SQRT_EPS = math.sqrt(np.finfo(float).eps)


def deriv(t, y, out, ctx):  # pragma: no cover - rebound by bind()
    """Placeholder for the model derivative; :func:`bind` rebinds this name in each kernel."""
    raise RuntimeError("integrate: kernels must be obtained through bind()")


# ---- helpers without the derivative ------------------------------------------------------

def rms_scaled(v, scale):
    """RMS of ``v / scale`` (scipy's error norm)."""
    s = 0.0
    for i in range(v.shape[0]):
        s += (v[i] / scale[i]) ** 2
    return math.sqrt(s / v.shape[0])


def lu_factor(a, piv):
    """LU factorisation of the square ``a`` in place, partial (row) pivoting.

    Doolittle elimination: after the call ``a`` holds ``L`` (unit diagonal, below) and ``U``;
    ``piv[k]`` is the row swapped with row ``k`` at step ``k``. Returns False when a pivot is
    exactly zero or not finite (singular matrix). Golub & Van Loan, *Matrix Computations*,
    algorithm 3.4.1.
    """
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if not (big > 0.0) or not math.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            m = a[i, k] * inv
            a[i, k] = m
            if m != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= m * a[k, j]
    return True


def lu_solve(a, piv, b):
    """Solve ``A x = b`` in place in ``b`` from :func:`lu_factor`'s ``a``, ``piv``."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= a[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= a[i, j] * b[j]
        b[i] = s / a[i, i]


def hermite(y0, f0, y1, f1, h, x, out, row):
    """Cubic Hermite value at ``t0 + x·h`` through ``(y0, f0)``, ``(y1, f1)`` into ``out[row]``."""
    h00 = (1 + 2 * x) * (1 - x) ** 2
    h10 = x * (1 - x) ** 2
    h01 = x * x * (3 - 2 * x)
    h11 = x * x * (x - 1)
    for i in range(y0.shape[0]):
        out[row, i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]


def first_sample(ts, t0, y, out):
    """Write ``y`` to every sample at or before ``t0``; returns the next sample's index."""
    j = 0
    while j < ts.shape[0] and ts[j] <= t0:
        out[j, :] = y
        j += 1
    return j


def spacing(t):
    """Distance from ``t`` to the next float above (Octave's ``eps(t)``)."""
    return abs(np.nextafter(t, np.inf) - t)


# ---- helpers calling the derivative (cloned per derivative by bind) ------------------------

def jacobian_fd(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp):
    """Forward-difference columns ``jlo ≤ j < jhi`` of ``∂f/∂y`` into ``jac`` (others zero).

    Column step ``δ_j = √eps·max(|y_j|, 1)`` (Dennis & Schnabel, *Numerical Methods for
    Unconstrained Optimization*, §5.4). Returns ``(ok, evaluations)``.
    """
    n = y.shape[0]
    jac[:, :] = 0.0
    ytmp[:] = y
    for j in range(jlo, jhi):
        d = _SQRT_EPS * max(abs(y[j]), 1.0)
        ytmp[j] = y[j] + d
        d = ytmp[j] - y[j]  # the step actually taken
        if not deriv(t, ytmp, ftmp, ctx):
            return False, j - jlo + 1
        for i in range(n):
            jac[i, j] = (ftmp[i] - f[i]) / d
        ytmp[j] = y[j]
    return True, jhi - jlo


jacobian = jacobian_fd
"""The Jacobian :func:`ros_prepare` calls: :func:`jacobian_fd` unless :func:`bind` is given a
model's own (same signature and result)."""


def ros_prepare(ctx, t, y, f, h_hint, jac, ft, jlo, jhi, autonomous, ytmp, ftmp):
    """Jacobian and ``∂f/∂t`` at ``(t, y)`` for ROS34PW2 (``∂f/∂t = 0`` without an evaluation
    where ``autonomous``). Returns ``(ok, evaluations)``."""
    ok, ev = jacobian(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp)
    if not ok:
        return False, ev
    if autonomous:
        ft[:] = 0.0
        return True, ev
    dt = _SQRT_EPS * max(abs(t), abs(h_hint), 1e-3)
    if not deriv(t + dt, y, ftmp, ctx):
        return False, ev + 1
    for i in range(y.shape[0]):
        ft[i] = (ftmp[i] - f[i]) / dt
    return True, ev + 1


def ros_step(ctx, t, y, f, h, jac, jlo, jhi, ft, w, piv, k, ytmp, acc, y_new, err):
    """One ROS34PW2 step of size ``h`` from ``(t, y)`` with ``f = f(t, y)``; ``jac`` is zero
    outside the columns ``jlo ≤ j < jhi``, so ``W`` is factored on those (module docstring).

    Writes the order-3 solution into ``y_new`` and the embedded difference into ``err``.
    Returns ``(status, evaluations)``: OK, NON_FINITE (a stage derivative), or TOO_SMALL when
    ``W = I − hγJ`` is singular (the caller shortens the step).
    """
    n = y.shape[0]
    nt = jhi - jlo
    hg = h * _RW_GAMMA
    wt = w[:nt, :nt]
    for i in range(nt):
        for j in range(nt):
            wt[i, j] = -hg * jac[jlo + i, jlo + j]
        wt[i, i] += 1.0
    if not lu_factor(wt, piv[:nt]):
        return TOO_SMALL, 0
    evals = 0
    for s in range(4):
        if s == 0:
            for i in range(n):
                k[0, i] = h * f[i] + h * h * _RW_GI[0] * ft[i]
        else:
            for i in range(n):
                a = y[i]
                g = 0.0
                for q in range(s):
                    a += _RW_A[s, q] * k[q, i]
                    g += _RW_G[s, q] * k[q, i]
                ytmp[i] = a
                acc[i] = g
            evals += 1
            if not deriv(t + _RW_C[s] * h, ytmp, k[s], ctx):
                return NON_FINITE, evals
            # J·acc column by column into y_new (free until the end): each row's sum in the
            # same order as a row's dot product, so the same numbers, but the rows' sums
            # are independent (body3d's 17×15: 0.34 against 0.62 µs a step, 2026-12-24)
            for i in range(n):
                y_new[i] = 0.0
            for q in range(jlo, jhi):
                aq = acc[q]
                for i in range(n):
                    y_new[i] += jac[i, q] * aq
            for i in range(n):
                k[s, i] = h * k[s, i] + h * y_new[i] + h * h * _RW_GI[s] * ft[i]
        ks = k[s]
        lu_solve(wt, piv[:nt], ks[jlo:jhi])
        for i in range(n):
            if i < jlo or i >= jhi:
                jx = 0.0
                for q in range(jlo, jhi):
                    jx += jac[i, q] * ks[q]
                ks[i] += hg * jx
    for i in range(n):
        a = y[i]
        e = 0.0
        for s in range(4):
            a += _RW_B[s] * k[s, i]
            e += (_RW_B[s] - _RW_BHAT[s]) * k[s, i]
        y_new[i] = a
        err[i] = e
        if not math.isfinite(a):
            return NON_FINITE, evals
    return OK, evals


def rk4_step(ctx, t, y, f0, h, k2, k3, k4, ytmp, y_new):
    """One classic RK4 step with ``f0 = f(t, y)`` given. Returns ``(ok, evaluations)``."""
    n = y.shape[0]
    for i in range(n):
        ytmp[i] = y[i] + 0.5 * h * f0[i]
    ok = deriv(t + 0.5 * h, ytmp, k2, ctx)
    for i in range(n):
        ytmp[i] = y[i] + 0.5 * h * k2[i]
    ok &= deriv(t + 0.5 * h, ytmp, k3, ctx)
    for i in range(n):
        ytmp[i] = y[i] + h * k3[i]
    ok &= deriv(t + h, ytmp, k4, ctx)
    for i in range(n):
        y_new[i] = y[i] + h / 6 * (f0[i] + 2 * k2[i] + 2 * k3[i] + k4[i])
    return ok, 3


# ---- kernels -------------------------------------------------------------------------------

def initial_step(ctx, t0, t1, y, f, rtol, atol, order, scale, ytmp, ftmp, stats):
    """scipy's ``select_initial_step`` for a method whose error estimate has order ``order``
    (``f = f(t0, y)`` given; one more evaluation, counted in ``stats``). Returns the step, or
    ``-1.0`` where that evaluation is not finite. ``scale``, ``ytmp``, ``ftmp``: work arrays."""
    n = y.shape[0]
    interval = t1 - t0
    for i in range(n):
        scale[i] = atol + abs(y[i]) * rtol
    d0, d1 = rms_scaled(y, scale), rms_scaled(f, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        ytmp[i] = y[i] + h0 * f[i]
    stats[EVALS] += 1
    if not deriv(t0 + h0, ytmp, ftmp, ctx):
        return -1.0
    for i in range(n):
        ftmp[i] -= f[i]
    d2 = rms_scaled(ftmp, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1 / (order + 1))
    return min(100 * h0, h1, interval)


def dp45(ctx, y0, edges, ts, out, stats, rtol, atol, max_evals):
    """Dormand–Prince 5(4) with scipy ``RK45``'s control, segment by segment.

    Parameters
    ----------
    ctx : the model's context tuple, passed to ``deriv``.
    y0 : (n,) initial state at ``edges[0]``.
    edges : (m + 1,) increasing segment edges (start, switch times, end).
    ts : (N,) increasing sample times in ``[edges[0], edges[-1]]``.
    out : (N, n) samples, written. stats : (:data:`N_STATS`,) float64, accumulated.
    rtol, atol : tolerances. max_evals : evaluation cap over the whole call.

    Returns
    -------
    status : :data:`OK`, :data:`STALLED`, :data:`NON_FINITE` or :data:`TOO_SMALL`.
    """
    n = y0.shape[0]
    y = y0.copy()
    f = np.empty(n)
    k = np.empty((7, n))
    ytmp = np.empty(n)
    y_new = np.empty(n)
    err = np.empty(n)
    scale = np.empty(n)
    j = first_sample(ts, edges[0], y, out)
    stats[T_REACHED] = edges[0]
    for seg in range(edges.shape[0] - 1):
        t0, t1 = edges[seg], edges[seg + 1]
        t = t0
        stats[EVALS] += 1
        if not deriv(t, y, f, ctx):
            return NON_FINITE
        # initial step: scipy.integrate._ivp.common.select_initial_step (error order 4)
        h_abs = initial_step(ctx, t0, t1, y, f, rtol, atol, 4, scale, ytmp, k[1], stats)
        if h_abs < 0.0:
            return NON_FINITE
        while t < t1:
            min_step = 10 * spacing(t)
            h_abs = max(h_abs, min_step)
            rejected = False
            while True:
                if h_abs < min_step:
                    return TOO_SMALL
                t_new = t + h_abs
                if t_new - t1 > 0:
                    t_new = t1
                h = t_new - t
                h_abs = abs(h)
                k[0] = f
                for s in range(1, 6):
                    for i in range(n):
                        a = 0.0
                        for q in range(s):
                            a += k[q, i] * _DP_A[s, q]
                        ytmp[i] = y[i] + a * h
                    if stats[EVALS] >= max_evals:
                        return STALLED
                    stats[EVALS] += 1
                    if not deriv(t + _DP_C[s] * h, ytmp, k[s], ctx):
                        return NON_FINITE
                for i in range(n):
                    a = 0.0
                    for q in range(6):
                        a += k[q, i] * _DP_B[q]
                    y_new[i] = y[i] + h * a
                if stats[EVALS] >= max_evals:
                    return STALLED
                stats[EVALS] += 1
                if not deriv(t + h, y_new, k[6], ctx):
                    return NON_FINITE
                for i in range(n):
                    scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                    a = 0.0
                    for q in range(7):
                        a += k[q, i] * _DP_E[q]
                    err[i] = a * h
                error_norm = rms_scaled(err, scale)
                if error_norm < 1:
                    if error_norm == 0:
                        factor = 10.0
                    else:
                        factor = min(10.0, 0.9 * error_norm ** -0.2)
                    if rejected:
                        factor = min(1.0, factor)
                    h_abs *= factor
                    break
                stats[REJECTED] += 1
                h_abs *= max(0.2, 0.9 * error_norm ** -0.2)
                rejected = True
            stats[STEPS] += 1
            # scipy's RkDenseOutput: y + h·K·P·[x, x², x³, x⁴]
            while j < ts.shape[0] and ts[j] <= t_new:
                x = (ts[j] - t) / h
                for i in range(n):
                    a = 0.0
                    for q in range(7):
                        a += k[q, i] * (_DP_P[q, 0] * x + _DP_P[q, 1] * x * x
                                        + _DP_P[q, 2] * x ** 3 + _DP_P[q, 3] * x ** 4)
                    out[j, i] = y[i] + h * a
                j += 1
            t = t_new
            y[:] = y_new
            f[:] = k[6]
            stats[T_REACHED] = t
    return OK


def ode45(ctx, y0, edges, ts, out, stats, rtol, atol, max_step, max_evals):
    """Dormand–Prince 5(4) under GNU Octave ``ode45``'s rules, segment by segment.

    Parameters as :func:`dp45`, plus ``max_step`` (Octave's ``MaxStep``; its default is
    ``0.1·|t_end − t0|`` of the whole ``ode45`` call, which :func:`integrate` applies).
    Octave's rejection limit (5000 in a row) returns :data:`STALLED`, as does ``max_evals``;
    a step at or below ``eps(t)`` returns :data:`TOO_SMALL` (Octave stops there with a
    warning).
    """
    n = y0.shape[0]
    y = y0.copy()
    f = np.empty(n)
    k = np.empty((7, n))
    ytmp = np.empty(n)
    y_new = np.empty(n)
    y_est = np.empty(n)
    u_half = np.empty(n)
    fac = 0.38 ** (1 / 6)
    j = first_sample(ts, edges[0], y, out)
    stats[T_REACHED] = edges[0]
    for seg in range(edges.shape[0] - 1):
        t0, t1 = edges[seg], edges[seg + 1]
        stats[EVALS] += 1
        if not deriv(t0, y, f, ctx):
            return NON_FINITE
        # starting_stepsize (order 5) with AbsRel_norm (infinity norm, max(atol, rtol·|x|))
        d0 = 0.0
        d1 = 0.0
        for i in range(n):
            d0 = max(d0, abs(y[i]) / max(atol, rtol * abs(y[i])))
            d1 = max(d1, abs(f[i]) / max(atol, rtol * abs(f[i])))
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * (d0 / d1)
        for i in range(n):
            ytmp[i] = y[i] + h0 * f[i]
        stats[EVALS] += 1
        if not deriv(t0 + h0, ytmp, k[1], ctx):
            return NON_FINITE
        d2 = 0.0
        for i in range(n):
            dd = k[1, i] - f[i]
            d2 = max(d2, abs(dd) / max(atol, rtol * abs(dd)))
        d2 /= h0
        if max(d1, d2) <= 1e-15:
            h1 = max(1e-6, h0 * 1e-3)
        else:
            h1 = (1e-2 / max(d1, d2)) ** (1 / 6)
        dt = min(100 * h0, h1, max_step)
        t_old = t0
        comp = 0.0
        ireject = 0
        while t_old < t1:
            # kahan (t_old, comp, dt): compensated time sum, updated on every attempt
            yk = dt - comp
            t_new = t_old + yk
            comp = (t_new - t_old) - yk
            k[0] = f
            for s in range(1, 6):
                for i in range(n):
                    a = 0.0
                    for q in range(s):
                        a += k[q, i] * _DP_A[s, q]
                    ytmp[i] = y[i] + a * dt
                if stats[EVALS] >= max_evals:
                    return STALLED
                stats[EVALS] += 1
                if not deriv(t_old + _DP_C[s] * dt, ytmp, k[s], ctx):
                    return NON_FINITE
            for i in range(n):
                a = 0.0
                for q in range(6):
                    a += k[q, i] * _DP_B[q]
                y_new[i] = y[i] + dt * a
            stats[EVALS] += 1
            if not deriv(t_old + dt, y_new, k[6], ctx):
                return NON_FINITE
            err = 0.0
            for i in range(n):
                a = 0.0
                for q in range(7):
                    a += k[q, i] * _OCT_CPRIME[q]
                y_est[i] = y[i] + dt * a
                sc = max(atol, rtol * max(abs(y_new[i]), abs(y[i])))
                err = max(err, abs(y_new[i] - y_est[i]) / sc)
            if err <= 1:
                ireject = 0
                stats[STEPS] += 1
                # runge_kutta_interpolate, order 5: Hermite quartic through u(t + dt/2)
                if j < ts.shape[0] and ts[j] <= t_new:
                    for i in range(n):
                        a = 0.0
                        for q in range(7):
                            a += k[q, i] * _OCT_UHALF[q]
                        u_half[i] = y[i] + 0.5 * dt * a
                while j < ts.shape[0] and ts[j] <= t_new:
                    s_ = (ts[j] - t_old) / (t_new - t_old)
                    s2, s3, s4 = s_ * s_, s_ ** 3, s_ ** 4
                    c0 = 1 - 11 * s2 + 18 * s3 - 8 * s4
                    c1 = s_ - 4 * s2 + 5 * s3 - 2 * s4
                    c2 = 16 * s2 - 32 * s3 + 16 * s4
                    c3 = -5 * s2 + 14 * s3 - 8 * s4
                    c4 = s2 - 3 * s3 + 2 * s4
                    for i in range(n):
                        out[j, i] = (c0 * y[i] + c1 * dt * k[0, i] + c2 * u_half[i]
                                     + c3 * y_new[i] + c4 * dt * k[6, i])
                    j += 1
                t_old = t_new
                y[:] = y_new
                f[:] = k[6]
                stats[T_REACHED] = t_old
            else:
                ireject += 1
                stats[REJECTED] += 1
                if ireject >= 5000:
                    return STALLED
            err += 2.220446049250313e-16
            dt *= min(1.5, max(0.8, fac * (1 / err) ** (1 / 6)))
            dt = min(dt, max_step)
            if t_old >= t1:
                break
            if t1 - t_old <= 4 * spacing(t1):
                # the Kahan sum ended within rounding of the edge: take it as reached
                t_old = t1
                break
            if not dt > spacing(t_old):
                return TOO_SMALL
            dt = min(dt, t1 - t_old)
        while j < ts.shape[0] and ts[j] <= t1:
            out[j, :] = y
            j += 1
    return OK


def rk4(ctx, y0, edges, ts, out, stats, h, rtol, atol, check_every):
    """Fixed-step RK4 (steps of at most ``h`` landing on samples and edges) with a guard.

    Every ``check_every``-th step (counting from the first of each segment) is also taken as
    two half steps; ``stats[ERR_RATIO]`` gets the largest Richardson estimate of a full step's
    local error against ``atol + rtol·max(|y|, |y_new|)`` (RMS over components) and
    ``stats[H_OK]`` the smallest ``h·ratio^(−1/5)`` over the checked steps.
    """
    n = y0.shape[0]
    y = y0.copy()
    f0 = np.empty(n)
    k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n)
    ytmp, y_new, y_mid, y_two = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    fm = np.empty(n)
    j = first_sample(ts, edges[0], y, out)
    stats[T_REACHED] = edges[0]
    for seg in range(edges.shape[0] - 1):
        t, t1 = edges[seg], edges[seg + 1]
        count = 0
        while t < t1:
            target = t1
            if j < ts.shape[0] and ts[j] < t1:
                target = ts[j]
            m = max(1, math.ceil((target - t) / h - 1e-9))
            hs = (target - t) / m
            for _ in range(m):
                stats[EVALS] += 1
                if not deriv(t, y, f0, ctx):
                    return NON_FINITE
                ok, ev = rk4_step(ctx, t, y, f0, hs, k2, k3, k4, ytmp, y_new)
                stats[EVALS] += ev
                if not ok:
                    return NON_FINITE
                if count % check_every == 0:
                    ok, ev = rk4_step(ctx, t, y, f0, 0.5 * hs, k2, k3, k4, ytmp, y_mid)
                    stats[EVALS] += ev + 1
                    ok &= deriv(t + 0.5 * hs, y_mid, fm, ctx)
                    if ok:
                        ok2, ev = rk4_step(ctx, t + 0.5 * hs, y_mid, fm, 0.5 * hs, k2, k3, k4,
                                           ytmp, y_two)
                        stats[EVALS] += ev
                        ok &= ok2
                    if not ok:
                        return NON_FINITE
                    s = 0.0
                    for i in range(n):
                        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
                        e = (y_new[i] - y_two[i]) * (16.0 / 15.0)
                        s += (e / sc) ** 2
                    ratio = math.sqrt(s / n)
                    stats[CHECKED] += 1
                    stats[ERR_RATIO] = max(stats[ERR_RATIO], ratio)
                    if ratio > 0:
                        h_ok = hs * ratio ** -0.2
                        stats[H_OK] = min(stats[H_OK], h_ok)
                count += 1
                stats[STEPS] += 1
                y[:] = y_new
                t = t + hs
            t = target  # land exactly on the sample or edge
            stats[T_REACHED] = t
            while j < ts.shape[0] and ts[j] <= t:
                out[j, :] = y
                j += 1
    return OK


def ros(ctx, y0, edges, ts, out, stats, rtol, atol, jac_lo, jac_hi, autonomous, max_evals):
    """Adaptive ROS34PW2 (see the module docstring), segment by segment.

    Parameters as :func:`dp45`, plus ``jac_lo``, ``jac_hi``: the state columns
    ``jac_lo ≤ j < jac_hi`` of the finite-difference Jacobian (the others are taken as zero),
    and ``autonomous``: the derivative does not depend on ``t`` inside a segment (a
    piecewise-constant schedule), so ``∂f/∂t = 0`` exactly and costs no evaluation.
    """
    n = y0.shape[0]
    y = y0.copy()
    f = np.empty(n)
    f_new = np.empty(n)
    jac = np.zeros((n, n))
    w = np.empty((n, n))
    piv = np.zeros(n, np.int64)
    k = np.empty((4, n))
    ft, ytmp, ftmp, acc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    y_new, err, scale = np.empty(n), np.empty(n), np.empty(n)
    j = first_sample(ts, edges[0], y, out)
    stats[T_REACHED] = edges[0]
    for seg in range(edges.shape[0] - 1):
        t0, t1 = edges[seg], edges[seg + 1]
        t = t0
        stats[EVALS] += 1
        if not deriv(t, y, f, ctx):
            return NON_FINITE
        # initial step: select_initial_step with the embedded order 2
        h_abs = initial_step(ctx, t0, t1, y, f, rtol, atol, 2, scale, ytmp, ftmp, stats)
        if h_abs < 0.0:
            return NON_FINITE
        fresh = True
        rejected = False
        since_jac = 0
        while t < t1:
            if fresh:
                if stats[EVALS] >= max_evals:
                    return STALLED
                ok, ev = ros_prepare(ctx, t, y, f, h_abs, jac, ft, jac_lo, jac_hi, autonomous,
                                     ytmp, ftmp)
                stats[EVALS] += ev
                stats[JACOBIANS] += 1
                if not ok:
                    return NON_FINITE
                fresh = False
                since_jac = 0
            if h_abs < 10 * spacing(t):
                return TOO_SMALL
            t_new = t + h_abs
            if t_new - t1 > 0:
                t_new = t1
            h = t_new - t
            if stats[EVALS] >= max_evals:
                return STALLED
            status, ev = ros_step(ctx, t, y, f, h, jac, jac_lo, jac_hi, ft, w, piv, k, ytmp, acc,
                                  y_new, err)
            stats[EVALS] += ev
            error_norm = math.inf
            if status == OK:
                for i in range(n):
                    scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                error_norm = rms_scaled(err, scale)
            if error_norm < 1:
                stats[EVALS] += 1
                if not deriv(t_new, y_new, f_new, ctx):
                    return NON_FINITE
                stats[STEPS] += 1
                while j < ts.shape[0] and ts[j] <= t_new:
                    hermite(y, f, y_new, f_new, h, (ts[j] - t) / h, out, j)
                    j += 1
                factor = 10.0 if error_norm == 0 else min(10.0, 0.9 * error_norm ** (-1 / 3))
                if rejected:
                    factor = min(1.0, factor)
                rejected = False
                h_abs = h * factor
                t = t_new
                y[:] = y_new
                f[:] = f_new
                since_jac += 1
                fresh = since_jac >= JAC_REUSE
                stats[T_REACHED] = t
            else:
                stats[REJECTED] += 1
                rejected = True
                fresh = since_jac > 0  # a rejection on a reused Jacobian: refresh it
                if math.isfinite(error_norm):
                    h_abs = h * max(0.2, 0.9 * error_norm ** (-1 / 3))
                else:
                    h_abs = 0.25 * h  # singular W or a non-finite stage: shorten and retry
    return OK


def ros_fixed(ctx, y0, edges, ts, out, stats, h, rtol, atol, jac_lo, jac_hi, autonomous):
    """Fixed-step ROS34PW2 (steps of at most ``h`` landing on samples and edges) with a guard;
    ``jac_lo``, ``jac_hi``, ``autonomous`` as :func:`ros`.

    The embedded estimate of every step gives ``stats[ERR_RATIO]`` (largest RMS of
    ``err / (atol + rtol·max(|y|, |y_new|))``) and ``stats[H_OK]`` (smallest
    ``h·ratio^(−1/3)``). A singular ``W`` returns :data:`TOO_SMALL`.
    """
    n = y0.shape[0]
    y = y0.copy()
    f = np.empty(n)
    jac = np.zeros((n, n))
    w = np.empty((n, n))
    piv = np.zeros(n, np.int64)
    k = np.empty((4, n))
    ft, ytmp, ftmp, acc = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    y_new, err = np.empty(n), np.empty(n)
    j = first_sample(ts, edges[0], y, out)
    stats[T_REACHED] = edges[0]
    for seg in range(edges.shape[0] - 1):
        t, t1 = edges[seg], edges[seg + 1]
        while t < t1:
            target = t1
            if j < ts.shape[0] and ts[j] < t1:
                target = ts[j]
            m = max(1, math.ceil((target - t) / h - 1e-9))
            hs = (target - t) / m
            for _ in range(m):
                stats[EVALS] += 1
                if not deriv(t, y, f, ctx):
                    return NON_FINITE
                ok, ev = ros_prepare(ctx, t, y, f, hs, jac, ft, jac_lo, jac_hi, autonomous,
                                     ytmp, ftmp)
                stats[EVALS] += ev
                stats[JACOBIANS] += 1
                if not ok:
                    return NON_FINITE
                status, ev = ros_step(ctx, t, y, f, hs, jac, jac_lo, jac_hi, ft, w, piv, k, ytmp,
                                      acc, y_new, err)
                stats[EVALS] += ev
                if status != OK:
                    return status
                s = 0.0
                for i in range(n):
                    sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
                    s += (err[i] / sc) ** 2
                ratio = math.sqrt(s / n)
                stats[CHECKED] += 1
                stats[ERR_RATIO] = max(stats[ERR_RATIO], ratio)
                if ratio > 0:
                    h_ok = hs * ratio ** (-1 / 3)
                    stats[H_OK] = min(stats[H_OK], h_ok)
                stats[STEPS] += 1
                y[:] = y_new
                t = t + hs
            t = target
            stats[T_REACHED] = t
            while j < ts.shape[0] and ts[j] <= t:
                out[j, :] = y
                j += 1
    return OK


# ---- binding and the Python entry point ------------------------------------------------------

_KERNELS = {"dp45": dp45, "ode45": ode45, "rk4": rk4, "ros": ros, "ros_fixed": ros_fixed}
_PLAIN_HELPERS = (rms_scaled, lu_factor, lu_solve, hermite, first_sample, spacing)
_DERIV_HELPERS = (initial_step, jacobian_fd, ros_prepare, ros_step, rk4_step)
"""Helpers that call ``deriv`` (cloned per derivative, callees first) and those that do not."""


NJIT_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}
"""How every kernel is compiled (``numba.njit(**NJIT_OPTIONS)``, here and in
:mod:`skidsteer.backends.compiled`): cached on disk; releasing the GIL, so threads run kernels
in parallel; and with IEEE division (``error_model="numpy"``: ``x/0`` is ±inf or NaN, which
every derivative's finiteness check turns into the solver's non-finite status) instead of
numba's default, which tests every division for a zero divisor to raise Python's
``ZeroDivisionError``. Those tests cost a sixth of a ``slip`` run's integration (the
``curve`` run's ROS34PW2 kernel, best of 60 calls, old and new code interleaved on one machine,
2026-12-17: 2.52 → 2.12 ms)."""


def _numba():  # pragma: no mutate block (compiled path: docs/testing.md)
    try:
        import numba
    except ImportError as e:
        raise ImportError("compiled integrators need numba: pip install 'skidsteer[fast]'") from e
    return numba


def _file_digest(path) -> str:  # pragma: no mutate block (compiled path: docs/testing.md)
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:10]
    except (OSError, TypeError):
        return "nofile"


@functools.cache
def _plain_compiled() -> dict:  # pragma: no mutate block (compiled path: docs/testing.md)
    nb = _numba()
    return {fn.__name__: nb.njit(**NJIT_OPTIONS)(fn) for fn in _PLAIN_HELPERS}


def _clone(fn, g, qualname):
    clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__module__ = fn.__module__
    clone.__qualname__ = qualname
    clone.__doc__ = fn.__doc__
    return clone


_bound: dict = {}


def bind(method: str, deriv_fn, *, compiled: bool = False, key: str = "", jacobian=None):
    """The kernel of ``method`` with the model derivative ``deriv_fn`` bound.

    Parameters
    ----------
    method : one of :data:`METHODS`.
    deriv_fn : ``deriv(t, y, out, ctx) -> bool``, a plain function or a ``numba.njit``
        dispatcher. With ``compiled=True`` a plain function is compiled here (its globals must
        be numba-compatible).
    compiled : return the ``numba.njit(**NJIT_OPTIONS)`` kernel (else plain Python).
    key : extra text for the disk-cache key, e.g. a digest of the files the derivative calls
        (a change there must recompile the kernel; numba itself only watches this file).
    jacobian : ``"ros"``/``"ros_fixed"``: the model's own Jacobian of ``deriv_fn``,
        ``jacobian(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp) -> (ok, evaluations)`` as
        :func:`jacobian_fd` (columns ``jlo ≤ j < jhi`` into ``jac``, the others zero;
        ``ytmp``, ``ftmp`` work arrays), compiled with ``deriv_fn`` (a dispatcher) or plain;
        default :func:`jacobian_fd`.

    Returns
    -------
    The kernel, called as documented for :func:`dp45`, :func:`ode45`, :func:`rk4`,
    :func:`ros`, :func:`ros_fixed` (``kernel(ctx, y0, edges, ts, out, stats, ...)``); it can
    be called from other compiled code, and it releases the GIL (``nogil``), so threads run
    it in parallel (:mod:`skidsteer.batch`).
    """
    if method not in _KERNELS:
        raise ValueError(f"method = {method!r}: must be one of {list(METHODS)}")
    ident = (method, id(deriv_fn), compiled, key, id(jacobian))
    if ident in _bound:
        return _bound[ident][0]
    py = getattr(deriv_fn, "py_func", deriv_fn)
    if jacobian is not None:  # its name and source file join the cache key
        jpy = getattr(jacobian, "py_func", jacobian)
        src_j = _file_digest(inspect.getsourcefile(jpy))
        key = f"{key}{jpy.__module__}.{jpy.__qualname__}{src_j}"
    if compiled:
        # pragma: no mutate block (compiled path: docs/testing.md, "Mutation testing")
        nb = _numba()
        dfn = deriv_fn if hasattr(deriv_fn, "py_func") else nb.njit(**NJIT_OPTIONS)(deriv_fn)
        src = inspect.getsourcefile(py) if hasattr(py, "__code__") else None
        tag = re.sub(r"\W", "_", f"{py.__module__}_{py.__qualname__}")
        digest = hashlib.sha256(
            f"{_file_digest(__file__)}{_file_digest(src)}{key}".encode()).hexdigest()[:12]
        g = dict(dp45.__globals__)
        g.update(_plain_compiled())
        g["deriv"] = dfn
        for fn in (*_DERIV_HELPERS, _KERNELS[method]):
            c = nb.njit(**NJIT_OPTIONS)(
                _clone(fn, dict(g), f"{fn.__name__}__{tag}_{digest}"))
            g[fn.__name__] = c
            if fn is jacobian_fd:
                g["jacobian"] = c if jacobian is None else (
                    jacobian if hasattr(jacobian, "py_func") else nb.njit(**NJIT_OPTIONS)(
                        jacobian))
        kernel = g[_KERNELS[method].__name__]
    else:
        g = dict(dp45.__globals__)
        g["deriv"] = deriv_fn
        for fn in (*_DERIV_HELPERS, _KERNELS[method]):
            g[fn.__name__] = _clone(fn, g, fn.__qualname__)
            if fn is jacobian_fd:
                g["jacobian"] = g[fn.__name__] if jacobian is None else jacobian
        kernel = g[_KERNELS[method].__name__]
    _bound[ident] = (kernel, deriv_fn, jacobian)  # hold both so their ids stay unique
    return kernel


class IntegrationError(RuntimeError):
    """An integration did not reach its end (stalled, non-finite, step too small)."""


class StepTooLarge(IntegrationError):
    """A fixed step's estimated local error exceeds the tolerances.

    Attributes
    ----------
    error_ratio : largest estimated local error over the tolerance (> 1).
    max_step : the largest step the estimate accepts, ``h·ratio^(−1/p)`` (the asymptotic
        error law; extrapolated from a step far beyond the bound it is optimistic, so
        re-check at the step it gives).
    """

    def __init__(self, message: str, error_ratio: float, max_step: float):
        super().__init__(message)
        self.error_ratio, self.max_step = error_ratio, max_step


class StepTooLargeWarning(UserWarning):
    """As :class:`StepTooLarge`, issued with ``on_inaccurate="warn"``."""


class Solution(NamedTuple):
    """Result of :func:`integrate`.

    Attributes
    ----------
    t : (N,) sample times. y : (N, n) states at ``t``.
    status : :data:`OK` (others raise unless ``check=False``).
    evaluations, steps, rejected, jacobians : counts.
    t_reached : time the integration reached.
    error_ratio : fixed-step methods: largest estimated local error over the tolerance
        (``nan`` for adaptive methods). max_step : the largest fixed step that estimate
        accepts (``nan`` for adaptive methods or when no error was seen).
    """

    t: np.ndarray
    y: np.ndarray
    status: int
    evaluations: int
    steps: int
    rejected: int
    jacobians: int
    t_reached: float
    error_ratio: float
    max_step: float


_ORDER = {"rk4": 5, "ros_fixed": 3}
"""Power of ``h`` in each fixed-step method's local error estimate."""


def integrate(deriv_fn, ctx, y0, t, *, edges=None, method: str = "dp45",
              rtol: float = 1e-6, atol: float = 1e-9, h: float | None = None,
              max_step: float | None = None, max_evals: int | None = None,
              jac_range: tuple[int, int] | None = None, autonomous: bool = False,
              check_every: int = 8,
              on_inaccurate: str = "raise", compiled: bool = False, key: str = "",
              check: bool = True, jacobian=None) -> Solution:
    """Integrate ``dy/dt = f(t, y)`` and return samples at the times ``t``.

    Parameters
    ----------
    deriv_fn : ``deriv(t, y, out, ctx) -> bool`` (see the module docstring).
    ctx : tuple passed to ``deriv_fn``.
    y0 : (n,) initial state at ``t[0]`` (or ``edges[0]``).
    t : (N,) increasing sample times.
    edges : segment edges (increasing, from ``t[0]`` to ``t[-1]``, schedule switches
        between); default ``[t[0], t[-1]]``. No step straddles an edge and adaptive methods
        restart at each.
    method : one of :data:`METHODS`.
    rtol, atol : tolerances; for the fixed-step methods they set the accuracy guard.
    h : fixed step (``"rk4"``, ``"ros_fixed"``).
    max_step : ``"ode45"`` only: Octave's ``MaxStep``, default ``0.1·(t_end − t0)``.
    max_evals : evaluation cap, default ``EVALS_PER_UNIT_TIME·(t_end − t0) + 10_000``.
    jac_range : ``(lo, hi)``: Jacobian columns for ``"ros"``/``"ros_fixed"``, default all.
    autonomous : ``"ros"``/``"ros_fixed"``: ``deriv_fn`` does not depend on ``t`` between
        edges, so ``∂f/∂t`` is taken as exactly zero (one evaluation fewer per Jacobian).
    check_every : ``"rk4"``: guard every this many steps (≥ 1); each check costs 7 extra
        evaluations (``1/check_every·7/4`` of the run).
    on_inaccurate : ``"raise"`` (:class:`StepTooLarge`) or ``"warn"``
        (:class:`StepTooLargeWarning`) when a fixed step fails the guard.
    compiled : run the numba kernel (:func:`bind`).
    key : cache key text for :func:`bind`.
    check : raise :class:`IntegrationError` unless the status is :data:`OK`.
    jacobian : ``"ros"``/``"ros_fixed"``: the model's own Jacobian function (:func:`bind`);
        default finite differences (:func:`jacobian_fd`).

    Returns
    -------
    Solution
    """
    if method not in _KERNELS:
        raise ValueError(f"method = {method!r}: must be one of {list(METHODS)}")
    ts = np.ascontiguousarray(t, dtype=float)
    y0 = np.ascontiguousarray(y0, dtype=float)
    if ts.ndim != 1 or ts.size < 2 or np.any(np.diff(ts) < 0) or not np.all(np.isfinite(ts)):
        raise ValueError(f"t: {ts.size} times: must be at least 2, finite and increasing")
    ed = (np.array([ts[0], ts[-1]]) if edges is None
          else np.ascontiguousarray(edges, dtype=float))
    if (ed.ndim != 1 or ed.size < 2 or np.any(np.diff(ed) <= 0) or ed[0] > ts[0]
            or ed[-1] < ts[-1]):
        raise ValueError(f"edges = {ed.tolist()}: must increase strictly and span the "
                         f"sample times [{ts[0]:g}, {ts[-1]:g}]")
    for name, val in (("rtol", rtol), ("atol", atol)):
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"{name} = {val!r}: must be positive and finite")
    n = y0.size
    span = float(ed[-1] - ed[0])
    cap = float(EVALS_PER_UNIT_TIME * span + 10_000 if max_evals is None else max_evals)
    lo, hi = (0, n) if jac_range is None else (int(jac_range[0]), int(jac_range[1]))
    if not 0 <= lo < hi <= n:
        raise ValueError(f"jac_range = {jac_range!r}: must satisfy 0 <= lo < hi <= {n}")
    if on_inaccurate not in ("raise", "warn"):
        raise ValueError(f"on_inaccurate = {on_inaccurate!r}: must be 'raise' or 'warn'")
    fixed = method in _ORDER
    if fixed and not (h is not None and math.isfinite(h) and h > 0):
        raise ValueError(f"h = {h!r}: method {method!r} needs a positive finite step")
    if method == "rk4" and not (isinstance(check_every, int) and check_every >= 1):
        raise ValueError(f"check_every = {check_every!r}: must be an integer >= 1")
    kernel = bind(method, deriv_fn, compiled=compiled, key=key, jacobian=jacobian)
    out = np.full((ts.size, n), np.nan)
    stats = np.zeros(N_STATS)
    stats[H_OK] = math.inf
    rt, at = float(rtol), float(atol)
    if method == "dp45":
        status = kernel(ctx, y0, ed, ts, out, stats, rt, at, cap)
    elif method == "ode45":
        ms = 0.1 * span if max_step is None else float(max_step)
        status = kernel(ctx, y0, ed, ts, out, stats, rt, at, ms, cap)
    elif method == "ros":
        status = kernel(ctx, y0, ed, ts, out, stats, rt, at, lo, hi, bool(autonomous), cap)
    elif method == "rk4":
        status = kernel(ctx, y0, ed, ts, out, stats, float(h), rt, at, int(check_every))
    else:
        status = kernel(ctx, y0, ed, ts, out, stats, float(h), rt, at, lo, hi, bool(autonomous))
    status = int(status)
    sol = Solution(t=ts, y=out, status=status, evaluations=int(stats[EVALS]),
                   steps=int(stats[STEPS]), rejected=int(stats[REJECTED]),
                   jacobians=int(stats[JACOBIANS]), t_reached=float(stats[T_REACHED]),
                   error_ratio=float(stats[ERR_RATIO]) if fixed else math.nan,
                   max_step=(float(stats[H_OK]) if fixed and math.isfinite(stats[H_OK])
                             else math.nan))
    if check and status != OK:
        raise IntegrationError(
            f"{method}: {STATUS_NAMES[status]} at t = {sol.t_reached:.6g} of {ed[-1]:g} "
            f"after {sol.evaluations} evaluations ({sol.steps} steps, {sol.rejected} "
            f"rejected; cap {cap:.0f})")
    if fixed and sol.error_ratio > 1:
        msg = (f"{method}: step h = {h:g} is beyond the accuracy bound: estimated local error "
               f"{sol.error_ratio:.3g} × the tolerance (rtol = {rtol:g}, atol = {atol:g}); "
               f"the largest acceptable step is about {sol.max_step:.3g}")
        if on_inaccurate == "raise":
            raise StepTooLarge(msg, sol.error_ratio, sol.max_step)
        warnings.warn(msg, StepTooLargeWarning, stacklevel=2)
    return sol
