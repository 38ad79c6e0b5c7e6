"""The one result type: time, named states, inputs, outputs, world pose and parameters used."""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import metrics
from .terrain import Plane
from .vehicle import Vehicle, atomic_write_text

POSE_NAMES = ("X", "Y", "Z", "roll", "pitch", "yaw_world")
"""World pose of the CG, REP-103: position m (z up), fixed-axis roll/pitch/yaw rad."""



@dataclass(frozen=True)
class Event:
    """Why and when a run ended early (or noteworthy moments)."""

    kind: str
    time: float
    detail: str = ""


@dataclass
class Trajectory:
    """Simulation result.

    Attributes
    ----------
    t : (N,) s.
    states : (N, k) in the model's own state layout, named by ``state_names``.
    inputs : (N, 2) commanded side torques (left, right), N·m.
    outputs : dict of (N,) arrays, e.g. wheel loads ``N1..N4`` (N); see the model's docs.
    pose : (N, 6) world pose of the CG, :data:`POSE_NAMES`.
    plane_xy : (N, 2) CG position in terrain-plane coordinates, m.
    heading : (N,) in-plane heading, rad.
    velocity : (N, 3) CG velocity in body axes (REP-103) and yaw rate: vx, vy (m/s), wz (rad/s),
        whatever the model's own state layout.
    """

    t: np.ndarray
    states: np.ndarray
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    inputs: np.ndarray
    outputs: dict[str, np.ndarray]
    pose: np.ndarray
    plane_xy: np.ndarray
    heading: np.ndarray
    velocity: np.ndarray
    vehicle: Vehicle
    terrain: Plane
    model: str
    scenario: str | None = None
    events: list[Event] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)

    # ---- access -------------------------------------------------------------------------
    def state(self, name: str) -> np.ndarray:
        """One state's history by name."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {self.state_names}") from None

    def to_named(self) -> dict[str, np.ndarray]:
        """All columns by name: time, states, inputs, outputs, pose."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        cols.update({n: self.states[:, i] for i, n in enumerate(self.state_names)})
        cols["tau_left_cmd"], cols["tau_right_cmd"] = self.inputs[:, 0], self.inputs[:, 1]
        cols.update(self.outputs)
        cols.update({n: self.pose[:, i] for i, n in enumerate(POSE_NAMES)})
        return cols

    @property
    def final(self) -> dict[str, float]:
        """Last sample of every column."""
        return {k: float(v[-1]) for k, v in self.to_named().items()}

    # ---- metrics ------------------------------------------------------------------------
    def distance(self) -> float:
        """Straight-line displacement of the CG from start to end, m (along the plane)."""
        return metrics.displacement(self.plane_xy)

    def path_length(self, point: tuple[float, float] = (0.0, 0.0)) -> float:
        """Length of the path of a body point (default the CG), m."""
        return metrics.path_length(self.point_path(point))

    def point_path(self, point: tuple[float, float]) -> np.ndarray:
        """Plane path (N, 2) of the body point ``point`` (body x, y in m)."""
        return metrics.body_point_track(self.plane_xy, self.heading, point)

    def steady_from(self, point: tuple[float, float] = (0.0, 0.0),
                    tol: float = metrics.STEADY_TOLERANCE) -> float:
        """Start (s) of the steady part of the run for a body point: the first time after
        which its velocity in body axes and the yaw rate stay within ``tol`` (relative) of
        their final values (:func:`skidsteer.metrics.steady_index`)."""
        return float(self.t[metrics.steady_index(self.velocity, point, tol)])

    def circle(self, point: tuple[float, float] = (0.0, 0.0), t_from: float | None = None,
               **rule) -> metrics.CircleFit:
        """Least-squares circle through a body point's path over the steady part of the run.

        Parameters
        ----------
        point : (x, y)
            Body point, m (body axes); default the CG, the thesis's marker is :data:`MARKER`.
        t_from : float, optional
            Start of the fitted window, s; default the steady-state rule's
            (:meth:`steady_from`).
        **rule
            ``tol``, ``min_turn`` (rad), ``max_relative_residual``: the rule's constants
            (:func:`skidsteer.metrics.steady_circle`).

        Returns
        -------
        skidsteer.metrics.CircleFit
            Diameter and RMS residual (m), window start, heading change, centre; its
            ``diameter`` is None, with a ``reason``, where the path is no circle.
        """
        return metrics.steady_circle(self.t, self.plane_xy, self.heading, self.velocity,
                                     point, t_from, **rule)

    def circle_diameter(self, point: tuple[float, float] = (0.0, 0.0),
                        t_from: float | None = None) -> float:
        """Diameter (m) of :meth:`circle`: the steady part's circle through a body point's
        path (default the CG), or NaN where that path is no circle."""
        d = self.circle(point, t_from).diameter
        return float("nan") if d is None else d

    # ---- export -------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """All columns as CSV (header = names); written atomically if ``path`` is given.

        A column a run does not define is NaN (``nan``): the slip model's motor currents
        ``current_left``, ``current_right`` (A) under ``hold`` and ``speed`` inputs (the wheels
        are locked, or their speed imposed: no motor model drives them) and with the
        envelope drive (a vehicle without a ``[motor]`` table)."""
        cols = self.to_named()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols.keys())
        data = np.column_stack(list(cols.values()))
        for row in data:
            w.writerow([f"{v:.10g}" for v in row])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text

    def to_pandas(self):
        """A ``pandas.DataFrame`` indexed by time (needs the optional ``pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install 'skidsteer[pandas]'") from e
        return pd.DataFrame(self.to_named()).set_index("t")

    def plot(self, path: str | os.PathLike | None = None, **kwargs):
        """Summary figure (:func:`skidsteer.plots.summary`); saved if ``path`` is given."""
        from . import plots

        return plots.summary(self, path=path, **kwargs)
