"""body3d's cost: a compiled run on a flat heightmap against the compiled plane ``slip`` run
of the same scenario (measured side by side), and a batch of ``bumps`` runs.

Usage::

    PYTHONPATH=src python benchmarks/bench_body3d.py ratio [REPEATS]
    PYTHONPATH=src python benchmarks/bench_body3d.py accuracy
    PYTHONPATH=src python benchmarks/bench_body3d.py cost
    PYTHONPATH=src python benchmarks/bench_body3d.py where [SCENARIO] [REPEATS]
    PYTHONPATH=src python benchmarks/bench_body3d.py batch [N] [DURATION_S]
    PYTHONPATH=src python benchmarks/bench_body3d.py sill

``ratio``: the thesis's ``straight``, ``incline`` and ``curve`` runs, each on its Plane with
``slip`` and on a heightmap of the same ground (0.25 m cells; flat, or the incline's plane
sampled) with ``body3d``, both compiled at their default methods (ROS) and tolerances,
alternating, best of REPEATS (default 5) after a warm-up; prints each pair's wall times and
their ratio (target: at most 3), and each run's right-hand-side evaluations; and ``body3d`` on
the plane itself, which parts the heightmap's own cost from the 3-D body's. ``accuracy``:
each pair's figure (distance; the curve's circle diameter) at the default tolerances and at
ROS's rtol 1e-6 with atol 1e-9 (the plane models' default) and 1e-6 (body3d's), as the
relative error against the same model at rtol 1e-10, atol 1e-13. ``cost``: the compiled
derivative's time a call, ``slip`` on the plane and ``body3d`` on the flat heightmap, over
the states of their ``straight`` runs (best of 1000 passes of 200 calls: short enough that
the shared machine rarely preempts one). ``where``: where a run's time goes, ``slip`` on the
plane and ``body3d`` on the heightmap of SCENARIO (default ``incline``): the evaluations in
windows of time (the compiled derivative under the plain-Python ROS, which takes the same steps
as the compiled one), and best of REPEATS (default 40) in CPU time of the calling thread: the
whole ``simulate``, the compiled integrator alone, the derivative over the states that
integrator evaluates, and, for a model with its own Jacobian (``body3d``:
``backends.compiled.jacobian_contacts``), that Jacobian at the states where the integrator
takes one (the evaluations it makes are then not among the derivative's; so the
integrator's own work, its LU factorisations, solves and step control, is the difference),
the outputs at the samples, and the rest (Python); for ``body3d`` also the four wheels'
contact search over the derivative's states. ``batch``: N (default 10,000) ``bumps`` runs, each its own
PI speed command (0.3-0.7 m/s a side, seed 7), compiled, on all cores; prints the wall and
CPU time, the runs per second and the evaluations per run. ``sill``: the largest sill the
``sill`` scenario's PI crawl climbs (the rear axle 5 cm past the top edge after 10 s), by
bisection over 1.9-5 cm (7 halvings, to 0.24 mm), on a ledge (width 0) and on the scenario's 15 cm
sill, beside the derived quasi-static limits (``body3d.climbable_sill``: rigid wheels with a
sharp and with the 1 cm edge, and the compliant tyre).
"""
import math
import os
import sys
import time

import numpy as np

import skidsteer as ss
from skidsteer import batch
from skidsteer.physics.terrain import Heightmap
from skidsteer.progress import Steps
from skidsteer.scenarios import get


def heightmap(tilted: bool) -> Heightmap:
    xs, ys = np.arange(-2.0, 6.01, 0.25), np.arange(-2.0, 2.01, 0.25)
    z = np.zeros((len(ys), len(xs))) + (np.tan(np.radians(10.0)) * xs[None, :] if tilted
                                        else 0.0)
    return Heightmap(z, 0.25, (-2.0, -2.0))


def cpu_time(fn):
    """Process CPU time of ``fn()`` (s): every thread's, the compiled kernel's worker too; the
    shared machine's load moves it far less than wall time."""
    t = time.process_time()
    fn()
    return time.process_time() - t


