"""Native HydraulicActuator (issue 18): the valve-cylinder actuators compiled from components/tail/hydraulics.py.

Independent references: the pythonfmu FMU (the numpy/float code the C was traced from, run by CPython) and,
for the sizing the native FMU computes in C at initialisation, the closed forms of ``design_actuators``'
docstring (A = 1.3 τ / (a(0) P_s), a(0) = r D / √(D² + r²); Q_NL = Q_r √(P_s / ΔP_r)).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from support import SCENARIOS, columns_differing, native_disagreements
from test_native_fmus import Slave, run_both_flavours

from biouuv.components.tail.hydraulics import MAX_TRACED_SUBSTEPS, HydraulicDesign

#: parameters away from their defaults: another sizing torque, supply, valve, oil, linkage and sub-step count
CHANGED = {
    "design_torque[2]": 150.0,
    "supply_pressure": 1.5e7,
    "valve_bandwidth": 250.0,
    "bulk_modulus": 8e8,
    "crank_radius[3]": 0.03,
    "base_distance[1]": 0.17,
    "leakage": 2e-12,
    "substeps": 5,
}


def drive(path: Path, tmp: Path, start: dict[str, float], steps: int, h: float = 1e-3) -> np.ndarray:
    """The actuator alone: torque commands, joint angles and rates a fixed function of time; every output."""
    act = Slave(path, tmp, start)
    rows, t = [], 0.0
    for _ in range(steps):
        for i in range(4):
            act.set(f"tau_cmd[{i + 1}]", (150.0 - 30.0 * i) * math.sin(2.0 * math.pi * 1.3 * t + i))
            act.set(f"q[{i + 1}]", 0.25 * math.sin(2.0 * math.pi * 1.3 * t + 0.5 * i))
            act.set(f"qd[{i + 1}]", 0.25 * 2.0 * math.pi * 1.3 * math.cos(2.0 * math.pi * 1.3 * t + 0.5 * i))
        rows.append(act.read())
        act.fmu.doStep(t, h)
        t += h
    rows.append(act.read())
    act.close()
    return np.array(rows)


def test_hydraulic_scenario_native_equals_pythonfmu(
    fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """vcuuv_hydraulic (controller → actuator → plant) in both flavours: every recorded signal to the bit.

    CI runs 1 s of the scenario's 4 s (measured over the whole 4 s: the same bits, README "Native FMUs")."""
    stop = 1.0
    header, py, c = run_both_flavours(SCENARIOS / "vcuuv_hydraulic.yaml", stop, fmu_dir, tmp_path)
    assert py.shape[0] == round(stop / 1e-3) + 1
    assert not native_disagreements(header, py, c)
    assert not columns_differing(header, py, c), "native and pythonfmu differ in the last bits"


def test_changed_parameters_agree_and_size_the_actuator(
    fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """Parameters changed before initialisation (the sizing runs in the generated C): both flavours give the
    same bits; the sized piston areas and no-load flows are the closed forms; and the changes did change them."""
    py = drive(fmu_dir / "HydraulicActuator.fmu", tmp_path / "py", CHANGED, 400)
    c = drive(native_fmus["HydraulicActuator"], tmp_path / "c", CHANGED, 400)
    default = drive(native_fmus["HydraulicActuator"], tmp_path / "c0", {}, 5)
    assert np.all(np.isfinite(c))
    assert np.array_equal(py, c)

    md = read_model_description(str(native_fmus["HydraulicActuator"]))
    names = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    column = {name: i for i, name in enumerate(names)}
    base = HydraulicDesign()
    torque = [1.0, 150.0, 1.0, 1.0]  # only joint 2's torque is checked against the closed form below
    r = list(base.crank_radius)
    d = list(base.base_distance)
    r[2], d[0] = CHANGED["crank_radius[3]"], CHANGED["base_distance[1]"]
    p_s = CHANGED["supply_pressure"]
    arm0 = r[1] * d[1] / math.sqrt(d[1] ** 2 + r[1] ** 2)
    assert c[-1, column["piston_area[2]"]] == pytest.approx(1.3 * torque[1] / (arm0 * p_s), rel=1e-14)
    for i in range(4):  # Q_NL = Q_r √(P_s/ΔP_r), the valve's no-load flow at the supply pressure
        q_r, q_nl = c[-1, column[f"rated_flow[{i + 1}]"]], c[-1, column[f"flow_limit[{i + 1}]"]]
        assert q_nl == pytest.approx(q_r * math.sqrt(p_s / base.rated_pressure_drop), rel=1e-14)
    for name in ("piston_area[2]", "piston_area[3]", "rated_flow[1]", "pump_capacity", "accumulator_volume"):
        assert c[-1, column[name]] != default[-1, column[name]], name


def test_substep_bound(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """The traced step holds MAX_TRACED_SUBSTEPS sub-steps: at that count (h = 5 ms, substeps = 8) both flavours
    agree to the bit; one more, and the automatic count at 5 ms (⌈h ω_v⌉ = 12), the native step is discarded."""
    n = MAX_TRACED_SUBSTEPS
    start = {"substeps": n}
    py = drive(fmu_dir / "HydraulicActuator.fmu", tmp_path / "py", start, 60, h=5e-3)
    c = drive(native_fmus["HydraulicActuator"], tmp_path / "c", start, 60, h=5e-3)
    assert np.array_equal(py, c)
    assert math.ceil(5e-3 * 2.0 * math.pi * HydraulicDesign().valve_bandwidth) > n
    for refused in ({"substeps": n + 1}, {}):
        with pytest.raises(FMICallException):
            drive(native_fmus["HydraulicActuator"], tmp_path / f"refused{len(refused)}", refused, 1, h=5e-3)
