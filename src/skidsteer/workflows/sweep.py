"""``skidsteer sweep``: Monte Carlo over parameter uncertainty, resumable, local or on Dask.

Spec (TOML)::

    scenario = "curve"             # built-in name or scenario TOML (relative to the spec)
    samples = 10000
    vehicle = "robot.toml"         # optional, relative to the spec; default the Pioneer 3-AT
    model = "slip"                 # optional: "coulomb" (default) or "slip"
    method = "RK45"                # optional: "RK45" (default, adaptive), "ROS" or "RK4"
    rtol = 1e-6                    # optional tolerances (default 1e-6, 1e-9; RK4's guard too)
    atol = 1e-9
    dt = 0.001                     # optional RK4 step, s (RK4 refuses a step too large)
    seed = 1                       # optional; --seed overrides
    [parameters."tyre.friction_coefficient"]
    distribution = "normal"        # mean, std
    mean = 0.506
    std = 0.02
    [parameters."mass.mass"]
    distribution = "uniform"       # low, high
    low = 35.0
    high = 36.7

All samples are drawn up front from ``numpy.random.default_rng(seed)`` (parameters in sorted
order), so a chunk's samples do not depend on where or in what order it runs. Chunks of
``--chunk`` samples run through :func:`skidsteer.batch.simulate_batch`; each finished chunk is
saved in the sidecar directory ``OUTPUT.parts/`` (with the sweep's fingerprint), so a sweep
interrupted and started again recomputes none of them. The result (CSV or Parquet, by
extension) is written atomically, then the sidecar is removed. With ``--scheduler
tcp://host:port`` the chunks are Dask tasks on that cluster (optional extra
``skidsteer[dask]``); results are identical to the local run with the same seed.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import json
import math
import os
import pickle
import shutil
import signal
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..vehicle import (
    FIGURE_SUFFIXES,
    ParameterError,
    atomic_output,
    atomic_write_text,
    check_keys,
    check_output,
    check_seed,
    in_file,
    read_toml,
)

DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("low", "high")}
MAX_SAMPLES = 10_000_000
"""Samples one sweep may draw: each holds its parameters and three result columns (8 B each),
so 10 million take some 0.5 GB with a few parameters; more are refused before anything is
drawn (split the sweep, or run several with different seeds)."""
SUMMARY = ("end_x", "end_y", "end_yaw")


def load_spec(path: str | os.PathLike) -> dict:
    """Read and check a sweep spec; paths in it are made relative to its directory."""
    data = read_toml(path, "sweep spec")
    with in_file(path, "sweep spec"):
        return check_spec(data, Path(path).parent)


def check_spec(data: dict, base_dir: str | os.PathLike = ".") -> dict:
    """Validate a spec table (layout in the module docstring); returns a normalised copy."""
    from ..batch import BATCH_MODELS, METHODS, PARAMETERS

    allowed = {"scenario", "samples", "vehicle", "model", "method", "dt", "rtol", "atol", "seed",
               "parameters"}
    check_keys(data, "sweep", allowed, required=("scenario", "samples", "parameters"))
    n = data["samples"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ParameterError(f"samples = {n!r}: must be a whole number >= 1")
    if n > MAX_SAMPLES:
        raise ParameterError(f"samples = {n:,}: more than the limit of {MAX_SAMPLES:,} per "
                             f"sweep (some {n * 40 / 1e9:.3g} GB and more of samples and "
                             "results); split it into sweeps with different seeds")
    check_seed(data.get("seed"), "seed")
    params = data["parameters"]
    if not isinstance(params, dict) or not params:
        raise ParameterError("parameters: need at least one [parameters.\"group.name\"] table")
    out = {}
    for name, d in sorted(params.items()):
        where = f"parameters.{name!r}"
        if name not in PARAMETERS:
            raise ParameterError(f"{where}: not a numeric vehicle field; allowed: "
                                 f"{sorted(PARAMETERS)}")
        dist = d.get("distribution") if isinstance(d, dict) else None
        if dist not in DISTRIBUTIONS:
            raise ParameterError(f"{where}.distribution = {dist!r}: must be one of "
                                 f"{sorted(DISTRIBUTIONS)}")
        fields = DISTRIBUTIONS[dist]
        extra = sorted(set(d) - {"distribution", *fields})
        if extra:
            raise ParameterError(f"{where}.{extra[0]}: unknown key for {dist!r}; "
                                 f"allowed: {list(fields)}")
        for f in fields:
            v = d.get(f)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"{where}.{f} = {v!r}: must be a finite number")
        if dist == "normal" and d["std"] < 0:
            raise ParameterError(f"{where}.std = {d['std']}: must be non-negative")
        if dist == "uniform" and d["high"] < d["low"]:
            raise ParameterError(f"{where}.high = {d['high']}: must be >= low = {d['low']}")
        out[name] = {"distribution": dist, **{f: float(d[f]) for f in fields}}
    dt = data.get("dt", 1e-3)
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0:
        raise ParameterError(f"dt = {dt!r} s: must be positive")
    tols = {}
    for name, default in (("rtol", 1e-6), ("atol", 1e-9)):
        v = data.get(name, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0 < v < math.inf):
            raise ParameterError(f"{name} = {v!r}: must be a positive finite number")
        tols[name] = float(v)
    model = data.get("model", "coulomb")
    if model not in BATCH_MODELS:
        raise ParameterError(f"model = {model!r}: must be one of {list(BATCH_MODELS)}")
    method = data.get("method", "RK45")
    if method not in METHODS:
        raise ParameterError(f"method = {method!r}: must be one of {list(METHODS)}")
    spec = {"scenario": str(data["scenario"]), "samples": n, "dt": float(dt), "model": model,
            "method": method, **tols,
            "parameters": out, "seed": data.get("seed"), "vehicle": data.get("vehicle")}
    base = Path(base_dir)
    if spec["scenario"].endswith(".toml"):
        spec["scenario"] = str(base / spec["scenario"])
    if spec["vehicle"] is not None:
        spec["vehicle"] = str(base / spec["vehicle"])
    return spec


def draw(spec: dict, seed: int | None) -> dict[str, np.ndarray]:
    """All samples of the sweep, by parameter (sorted order, one generator)."""
    rng = np.random.default_rng(seed)
    n = spec["samples"]
    out = {}
    for name, d in sorted(spec["parameters"].items()):
        if d["distribution"] == "normal":
            out[name] = rng.normal(d["mean"], d["std"], n)
        else:
            out[name] = rng.uniform(d["low"], d["high"], n)
    return out


def run_chunk(spec: dict, samples: dict[str, np.ndarray], parallel: bool = True,
              progress: Callable[[int, int], None] | None = None) -> dict:
    """One chunk's result columns (the unit of work, local or a Dask task); ``progress(done,
    total)`` in runs of this chunk while it goes (:func:`skidsteer.batch.simulate_batch`)."""
    from .. import batch, vehicle

    v = vehicle.load_or_preset(spec["vehicle"])
    res = batch.simulate_batch(v, spec["scenario"], samples, model=spec["model"],
                               method=spec["method"], dt=spec["dt"],
                               rtol=spec.get("rtol", 1e-6), atol=spec.get("atol", 1e-9),
                               parallel=parallel, progress=progress)
    return res.columns()


def _inputs_digest(spec: dict) -> dict:
    """What the sweep's results depend on beyond the spec's text: the vehicle and the
    scenario as loaded (file contents, a scenario's CSV inputs included; not their paths), so
    that an input edited between an interrupted run and its resumption is noticed."""
    from .. import scenarios, vehicle

    v = vehicle.load_or_preset(spec["vehicle"])
    sc = scenarios.resolve(spec["scenario"])
    return {"vehicle": json.dumps(vehicle.to_dict(v), sort_keys=True),
            "scenario": hashlib.sha256(pickle.dumps(sc, protocol=4)).hexdigest()}


def _fingerprint(spec: dict, seed, chunk: int) -> str:
    text = json.dumps({"spec": spec, "seed": seed, "chunk": chunk,
                       "inputs": _inputs_digest(spec)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _check_inputs(spec: dict, samples: dict[str, np.ndarray]) -> None:
    """Before any work or any file: the vehicle and scenario load, the run size is within
    limits, and each parameter's smallest and largest draw is a valid value of its field
    (with the others at the vehicle's), so a bad spec fails at once and leaves nothing."""
    from .. import scenarios, vehicle

    v = vehicle.load_or_preset(spec["vehicle"])
    run = scenarios.prepare_run(v, spec["scenario"])
    scenarios.check_run_size(run.duration, 0.01, spec["dt"], spec["method"])
    for name, arr in samples.items():
        if arr.size:
            for value in (float(arr.min()), float(arr.max())):
                try:
                    run.vehicle.with_changes(**{name: value})
                except ParameterError as e:
                    raise ParameterError(f"parameters.{name!r}: draws reach {value:.6g}, which "
                                         f"is not a valid value ({e})") from None


def _save_part(path: Path, cols: dict) -> None:
    with atomic_output(path, suffix=".npz") as tmp, open(tmp, "wb") as f:
        np.savez(f, **cols)


def _load_part(path: Path, size: int) -> dict | None:
    """A saved chunk's columns, or None (and the file removed) if it is unreadable or not
    ``size`` rows: a chunk cut short by a crash is recomputed, never used."""
    try:
        with np.load(path) as z:
            cols = {name: z[name] for name in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        cols = None
    if cols is None or not cols or any(len(c) != size for c in cols.values()):
        path.unlink(missing_ok=True)
        return None
    return cols


class _Lock:
    """``parts/lock`` holding this process's id, created exclusively: a second sweep on the
    same output is refused while the first runs; a lock left by a killed sweep (its process
    gone) is taken over."""

    def __init__(self, parts: Path):
        self.path = parts / "lock"

    def __enter__(self):
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(self.path.read_text() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid and pid != os.getpid() and _alive(pid):
                    raise ParameterError(f"{str(self.path.parent)!r}: another sweep (process "
                                         f"{pid}) is writing this output; wait for it or "
                                         "choose another output") from None
                self.path.unlink(missing_ok=True)
                continue
            try:
                with os.fdopen(fd, "w") as f:
                    f.write(str(os.getpid()))
            except BaseException:  # a full disk: no lock without its owner's id left behind
                self.path.unlink(missing_ok=True)
                raise
            return self
        raise ParameterError(f"{str(self.path)!r}: could not take the sweep's lock")

    def __exit__(self, *exc):
        with contextlib.suppress(FileNotFoundError):  # gone with its sidecar
            self.path.unlink()
        return False


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def run_sweep(spec: dict, output: str | os.PathLike, *, chunk: int = 1000,
              seed: int | None = None, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None,
              on_chunk: Callable[[int], None] | None = None) -> dict[str, np.ndarray]:
    """Run a sweep (see the module docstring) and write ``output``; returns its columns.

    Parameters
    ----------
    spec : from :func:`load_spec` or :func:`check_spec`.
    output : ``.csv`` or ``.parquet`` file.
    chunk : samples per chunk (unit of resumption and of Dask tasks).
    seed : overrides the spec's seed.
    scheduler : Dask scheduler address (``tcp://...``); None runs in-process on all cores.
    progress : ``f(done, total)`` in runs (samples): while a local chunk runs (about every
        0.5 s) and after each chunk; with Dask, after each chunk. Runs of chunks saved by an
        earlier, interrupted sweep count as done from the start.
    on_chunk : ``f(index)`` after chunk ``index`` has been computed and saved.

    Everything is checked before the sidecar ``OUTPUT.parts/`` is made (spec, inputs, the
    output path); chunks are kept only under the fingerprint of the spec, the seed, the chunk
    size and the contents of the vehicle and scenario, and a sidecar with chunks of another
    fingerprint is refused, never mixed in.
    """
    out = Path(output)
    if out.suffix not in (".csv", ".parquet"):
        raise ParameterError(f"output = {str(out)!r}: must end in .csv or .parquet")
    check_output(out, "output")
    if out.suffix == ".parquet":
        _pyarrow()
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ParameterError(f"--chunk = {chunk!r}: must be a whole number >= 1")
    seed = check_seed(spec["seed"] if seed is None else seed, "seed")
    samples = draw(spec, seed)
    _check_inputs(spec, samples)
    n = spec["samples"]
    bounds = [(a, min(a + chunk, n)) for a in range(0, n, chunk)]
    parts = out.with_name(out.name + ".parts")
    made = not parts.exists()
    parts.mkdir(exist_ok=True)
    try:
        with _Lock(parts):  # refused while another sweep holds it: its sidecar is left alone
            # a temporary output left by a sweep killed (SIGKILL) in its final write: only a
            # sweep holding this output's lock writes one, so any found now is stale
            for stale in out.parent.glob(f".{glob.escape(out.name)}.*{out.suffix}"):
                stale.unlink(missing_ok=True)
            cols = _run_locked(spec, seed, chunk, parts, bounds, samples, scheduler, progress,
                               on_chunk)
            write_table(cols, out)
    except BaseException:  # the lock not taken (a full disk) or the run failed
        if made and not any(parts.glob("chunk-*.npz")):
            with _signals_held():
                shutil.rmtree(parts, ignore_errors=True)  # nothing worth keeping for a retry
        raise
    with _signals_held():  # a Ctrl-C here would leave the sidecar half deleted
        shutil.rmtree(parts)
    return cols


@contextlib.contextmanager
def _signals_held():
    """Hold SIGINT and SIGTERM over a short step that must not be cut in half (removing the
    sidecar: a few files): a signal that arrives is delivered as the step ends, so the
    command still stops, with nothing half deleted. Outside the main thread, where Python
    lets no handler be set, the step runs as it is."""
    got = []

    def hold(signum, frame):
        got.append(signum)

    try:
        before = [(s, signal.signal(s, hold)) for s in (signal.SIGINT, signal.SIGTERM)]
    except ValueError:
        before = []
    try:
        yield
    finally:
        for s, handler in before:
            signal.signal(s, handler)
        if got:
            signal.raise_signal(got[0])


def _run_locked(spec, seed, chunk, parts, bounds, samples, scheduler, progress, on_chunk):
    n = spec["samples"]
    fp = _fingerprint(spec, seed, chunk)
    stamp = parts / "fingerprint"
    path = [parts / f"chunk-{k:06d}.npz" for k in range(len(bounds))]
    held = sorted(parts.glob("chunk-*.npz"))
    if stamp.exists() and stamp.read_text() != fp and held:
        raise ParameterError(f"{str(parts)!r}: holds chunks of a different sweep (spec, seed, "
                             "chunk or the contents of the vehicle or scenario changed); "
                             "remove it to start afresh")
    if not (stamp.exists() and stamp.read_text() == fp):
        for p in held:  # chunks without the stamp that vouches for them
            p.unlink()
    atomic_write_text(stamp, fp)
    for tmp in parts.glob(".chunk-*"):
        tmp.unlink(missing_ok=True)  # temporary files of a killed run
    loaded: dict[int, dict] = {}
    for k, p in enumerate(path):
        if p.exists():
            cols = _load_part(p, bounds[k][1] - bounds[k][0])
            if cols is not None:
                loaded[k] = cols
    todo = [k for k in range(len(bounds)) if k not in loaded]
    done = n - sum(bounds[k][1] - bounds[k][0] for k in todo)
    if progress:
        progress(done, n)

    def finish(k, cols):
        nonlocal done
        _save_part(path[k], cols)
        loaded[k] = cols
        done += bounds[k][1] - bounds[k][0]
        if on_chunk:
            on_chunk(k)
        if progress:
            progress(done, n)

    def piece(k):
        a, b = bounds[k]
        return {name: v[a:b] for name, v in samples.items()}

    if scheduler is None:
        for k in todo:
            inner = None if progress is None else (lambda d, _t, base=done: progress(base + d, n))
            finish(k, run_chunk(spec, piece(k), progress=inner))
    else:
        _run_dask(scheduler, spec, todo, piece, finish)
    chunks = [loaded[k] for k in range(len(bounds))]
    cols = {"sample": np.arange(n)}
    cols.update({name: np.concatenate([c[name] for c in chunks]) for name in chunks[0]})
    return cols


def _run_dask(scheduler, spec, todo, piece, finish) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as e:
        raise ImportError("--scheduler needs Dask: pip install 'skidsteer[dask]'") from e
    with Client(scheduler) as client:
        futures = {client.submit(run_chunk, spec, piece(k), False, pure=False): k for k in todo}
        for fut in as_completed(futures):
            finish(futures[fut], fut.result())


def write_table(cols: dict[str, np.ndarray], path: str | os.PathLike) -> None:
    """Write columns as CSV or Parquet (by extension), atomically."""
    p = Path(path)
    if p.suffix == ".csv":
        names = list(cols)

        def cell(k, v):
            if k == "sample":
                return str(int(v))
            if isinstance(v, str):  # a run's status and reason (no commas or quotes)
                return v
            return repr(float(v))

        lines = [",".join(names)]
        lines += [",".join(cell(k, cols[k][i]) for k in names)
                  for i in range(len(cols[names[0]]))]
        atomic_write_text(p, "\n".join(lines) + "\n")
        return
    pa, pq = _pyarrow()
    with atomic_output(p, suffix=".parquet") as tmp:
        pq.write_table(pa.table(cols), tmp)


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as e:
        raise ImportError("Parquet output needs pyarrow: pip install 'skidsteer[dask]'") from e
    return pa, pq


def summary(cols: dict[str, np.ndarray]) -> str:
    """Table of mean, std and 5/50/95th percentiles of end x, y (m) and heading (rad) over the
    runs that are ``ok``, then the runs that are not (sample, status, reason), if any."""
    head = f"{'quantity':10s} {'mean':>10s} {'std':>10s} {'p5':>10s} {'p50':>10s} {'p95':>10s}"
    lines = [head]
    ok = (np.asarray(cols["status"]) == "ok") if "status" in cols else np.ones(
        len(cols[SUMMARY[0]]), dtype=bool)
    for k in SUMMARY:
        v = np.asarray(cols[k])[ok]
        if not v.size:
            lines.append(f"{k:10s} {'no run ok':>10s}")
            continue
        p5, p50, p95 = np.percentile(v, (5, 50, 95))
        lines.append(f"{k:10s} {v.mean():10.4f} {v.std(ddof=1) if len(v) > 1 else 0.0:10.4f} "
                     f"{p5:10.4f} {p50:10.4f} {p95:10.4f}")
    bad = np.flatnonzero(~ok)
    if bad.size:
        lines.append(f"{bad.size} of {ok.size} runs not ok (NaN in the output; its status and "
                     "reason columns):")
        lines += [f"  sample {int(cols['sample'][i])}: {cols['status'][i]}, {cols['reason'][i]}"
                  for i in bad[:10]]
        if bad.size > 10:
            lines.append(f"  ... and {bad.size - 10} more")
    return "\n".join(lines)


def scatter(cols: dict[str, np.ndarray], path: str | os.PathLike | None = None,
            model: str = "coulomb"):
    """Scatter plot of the end positions in the model's colour
    (:func:`skidsteer.views.plots.colour_of`); saved with :func:`skidsteer.views.plots.save_figure` (and
    closed) if ``path`` is given. Returns the figure."""
    from ..views import plots  # first: it selects the Agg backend unless MPLBACKEND is set

    fig, ax = plots.plt.subplots(figsize=(5, 5), layout="constrained")
    ax.scatter(cols["end_x"], cols["end_y"], s=4, alpha=0.5, color=plots.colour_of(model))
    ax.set_xlabel("end x, plane (m)")
    ax.set_ylabel("end y, plane (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"end positions, {len(cols['end_x'])} runs, model {model}", fontsize=10)
    if path is not None:
        plots.save_figure(fig, path)
        plots.plt.close(fig)
    return fig


def cmd_sweep(args) -> int:
    """``skidsteer sweep``: run, print the summary, optionally plot."""
    spec = load_spec(args.spec)
    check_output(args.plot, "--plot", FIGURE_SUFFIXES)
    from ..progress import Steps

    with Steps("sweep runs") as steps:
        cols = run_sweep(spec, args.output, chunk=args.chunk, seed=args.seed,
                         scheduler=args.scheduler, progress=steps)
    print(summary(cols))
    print(f"wrote {args.output}")
    if args.plot:
        scatter(cols, args.plot, model=spec["model"])
        print(f"wrote {args.plot}")
    return 0