def ratio(repeats: int) -> None:
    for name in ("straight", "incline", "curve"):
        hm = heightmap(name == "incline")

        def plane(name=name):
            return ss.simulate(scenario=name, model="slip", backend="compiled")

        def body(name=name, hm=hm):
            return ss.simulate(scenario=name, model="body3d", terrain=hm, backend="compiled")

        def body_plane(name=name):
            return ss.simulate(scenario=name, model="body3d", backend="compiled")

        ep, eb, eq = (r.settings["evaluations"] for r in (plane(), body(), body_plane()))
        tp, tb, tq = [], [], []
        for _ in range(repeats):  # alternate, so that load drifts hit all three
            tp.append(cpu_time(plane))
            tb.append(cpu_time(body))
            tq.append(cpu_time(body_plane))
        print(f"{name:9s} slip on its plane {1e3 * min(tp):6.2f} ms CPU, body3d on a heightmap "
              f"{1e3 * min(tb):6.2f} ms: ratio {min(tb) / min(tp):.2f} (median of the pairs "
              f"{np.median(np.array(tb) / np.array(tp)):.2f}; evaluations {ep} and {eb}); "
              f"body3d on the plane {1e3 * min(tq):6.2f} ms ({eq} evaluations): the heightmap "
              f"costs {min(tb) / min(tq):.2f} times it")


def figure(tr, name):
    return tr.circle_diameter() if name == "curve" else tr.distance()


def accuracy() -> None:
    for name in ("straight", "incline", "curve"):
        hm = heightmap(name == "incline")
        for model, kw in (("slip", {}), ("body3d", {"terrain": hm})):
            def run(name=name, model=model, kw=kw, **tol):
                return ss.simulate(scenario=name, model=model, backend="compiled", **kw, **tol)
            ref = figure(run(rtol=1e-10, atol=1e-13), name)
            for label, tol in (("default", {}), ("atol 1e-9", {"atol": 1e-9}),
                               ("atol 1e-6", {"atol": 1e-6})):
                tr = run(**tol)
                print(f"{name:9s} {model:7s} {label:10s} evaluations "
                      f"{tr.settings['evaluations']:6d}, relative error "
                      f"{abs(figure(tr, name) / ref - 1):.1e}")


def cost() -> None:
    import numba

    from skidsteer.backends import compiled
    from skidsteer.models import get as get_model
    from skidsteer.scenarios import prepare_run

    @numba.njit
    def sweep(d, states, out, ctx):
        s = 0.0
        for k in range(states.shape[0]):
            d(0.1, states[k], out, ctx)
            s += out[2]
        return s

    for model, terrain in (("slip", None), ("body3d", heightmap(False))):
        m = get_model(model)
        run = prepare_run(ss.pioneer3at(), get("straight"), None, terrain, None, None)
        ctx = compiled.context(run.inputs, m.params(run.vehicle, run.terrain))
        tr = ss.simulate(scenario="straight", model=model, terrain=terrain, backend="compiled")
        states = np.ascontiguousarray(tr.states[::2][:200])
        d, out = compiled.kernels(m).derivative, np.empty(states.shape[1])
        sweep(d, states[:2], out, ctx)
        best = math.inf
        for _ in range(1000):
            t = time.perf_counter()
            sweep(d, states, out, ctx)
            best = min(best, time.perf_counter() - t)
        print(f"{model:7s} {1e6 * best / len(states):.2f} µs a derivative call")


def where(name: str, repeats: int) -> None:
    import numba

    @numba.njit
    def sweep(d, ts, states, out, ctx):
        s = 0.0
        for k in range(states.shape[0]):
            d(ts[k], states[k], out, ctx)
            s += out[2]
        return s

    for model, terrain in (("slip", None), ("body3d", heightmap(name == "incline"))):
        _where_one(name, model, terrain, repeats, sweep)


