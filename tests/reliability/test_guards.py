"""The guards as units: what is called on a failed instance, the halving schedule of a retried step, the
watchdog's timing and signal escalation (with callbacks that record instead of ending the process)."""

from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from biouuv.cosim.fmu import FmuCallError, FmuInstance
from biouuv.cosim.guards import DiscardRetry, Watchdog


class _FakeFmu:
    """Records the FMI calls the master makes on an instance."""

    def __init__(self):
        self.calls: list[str] = []
        self.component = object()

    def terminate(self):
        self.calls.append("terminate")

    def freeInstance(self):
        self.calls.append("freeInstance")

    def freeLibrary(self):
        self.calls.append("freeLibrary")


def _instance(dead: bool, fatal: bool) -> tuple[FmuInstance, _FakeFmu]:
    inst = object.__new__(FmuInstance)
    inst.name, inst.log, inst.log_total, inst.time = "x", [], 0, 0.0
    inst.dead, inst.fatal = dead, fatal
    inst.fmu = _FakeFmu()
    return inst, inst.fmu


@pytest.mark.parametrize(
    ("dead", "fatal", "expected"),
    [
        (False, False, ["terminate", "freeInstance"]),  # alive (also after Discard): terminate, then free
        (True, False, ["freeInstance"]),  # after Error: only free
        (True, True, ["freeLibrary"]),  # after Fatal: no FMI call at all (pythonfmu already freed it)
    ],
)
def test_calls_after_a_failure(dead, fatal, expected):
    inst, fmu = _instance(dead, fatal)
    inst.terminate_and_free()
    assert fmu.calls == expected
    inst.terminate_and_free()  # a second call does nothing
    assert fmu.calls == expected


def test_error_and_fatal_status_mark_the_instance():
    inst, _ = _instance(False, False)
    assert inst.call_error("fmi2DoStep", 2).status == "discard" and not inst.dead
    assert inst.call_error("fmi2DoStep", 3).status == "error" and inst.dead and not inst.fatal
    assert inst.call_error("fmi2DoStep", 4).status == "fatal" and inst.fatal


class _Discarder:
    """A fake instance that discards any step longer than ``max_step`` or ending after ``wall``; its state
    is its time, so a restore is checked."""

    def __init__(self, max_step: float, wall: float = float("inf")):
        self.name, self.log, self.dead = "d", [], False
        self.max_step, self.wall = max_step, wall
        self.t = 0.0
        self.steps: list[tuple[float, float]] = []
        self.states: dict[int, float] = {}

    def get_state(self):
        key = len(self.states) + 1
        self.states[key] = self.t
        return key

    def set_state(self, key):
        self.t = self.states[key]

    def free_state(self, key):
        del self.states[key]

    def do_step(self, t, h):
        assert abs(t - self.t) < 1e-12, "stepped from a point the FMU is not at (state not restored?)"
        if h > self.max_step + 1e-15 or t + h > self.wall + 1e-12:
            raise FmuCallError(self.name, "fmi2DoStep", "discard", t, [])
        self.steps.append((t, h))
        self.t = t + h


def test_retry_halves_until_the_step_is_accepted():
    inner = _Discarder(max_step=0.25)
    records = []
    retry = DiscardRetry(inner, 3, records.append)
    retry.do_step(0.0, 1.0)
    assert inner.steps == [(0.0, 0.25), (0.25, 0.25), (0.5, 0.25), (0.75, 0.25)]
    assert inner.t == pytest.approx(1.0)
    assert records[0].halvings == 2 and records[0].substeps == 4
    assert inner.states == {}  # every saved state freed


def test_retry_gives_up_after_n_halvings_and_frees_its_states():
    inner = _Discarder(max_step=1.0, wall=0.3)
    retry = DiscardRetry(inner, 2, lambda r: None)
    with pytest.raises(FmuCallError) as caught:
        retry.do_step(0.0, 1.0)
    assert caught.value.status == "discard"
    assert caught.value.extra["retry"] == {
        "halvings": 2,
        "smallest_step": 0.25,
        "discarded_at": 0.25,
        "substeps_completed": 1,
    }
    assert inner.states == {}


def test_retry_does_not_touch_an_accepted_step():
    inner = _Discarder(max_step=1.0)
    records = []
    DiscardRetry(inner, 3, records.append).do_step(0.0, 0.5)
    assert inner.steps == [(0.0, 0.5)] and records == []


def test_watchdog_reports_an_overrun_call_once():
    fired = []
    wd = Watchdog(fired.append, lambda s: None, answered=lambda: False, catch_signals=False)
    wd.start()
    try:

        class Inst:
            name, log = "slow", []

        wd.arm(Inst, "fmi2DoStep", 0.5, 0.1)
        time.sleep(0.2)
        wd.disarm()
        wd.arm(Inst, "fmi2DoStep", 0.6, 5.0)  # a call that returns in time
        time.sleep(0.1)
        wd.disarm()
        time.sleep(0.1)
    finally:
        wd.stop()
    assert len(fired) == 1 and fired[0].function == "fmi2DoStep" and fired[0].time == 0.5


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals: main thread only")
def test_watchdog_escalates_a_signal_the_main_thread_does_not_answer():
    escalated = []
    handler = signal.signal(signal.SIGTERM, lambda *a: None)  # the Python handler alone would never act
    wd = Watchdog(lambda c: None, escalated.append, answered=lambda: False, catch_signals=True, grace=0.2)
    wd.start()
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        deadline = time.monotonic() + 3.0
        while not escalated and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        wd.stop()
        signal.signal(signal.SIGTERM, handler)
    assert escalated == [signal.SIGTERM]
