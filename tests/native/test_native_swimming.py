"""Native twins of the free-swimming vehicle (issue 18): VcuuvHull, HeadingController, TurnMonitor, and the
TailController with ``free_swimming`` (a free parameter of its native twin: the recoil inertia C M_b⁻¹ Cᵀ is
computed in the generated initialisation from the controller's own tail parameters).

Independent reference: the pythonfmu FMUs of the same components (the numpy code the C was traced from, run by
CPython), in the same scenario and the same master. Every recorded signal must agree to the issue's criterion,
1e-10 relative to max(|value|, 1e-3 of the signal's range).

Measured over the scenarios' whole length (README "Native FMUs"): vcuuv_free_swimming (90 s),
vcuuv_drag_reduction (60 s) and vcuuv_turn (30 s) equal to the bit on every recorded signal.
Here shortened for CI: 3 s of each free-swimming run, 7 s of the turn (the heading command steps at 5 s, so the
heading law's bias, the turn monitor's start and its circle fit are exercised), and the turn with non-default
values of the parameters that stay free (one of each component), including ``model_error`` on the free-swimming
controller, which changes the recoil inertia computed at initialisation.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from support import SCENARIOS
from test_native_fmus import refused_at_initialisation, relative_errors, run_both_flavours

CRITERION = 1e-10
#: the parameters that stay free, at values other than their defaults (hull, controller, heading law, monitor)
NON_DEFAULT = {
    "hull": {"drag_reduction": 0.5, "viscosity": 1.0e-6, "u0": 1.0, "psi0": 0.3, "r0": 0.02},
    "ctrl": {"model_error": 1.25, "v_max": 12.0},
    "heading": {"filter_omega": 3.0, "window": 0.95},
    "turn": {"window": 0.9},
}


def _agree(path: Path, stop: float, fmu_dir: Path, tmp: Path) -> None:
    header, a, b = run_both_flavours(path, stop, fmu_dir, tmp)
    assert a.shape[0] >= stop / 0.01
    rel = relative_errors(a, b)
    worst = {column: float(rel[:, i].max()) for i, column in enumerate(header)}
    failures = {c: e for c, e in worst.items() if not e <= CRITERION}
    assert not failures, f"{path.name}: signals beyond the criterion: {failures}"
    span = a.max(axis=0) - a.min(axis=0)
    assert any(span[i] > 1e-3 for i, c in enumerate(header) if c.startswith("hull.")), "the hull did not move"


@pytest.mark.parametrize(
    ("name", "stop"), [("vcuuv_free_swimming", 3.0), ("vcuuv_drag_reduction", 3.0), ("vcuuv_turn", 7.0)]
)
def test_swimming_scenario_native_equals_pythonfmu(
    name: str, stop: float, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """Every recorded signal of the scenario agrees between the flavours (criterion in the module docstring)."""
    _agree(SCENARIOS / f"{name}.yaml", stop, fmu_dir, tmp_path)


def test_turn_with_non_default_free_parameters(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """vcuuv_turn with other values of the parameters that stay free: the flavours still agree, and the run is
    not the default one (the hull starts turned, slower, the controller's model 25 % heavy)."""
    spec = yaml.safe_load((SCENARIOS / "vcuuv_turn.yaml").read_text())
    for instance, values in NON_DEFAULT.items():
        spec["components"][instance].setdefault("parameters", {}).update(values)
    spec["name"] = "vcuuv_turn_non_default"
    spec.pop("checks", None)
    spec.pop("plots", None)
    path = tmp_path / "vcuuv_turn_non_default.yaml"
    path.write_text(yaml.safe_dump(spec))
    _agree(path, 6.0, fmu_dir, tmp_path / "changed")
    header, a, _ = run_both_flavours(path, 0.5, fmu_dir, tmp_path / "check")
    assert a[0, header.index("hull.psi")] == pytest.approx(0.3)  # the changed parameters took effect
    assert a[0, header.index("hull.u")] == pytest.approx(1.0)


def test_structural_swimming_parameters_refused(
    native_fmus: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """What the twins evaluate at build time (the hull's geometry and mass, the heading law's gain design) is
    refused at initialisation by name, with the value the FMU was generated for."""
    refused_at_initialisation(native_fmus["VcuuvHull"], tmp_path / "a", "VcuuvHull", {}, {"mass": 100.0})
    out = capsys.readouterr().out
    assert "parameter mass = 100: the native FMU was generated for mass =" in out
    refused_at_initialisation(
        native_fmus["HeadingController"], tmp_path / "b", "HeadingController", {}, {"design_speed": 0.5}
    )
    out = capsys.readouterr().out
    assert "parameter design_speed = 0.5: the native FMU was generated for design_speed = 1.12" in out