def _where_one(name, model, terrain, repeats, sweep) -> None:
    """:func:`where` for one model."""
    from skidsteer import integrate
    from skidsteer.backends import compiled
    from skidsteer.backends.common import sample_times, segment_edges
    from skidsteer.models import get as get_model
    from skidsteer.scenarios import prepare_run

    def best(fn):  # ms of process CPU time (the whole run's kernel runs on a worker thread)
        b = math.inf
        for _ in range(repeats):
            b = min(b, cpu_time(fn))
        return 1e3 * b

    m = get_model(model)
    run = prepare_run(ss.pioneer3at(), get(name), None, terrain, None, None)
    ctx = compiled.context(run.inputs, m.params(run.vehicle, run.terrain))
    x0 = m.initial_state(run.initial, run.terrain, run.vehicle)
    edges = segment_edges(run.inputs, float(run.duration))
    ts = sample_times(float(run.duration), 0.01, edges)
    out = np.empty((len(ts), len(x0)))
    rtol, atol = m.tolerances
    k = compiled.kernels(m)
    d = k.derivative
    seen, at_jac = [], []

    def logged(t, y, o, c):
        seen.append((t, y.copy()))
        return d(t, y, o, c)

    def logged_jac(c, t, y, f, jac, lo, hi, ytmp, ftmp):  # the model's own Jacobian
        at_jac.append((t, y.copy(), f.copy()))
        return k.jacobian(c, t, y, f, jac, lo, hi, ytmp, ftmp)

    stats = np.zeros(integrate.N_STATS)
    own = k.jacobian is not None
    compiled.run_kernel(m, "ROS", ctx, x0, edges, ts, out, stats, rtol=rtol, atol=atol,
                        cap=1e7, kernel=integrate.bind("ros", logged,
                                                       jacobian=logged_jac if own else None))
    te = np.array([t for t, _ in seen])
    ye = np.ascontiguousarray(np.array([y for _, y in seen]))
    counts = np.histogram(te, (0.0, 0.03, 0.1, 0.5, math.inf))[0]
    print(f"{name} {model}: {stats[integrate.EVALS]:.0f} evaluations, "
          f"{stats[integrate.STEPS]:.0f} steps, {stats[integrate.REJECTED]:.0f} rejected, "
          f"{stats[integrate.JACOBIANS]:.0f} Jacobians"
          + (f" (the model's own: {len(te)} evaluations outside them)" if own else "")
          + "; evaluations in t = 0-0.03 / 0.03-0.1 / 0.1-0.5 / 0.5- s: "
          + " / ".join(str(c) for c in counts))
    outs = np.empty((len(ts), len(m.output_names)))
    o = np.empty(len(x0))
    sweep(d, te[:2], ye[:2], o, ctx)

    def kernel():
        compiled.run_kernel(m, "ROS", ctx, x0, edges, ts, out, np.zeros(integrate.N_STATS),
                            rtol=rtol, atol=atol, cap=1e7)

    def whole():
        ss.simulate(scenario=name, model=model, terrain=terrain, backend="compiled")

    whole()
    t_all, t_kernel = best(whole), best(kernel)
    t_deriv = best(lambda: sweep(d, te, ye, o, ctx))
    t_jac, jac_part = 0.0, ""
    if own:
        lo, hi = compiled.jacobian_columns(m)
        jac_sweep = _jacobian_sweep()
        tj = np.array([t for t, _, _ in at_jac])
        yj = np.ascontiguousarray(np.array([y for _, y, _ in at_jac]))
        fj = np.ascontiguousarray(np.array([f for _, _, f in at_jac]))
        jac_sweep(k.jacobian, tj[:1], yj[:1], fj[:1], ctx, lo, hi)
        t_jac = best(lambda: jac_sweep(k.jacobian, tj, yj, fj, ctx, lo, hi))
        jac_part = (f", the model's {len(tj)} Jacobians {t_jac:.3f}, "
                    f"{1e3 * t_jac / len(tj):.2f} µs each")
    t_out = best(lambda: compiled.kernels(m).outputs_along(ts, out, ctx, outs))
    line = (f"  CPU ms: whole run {t_all:.3f} = integrator {t_kernel:.3f} (derivative "
            f"{t_deriv:.3f}, {1e3 * t_deriv / len(te):.3f} µs a call{jac_part}; the "
            f"integrator's own {t_kernel - t_deriv - t_jac:.3f}) + outputs {t_out:.3f} + the "
            f"rest {t_all - t_kernel - t_out:.3f}")
    if model == "body3d":
        search = _contact_search()
        search(ye[:2], ctx[5])
        t_s = best(lambda: search(ye, ctx[5]))
        line += (f"; the contact search {1e3 * t_s / len(te):.3f} µs a call of the "
                 f"derivative's")
    print(line)


def _jacobian_sweep():
    """A compiled loop of a model's own Jacobian function over states."""
    import numba

    @numba.njit(error_model="numpy")
    def sweep(jacobian, ts, states, fs, ctx, lo, hi):
        n = states.shape[1]
        jac, ytmp, ftmp = np.empty((n, n)), np.empty(n), np.empty(n)
        acc = 0.0
        for k in range(states.shape[0]):
            jacobian(ctx, ts[k], states[k], fs[k], jac, lo, hi, ytmp, ftmp)
            acc += jac[2, 2]
        return acc

    return sweep


