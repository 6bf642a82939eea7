"""Native NRL FMUs (issue 18, NRL slice): VehicleBody, PectoralFin, DepthController, LinearDivePlane and
PaperDivePlane compiled from their Python.

Independent reference: the pythonfmu FMUs of the same components (the numpy code the C was traced from, run by
CPython), in the same scenario and the same master. Every recorded signal must agree to the issue's criterion,
1e-10 relative to max(|value|, 1e-3 of the signal's range). A signal that is zero to round-off in both flavours
(the lateral states under symmetric flapping, ~1e-19, whose range is round-off too) is compared against an
absolute floor of 1e-12 instead: its relative error compares two round-off residues (measured 1e-20 apart).
Measured: to the bit with the fins' mean and mean + sinusoid forces; with the time-history table between its
grid points (CasADi's interpolant forms its weights in its own order) to 3e-14 over 10 s, 2.1e-13 over 80 s.

The shipped scenarios are compared over their whole length in tests/test_scenarios.py (the same criterion,
tests/support.py ``native_disagreements``); here ``nrl_depth_step``'s nonlinear loop with the controller's
``mean`` sampling (the scenarios use ``instant``), 10 s: 7.3 s for both flavours (``pytest --durations``, loaded
2-core machine, -n 2), nearly all of it the pythonfmu flavour.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from support import SCENARIOS, native_disagreements
from test_native_fmus import refused_at_initialisation, run_both_flavours

STOP = 10.0


def _nl_loop_of_depth_step(tmp: Path) -> Path:
    """nrl_depth_step's nonlinear loop alone, its controller sampling the stroke means, checks dropped."""
    spec = yaml.safe_load((SCENARIOS / "nrl_depth_step.yaml").read_text())
    keep = ("nl", "nl_ctrl", "nl_fins")
    spec["name"] = "nrl_depth_step_nl_mean"
    spec["components"] = {k: v for k, v in spec["components"].items() if k in keep}
    spec["components"]["nl_ctrl"]["parameters"]["sampling"] = "mean"
    spec["connections"] = [c for c in spec["connections"] if c.split(".")[0] in keep]
    spec["record"] = [r for r in spec["record"] if r.split(".")[0] in keep]
    spec["events"] = [{"time": 0.0, "set": {"nl_ctrl.depth_ref": 1.0}}]
    spec.pop("checks", None)
    spec.pop("plots", None)
    path = tmp / "nrl_depth_step_nl_mean.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_nrl_mean_sampling_loop_native_equals_pythonfmu(
    fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """Every recorded signal of nrl_depth_step's nonlinear loop with the controller sampling the stroke means
    (10 s) agrees between the flavours (criterion in the docstring). The shipped NRL scenarios themselves are
    compared over their whole length by tests/test_scenarios.py."""
    name = "nrl_depth_step_nl_mean"
    path = _nl_loop_of_depth_step(tmp_path)
    header, a, b = run_both_flavours(path, STOP, fmu_dir, tmp_path)
    assert a.shape[0] >= STOP / 0.05
    span = a.max(axis=0) - a.min(axis=0)
    failures = native_disagreements(header, a, b)
    assert not failures, f"{name}: signals beyond the criterion: {failures}"
    moving = [c for i, c in enumerate(header) if span[i] > 1e-3 and c != "time"]
    assert moving, "the scenario moved nothing: the comparison would say nothing"


