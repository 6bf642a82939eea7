"""One FMU alone (``biouuv run Model.fmu``): its model description made into a one-component scenario.

As ``fmpy simulate`` does it: the FMU's ``DefaultExperiment`` gives start and stop (stop 1 s when it names
none; FMI 2.0 §2.2.5 / FMI 3.0 §2.4.4 leave the choice to the importer), its ``stepSize`` the communication
step, else (stop − start)/500 — fmpy's default output interval — with a warning that says so. The command
line's ``--stop-time``/``--step`` take precedence (they are applied when the experiment is bound, as for any
scenario). Every output is recorded; inputs keep their start values; ``--set INSTANCE.VAR=VALUE`` sets a
parameter, or an input's start value, exactly as in scenarios (the instance is named after the FMU's model
identifier: ``biouuv run --plan`` prints it).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path

from biouuv.cosim.fmu import FmuDescription, FmuError
from biouuv.scenario import ComponentSpec, Scenario, ScenarioError, apply_override

#: fmpy's default number of output intervals when the FMU names no step
DEFAULT_INTERVALS = 500


def is_fmu_file(path: str | Path) -> bool:
    """A ``.fmu`` file (``biouuv run`` then runs it alone)."""
    return str(path).lower().endswith(".fmu")


def instance_name(desc: FmuDescription) -> str:
    """The instance name for the FMU: its model identifier, made an identifier."""
    name = re.sub(r"[^A-Za-z0-9_]", "_", desc.model_identifier) or "fmu"
    return name if re.match(r"[A-Za-z_]", name) else f"_{name}"


def scenario_for_fmu(
    path: Path,
    overrides: Sequence[str] = (),
    step: float | None = None,
    warn: Callable[[str], None] = lambda message: None,
) -> Scenario:
    """The one-component scenario that runs ``path`` alone (see the module docstring); ``step`` is the
    command line's ``--step`` (no warning about a missing step then)."""
    path = Path(path)
    try:
        desc = FmuDescription.load(path)
    except FmuError as exc:
        raise ScenarioError(str(exc)) from exc
    try:
        experiment = desc.model.defaultExperiment
        start = _number(getattr(experiment, "startTime", None), 0.0)
        stop = _number(getattr(experiment, "stopTime", None), start + 1.0)
        default_step = desc.default_step
        if default_step is None or not default_step > 0:
            default_step = (stop - start) / DEFAULT_INTERVALS
            if step is None:
                warn(
                    f"{path.name} names no step size in its DefaultExperiment: stepping at (stop − start)/"
                    f"{DEFAULT_INTERVALS} = {default_step:g} s (--step sets another)"
                )
        name = instance_name(desc)
        component = ComponentSpec(name=name, fmu=str(path.resolve()), line=0)
        scenario = Scenario(
            path=path,
            name=re.sub(r"[^A-Za-z0-9_.\-]", "_", path.stem) or "fmu",
            description=f"{path.name} alone ({desc.model.modelName})",
            start=start,
            stop=stop,
            step=default_step,
            algorithm="gauss-seidel",
            tolerance=1e-10,
            max_iterations=50,
            record_interval=None,
            components={name: component},
            connections=[],
            record=None,
            record_line=0,
            events=[],
            checks=[],
            plots=[],
            sha256=desc.sha256,
        )
    finally:
        desc.close()
    for text in overrides:
        apply_override(scenario, text)
    return scenario


def _number(value: object, default: float) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return default
    return number if math.isfinite(number) else default
