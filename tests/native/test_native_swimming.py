"""Native twins of the free-swimming vehicle (issue 18): VcuuvHull, HeadingController, TurnMonitor, and the
TailController with ``free_swimming`` (a free parameter of its native twin: the recoil inertia C M_b⁻¹ Cᵀ is
computed in the generated initialisation from the controller's own tail parameters).

Independent reference: the pythonfmu FMUs of the same components (the numpy code the C was traced from, run by
CPython), in the same scenario and the same master. Every recorded signal must agree to the issue's criterion,
1e-10 relative to max(|value|, 1e-3 of the signal's range).

The three shipped scenarios (vcuuv_free_swimming 90 s, vcuuv_drag_reduction 60 s, vcuuv_turn 30 s) are compared
over their whole length by tests/test_scenarios.py. Here: 6 s of the turn (the heading command steps at 5 s, so
the heading law's bias, the turn monitor's start and its circle fit are exercised) with non-default values of the
parameters that stay free (one of each component), including ``model_error`` on the free-swimming controller,
which changes the recoil inertia computed at initialisation; and the structural parameters refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from support import SCENARIOS, native_disagreements
from test_native_fmus import refused_at_initialisation, run_both_flavours

#: the parameters that stay free, at values other than their defaults (hull, controller, heading law, monitor)
NON_DEFAULT = {
    "hull": {"drag_reduction": 0.5, "viscosity": 1.0e-6, "u0": 1.0, "psi0": 0.3, "r0": 0.02},
    "ctrl": {"model_error": 1.25, "v_max": 12.0},
    "heading": {"filter_omega": 3.0, "window": 0.95},
    "turn": {"window": 0.9},
}


def _disagreements(header: list[str], a: np.ndarray, b: np.ndarray) -> list[str]:
    """The signals beyond issue 18's criterion (tests/support.py), and "the hull did not move" if it did not."""
    span = a.max(axis=0) - a.min(axis=0)
    moved = any(span[i] > 1e-3 for i, c in enumerate(header) if c.startswith("hull."))
    return native_disagreements(header, a, b) + ([] if moved else ["the hull did not move"])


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
    header, a, b = run_both_flavours(path, 6.0, fmu_dir, tmp_path / "changed")
    assert a.shape[0] >= 6.0 / 0.01
    assert not _disagreements(header, a, b)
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
