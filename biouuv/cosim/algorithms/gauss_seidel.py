"""Gauss-Seidel (the default): FMUs step one after the other in the plan's order.

Each FMU's inputs are set from the newest values, so an FMU later in the order sees the t_{n+1} outputs of
those before it; then it steps, then its outputs are read. With state-type sources first, a feedthrough
controller sees the plant at t_{n+1} and its output is held by the plant over the next step — a
zero-order hold sampled at each communication point (``tests/platform/test_cosim_accuracy.py``: the demo
matches its sampled monolithic reference to 1e-10). The order is the topological order of the FMU-level
feedthrough graph (:func:`biouuv.cosim.graph.stepping_order`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from biouuv.cosim import chain
from biouuv.cosim.algorithms.base import Algorithm, PlanContext, has_feedthrough, register_algorithm

if TYPE_CHECKING:
    from biouuv.cosim.graph import Connection
    from biouuv.cosim.layout import Values


@register_algorithm
class GaussSeidel(Algorithm):
    name = "gauss-seidel"
    summary = "FMUs step in dependency order, each seeing the newest outputs of those before it"

    @classmethod
    def sampling(cls, conn: Connection, context: PlanContext) -> tuple[str, bool]:
        if context.position[conn.source_instance] < context.position[conn.target_instance]:
            return "newest value: the source steps first (Gauss-Seidel)", False
        late = has_feedthrough(conn.source) and _stale_feedthrough(conn, context)
        return "value at the start of the step: the source steps later", late

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        #: every FMU steps at the base rate: each node's advance (set inputs, step, read outputs) in turn
        self._single_rate = all(node.rate == 1 for node in self.nodes)
        #: the whole step in one C call (biouuv/cosim/chain.py) while every node is eligible; None: not
        #: (yet) decided, False: the Python loop. Dropped when a node's feeds change (events).
        self._chain_possible = self._single_rate and not self.loop_nodes
        self._chain: chain.ChainStep | bool | None = None if self._chain_possible else False
        for node in self.nodes:
            node.on_change.append(self._feeds_changed)

    def _feeds_changed(self) -> None:
        if self._chain_possible:
            self._chain = None

    def step(self, n: int, t: float, values: Values) -> str | None:
        h = self.h
        request = None
        stepper = self._chain
        if stepper is None:
            stepper = self._chain = chain.chain_for(self.nodes) or False
        if stepper is not False:
            return stepper(t, h)
        if self._single_rate:
            for node in self.nodes:
                said = node.advance(t, h, values)
                if said is not None:
                    request = request or said
            return request
        for node in self.nodes:
            k = node.rate
            if k == 1:
                node.set_inputs(values)
                said = node.instance.do_step(t, h)
                node.get_outputs(values)
                if said is not None:
                    request = request or said
                continue
            if n % k == 0:
                node.set_inputs(values)
                said = node.instance.do_step(t, k * h)
                if said is not None:
                    request = request or said
            if (n + 1) % k == 0:
                node.get_outputs(values)
        return request


def _stale_feedthrough(conn: Connection, context: PlanContext) -> bool:
    """A source that steps after its target and whose output feeds through from an input that is itself fed
    by an FMU stepping after the source: that value is one step old."""
    deps = conn.source.dependencies
    src = conn.source_instance
    position = context.position
    feeding = [c for (inst, name), c in context.inputs_from.items() if inst == src and (deps is None or name in deps)]
    return any(position[c.source_instance] >= position[src] for c in feeding)
