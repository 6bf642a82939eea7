"""Registries of extension classes: one class per module of a package, found by importing the package.

The coupling algorithms (:data:`biouuv.cosim.algorithms.ALGORITHMS`) and the check metrics
(:data:`biouuv.checks.METRICS`) are registries: a new one is a new module in its package whose class is
decorated with the registry's :meth:`Registry.register`; everything that lists them (the scenario schema, the
command line's choices, SSP import, error messages) reads the registry.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable
from typing import Any


class Registry(dict[str, Any]):
    """Classes by their ``name`` attribute (``kind`` names what they are, for error messages)."""

    def __init__(self, kind: str):
        super().__init__()
        self.kind = kind

    def register(self, cls: Any) -> Any:
        """Class decorator: make ``cls`` available by its ``name``."""
        name = getattr(cls, "name", "")
        if not name:
            raise TypeError(f"{self.kind} {cls.__name__} has no name")
        if name in self and self[name] is not cls:
            raise TypeError(f"two {self.kind}s are called '{name}': {self[name].__name__} and {cls.__name__}")
        self[name] = cls
        return cls

    def discover(self, package: str, path: Iterable[str]) -> None:
        """Import every module of ``package`` (at ``path``) but ``base``: their classes register themselves."""
        for module in pkgutil.iter_modules(path):
            if module.name != "base":
                importlib.import_module(f"{package}.{module.name}")
