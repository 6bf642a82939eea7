"""Synthetic FMUs for unit tests of the master: model descriptions and instances written in Python, no fmpy,
no FMU file. Their outputs are closed-form functions of time, inputs and state, so what the coupling does
(who sees which value when) can be checked exactly, in milliseconds.

- :func:`variable` / :class:`Description` — what binding, the plan and the layout read of an FMU;
- :class:`Block` — an instance: ``output(t, u, x)`` gives the outputs at the block's time ``t`` from its
  inputs ``u`` and state ``x``; ``advance(t, h, u, x)`` the state after a step (default: none);
- :func:`bound` — a scenario text bound to such descriptions (the real loader and :func:`bind`);
- :func:`run` — a whole run of the master (:class:`biouuv.cosim.engine.Run`) with blocks for instances.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from biouuv.cosim.binding import BoundSystem, bind, bind_experiment
from biouuv.cosim.engine import Run, RunOptions, RunResult
from biouuv.cosim.fmu import VariableInfo
from biouuv.scenario import load_scenario


def variable(
    name: str,
    causality: str,
    vr: int,
    *,
    type: str = "Real",
    depends: Sequence[str] | None = (),
    start: Any = None,
    unit: str | None = None,
    unit_base: tuple | None = None,
    variability: str | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
) -> VariableInfo:
    """A variable as :class:`~biouuv.cosim.fmu.FmuDescription` gives it (``depends`` for outputs; None: all)."""
    if variability is None:
        variability = "fixed" if causality == "parameter" else ("continuous" if type == "Real" else "discrete")
    return VariableInfo(
        name=name,
        value_reference=vr,
        type=type,
        fmi_type=type,
        causality=causality,
        variability=variability,
        initial=None,
        start=start,
        unit=unit,
        unit_base=unit_base,
        min=minimum,
        max=maximum,
        description="",
        dependencies=tuple(depends) if causality == "output" and depends is not None else None,
    )


@dataclass
class Description:
    """The parts of :class:`~biouuv.cosim.fmu.FmuDescription` the master reads before instantiating."""

    name: str
    variables: dict[str, VariableInfo]
    default_step: float | None = None
    default_tolerance: float | None = None
    generation_tool: str = "biouuv (synthetic: outputs computed on demand)"
    can_handle_variable_step: bool = True
    can_get_set_state: bool = True
    fmi_major: int = 2
    has_event_mode: bool = False
    sha256: str = "0" * 64
    path: Path = field(init=False)

    def __post_init__(self) -> None:
        self.path = Path(f"{self.name}.fmu")

    @classmethod
    def of(cls, name: str, *variables: VariableInfo, **options: Any) -> Description:
        return cls(name, {v.name: v for v in variables}, **options)

    def unsupported(self) -> str | None:
        return None

    def close(self) -> None:
        pass


class _Port:
    def __init__(self, block: Block, vrs: Sequence[int], setter: bool):
        self.block, self.vrs, self.setter, self.count = block, list(vrs), setter, len(vrs)

    def get(self) -> list[float]:
        return [self.block.read(vr) for vr in self.vrs]

    def set(self, values: Sequence[float]) -> None:
        for vr, value in zip(self.vrs, values, strict=True):
            self.block.values[vr] = value


class Block:
    """A synthetic instance (see the module docstring). ``steps`` lists each ``(t, h)`` it was stepped with."""

    def __init__(
        self,
        description: Description,
        output: Callable[[float, dict[str, Any], Any], dict[str, float]],
        advance: Callable[[float, float, dict[str, Any], Any], Any] | None = None,
        x0: Any = 0.0,
        strict: bool = False,
    ):
        #: as FMI 2 co-simulation (and FMI 3 Step Mode) allow: outside initialisation (and Event Mode) the
        #: outputs are those of the last step, whatever was set since
        self.strict = strict
        self.mode = "instantiated"
        self.event_mode = False  # FMI 3 eventModeUsed (set by :func:`run` from the bound component)
        self.calls: list[str] = []  # the Event Mode and state calls, in order
        self.cached: dict[str, float] = {}
        self.description = description
        self.name = description.name
        self.output = output
        self.advance = advance
        self.x = x0
        self.t = math.nan
        self.values: dict[int, Any] = {v.value_reference: v.start for v in description.variables.values()}
        self.by_vr = {v.value_reference: v for v in description.variables.values()}
        self.steps: list[tuple[float, float]] = []
        self.log: list[str] = []
        self.dead = self.fatal = False

    def _inputs(self) -> dict[str, Any]:
        return {v.name: self.values[vr] for vr, v in self.by_vr.items() if v.causality in ("input", "parameter")}

    def read(self, vr: int) -> Any:
        var = self.by_vr[vr]
        if var.causality == "output":
            if self.strict and self.mode not in ("initialization", "event"):
                return self.cached[var.name]
            return self.output(self.t, self._inputs(), self.x)[var.name]
        return self.values[vr]

    def _cache(self) -> None:
        self.cached = self.output(self.t, self._inputs(), self.x)

    # ---- the instance interface the master uses ---------------------------------------------------------
    def instantiate(self) -> None:
        pass

    def enter_initialization(self, start: float, stop: float | None, tolerance: float | None = None) -> None:
        self.t = start
        self.mode = "initialization"

    def exit_initialization(self) -> None:
        self._cache()
        self.mode = "event" if self.event_mode else "step"

    def enter_event_mode(self) -> None:
        assert self.event_mode and self.mode == "step", (self.name, self.mode)
        self.calls.append("enter_event_mode")
        self.mode = "event"

    def update_discrete_states(self) -> None:
        assert self.mode == "event", (self.name, self.mode)
        self.calls.append("update_discrete_states")

    def enter_step_mode(self) -> None:
        assert self.mode == "event", (self.name, self.mode)
        self.calls.append("enter_step_mode")
        self._cache()
        self.mode = "step"

    def leave_event_mode(self) -> None:
        self.update_discrete_states()
        self.enter_step_mode()

    def get_state(self) -> Any:
        self.calls.append("get_state")
        return (self.x, self.t, dict(self.values), dict(self.cached), len(self.steps))

    def set_state(self, state: Any) -> None:
        self.calls.append("set_state")
        self.x, self.t, values, cached, n = state
        self.values, self.cached = dict(values), dict(cached)
        del self.steps[n:]

    def free_state(self, state: Any) -> None:
        pass

    def real_port(self, value_references: Sequence[int], setter: bool) -> _Port:
        return _Port(self, value_references, setter)

    def set_value(self, var: VariableInfo, value: Any) -> None:
        self.values[var.value_reference] = value

    def get_value(self, var: VariableInfo) -> Any:
        return self.read(var.value_reference)

    def do_step(self, t: float, h: float) -> None:
        assert self.mode == "step", (self.name, self.mode)
        self.steps.append((t, h))
        if self.advance is not None:
            self.x = self.advance(t, h, self._inputs(), self.x)
        self.t = t + h
        self._cache()

    def terminate_and_free(self) -> None:
        pass


def bound(tmp_path: Path, text: str, descriptions: dict[str, Description], **overrides: Any) -> BoundSystem:
    """``text`` (a scenario; components name any FMU, their descriptions are given) bound to ``descriptions``."""
    path = tmp_path / "synthetic.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    return bind(scenario, dict(descriptions), bind_experiment(scenario, **overrides))  # type: ignore[arg-type]


def run(system: BoundSystem, blocks: dict[str, Block], out: Path) -> RunResult:
    """A whole run of the master with ``blocks`` as the instances (results in ``out``)."""
    master = Run(system, RunOptions(out_dir=out, plot=False, progress=False, status_interval=None))

    def make_instance(component: Any) -> Block:
        block = blocks[component.name]
        block.event_mode = component.event_mode
        return block

    master.execution.make_instance = make_instance
    return master.execute()


H = 0.1  # the base step of the systems below [s]


# ---- the blocks most tests use ------------------------------------------------------------------------------
def clock(name: str) -> tuple[Description, Block]:
    """y = t: a state-type output (no input)."""
    desc = Description.of(name, variable("y", "output", 1))
    return desc, Block(desc, lambda t, u, x: {"y": t})


def gain(name: str, k: float, bias: Callable[[float], float] = lambda t: 0.0) -> tuple[Description, Block]:
    """y = k·u + bias(t): direct feedthrough of the input u (start 0)."""
    desc = Description.of(name, variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
    return desc, Block(desc, lambda t, u, x: {"y": k * u["u"] + bias(t)})


def integrator(name: str) -> tuple[Description, Block]:
    """x' = u by explicit Euler, y = x: a state output (no feedthrough)."""
    desc = Description.of(name, variable("u", "input", 1, start=0.0), variable("y", "output", 2))
    return desc, Block(desc, lambda t, u, x: {"y": x}, advance=lambda t, h, u, x: x + h * u["u"])


def gain_loop(
    tmp_path: Path, algorithm: str, k_a: float = 0.5, k_b: float = 0.5, switch: float = 0.5
) -> tuple[BoundSystem, RunResult]:
    """A run (1 s at 0.1 s) of a.y = k_a·a.u + step(t − switch), b.y = k_b·b.u, a.y -> b.u, b.y -> a.u: a real
    algebraic loop."""
    parts = {"a": gain("a", k_a, lambda t: 1.0 if t >= switch - 1e-12 else 0.0), "b": gain("b", k_b)}
    text = f"""\
name: loop
experiment: {{stop: 1.0, step: {H}, algorithm: {algorithm}, tolerance: 1.0e-12, max_iterations: 100}}
components: {{a: {{fmu: X}}, b: {{fmu: X}}}}
connections: [a.y -> b.u, b.y -> a.u]
"""
    system = bound(tmp_path, text, {n: d for n, (d, _) in parts.items()})
    result = run(system, {n: b for n, (_, b) in parts.items()}, tmp_path / algorithm)
    return system, result
