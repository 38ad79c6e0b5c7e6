"""The one result type: time, named states, inputs, outputs, world pose and parameters used."""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import metrics
from .physics.terrain import Plane
from .vehicle import Vehicle, atomic_write_text

POSE_NAMES = ("X", "Y", "Z", "roll", "pitch", "yaw_world")
"""World pose of the CG, REP-103: position m (z up), fixed-axis roll/pitch/yaw rad."""
POSE_UNITS = ("m", "m", "m", "rad", "rad", "rad")

COMMAND_COLUMNS: dict[str, tuple[tuple[str, ...], str]] = {
    "torque": (("tau_left_cmd", "tau_right_cmd"), "N*m"),
    "hold": ((), ""),
    "speed": (("rim_left_cmd", "rim_right_cmd"), "m/s"),
    "pid": (("rim_left_cmd", "rim_right_cmd"), "m/s"),
}
"""The command columns of each input mode (:mod:`skidsteer.physics.drive`) and their unit: commanded
side torques; none with the wheels held; prescribed rim speeds (``speed``) or the PI loop's
rim-speed set-points (``pid``)."""

_OUTPUT_UNITS = (("N", "N"), ("Z", "N"), ("Fx", "N"), ("Fy", "N"), ("tau_", "N*m"),
                 ("current_", "A"), ("rim_", "m/s"), ("slip_", "m/s"), ("stuck", "1"),
                 ("min_load_ratio", "1"), ("w", "rad/s"), ("kinetic_energy", "J"),
                 ("potential_energy", "J"), ("contact_energy", "J"), ("contact_z", "m"),
                 ("tip_margin", "m"))


