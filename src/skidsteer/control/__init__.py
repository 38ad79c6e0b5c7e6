"""Closed-loop control: plants, observations, reference paths, tracking controllers, MPC,
linearisation and the interfaces planners and learners use (issues 12 and 24;
docs/control.md).

One file per concern: :mod:`.plant` (models advanced per hold interval), :mod:`.observe`
(what a controller sees), :mod:`.paths` (shapes and speed profiles), :mod:`.limits` (the
steady turns the drive can hold), :mod:`.estimate` (the ICR Kalman filter), :mod:`.controllers`
(pure pursuit, Kanayama, Kozłowski–Pazderski, Caracciolo–De Luca–Iannitti), :mod:`.mpc` (CasADi), :mod:`.loop` (the
zero-order-hold loop and tracking figures), :mod:`.track` (one run as the CLI does it),
:mod:`.linearize`, :mod:`.interfaces`
(python-control and CasADi exports), :mod:`.env` (Gymnasium), :mod:`.plot`.
"""

from __future__ import annotations

import importlib

CONTROLLERS = ("pure-pursuit", "kanayama", "kozlowski", "caracciolo", "mpc")
"""Controller names of :func:`.controllers.make` (and the CLI's ``--controller``)."""

INTERNAL_MODELS = ("unicycle", "icr", "dynamic")
"""The MPC's internal models (:mod:`.mpc`; the CLI's ``--internal-model``)."""

_EXPORTS = {
    # public name: module; imported on first use (PEP 562), so that `skidsteer track --help`
    # imports neither numpy nor the plant
    "Caracciolo": "controllers", "Kanayama": "controllers", "Kozlowski": "controllers",
    "PurePursuit": "controllers", "make": "controllers",
    "TrackingResult": "loop", "run_closed_loop": "loop",
    "Observation": "observe", "Sensor": "observe",
    "Path": "paths", "Reference": "paths", "time_parametrise": "paths",
    "UNICYCLE": "plant", "Plant": "plant",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["CONTROLLERS", "INTERNAL_MODELS", "UNICYCLE", "Caracciolo", "Kanayama", "Kozlowski",
           "Observation", "Path", "Plant", "PurePursuit", "Reference", "Sensor", "TrackingResult",
           "make", "run_closed_loop", "time_parametrise"]
