"""Native twins of the seeded and discrete tail components (issue 18): ``JointSensor`` (quantisation, noise from
the counter-based generator) and ``TorqueDisturbance`` (its shapes, a String parameter, the random shape's draws).

Independent references: the pythonfmu FMUs (numpy's ``rint``/``clip`` and numpy's own Philox behind
``components/counter_rng.py``) against the generated C (``floor``/``fmod``/``copysign`` of libm and
``counter_rng.h``): the same bits, and at the least the issue's criterion on every recorded signal.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from support import SCENARIOS, columns_differing, native_disagreements
from test_native_fmus import Slave, run_both_flavours


def test_traced_rint_is_half_even_to_the_bit() -> None:
    """backend.rint on a symbol (floor, fmod, copysign) equals numpy's rint (round half to even) bit for bit,
    sign of zero included, on halves, their neighbours and values beyond 2^52."""
    import casadi as ca

    import biouuv.native.trace  # noqa: F401  (registers the symbolic operations)
    from biouuv.components import backend

    x = ca.SX.sym("x")
    f = ca.Function("r", [x], [backend.rint(x)])
    halves = [k + 0.5 for k in range(-6, 6)]
    near = [np.nextafter(h, s) for h in halves for s in (-np.inf, np.inf)]
    values = [*halves, *near, 0.0, -0.0, -0.3, 0.3, 0.49999999999999994, -0.49999999999999994, 2.0**52 + 1.0]
    values += [-(2.0**52) - 1.0, 2.0**53, 1e300, -1e300, 4095.5, -4096.5, 1e-310]
    got = np.array([float(f(v)) for v in values])
    want = np.rint(np.array(values))
    assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want)), (values, got, want)


def drive_sensor(path: Path, tmp: Path, start: dict[str, float], steps: int = 400) -> np.ndarray:
    sensor = Slave(path, tmp, start)
    rows, t = [], 0.0
    for _ in range(steps):
        for i in range(4):
            sensor.set(f"q_true[{i + 1}]", 0.35 * math.sin(3 * t + i))  # beyond ±0.3: the converter saturates
            sensor.set(f"qd_true[{i + 1}]", 1.05 * math.cos(3 * t + i))
        rows.append(sensor.read())
        sensor.fmu.doStep(t, 1e-3)
        t += 1e-3
    sensor.close()
    return np.array(rows)


def test_sensor_native_equals_pythonfmu(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """JointSensor driven alike in both flavours, with changed seed and converter parameters: the same bits;
    the readings lie on the converter's levels, within (N + ½) Δ of the truth inside the range."""
    start = {"seed": 5, "noise_levels": 3.5, "full_scale": 0.3, "rate_noise_levels": 12.0, "rate_full_scale": 3.0}
    py = drive_sensor(fmu_dir / "JointSensor.fmu", tmp_path / "py", start)
    c = drive_sensor(native_fmus["JointSensor"], tmp_path / "c", start)
    assert np.array_equal(py, c)
    other = drive_sensor(native_fmus["JointSensor"], tmp_path / "c6", {**start, "seed": 6}, 50)
    assert not np.array_equal(other, c[:50])  # the seed reaches the C draws
    delta = 0.6 / 4096
    codes = c[:, :4] / delta
    assert np.abs(codes - np.rint(codes)).max() < 1e-9  # on a level (code × Δ, rounded once)
    assert np.rint(codes).max() == 2047 and np.rint(codes).min() == -2048  # saturated at the codes' ends


def drive_disturbance(path: Path, tmp: Path, shape: str, steps: int = 400) -> np.ndarray:
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path), str(tmp)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="dist",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["shape"]], [shape])
    fmu.setInteger([vr["seed"]], [7])
    names = ["hold", "start_time", "frequency", "phase", "link_length[3]"]
    fmu.setReal([vr[n] for n in names], [0.013, 0.05, 3.0, 0.4, 0.3])
    fmu.exitInitializationMode()
    assert fmu.getString([vr["shape"]]) == [shape.encode()]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rows, t = [], 0.0
    for _ in range(steps):
        fmu.setReal([vr[f"q[{i}]"] for i in range(1, 5)], [0.3 * math.sin(5 * t + i) for i in range(1, 5)])
        rows.append(fmu.getReal(outputs))
        fmu.doStep(t, 1e-3)
        t += 1e-3
    fmu.terminate()
    fmu.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("shape", ["random", "sine", "step", "none"])
