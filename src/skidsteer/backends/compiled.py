"""The compiled backend: any model's own ``rhs``, compiled with numba, under compiled integrators.

Nothing here restates the physics. :func:`jit` compiles a plain-Python function with
``numba.njit`` after rebinding the physics functions it calls (:data:`PHYSICS`, the
friction laws, drive, loads, contact mechanics and the listing's helpers) to their compiled
versions, so the kernel is the reference model's own code; the model derivative
:func:`derivative` (schedule lookup + the model's ``rhs``) is compiled once per model and bound
into the integrators of :mod:`skidsteer.integrate` (:func:`skidsteer.integrate.bind`):

* ``"RK45"``: Dormand–Prince 5(4) with scipy's RK45 control step for step (``dp45``);
* ``"ode45"``: the same pair under GNU Octave's ode45 rules (the thesis listing as it ran);
* ``"ROS"``: the adaptive Rosenbrock–W method ROS34PW2 (stiff-aware);
* ``"RK4"``: fixed-step RK4 with an accuracy guard that refuses a step too large for the
  tolerances (:class:`skidsteer.integrate.StepTooLarge`) instead of returning a silently
  wrong run.

numba is an optional extra (``pip install "skidsteer[fast]"``). Compiled code is cached on
disk; the cache key includes a digest of every physics source file, so editing a helper in
another module (which numba's own cache would not notice) recompiles.
"""

from __future__ import annotations

import functools
import hashlib
import math
import threading
import types
from pathlib import Path

import numpy as np

from .. import integrate as _integrate
from ..models import body3d as _body3d
from ..models import thesis_listing as _listing
from ..physics import contact as _contact
from ..physics import drive as _drive
from ..physics import friction as _friction
from ..physics import loads as _loads
from ..physics.contact import MODE_CODES
from ..physics.drive import PiecewiseTorque, SampledTorque
from ..physics.terrain import kernel as _terrain
from ..vehicle import ParameterError
from . import SimulationError, evaluation_cap
from .common import build_trajectory, sample_times, segment_edges

PHYSICS = (
    (_friction, ("_norm", "smooth_sign", "friction_circle", "anisotropic", "shear_saturation",
                 "shear_displacement")),
    (_drive, ("envelope_clip", "motor_side_torque", "pi_speed_torque")),
    (_loads, ("wheel_loads", "clip_liftoff")),
    (_contact, ("unit_force", "drive_torque", "tread_relaxation", "dig_rate",
                "dig_lateral_limit", "dug_in_lateral",
                "_side_force", "_balance",
                "_side_rim_speed",
                "_contact_ok", "_shares", "_feasible", "_powers", "_decay_rate",
                "_lateral_at_limit", "_band_weight", "_mix9",
                "_mix22",
                "_rolling_range", "_lateral_box", "_stick_free", "_solve3", "_stick_prescribed", "_load_step", "dynamics")),
    (_listing, ("_sign", "_mdiv", "sind", "cosd", "diffa1a12")),
    (_terrain, _terrain.KERNEL_FUNCTIONS),
    (_body3d, ("rotation", "profile_point", "nearest_point", "local_minimum",
                "wheel_contacts", "wheel_search", "normal_force", "wheel", "load_ratio", "foot",
                "edge_margin", "rhs_contacts")),
)
"""Physics functions compiled, callees first, by module."""

INLINE = frozenset({"keys_weights", "bicubic", "friction_factor", "surface", "profile_point",
                    "nearest_point", "wheel_contacts", "wheel_search", "normal_force", "wheel",
                    "rhs_contacts"})
