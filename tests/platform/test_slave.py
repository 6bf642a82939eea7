"""The component base class (biouuv/slave.py) through real FMUs: state round trips, exceptions → Discard,
feedthrough semantics, parameter checks."""

from __future__ import annotations

import math

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave


def _open(fmu_dir, name, **start):
    path = fmu_dir / f"{name}.fmu"
    md = read_model_description(str(path))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu.instantiate()
    for key, value in start.items():
        if isinstance(value, str):
            fmu.setString([refs[key]], [value])
        else:
            fmu.setReal([refs[key]], [value])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, refs


def _trajectory(fmu, refs, start_step, n, h=1e-3):
    out = []
    for i in range(start_step, start_step + n):
        fmu.setReal([refs["F"]], [math.sin(0.37 * i)])
        fmu.doStep(i * h, h)
        out.append(tuple(fmu.getReal([refs["x"], refs["v"], refs["a"]])))
    return out


def test_state_round_trip_restores_the_exact_trajectory(fmu_dir):
    fmu, refs = _open(fmu_dir, "MassSpringDamper", x0=0.3)
    _trajectory(fmu, refs, 0, 50)
    state = fmu.getFMUstate()
    first = _trajectory(fmu, refs, 50, 100)
    fmu.setFMUstate(state)
    again = _trajectory(fmu, refs, 50, 100)
    assert again == first  # bit for bit
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


def test_serialized_state_restores_into_a_fresh_instance(fmu_dir):
    fmu, refs = _open(fmu_dir, "MassSpringDamper", x0=0.3)
    _trajectory(fmu, refs, 0, 30)
    blob = fmu.serializeFMUstate(fmu.getFMUstate())
    expected = _trajectory(fmu, refs, 30, 60)
    other, _ = _open(fmu_dir, "MassSpringDamper", x0=-5.0)  # a different initial state
    other.setFMUstate(other.deSerializeFMUstate(blob))
    assert _trajectory(other, refs, 30, 60) == expected
    for f in (fmu, other):
        f.terminate()
        f.freeInstance()


def test_pid_memory_is_part_of_the_state(fmu_dir):
    """Hidden state (integral, filtered derivative, last measurement) must round-trip, not just variables."""
    fmu, refs = _open(fmu_dir, "PidController", kp=2.0, ki=5.0, kd=0.5)
    fmu.setReal([refs["setpoint"]], [1.0])

    def run(n0, n):
        values = []
        for i in range(n0, n0 + n):
            fmu.setReal([refs["y"]], [0.01 * i])
            fmu.doStep(i * 1e-2, 1e-2)
            values.append(fmu.getReal([refs["u"]])[0])
        return values

    run(0, 20)
    state = fmu.getFMUstate()
    first = run(20, 20)
    fmu.setFMUstate(state)
    assert run(20, 20) == first
    fmu.terminate()
    fmu.freeInstance()


def test_exception_in_step_becomes_discard_with_the_traceback_logged(fmu_dir):
    messages = []
    path = fmu_dir / "FaultInjector.fmu"
    md = read_model_description(str(path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier="FaultInjector", instanceName="fi")
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: messages.append((status, msg)))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setString([refs["fault"]], ["raise"])
    fmu.setReal([refs["fail_time"]], [0.05])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for i in range(4):
        fmu.doStep(i * 0.01, 0.01)
    with pytest.raises(FMICallException) as err:
        fmu.doStep(0.04, 0.01)
    assert err.value.status == 2  # fmi2Discard, not Fatal
    text = " ".join(m.decode() for s, m in messages if s == 3)
    assert "injected fault at t=0.05" in text and "Traceback" in text
    # the instance is still usable: a Discard is not an Error
    assert fmu.getReal([refs["y"]]) == [0.0]
    fmu.terminate()
    fmu.freeInstance()


def test_feedthrough_output_follows_the_input_without_a_step(fmu_dir):
    fmu, refs = _open(fmu_dir, "MassSpringDamper", k=4.0)
    fmu.setReal([refs["F"]], [2.0])
    assert fmu.getReal([refs["a"]]) == [2.0]  # a = F/m at x = v = 0, before any doStep
    fmu.setReal([refs["F"]], [-1.0])
    assert fmu.getReal([refs["a"]]) == [-1.0]
    fmu.terminate()
    fmu.freeInstance()


def test_parameter_outside_its_range_fails_initialisation(fmu_dir):
    with pytest.raises(FMICallException):
        _open(fmu_dir, "MassSpringDamper", m=-1.0)


def test_two_instances_of_one_fmu_in_one_process(fmu_dir):
    """pythonfmu 0.7.0 drops a reference to the entry module's globals at every instantiation; the
    builder's entry module balances it (see biouuv/build.py ENTRY_TEMPLATE)."""
    fmus = [_open(fmu_dir, "MassSpringDamper", x0=float(i)) for i in range(4)]
    for i, (fmu, refs) in enumerate(fmus):
        assert fmu.getReal([refs["x"]]) == [float(i)]
    for fmu, _ in fmus:
        fmu.terminate()
        fmu.freeInstance()
    again, refs = _open(fmu_dir, "MassSpringDamper", x0=7.0)
    assert again.getReal([refs["x"]]) == [7.0]
    again.terminate()
    again.freeInstance()
