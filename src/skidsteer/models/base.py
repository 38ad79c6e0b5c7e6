"""The model interface: what every model gives the backends (:class:`Model`).

A model is one module in :mod:`skidsteer.models` and one object registered in
:data:`skidsteer.models.MODELS`. It is pure: ``rhs`` has no hidden state and never reads
files, prints or plots; controller memory and wheel spin are ODE states. Every backend
(:mod:`skidsteer.backends`) consumes this interface only, so a new model is one file plus one
registry line.

Data flow::

    Vehicle, Terrain, options ──params()──▶ p (flat NamedTuple of floats and ints)
    InitialState ──initial_state()──▶ x0 (numpy array, state_names order)
    (x, command, mode code, p) ──rhs()──▶ (ẋ, outputs)        one scalar function
    states ──geometry()──▶ plane x–y, heading, world pose, body velocity (REP-103)

``rhs(y, cmd_left, cmd_right, mode, p)`` takes the state ``y`` (indexable, :attr:`state_names`
order), the side commands (N·m for torque mode, rim speeds m/s for the speed modes), the mode
code (:data:`skidsteer.physics.contact.MODE_CODES`) and the parameters, and returns two tuples of floats:
``ẏ`` and the outputs (:attr:`output_names`). It is plain scalar Python so that
:mod:`skidsteer.backends.compiled` compiles the same source with numba.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class Model(Protocol):
    """Protocol of a skidsteer model (see the module docstring)."""

    name: str
    """Registry name, e.g. ``"slip"``."""
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    output_names: tuple[str, ...]
    modes: tuple[str, ...]
    """Input modes accepted: ``"torque"``, ``"hold"``, ``"speed"``, ``"pid"``."""
    tolerances: tuple[float, float]
    """Default ``(rtol, atol)``."""

    def params(self, vehicle, terrain, options) -> Any:
        """Flat parameters for :meth:`rhs` from a vehicle, a terrain and numerical options."""

    def method_for(self, mode: str, vehicle, inputs=None) -> str:
        """Default scipy method of the reference backend for input ``mode`` on ``vehicle``,
        driven by the schedule ``inputs`` where known (the compiled backend runs its
        counterpart, :func:`skidsteer.backends.compiled_method`)."""

    def check_mode(self, vehicle, mode: str) -> None:
        """Raise ParameterError where the vehicle lacks what ``mode`` needs."""

    def initial_state(self, initial, terrain, vehicle) -> np.ndarray:
        """State vector at the start from an :class:`~skidsteer.scenarios.InitialState`."""

    def rhs(self, y, cmd_left: float, cmd_right: float, mode: int, p) -> tuple[tuple, tuple]:
        """``(ẏ, outputs)``; the module-level function the compiled backend jits."""

    def liftoff(self, outputs) -> float:
        """Smallest raw wheel load over weight (< 0 once a wheel has lifted off)."""

    def geometry(self, states: np.ndarray, terrain, vehicle) -> tuple:
        """``(plane_xy (N, 2), heading (N,), world pose (N, 6), body velocity (N, 3))``."""


def plane_pose(terrain, xy: np.ndarray, heading: np.ndarray, h: float) -> np.ndarray:
    """World pose (N, 6: X, Y, Z in m; roll, pitch, yaw in rad) of a CG at plane coordinates
    ``xy`` (m), height ``h`` (m) above the plane, in-plane heading ψ (rad).

    The body's attitude is ``R = P Rz(ψ)`` with ``P`` the plane's rotation
    (:meth:`~skidsteer.physics.terrain.Plane.rotation`); its ZYX angles
    (:func:`skidsteer.physics.frames.rpy_from_matrix`) need only five entries, in closed form
    (``c, s = cos ψ, sin ψ``)::

        R00 = P00 c + P01 s    R10 = P10 c + P11 s    R20 = P20 c + P21 s
        R21 = P21 c − P20 s    R22 = P22
        yaw = atan2(R10, R00)   pitch = asin(−R20)   roll = atan2(R21, R22)

    (the stacked 3×3 products cost more than the integration of a short run).
    """
    r_wp = terrain.rotation()
    local = np.column_stack([xy, np.full(len(xy), h)])
    pos = local @ r_wp.T
    c, s = np.cos(heading), np.sin(heading)
    r00, r10 = r_wp[0, 0] * c + r_wp[0, 1] * s, r_wp[1, 0] * c + r_wp[1, 1] * s
    r20, r21 = r_wp[2, 0] * c + r_wp[2, 1] * s, r_wp[2, 1] * c - r_wp[2, 0] * s
    roll = np.arctan2(r21, np.full(len(c), r_wp[2, 2]))
    pitch = np.arcsin(np.clip(-r20, -1.0, 1.0))
    return np.column_stack([pos, roll, pitch, np.arctan2(r10, r00)])


def contact_liftoff(outputs) -> float:
    """:meth:`Model.liftoff` of a model whose outputs are :data:`skidsteer.physics.contact.OUTPUT_NAMES`
    (the smallest raw load over weight comes last)."""
    return outputs[-1]


def planar_geometry(states: np.ndarray, terrain, vehicle) -> tuple:
    """:meth:`Model.geometry` of a model whose states start ``x, y, yaw, vx, vy, wz``."""
    xy, heading = states[:, :2], states[:, 2]
    pose = plane_pose(terrain, xy, heading, vehicle.geometry.cg_height)
    return xy, heading, pose, states[:, 3:6]
