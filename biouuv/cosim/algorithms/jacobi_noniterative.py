"""``jacobi-noniterative``: Jacobi that never re-solves a real algebraic loop at a communication point.

Each loop then carries a one-step delay — what OSP libcosim does while stepping (README "The same system in
OSP libcosim"), so a looped system can be compared with it step for step. Initialisation still settles
the loop to the tolerance.
"""

from __future__ import annotations

from biouuv.cosim.algorithms.base import register_algorithm
from biouuv.cosim.algorithms.jacobi import Jacobi


@register_algorithm
class JacobiNonIterative(Jacobi):
    name = "jacobi-noniterative"
    summary = "Jacobi without re-solving algebraic loops: each loop carries a one-step delay (as OSP libcosim)"
    iterates_loops = False