"""Physics functions numba inlines into their callers (``inline="always"``, at its IR level):
the contact search's chain, wheel → candidates → nearest point → profile point → terrain
kernel, four wheels an evaluation, each call passing a terrain grid of 20 fields. Inlined,
``body3d``'s derivative costs 1.06–1.14 µs a call on the plane and 1.19–1.29 µs on a flat
heightmap instead of 1.56 and 1.73 µs (2026-12-24, ``benchmarks/bench_body3d.py cost``'s
sweep, repeated runs), at 2.9 times the cold compile of its kernels (27 → 79 s of CPU, once
per source change: the disk cache keeps them). Part of the chain is not enough: the terrain
kernel and the profile point alone give 1.66 µs (47 s), the candidates and the nearest point
alone 1.55 µs (30 s). The wheel itself (2026-12-24) is inlined once: ``body3d.rhs`` calls it
from a loop over the four wheels (one call site; four inlined copies had not finished
compiling after 6 min of CPU), 1.225 → 1.024 µs a call on the straight run's states and
1.497 → 1.310 µs on the incline's (docs/notes/2026-12-24-body3d-derivative-inlining.md).
``rhs_contacts`` (``rhs``'s body, its contact search optional: :func:`jacobian_contacts`) and
``wheel_search`` (one wheel's search, split from ``wheel``) are inlined too, each at its one
call site; every output stays bit-identical (2026-12-24)."""

METHODS = {"RK45": "dp45", "ode45": "ode45", "ROS": "ros", "RK4": "rk4"}
"""Methods of this backend and the :mod:`skidsteer.integrate` kernel each runs."""


def _numba():
    try:
        import numba
    except ImportError as e:
        raise ImportError("backend 'compiled' needs numba: pip install 'skidsteer[fast]'") from e
    return numba