def output_unit(name: str) -> str:
    """Unit of a model output by its name (:data:`skidsteer.physics.contact.OUTPUT_NAMES`, the
    listing's and the MuJoCo backend's outputs); ``"1"`` is dimensionless."""
    for prefix, unit in _OUTPUT_UNITS:
        if name.startswith(prefix) and (prefix.endswith("_") or len(prefix) > 2
                                        or name[len(prefix):].isdigit()):
            return unit
    raise KeyError(f"output {name!r}: no unit known")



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
    inputs : (N, 2) the side commands (left, right) of ``input_mode``: torques (N·m) under
        ``"torque"``, rim speeds (m/s) under ``"speed"`` and ``"pid"``, zeros under
        ``"hold"``; their columns are named by mode (:data:`COMMAND_COLUMNS`).
    outputs : dict of (N,) arrays, e.g. wheel loads ``N1..N4`` (N); see the model's docs.
        ``current_left``/``current_right`` (A per motor) are the motor model's currents: NaN
        wherever no motor model runs, that is under the ``coulomb`` model (its drive is the
        torque envelope) and under ``"hold"`` and ``"speed"`` (the rims are locked or imposed
        by an ideal source); numbers for ``slip`` (and MuJoCo's motor drive) under
        ``"torque"`` and ``"pid"``.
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
    input_mode: str = "torque"
    """The inputs' mode: ``"torque"``, ``"hold"``, ``"speed"`` or ``"pid"``."""

    # ---- access -------------------------------------------------------------------------
    def state(self, name: str) -> np.ndarray:
        """One state's history by name."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {self.state_names}") from None

    def to_named(self) -> dict[str, np.ndarray]:
        """All columns by name: time, states, commands (named by :attr:`input_mode`,
        :data:`COMMAND_COLUMNS`), outputs, pose; units in :meth:`units`."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        cols.update({n: self.states[:, i] for i, n in enumerate(self.state_names)})
        names, _ = COMMAND_COLUMNS[self.input_mode]
        cols.update({n: self.inputs[:, i] for i, n in enumerate(names)})
        cols.update(self.outputs)
        cols.update({n: self.pose[:, i] for i, n in enumerate(POSE_NAMES)})
        return cols

    def units(self) -> dict[str, str]:
        """The unit of every column of :meth:`to_named` (``"1"``: dimensionless)."""
        names, cmd_unit = COMMAND_COLUMNS[self.input_mode]
        units = {"t": "s", **dict(zip(self.state_names, self.state_units)),
                 **{n: cmd_unit for n in names}, **{n: output_unit(n) for n in self.outputs},
                 **dict(zip(POSE_NAMES, POSE_UNITS))}
        return {n: units[n] for n in self.to_named()}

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

    def saturation(self, tol: float = 1e-6) -> dict[str, np.ndarray]:
        """Where the drive's limit cut each side's command: ``{"left": (N,) bool, "right":
        ...}``; empty where no drive limit applies (held or prescribed wheels, the listing).

        The torque envelope (``coulomb``, MuJoCo's ``envelope`` drive) is at its limit when
        the delivered torque sits on ``τ_hi(u) = min(τ_max, τ_max (1 − u/v₀))`` or
        ``τ_lo(u)`` (:mod:`skidsteer.physics.drive`) at the side's rim speed ``u``; the DC motor
        (``slip``, MuJoCo's ``motor`` drive) when its current sits on the current limit or
        on what the battery can drive against the back-EMF, ``(±V − Kt G ω)/R``
        (:func:`skidsteer.physics.drive.motor_side_torque`). ``tol`` is relative to the limit.
        """
        if self.input_mode not in ("torque", "pid") or self.model == "thesis-listing":
            return {}
        v, out = self.vehicle, self.outputs
        r = v.geometry.wheel_radius
        motor = self.model == "slip" or (self.model == "mujoco" and str(
            self.settings.get("drive", "")).startswith("DC motor"))
        res = {}
        for side, wheels in (("left", (1, 3)), ("right", (2, 4))):
            if f"rim_{side}" in out:
                u = out[f"rim_{side}"]
            else:  # MuJoCo: the side's wheel speeds
                u = r * (out[f"w{wheels[0]}"] + out[f"w{wheels[1]}"]) / 2
            if motor:
                mo, i = v.motor, out[f"current_{side}"]
                ktg = mo.torque_constant * mo.gear_ratio
                e = ktg * u / r
                lim = tol * max(mo.current_limit if np.isfinite(mo.current_limit) else 0.0,
                                mo.battery_voltage / mo.winding_resistance)
                hi = (mo.battery_voltage - e) / mo.winding_resistance
                lo = (-mo.battery_voltage - e) / mo.winding_resistance
                res[side] = ((np.abs(i) >= mo.current_limit - lim) | (i >= hi - lim)
                             | (i <= lo + lim))
            else:
                tau_max, v0 = v.drive.max_side_torque, v.drive.no_load_speed
                if not np.isfinite(tau_max):
                    continue
                hi = np.minimum(tau_max, tau_max * (1 - u / v0))
                lo = np.maximum(-tau_max, -tau_max * (1 + u / v0))
                tau = out[f"tau_{side}"]
                res[side] = (tau >= hi - tol * tau_max) | (tau <= lo + tol * tau_max)
        return res

    # ---- export -------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike | None = None) -> str:
        """All columns as CSV, written atomically if ``path`` is given. The header row names
        each column with its unit, ``name [unit]`` (``[1]``: dimensionless), e.g. ``t [s]``,
        ``tau_left_cmd [N*m]``; a NaN cell is ``nan``.

        A column a run does not define is NaN: the slip model's motor currents
        ``current_left``, ``current_right`` (A) under ``hold`` and ``speed`` inputs (the wheels
        are locked, or their speed imposed: no motor model drives them) and with the
        envelope drive (a vehicle without a ``[motor]`` table)."""
        cols = self.to_named()
        units = self.units()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow([f"{n} [{units[n]}]" for n in cols])
        data = np.column_stack(list(cols.values()))
        for row in data:
            w.writerow([f"{v:.10g}" for v in row])
        text = buf.getvalue()
        if path is not None:
            atomic_write_text(path, text)
        return text

    def to_pandas(self):
        """A ``pandas.DataFrame`` indexed by time ``t`` (s), columns as :meth:`to_named`;
        ``df.attrs["units"]`` maps every column (and ``t``) to its unit, and ``attrs`` also
        hold ``input_mode``, ``model``, ``scenario`` and ``vehicle`` (needs ``pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install 'skidsteer[pandas]'") from e
        df = pd.DataFrame(self.to_named()).set_index("t")
        df.attrs.update({"units": self.units(), "input_mode": self.input_mode,
                         "model": self.model, "scenario": self.scenario,
                         "vehicle": self.vehicle.name})
        return df

    def plot(self, path: str | os.PathLike | None = None, **kwargs):
        """Summary figure (:func:`skidsteer.views.plots.summary`); saved if ``path`` is given."""
        from .views import plots

        return plots.summary(self, path=path, **kwargs)