def _contact_search():
    """A compiled loop of ``body3d``'s four wheels' contact search over states (the
    derivative's own compiled functions, the wheel centres placed as in its ``rhs``)."""
    import numba

    from skidsteer.backends import compiled

    compiled.jit(lambda: 0)  # the physics functions compiled (compiled.PHYSICS)
    rotation = compiled._compiled["rotation"]
    wheel_contacts = compiled._compiled["wheel_contacts"]

    @numba.njit(error_model="numpy")
    def search(states, p):
        acc = 0.0
        xs, ys, zs = (p.x_c1, p.x_c2, p.x_c3, p.x_c4), (p.y_c1, p.y_c2, p.y_c3, p.y_c4), (
            p.z_c1, p.z_c2, p.z_c3, p.z_c4)
        for k in range(states.shape[0]):
            y = states[k]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(y[9], y[10], y[11], y[12])
            h1 = math.sqrt(r11 * r11 + r01 * r01)
            e1x, e1y = r11 / h1, -r01 / h1
            e2x, e2y, e2z = e1y * r21, -e1x * r21, e1x * r11 - e1y * r01
            for i in range(4):
                cx = y[0] + r00 * xs[i] + r01 * ys[i] + r02 * zs[i]
                cy = y[1] + r10 * xs[i] + r11 * ys[i] + r12 * zs[i]
                cz = y[8] + r20 * xs[i] + r21 * ys[i] + r22 * zs[i]
                c = wheel_contacts(cx, cy, cz, e1x, e1y, e2x, e2y, e2z, p.r, p.pieces, p.grid)
                acc += c[1][0] + c[1][1]
        return acc

    return search


def batch_run(n: int, duration: float | None) -> None:
    sc = get("bumps")
    rng = np.random.default_rng(7)
    v = ss.pioneer3at()
    batch.simulate_batch(v, scenario=sc, inputs=[ss.SpeedCommand.constant(0.5, 0.5)] * 2,
                         duration=0.2, model="body3d", method="ROS")  # compile
    speeds = rng.uniform(0.3, 0.7, (n, 2))
    sched = [ss.SpeedCommand.constant(float(a), float(b)) for a, b in speeds]
    t, c = time.perf_counter(), time.process_time()
    with Steps("bumps runs") as steps:
        r = batch.simulate_batch(v, scenario=sc, inputs=sched, duration=duration,
                                 model="body3d", method="ROS",
                                 progress=lambda done, total: steps(done, total))
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    cores = len(os.sched_getaffinity(0))
    print(f"{n} body3d bumps runs of {duration or sc.duration:g} s on {cores} cores: {wall:.1f} s "
          f"wall, {cpu:.1f} s CPU, {n / wall:.1f} runs/s; evaluations per run "
          f"{np.mean(r.evaluations):.0f} (max {np.max(r.evaluations):.0f})")


def sill() -> None:
    import dataclasses

    from skidsteer.models import body3d

    v = ss.pioneer3at()
    k_t, _ = body3d._stiffness(v)
    for label, kw in (("rigid, sharp edge", {}), ("rigid, 1 cm edge", {"edge_radius": 0.01}),
                      ("compliant tyre, 1 cm edge", {"edge_radius": 0.01,
                                                     "tyre_stiffness": k_t})):
        print(f"derived limit, {label}: {100 * body3d.climbable_sill(v, **kw)['limit']:.3f} cm")
    sc = get("sill")
    b = v.geometry.cg_to_rear_axle

    def climbs(h, width):
        step = dataclasses.replace(sc.terrain, rise=h, width=width)
        tr = ss.simulate(scenario=dataclasses.replace(sc, terrain=step, duration=10.0),
                         model="body3d", backend="compiled")
        return tr.pose[-1, 0] - b - (step.distance + step.footprint() / 2) > 0.05

    for width in (0.0, sc.terrain.width):
        lo, hi = 0.019, 0.05
        for _ in range(7):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if climbs(mid, width) else (lo, mid)
        print(f"width {width:g} m: climbs {100 * lo:.3f} cm, not {100 * hi:.3f} cm")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "ratio"
    if what == "ratio":
        ratio(int(sys.argv[2]) if len(sys.argv) > 2 else 5)
    elif what == "accuracy":
        accuracy()
    elif what == "cost":
        cost()
    elif what == "sill":
        sill()
    elif what == "where":
        where(sys.argv[2] if len(sys.argv) > 2 else "incline",
              int(sys.argv[3]) if len(sys.argv) > 3 else 40)
    else:
        batch_run(int(sys.argv[2]) if len(sys.argv) > 2 else 10_000,
                  float(sys.argv[3]) if len(sys.argv) > 3 else None)
