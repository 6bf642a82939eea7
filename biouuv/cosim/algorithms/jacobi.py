"""Jacobi: every FMU's inputs are set from the values at t_n, all step, then all outputs are read (as OSP
libcosim does). A feedthrough output therefore reaches its consumers one step late; the order is immaterial
(the scenario's)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from biouuv.cosim.algorithms.base import Algorithm, PlanContext, has_feedthrough, register_algorithm

if TYPE_CHECKING:
    from biouuv.cosim.graph import Connection
    from biouuv.cosim.layout import Values


@register_algorithm
class Jacobi(Algorithm):
    name = "jacobi"
    summary = "every FMU steps from the same communication point; feedthrough outputs arrive one step late"

    @classmethod
    def stepping_order(
        cls, instances: Sequence[str], connections: Sequence[Connection], feedthrough: dict[str, set[str] | None]
    ) -> tuple[list[str], list[list[str]]]:
        return list(instances), []  # every FMU steps from the same point: the order is immaterial

    @classmethod
    def sampling(cls, conn: Connection, context: PlanContext) -> tuple[str, bool]:
        text = "value at the start of the step (Jacobi)"
        if has_feedthrough(conn.source):
            return text + "; the source output feeds through, so it reflects inputs one step old", True
        return text, False

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        #: every FMU steps at the base rate: each instance's do_step looked up once
        self._single_rate = (
            [node.instance.do_step for node in self.nodes] if all(node.rate == 1 for node in self.nodes) else None
        )

    def step(self, n: int, t: float, values: Values) -> str | None:
        h = self.h
        nodes = self.nodes
        single = self._single_rate
        if single is not None:
            for node in nodes:
                node.set_inputs(values)
            request = None
            for do_step in single:
                said = do_step(t, h)
                if said is not None and request is None:
                    request = said
            for node in nodes:
                node.get_outputs(values)
            return request
        starting = [node for node in nodes if node.rate == 1 or n % node.rate == 0]
        for node in starting:
            node.set_inputs(values)
        requests = [node.instance.do_step(t, node.rate * h) for node in starting]
        for node in nodes:
            if node.rate == 1 or (n + 1) % node.rate == 0:
                node.get_outputs(values)
        return next((r for r in requests if r is not None), None)
