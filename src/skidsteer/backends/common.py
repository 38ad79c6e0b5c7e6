"""What the backends share after a run: the output time grid and the assembly of a
:class:`~skidsteer.trajectory.Trajectory` from sampled states (lift-off and tip-over events)."""

from __future__ import annotations

import math

import numpy as np

from ..trajectory import Event, Trajectory
from . import SimulationError


def time_grid(t0: float, t1: float, dt: float) -> np.ndarray:
    """Samples ``t0, t0 + dt, …`` ending exactly at ``t1`` (s), none past it."""
    n = math.floor((t1 - t0) / dt + 1e-9)
    g = t0 + dt * np.arange(n + 1)
    if t1 - g[-1] > 1e-9 * dt:  # relative to the spacing: a run shorter than dt keeps its end
        g = np.append(g, t1)
    else:  # the last sample is the end, up to rounding (0.01 · 70 = 0.7000000000000001)
        g[-1] = t1
    return g


def segment_edges(inputs, duration: float) -> np.ndarray:
    """``[0, the schedule's switch times inside (0, duration), duration]`` (s): where an
    integration restarts (:mod:`skidsteer.physics.drive` ``breakpoints``)."""
    return np.array([0.0, *(float(b) for b in inputs.breakpoints if 0 < b < duration),
                     float(duration)])


def sample_times(duration: float, output_dt: float, edges: np.ndarray) -> np.ndarray:
    """The output grid over ``[0, duration]`` with the segment ``edges`` (s, increasing, from 0
    to ``duration``) added: a grid sample within ``1e-9 output_dt`` of an edge is that edge
    (rounding, not a sample of its own: ``0.01 · 70`` and a switch at 0.7 s are one sample)."""
    grid = time_grid(0.0, duration, output_dt)
    inner = edges[1:-1]  # the ends are the grid's own first and last samples
    if inner.size == 0:
        return grid
    k = np.searchsorted(inner, grid)
    below = inner[np.maximum(k - 1, 0)]
    above = inner[np.minimum(k, inner.size - 1)]
    gap = np.minimum(np.abs(grid - below), np.abs(grid - above))
    return np.unique(np.concatenate([grid[gap > 1e-9 * output_dt], inner]))


LIFTOFF_MERGE_GAP = 0.05
"""s: lift-off intervals closer than this are one event (a wheel chattering on and off the
ground at a start is one lift-off, not a dozen)."""


def liftoff_intervals(t: np.ndarray, outputs: dict[str, np.ndarray],
                      merge_gap: float = LIFTOFF_MERGE_GAP) -> list[Event]:
    """One event for each lift-off: a sampled interval of non-zero length during which a
    wheel carried no load, intervals less than ``merge_gap`` (s) apart merged into one."""
    off = outputs["min_load_ratio"] <= 0
    if not off.any():
        return []
    loads = np.column_stack([outputs[f"N{i}"] for i in range(1, 5)])
    # runs of consecutive lifted samples: each from a rising to the next falling edge
    edge = np.diff(np.concatenate([[0], off.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1) - 1
    spans = []
    for i, j in zip(starts.tolist(), ends.tolist()):
        if j == i:  # a single sample: no length
            continue
        if spans and t[i] - t[spans[-1][1]] < merge_gap:
            spans[-1] = (spans[-1][0], j, spans[-1][2] + 1)
        else:
            spans.append((i, j, 1))
    events = []
    for i, j, n in spans:
        wheels = (np.flatnonzero((loads[i:j + 1] <= 0).any(axis=0)) + 1).tolist()
        times = f" ({n} times)" if n > 1 else ""
        events.append(Event("liftoff", float(t[i]), f"wheel(s) {wheels} off the ground{times} "
                            f"from {t[i]:.3f} s to {t[j]:.3f} s"))
    return events


def tipover_event(t: np.ndarray, outputs: dict[str, np.ndarray]) -> list[Event]:
    """A ``tipover`` event at the first sample whose static stability margin
    (``tip_margin``, m: :mod:`skidsteer.models.body3d`) is negative, if any."""
    margin = outputs.get("tip_margin")
    if margin is None or not (margin < 0).any():
        return []
    k = int(np.argmax(margin < 0))
    return [Event("tipover", float(t[k]), f"the CG passed over the footprint's edge at "
                  f"{t[k]:.3f} s (tip margin {margin[k]:.3g} m): the robot tips over; the "
                  "motion after it is not physical (no chassis collision)")]


def build_trajectory(model, run, t, states, cmds, outs, events, settings) -> Trajectory:
    """A :class:`Trajectory` from sampled times, states, commands and outputs of ``model``."""
    if not np.all(np.isfinite(states)):
        raise SimulationError("non-finite state in the solution")
    outputs = {n: outs[:, i] for i, n in enumerate(model.output_names)}
    log = list(events)
    if "min_load_ratio" in outputs and not log:
        log.extend(liftoff_intervals(t, outputs))
    log.extend(tipover_event(t, outputs))
    off = getattr(model, "off_map", None)
    why = off(t, states, run.terrain, run.vehicle) if off else None
    if why:
        raise SimulationError(why)
    xy, heading, pose, velocity = model.geometry(states, run.terrain, run.vehicle)
    for what, arr in (("position", xy), ("heading", heading), ("pose", pose),
                      ("velocity", velocity)):
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"non-finite {what} in the solution (an input or parameter "
                                  "too large for float64)")
    return Trajectory(
        t=t, states=states, state_names=model.state_names, state_units=model.state_units,
        inputs=cmds, outputs=outputs, pose=pose, plane_xy=xy, heading=heading,
        velocity=velocity, vehicle=run.vehicle, terrain=run.terrain, model=model.name,
        scenario=run.scenario.name if run.scenario else None, events=log, settings=settings,
        input_mode=run.inputs.mode)
