"""The models, one module each, registered in :data:`MODELS` (interface: :mod:`.base`).

* ``coulomb`` (:mod:`.coulomb`): the thesis's chapter 3 with one friction circle per contact,
  massless wheels, exact stick and the thesis's torque envelope.
* ``slip`` (:mod:`.slip`): wheel spin as state, a choice of friction laws, the DC motor and PI
  wheel-speed loop: the faithful model.
* ``thesis-listing`` (:mod:`.thesis_listing`): the appendix MATLAB code as printed, a
  reproduction kept as a reference.
* ``body3d`` (:mod:`.body3d`): ``slip``'s tyres and drive on a 6-DOF chassis whose wheels meet
  any terrain at their own contact points (compliant contact, optional suspension).

A new model is one module with the attributes of :class:`.base.Model` plus one entry in
:data:`MODELS`.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from types import ModuleType
from typing import TYPE_CHECKING, ClassVar

from ..vehicle import ParameterError
from .options import ModelOptions

if TYPE_CHECKING:
    from .base import Model


class _Registry(Mapping[str, ModuleType]):
    """Model name → its module, each imported on first use, so that the names (``skidsteer run
    --help`` lists them) cost no numpy; ``tests/test_models_registry.py`` checks that every
    module's own ``name`` is its key here."""

    _MODULES: ClassVar[dict[str, str]] = {"coulomb": "coulomb", "slip": "slip",
                                          "thesis-listing": "thesis_listing", "body3d": "body3d"}

    def __getitem__(self, name: str) -> ModuleType:
        return importlib.import_module(f".{self._MODULES[name]}", __name__)

    def __iter__(self) -> Iterator[str]:
        return iter(self._MODULES)

    def __len__(self) -> int:
        return len(self._MODULES)


MODELS: Mapping[str, ModuleType] = _Registry()


def get(name: str) -> Model:
    """The registered model called ``name``."""
    if not isinstance(name, str) or name not in MODELS:
        raise ParameterError(f"model = {name!r}: must be one of {sorted(MODELS)}")
    return MODELS[name]


def __getattr__(name: str):
    if name == "Model":  # the protocol, for type hints; imports numpy, so only when asked
        from .base import Model
        return Model
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MODELS", "Model", "ModelOptions", "get"]