def test_structural_nrl_parameters_refused(
    native_fmus: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """What the native twins compute at build time (the parameter set, the vehicle parameters) is refused at
    initialisation with a message naming the parameter and the value it was generated for."""
    refused_at_initialisation(
        native_fmus["VehicleBody"], tmp_path / "a", "VehicleBody", {"parameter_set": "estimated"}, {}
    )
    out = capsys.readouterr().out
    assert "parameter parameter_set = 'estimated': the native FMU was generated for parameter_set = 'identified'" in out
    refused_at_initialisation(native_fmus["VehicleBody"], tmp_path / "b", "VehicleBody", {}, {"rho": 1025.0})
    assert "parameter rho = 1025: the native FMU was generated for rho = 1000 only" in capsys.readouterr().out


def test_string_choices_and_lateral_refusal(
    native_fmus: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A String parameter takes its choices only (the message lists them); the dive plane refuses a lateral initial
    state, as the pythonfmu FMU's setup does, as an invalid initial state."""
    md = read_model_description(str(native_fmus["PectoralFin"]))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(native_fmus["PectoralFin"]), str(tmp_path / "fin")),
        modelIdentifier="PectoralFin",
        instanceName="fin",
    )
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([refs["mode"]], ["mean"])
    assert fmu.getString([refs["mode"]]) == [b"mean"]  # fmpy returns the bytes
    with pytest.raises(FMICallException):
        fmu.setString([refs["mode"]], ["cfd"])
    assert "mode = 'cfd' is not one of its choices (mean, mean_sinusoid, time_history)" in capsys.readouterr().out
    fmu.exitInitializationMode()
    fmu.terminate()
    fmu.freeInstance()
    refused_at_initialisation(
        native_fmus["VehicleBody"], tmp_path / "c", "VehicleBody", {"mode": "dive_plane"}, {"v0": 0.1}
    )
    assert "VehicleBody: mode dive_plane has no lateral states: v0 must be 0 (got 0.10000000000000001)" in (
        capsys.readouterr().out
    )


def test_refusals_name_their_reason(
    native_fmus: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A parameter combination both flavours refuse: the native FMU names the parameter and its value (as the
    pythonfmu FMU's setup does), not just "no valid initial state"; an accepted combination still initialises."""
    refused_at_initialisation(
        native_fmus["VehicleBody"], tmp_path / "a", "VehicleBody", {"mode": "dive_plane"}, {"psi0": -0.25}
    )
    out = capsys.readouterr().out
    assert "mode dive_plane has no lateral states: psi0 must be 0 (got -0.25)" in out
    assert "no valid initial state" not in out
    assert "psi0 must be 0" in python_refuses("VehicleBody", {"mode": "dive_plane", "psi0": -0.25})
    for name, reals, reason in (
        ("DepthController", {"delta_init": 0.05, "delta_min": 0.1}, "delta_init is below delta_min (got 0.05"),
        ("DepthController", {"delta_init": 0.95, "delta_max": 0.9}, "delta_init is above delta_max (got 0.94"),
        ("DepthController", {"delta0": -0.5}, "delta0 is outside [0, 1] (got -0.5)"),
    ):
        refused_at_initialisation(
            native_fmus[name], tmp_path / name / reason[:12], name, {}, reals
        )  # the native twin, then
        out = capsys.readouterr().out
        assert f"{name}: {reason}" in out, out
        assert python_refuses(name, reals) is not None, reals
    # six_dof takes lateral states: no refusal
    md = read_model_description(str(native_fmus["VehicleBody"]))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(native_fmus["VehicleBody"]), str(tmp_path / "ok")),
        modelIdentifier="VehicleBody",
        instanceName="ok",
    )
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([refs["psi0"]], [-0.25])
    fmu.exitInitializationMode()
    assert fmu.getReal([refs["psi"]]) == [-0.25]
    fmu.terminate()
    fmu.freeInstance()


def python_refuses(name: str, values: dict[str, float]) -> str | None:
    """The Python component's own setup (the pythonfmu FMU's code, in-process without the FMU: a pythonfmu FMU
    that raises at initialisation cannot be freed safely in the same process): its refusal, or None."""
    from biouuv.components.nrl.depth_controller_fmu import DepthController
    from biouuv.components.nrl.vehicle_body_fmu import VehicleBody
    from biouuv.slave import ComponentError

    slave = {"DepthController": DepthController, "VehicleBody": VehicleBody}[name](instance_name="py")
    for var, value in values.items():
        slave.values[slave._index[var]] = value
    try:
        slave.setup()
    except ComponentError as exc:
        return str(exc)
    return None
