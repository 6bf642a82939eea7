"""Coupling algorithms, one module each; importing this package registers every one of them.

- :mod:`.base` — the :class:`Algorithm` interface, the registry :data:`ALGORITHMS`, the loop solver;
- :mod:`.gauss_seidel` — ``gauss-seidel`` (default), :mod:`.jacobi` — ``jacobi``,
  :mod:`.jacobi_noniterative` — ``jacobi-noniterative`` (Jacobi without loop iteration, as libcosim).

A new algorithm is a new module here with one registered class (README "Extending biouuv").
"""

from __future__ import annotations

from biouuv.cosim.algorithms.base import (
    ALGORITHMS,
    Algorithm,
    LoopNotConvergedError,
    PlanContext,
    propagate,
    register_algorithm,
)

DEFAULT_ALGORITHM = "gauss-seidel"

ALGORITHMS.discover(__name__, __path__)


def algorithm_names() -> tuple[str, ...]:
    """Every registered algorithm, the default first."""
    return (DEFAULT_ALGORITHM, *sorted(n for n in ALGORITHMS if n != DEFAULT_ALGORITHM))


def unknown_algorithm(name: str) -> str | None:
    """None if ``name`` is a registered algorithm, else what to tell the user."""
    if name in ALGORITHMS:
        return None
    from biouuv.scenario import did_you_mean

    return f"unknown algorithm '{name}'{did_you_mean(name, ALGORITHMS)}; use one of {algorithm_names()}"


__all__ = [
    "ALGORITHMS",
    "DEFAULT_ALGORITHM",
    "Algorithm",
    "LoopNotConvergedError",
    "PlanContext",
    "algorithm_names",
    "propagate",
    "register_algorithm",
    "unknown_algorithm",
]