@functools.cache
def digest() -> str:
    """Digest of every source file the compiled kernels are built from (the cache key)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in ("physics/friction.py", "physics/drive.py", "physics/loads.py",
                "physics/contact.py", "integrate.py", "models/coulomb.py", "models/slip.py",
                "models/thesis_listing.py", "models/body3d.py", "physics/terrain/kernel.py",
                "backends/compiled.py"):
        h.update((root / rel).read_bytes())
    return h.hexdigest()[:12]


_compiled: dict[str, object] = {}


def jit(fn, extra: dict | None = None, name: str | None = None, inline: bool = False):
    """``numba.njit`` of ``fn`` (:data:`skidsteer.integrate.NJIT_OPTIONS`) with the physics
    functions it calls compiled.

    Parameters
    ----------
    fn : a plain-Python function whose globals name :data:`PHYSICS` functions.
    extra : further global names to bind in the clone (e.g. a model's compiled ``rhs``).
    name : cache name of the clone (default ``fn``'s); must be unique per ``extra``.
    inline : numba inlines the clone into its callers (``inline="always"``).
    """
    nb = _numba()
    if not _compiled:
        for module, names in PHYSICS:
            for n in names:
                _compiled[n] = _clone_and_jit(nb, getattr(module, n), {}, n, n in INLINE)
    return _clone_and_jit(nb, fn, extra or {}, name or fn.__name__, inline)


def _clone_and_jit(nb, fn, extra, name, inline=False):
    g = dict(fn.__globals__)
    g.update(_compiled)
    g.update(extra)
    clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__module__ = fn.__module__
    clone.__qualname__ = f"{name}_{digest()}"
    if inline:
        return nb.njit(inline="always", **_integrate.NJIT_OPTIONS)(clone)
    return nb.njit(**_integrate.NJIT_OPTIONS)(clone)


# ---- kernels (compiled by jit(); plain Python otherwise) -----------------------------------

def model_rhs(y, cmd_left, cmd_right, mode, p):  # pragma: no cover - rebound per model
    """Placeholder for the model's ``rhs``; :func:`kernels` binds this name per model."""
    raise NotImplementedError


def model_rhs_contacts(y, cmd_left, cmd_right, mode, p, found, search):  # pragma: no cover
    """Placeholder for a model's ``rhs_contacts``; :func:`kernels` binds it (and the two
    names below) where the model has one."""
    raise NotImplementedError


model_moves_contacts: tuple = ()
"""Per state: whether the model's contact search reads it (``contact_states``)."""
model_no_contacts: tuple = ()
"""The model's ``NO_CONTACTS`` (``rhs_contacts``'s ``found`` where it searches)."""


def command_at(t, times, left, right, linear):
    """Commanded side values at ``t``: piecewise constant (``times[k] ≤ t``) or linear."""
    n = times.shape[0]
    if linear:
        if t <= times[0]:
            return left[0], right[0]
        if t >= times[n - 1]:
            return left[n - 1], right[n - 1]
        k = 0
        while times[k + 1] <= t:
            k += 1
        f = (t - times[k]) / (times[k + 1] - times[k])
        return left[k] + f * (left[k + 1] - left[k]), right[k] + f * (right[k + 1] - right[k])
    k = 0
    while k + 1 < n and times[k + 1] <= t:
        k += 1
    return left[k], right[k]


def derivative(t, y, out, ctx):
    """The integrators' ``deriv(t, y, out, ctx)``: ``ctx = (times, left, right, linear, mode,
    p)``; writes the model's ``ẏ`` into ``out``, False where a component is not finite, or
    where ``y`` or ``out`` is not the model's length (compiled code does not check bounds:
    a wrong length would write past the array)."""
    times, left, right, linear, mode, p = ctx
    cl, cr = command_at(t, times, left, right, linear)
    xd = model_rhs(y, cl, cr, mode, p)[0]
    if y.shape[0] != len(xd) or out.shape[0] != len(xd):
        return False
    ok = True
    for i in range(len(xd)):
        out[i] = xd[i]
        if not math.isfinite(xd[i]):
            ok = False
    return ok


def jacobian_contacts(ctx, t, y, f, jac, jlo, jhi, ytmp, ftmp):
    """The Rosenbrock method's Jacobian of :func:`derivative` for a model whose
    ``rhs_contacts(y, cmd_left, cmd_right, mode, p, found, search)`` can take its contact
    search's result ``found`` instead of searching (:mod:`skidsteer.models.body3d`): the
    forward differences of :func:`skidsteer.integrate.jacobian_fd`, the same steps and the
    same numbers bit for bit, with the columns of the states the search does not read (not in
    the model's ``contact_states``: the velocities, the rates, the wheel spins) on the search
    at ``y``, done once first. Same signature and result as ``jacobian_fd``; every right-hand
    side it evaluates counts, the first (at ``y``, for its search) too."""
    times, left, right, linear, mode, p = ctx
    cl, cr = command_at(t, times, left, right, linear)
    n = y.shape[0]
    jac[:, :] = 0.0
    ytmp[:] = y
    found = model_no_contacts
    for j in range(jlo - 1, jhi):  # jlo − 1: y itself, for its contacts
        d = 1.0
        if j >= jlo:
            d = _integrate._SQRT_EPS * max(abs(y[j]), 1.0)
            ytmp[j] = y[j] + d
            d = ytmp[j] - y[j]  # the step actually taken
        search = j < jlo or model_moves_contacts[j]
        xd, _out, got = model_rhs_contacts(ytmp, cl, cr, mode, p, found, search)
        if n != len(xd):
            return False, j - jlo + 2
        if j < jlo:
            found = got
            continue
        for i in range(n):
            if not math.isfinite(xd[i]):
                return False, j - jlo + 2
            jac[i, j] = (xd[i] - f[i]) / d
        ytmp[j] = y[j]
    return True, jhi - jlo + 1


def outputs_along(ts, states, ctx, out):
    """Model outputs at every sample (rows of ``states`` at times ``ts``) into ``out``."""
    times, left, right, linear, mode, p = ctx
    for j in range(states.shape[0]):
        cl, cr = command_at(ts[j], times, left, right, linear)
        o = model_rhs(states[j], cl, cr, mode, p)[1]
        for i in range(len(o)):
            out[j, i] = o[i]


@functools.cache
def kernels(model) -> types.SimpleNamespace:
    """The compiled derivative and output kernel of ``model`` (compiled or loaded from the
    disk cache on first use). The derivative calls its own clone of the model's ``rhs``,
    inlined (no call passing the parameters; the outputs it does not read can go): body3d's
    1.012 → 0.921 µs a call on the straight run's states, 1.294 → 1.175 µs on the incline's,
    slip's 0.36–0.38 µs unchanged (2026-12-24); so does the output kernel (2026-12-24:
    body3d's 0.49 → 0.40 ms over the incline's 401 samples, slip's 0.16 → 0.11 ms). A model
    with ``rhs_contacts`` also gets :func:`jacobian_contacts` (``jacobian``; else None: finite
    differences)."""
    tag = model.name.replace("-", "_")
    rhs = jit(model.rhs, name=f"rhs_{tag}")
    bound = {"model_rhs": rhs, "command_at": _command_at()}
    ns = types.SimpleNamespace()
    inlined = jit(model.rhs, name=f"rhs_inline_{tag}", inline=True)
    ns.derivative = jit(derivative, {**bound, "model_rhs": inlined}, name=f"derivative_{tag}")
    ns.outputs_along = jit(outputs_along, {**bound, "model_rhs": inlined},
                           name=f"outputs_{tag}")
    ns.rhs = rhs
    ns.jacobian = None
    if hasattr(model, "rhs_contacts"):
        moves = tuple(s in model.contact_states for s in model.state_names)
        ns.jacobian = jit(jacobian_contacts, {
            "command_at": bound["command_at"], "model_moves_contacts": moves,
            "model_no_contacts": model.NO_CONTACTS,
            "model_rhs_contacts": jit(model.rhs_contacts, name=f"rhs_contacts_{tag}",
                                      inline=True)}, name=f"jacobian_{tag}")
    return ns


@functools.cache
def _command_at():
    return jit(command_at)


def integrator(model, method: str):
    """The compiled :mod:`skidsteer.integrate` kernel of ``method`` for ``model``."""
    k = kernels(model)
    return _integrate.bind(METHODS[method], k.derivative, compiled=True, key=digest(),
                           jacobian=k.jacobian if METHODS[method] == "ros" else None)


def run_kernel(model, method: str, ctx, x0, edges, ts, out, stats, *, rtol: float,
               atol: float, cap: float, dt: float | None = None, kernel=None) -> int:
    """One call of ``model``'s compiled integrator ``method`` (a :data:`METHODS` key) over
    ``edges``, samples ``ts`` into ``out``, counters into ``stats``; returns the kernel's
    status. Each method's own arguments are put together here only: Octave's ``MaxStep``
    (a tenth of the span) for ``ode45``; the Jacobian columns and, for a piecewise-constant
    schedule (``ctx[3]`` false), ``∂f/∂t = 0`` for ``ROS``; the step ``dt`` and the guard's
    period for ``RK4``. ``kernel`` replaces the compiled integrator by another of the same
    method (the tests run the plain-Python one on the compiled derivative)."""
    kernel = kernel or integrator(model, method)
    m = METHODS[method]
    rtol, atol, cap = float(rtol), float(atol), float(cap)  # one compiled signature
    if m == "dp45":
        return kernel(ctx, x0, edges, ts, out, stats, rtol, atol, cap)
    if m == "ode45":
        return kernel(ctx, x0, edges, ts, out, stats, rtol, atol,
                      0.1 * (edges[-1] - edges[0]), cap)
    if m == "ros":
        return kernel(ctx, x0, edges, ts, out, stats, rtol, atol, *jacobian_columns(model),
                      not ctx[3], cap)
    return kernel(ctx, x0, edges, ts, out, stats, float(dt), rtol, atol, 8)


def precompile(methods: dict[str, tuple[str, ...]]) -> None:
    """Compile, or load from the disk cache, each model's kernels and the integrators
    ``methods[model name]`` (:data:`METHODS` keys), with the argument types every run passes,
    so that later runs, in this process or any other on this machine, start from the cache.

    Each kernel is typed by its first call, here a 10 ms run of the model's preset vehicle
    (the Pioneer 3-AT) on flat ground. Used by the tests to compile once before their worker
    processes start, instead of once per worker; a Dask cluster or a container image can
    call it the same way."""
    from ..models import get
    from ..physics.terrain import FLAT
    from ..scenarios import InitialState
    from ..vehicle import pioneer3at

    vehicle = pioneer3at()
    for name, names in methods.items():
        model = get(name)
        x0 = model.initial_state(InitialState(), FLAT, vehicle)
        ctx = context(PiecewiseTorque((0.0,), (1.0,), (2.0,)), model.params(vehicle, FLAT))
        edges = ts = np.array([0.0, 0.01])
        kernels(model).outputs_along(ts, np.vstack([x0, x0]), ctx,
                                     np.empty((2, len(model.output_names))))
        for method in names:
            run_kernel(model, method, ctx, x0, edges, ts, np.empty((2, len(x0))),
                       np.zeros(_integrate.N_STATS), rtol=1e-6, atol=1e-9, cap=1e6, dt=1e-3)


def jacobian_columns(model) -> tuple[int, int]:
    """The state columns ``[lo, hi)`` of the Rosenbrock method's finite-difference Jacobian.

    The velocity states and the wheels' rim speeds: the friction smoothing's fast modes live
    there (:mod:`skidsteer.integrate`, ``"ros"``). The plane position never enters ``rhs``
    (its columns are exactly zero); the heading enters only through gravity's direction on a
    slope and the PI integrals only through the drive law, both at the motion's own slow
    rates, so ROS34PW2, a W-method, keeps its order with those columns left out (each
    left-out column saves one evaluation a Jacobian). A model without these state names
    (the thesis listing) gets every column.

    A model on any terrain (``any_terrain``, :mod:`skidsteer.models.body3d`) starts at column
    0: its horizontal position sets the ground height under each wheel, so ``x`` and ``y``
    enter the contact's stiff normal force (``∂N/∂x = −k_t ∂S/∂x`` at every contact, 0.18
    ``k_t`` on a 10° incline). Left out, the W-method's Jacobian misses that coupling and the
    incline's run took 15,568 steps instead of 1,035 (2026-12-23, ``benchmarks/bench_body3d.py``).
    """
    names = model.state_names
    if "vx" not in names:
        return 0, len(names)
    lo = 0 if getattr(model, "any_terrain", False) else names.index("vx")
    hi = lo
    while hi < len(names) and not names[hi].startswith("int_"):
        hi += 1
    return lo, hi


def schedule_arrays(inputs) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """``(times, left, right, linear)`` of any input schedule (:mod:`skidsteer.physics.drive`)."""
    if inputs.mode == "hold":
        return np.zeros(1), np.zeros(1), np.zeros(1), False
    if isinstance(inputs, (PiecewiseTorque, SampledTorque)):
        return (np.asarray(inputs.times, float), np.asarray(inputs.left, float),
                np.asarray(inputs.right, float), isinstance(inputs, SampledTorque))
    left, right = inputs(0.0)
    return np.zeros(1), np.array([float(left)]), np.array([float(right)]), False


def commands_along(ctx, ts: np.ndarray) -> np.ndarray:
    """The side commands at every sample time, ``(N, 2)``: :func:`command_at` vectorised
    (piecewise constant: the last switch at or before ``t``; linear: interpolated, held
    beyond the ends)."""
    times, left, right, linear = ctx[:4]
    if linear:
        return np.column_stack([np.interp(ts, times, left), np.interp(ts, times, right)])
    k = np.searchsorted(times[1:], ts, side="right")
    return np.column_stack([left[k], right[k]])


def flat_params(p):
    """``p`` with every field a float, except the integer codes and a nested tuple (a
    terrain's kernel grid, itself flattened) (one compiled signature)."""
    return type(p)(*(flat_params(v) if isinstance(v, tuple)
                     else np.asarray(v, float) if isinstance(v, np.ndarray)
                     else v if isinstance(v, int) and not isinstance(v, bool) else float(v)
                     for v in p))


def context(inputs, params) -> tuple:
    """The kernels' ``ctx``: ``(times, left, right, linear, mode, p)`` of an input schedule
    and the model's parameters (:func:`derivative`), with the argument types every run passes
    (one compiled signature per model)."""
    return (*schedule_arrays(inputs), MODE_CODES[inputs.mode], flat_params(params))


def _interruptible(fn):
    """``fn()`` on a daemon thread while the calling thread waits in 0.1 s slices. A
    compiled kernel releases the GIL but does not return to Python until it ends, so in the
    calling thread a Ctrl-C (or SIGTERM, :mod:`skidsteer.errors`) would wait for the whole
    run; this way it is raised in the caller within 0.1 s. The abandoned kernel runs on to
    its end (its evaluation cap bounds it) or until the process exits."""
    box = {}

    def work():
        try:
            box["value"] = fn()
        except BaseException as e:  # noqa: BLE001 - handed to the caller, re-raised there
            box["error"] = e

    worker = threading.Thread(target=work, daemon=True, name="skidsteer-kernel")
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if "error" in box:
        raise box["error"]
    return box["value"]


def run_model(model, run, params, *, method, rtol, atol, dt, output_dt, stop_on_liftoff,
              stop, max_evaluations, options):
    """Integrate ``model`` over the prepared ``run`` with compiled kernels."""
    if stop is not None or stop_on_liftoff:
        raise ParameterError("backend = 'compiled': stop and stop_on_liftoff apply to the "
                             "scipy backend only (lift-off is reported as events)")
    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: backend 'compiled' has {list(METHODS)}")
    inputs, duration = run.inputs, float(run.duration)
    ctx = context(inputs, params)
    x0 = model.initial_state(run.initial, run.terrain, run.vehicle)
    edges = segment_edges(inputs, duration)
    ts = sample_times(duration, output_dt, edges)
    cap = evaluation_cap(duration, max_evaluations, model)
    out = np.empty((len(ts), len(x0)))
    stats = np.zeros(_integrate.N_STATS)
    m = METHODS[method]
    status = _interruptible(lambda: run_kernel(model, method, ctx, x0, edges, ts, out, stats,
                                               rtol=rtol, atol=atol, cap=cap, dt=dt))
    if status != _integrate.OK:
        t = stats[_integrate.T_REACHED]
        raise SimulationError(f"solver {_integrate.STATUS_NAMES[status]} at t = {t:.6g} s of "
                              f"{duration:g} s ({int(stats[_integrate.EVALS])} evaluations)")
    if m == "rk4" and stats[_integrate.ERR_RATIO] > 1.0:
        raise SimulationError(
            f"dt = {dt:g} s is too large for rtol = {rtol:g}, atol = {atol:g}: estimated local "
            f"error {stats[_integrate.ERR_RATIO]:.3g} times the tolerance; use dt <= "
            f"{stats[_integrate.H_OK]:.3g} s or an adaptive method")
    cmds = commands_along(ctx, ts)
    outs = np.empty((len(ts), len(model.output_names)))
    kernels(model).outputs_along(ts, out, ctx, outs)
    settings = {"backend": "compiled", "method": method, "rtol": rtol, "atol": atol, "dt": dt,
                "output_dt": output_dt, "evaluations": int(stats[_integrate.EVALS]),
                "steps": int(stats[_integrate.STEPS]),
                "rejected": int(stats[_integrate.REJECTED]),
                "jacobians": int(stats[_integrate.JACOBIANS]), "options": options,
                "inputs": inputs.describe(), "kernel": "numba"}
    return build_trajectory(model, run, ts, out, cmds, outs, [], settings)
