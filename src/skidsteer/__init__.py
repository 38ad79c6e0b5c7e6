"""skidsteer: dynamics of skid-steered wheeled robots, starting with the Pioneer 3-AT.

Quick start::

    import skidsteer as ss
    traj = ss.simulate(ss.pioneer3at(), "straight")
    traj.distance(), traj.plot("straight.png")
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
from typing import TYPE_CHECKING

__version__ = "0.1.0"

_EXPORTS = {
    # public name: (module, name there); imported on first use (PEP 562), so that
    # `import skidsteer` and `skidsteer --help` load neither numpy nor the models
    "ConstantTorque": ("physics.drive", "ConstantTorque"),
    "Hold": ("physics.drive", "Hold"),
    "PiecewiseTorque": ("physics.drive", "PiecewiseTorque"),
    "PrescribedSpeed": ("physics.drive", "PrescribedSpeed"),
    "SampledTorque": ("physics.drive", "SampledTorque"),
    "SpeedCommand": ("physics.drive", "SpeedCommand"),
    "read_torque_csv": ("physics.drive", "read_torque_csv"),
    "MARKER": ("metrics", "MARKER"),
    "ModelOptions": ("models", "ModelOptions"),
    "SCENARIOS": ("scenarios", "REGISTRY"),
    "InitialState": ("scenarios", "InitialState"),
    "Reference": ("scenarios", "Reference"),
    "Scenario": ("scenarios", "Scenario"),
    "MODELS": ("simulate", "MODELS"),
    "SimulationError": ("simulate", "SimulationError"),
    "simulate": ("simulate", "simulate"),
    "FLAT": ("physics.terrain", "FLAT"),
    "Plane": ("physics.terrain", "Plane"),
    "Trajectory": ("trajectory", "Trajectory"),
    "ParameterError": ("vehicle", "ParameterError"),
    "Vehicle": ("vehicle", "Vehicle"),
    "load": ("vehicle", "load"),
    "pioneer3at": ("vehicle", "pioneer3at"),
    "save": ("vehicle", "save"),
}

if TYPE_CHECKING:  # the same names for type checkers and the API reference
    from .metrics import MARKER
    from .models import ModelOptions
    from .physics.drive import (
        ConstantTorque,
        Hold,
        PiecewiseTorque,
        PrescribedSpeed,
        SampledTorque,
        SpeedCommand,
        read_torque_csv,
    )
    from .physics.terrain import FLAT, Plane
    from .scenarios import REGISTRY as SCENARIOS
    from .scenarios import InitialState, Reference, Scenario
    from .simulate import MODELS, SimulationError, simulate
    from .trajectory import Trajectory
    from .vehicle import ParameterError, Vehicle, load, pioneer3at, save


def __getattr__(name: str):
    """A public name (:data:`_EXPORTS`) or a submodule (``skidsteer.views.plots``), imported now."""
    if name in _EXPORTS:
        module, attr = _EXPORTS[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
    elif importlib.util.find_spec(f"{__name__}.{name}") is not None:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


class _Package(types.ModuleType):
    """The package's module type: importing the submodule ``skidsteer.simulate`` binds it as
    the package's attribute ``simulate``, where the public name is the function (as it was
    when this file imported it eagerly)."""

    def __setattr__(self, name: str, value) -> None:
        if name == "simulate" and isinstance(value, types.ModuleType):
            value = value.simulate
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

GYM_ENV_ID = "skidsteer/SkidSteer-v0"
"""The Gymnasium environment (:class:`skidsteer.control.env.SkidSteerEnv`): registered with
Gymnasium once both are imported, in either order, so that ``gymnasium.make(GYM_ENV_ID)``
works after ``import skidsteer`` without importing Gymnasium here (it takes longer to import
than all of skidsteer's start-up)."""


def _register_gym_env(gym) -> None:
    if GYM_ENV_ID not in gym.registry:
        gym.register(id=GYM_ENV_ID, entry_point="skidsteer.control.env:SkidSteerEnv",
                     vector_entry_point="skidsteer.control.env:make_vector")


class _GymnasiumHook(importlib.abc.MetaPathFinder):
    """Registers the environment right after ``gymnasium`` is imported (a post-import hook:
    it wraps the loader that the other finders return for ``gymnasium``)."""

    busy = False

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium" or self.busy:
            return None
        self.busy = True  # the other finders answer for it
        try:
            spec = importlib.util.find_spec(name)
        finally:
            self.busy = False
        if spec is None or spec.loader is None:
            return spec
        exec_module = spec.loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            _register_gym_env(module)
            if self in sys.meta_path:
                sys.meta_path.remove(self)

        spec.loader.exec_module = exec_and_register
        return spec


if "gymnasium" in sys.modules:
    _register_gym_env(sys.modules["gymnasium"])
else:
    sys.meta_path.insert(0, _GymnasiumHook())

__all__ = [
    "FLAT",
    "MARKER",
    "MODELS",
    "SCENARIOS",
    "ConstantTorque",
    "Hold",
    "InitialState",
    "ModelOptions",
    "ParameterError",
    "PiecewiseTorque",
    "Plane",
    "PrescribedSpeed",
    "Reference",
    "SampledTorque",
    "Scenario",
    "SimulationError",
    "SpeedCommand",
    "Trajectory",
    "Vehicle",
    "load",
    "pioneer3at",
    "read_torque_csv",
    "save",
    "simulate",
]