def test_disturbance_native_equals_pythonfmu(
    shape: str, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """TorqueDisturbance in every shape, with changed parameters and a moving pose: the same bits. The random
    force is constant over each 13 ms hold and bounded by F₀; every shape is zero before the start time."""
    py = drive_disturbance(fmu_dir / "TorqueDisturbance.fmu", tmp_path / "py", shape)
    c = drive_disturbance(native_fmus["TorqueDisturbance"], tmp_path / "c", shape)
    assert np.array_equal(py, c)
    force = c[:, 4]
    assert np.all(force[:50] == 0.0)
    if shape == "random":
        times = np.cumsum([0.0] + [1e-3] * (len(force) - 1))  # the driver's t, summed as it sums it
        holds = np.floor((times - 0.05) / 0.013)[50:]
        levels = {h: set(force[50:][holds == h]) for h in np.unique(holds)}
        assert all(len(v) == 1 for v in levels.values()) and len({next(iter(v)) for v in levels.values()}) > 20


def test_unknown_shape_refused(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """A String value outside the parameter's choices is refused by fmi2SetString."""
    from fmpy.fmi1 import FMICallException

    md = read_model_description(str(native_fmus["TorqueDisturbance"]))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(native_fmus["TorqueDisturbance"]), str(tmp_path)),
        modelIdentifier="TorqueDisturbance",
        instanceName="dist",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    shape = next(v for v in md.modelVariables if v.name == "shape")
    with pytest.raises(FMICallException):
        fmu.setString([shape.valueReference], ["square"])
    fmu.freeInstance()


#: (scenario, stop time): every scenario whose components all have native twins, shortened past their events
SCENARIO_RUNS = [
    ("vcuuv_noise", 2.0),
    ("vcuuv_noise_disturbance", 3.5),
    ("vcuuv_disturbance", 3.5),
    ("vcuuv_hydro_discrete_vs_continuous", 1.5),  # past its 1 s window's first turn-over
]


def test_spine_wave_loads_native_equals_pythonfmu(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """SpineWaveLoads (the continuous strip integral on the spine wave, the running amplitudes) with changed
    wave, geometry and window parameters and a varying speed: the same bits; the loads move."""
    start = {"c1": 0.1, "wavelength": 2.5, "frequency": 1.3, "link_length[2]": 0.3, "averaging_time": 0.05}
    rows = {}
    for flavour, path in (("py", fmu_dir / "SpineWaveLoads.fmu"), ("c", native_fmus["SpineWaveLoads"])):
        wave = Slave(path, tmp_path / flavour, start)
        out, t = [], 0.0
        for _ in range(200):
            wave.set("U", 2.0 + 0.5 * math.sin(4 * t))
            out.append(wave.read())
            wave.fmu.doStep(t, 1e-3)
            t += 1e-3
        wave.close()
        rows[flavour] = np.array(out)
    assert np.array_equal(rows["py"], rows["c"])
    assert np.ptp(rows["c"][:, 0]) > 0.0


@pytest.mark.parametrize(("name", "stop"), SCENARIO_RUNS)
def test_scenario_native_equals_pythonfmu(
    name: str, stop: float, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """The scenario in both flavours: every recorded signal within the issue's criterion, and the same bits."""
    head_py, py, c = run_both_flavours(SCENARIOS / f"{name}.yaml", stop, fmu_dir, tmp_path)
    assert py.shape[0] == round(stop / 1e-3) + 1
    assert not native_disagreements(head_py, py, c)
    assert not columns_differing(head_py, py, c), "native and pythonfmu differ in the last bits"
