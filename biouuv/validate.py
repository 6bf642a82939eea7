"""Checks of any FMU file (ours or third-party): fmpy's validator plus what co-simulation relies on.

Reported problems (each one line):
- everything ``fmpy.validation.validate_fmu`` reports (schema, names, start values, causality/variability/
  initial combinations, declared units, Outputs/InitialUnknowns sets);
- archive safety (zip-slip, zip bomb, XML entities) — see :mod:`biouuv.archive`;
- a Real variable without a ``unit``;
- an output without explicit ``dependencies`` (masters must then assume it depends on every input,
  which invents algebraic loops);
- an FMI version other than 2.0 and 3.0 (FMI 1.0 is not supported), not a co-simulation FMU.
Notes (not problems): no FMU state support (no rollback, no Discard retry), fixed communication step.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from fmpy.model_description import read_model_description
from fmpy.validation import validate_fmu

from biouuv.archive import ArchiveError, check_model_description_xml, safe_extract, unsupported_fmi_version
from biouuv.cosim.fmu import missing_file


def validate(path: Path) -> tuple[list[str], list[str]]:
    """(problems, notes) for the FMU at ``path``; clean means no problems."""
    path = Path(path)
    if not path.is_file():
        return [missing_file(path, "file")], []
    problems: list[str] = []
    notes: list[str] = []
    with tempfile.TemporaryDirectory(prefix="biouuv_validate_") as tmp:
        try:
            safe_extract(path, Path(tmp))
            check_model_description_xml(Path(tmp) / "modelDescription.xml", path)
        except ArchiveError as exc:
            return [str(exc)], []
        if (problem := unsupported_fmi_version(Path(tmp) / "modelDescription.xml")) is not None:
            return [problem], []  # run and info refuse it too
        try:
            problems.extend(str(p).strip() for p in validate_fmu(str(path)))
        except Exception as exc:
            problems.append(f"fmpy validation failed: {exc}")
        try:
            md = read_model_description(str(Path(tmp) / "modelDescription.xml"), validate=False)
        except Exception as exc:
            problems.append(f"cannot read the model description: {exc}")
            return problems, notes
    if md.coSimulation is None:
        problems.append("not a co-simulation FMU (no CoSimulation element)")
    for var in md.modelVariables:
        if var.type in ("Real", "Float64", "Float32"):
            unit = var.unit or (var.declaredType.unit if var.declaredType is not None else None)
            if not unit:
                problems.append(f"variable '{var.name}' (Real) has no unit (use unit=\"1\" for dimensionless)")
    for unknown in md.outputs:
        if unknown.dependencies is None:
            problems.append(
                f"output '{unknown.variable.name}' declares no dependencies: masters must assume it depends on "
                "every input"
            )
    cs = md.coSimulation
    if cs is not None:
        if not cs.canGetAndSetFMUstate:
            notes.append("no FMU state support: no rollback, no retry of a discarded step")
        if not getattr(cs, "canHandleVariableCommunicationStepSize", True):
            notes.append("fixed communication step size only")
    return problems, notes
