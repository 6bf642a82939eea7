"""FMUs failing while stepping: Discard, Error, Fatal, an exception in a Python FMU, NaN/Inf, a hang, a crash.

Every run goes through ``biouuv run`` in a subprocess. For each failure the test asserts the exit code (3),
the failure recorded in summary.json (component, time, status, the FMU's own log lines), and that
results.csv holds every communication point up to the last good one — and nothing after it.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from reliability_support import (
    assert_clean_error,
    assert_rows_until,
    edit_model_description,
    run_scenario_text,
    summary_of,
)

H = 0.01


def _fault(fault: str, options: str = "", fail_time: float = 0.5, algorithm: str = "gauss-seidel") -> str:
    """A plant and a FaultInjector fed by it (the injector steps second under Gauss-Seidel)."""
    return f"""\
name: fault_{fault}
experiment: {{start: 0.0, stop: 1.0, step: {H}, algorithm: {algorithm}}}
components:
  plant: {{fmu: MassSpringDamper, parameters: {{x0: 0.1}}}}
  f: {{fmu: FaultInjector, parameters: {{fault: {fault}, fail_time: {fail_time}}}, start: {{u: 1.0}}{options}}}
record: [plant.x, f.y, f.steps]
"""


def _crasher(path, mode: int, options: str = "", crash_time: float = 0.5, step: float = 0.1) -> str:
    return f"""\
name: crasher_{mode}
experiment: {{start: 0.0, stop: 1.0, step: {step}}}
components:
  plant: {{fmu: MassSpringDamper, parameters: {{x0: 0.1}}}}
  c: {{fmu: {path}, parameters: {{mode: {mode}, crash_time: {crash_time}, T: 0.05}}, start: {{u: 1.0}}{options}}}
record: [plant.x, c.y]
"""


# ---- Discard ----------------------------------------------------------------------------------------
def test_exception_in_our_python_fmu_is_a_discard_with_the_traceback(fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _fault("raise"))
    assert_clean_error(result, 3, "component 'f'", "fmi2DoStep returned discard at t = 0.49 s", "retry_on_discard")
    failure = summary_of(out)["failure"]
    assert failure["component"] == "f" and failure["status"] == "discard" and failure["time"] == pytest.approx(0.49)
    assert failure["function"] == "fmi2DoStep" and failure["phase"] == "stepping"
    assert any("RuntimeError: injected fault at t=0.5" in line for line in failure["log"])  # the FMU's own log
    assert summary_of(out)["status"] == "error"
    data = assert_rows_until(out, 0.49, H)
    assert np.all(data["f.y"] == 1.0) and data["f.steps"][-1] == 49


def test_discard_is_retried_with_smaller_steps_and_reported(fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _fault("discard_once", ", retry_on_discard: 3"))
    assert result.returncode == 0, result.stderr
    assert "warning: f: 1 discarded step(s) recovered by retrying with smaller steps" in result.stderr
    summary = summary_of(out)
    assert summary["status"] == "ok" and summary["failure"] is None
    retries = summary["discard_retries"]["f"]
    assert retries["count"] == 1 and retries["max_halvings"] == 1
    assert retries["first"][0]["time"] == pytest.approx(0.49) and retries["first"][0]["substeps"] == 2
    assert any("recovered by retrying" in w for w in summary["warnings"])
    data = assert_rows_until(out, 1.0, H)
    assert data["f.steps"][-1] == 101  # 100 macro steps, one of them taken as two sub-steps


def test_discard_retry_works_under_jacobi_and_for_an_isolated_component(fmu_dir, tmp_path):
    text = _fault("discard_once", ", retry_on_discard: 2, isolate: true", algorithm="jacobi")
    result, out = run_scenario_text(tmp_path, text)
    assert result.returncode == 0, result.stderr
    assert summary_of(out)["discard_retries"]["f"]["count"] == 1
    assert_rows_until(out, 1.0, H)


def test_discard_retries_that_run_out_stop_at_the_last_good_point(fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _fault("raise", ", retry_on_discard: 2"))
    assert_clean_error(result, 3, "returned discard at t = 0.49 s and still did after 2 halving(s)")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "discard" and failure["retry"]["halvings"] == 2
    assert failure["retry"]["smallest_step"] == pytest.approx(H / 4)
    assert failure["retry"]["discarded_at"] == pytest.approx(0.4975)
    assert_rows_until(out, 0.49, H)


def test_c_fmu_discard_without_the_option_stops_the_run(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 2))
    assert_clean_error(result, 3, "component 'c': fmi2DoStep returned discard at t = 0.5 s", "retry_on_discard")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "discard" and failure["component"] == "c"
    assert any("Crasher: failing at t=0.5" in line for line in failure["log"])
    assert_rows_until(out, 0.5, 0.1)


def test_c_fmu_discard_retried_up_to_its_limit(crasher, fmu_dir, tmp_path):
    """The Crasher discards every step ending after crash_time = 0.55: halving reaches 0.55 exactly, the
    sub-step after it is discarded at every depth, so the run stops at the last macro point, 0.5."""
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 2, ", retry_on_discard: 3", crash_time=0.55))
    assert_clean_error(result, 3, "after 3 halving(s)")
    failure = summary_of(out)["failure"]
    assert failure["retry"]["discarded_at"] == pytest.approx(0.55)
    assert failure["retry"]["substeps_completed"] >= 1
    assert_rows_until(out, 0.5, 0.1)


# ---- Error and Fatal -----------------------------------------------------------------------------------
def test_c_fmu_error_stops_the_run(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 3))
    assert_clean_error(result, 3, "component 'c': fmi2DoStep returned error at t = 0.5 s", "Crasher: failing")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "error" and failure["time"] == pytest.approx(0.5)
    assert any("mode 3 = fmi2Error" in line for line in failure["log"])
    assert_rows_until(out, 0.5, 0.1)


def test_c_fmu_fatal_stops_the_run(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 4))
    assert_clean_error(result, 3, "component 'c': fmi2DoStep returned fatal at t = 0.5 s")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "fatal"
    assert any("mode 4 = fmi2Fatal" in line for line in failure["log"])
    assert_rows_until(out, 0.5, 0.1)


def test_exception_in_a_plain_pythonfmu_fmu_is_fatal(raw_pythonfmu, fmu_dir, tmp_path):
    text = f"""\
name: raw
experiment: {{start: 0.0, stop: 1.0, step: 0.1}}
components:
  plant: {{fmu: MassSpringDamper}}
  r: {{fmu: {raw_pythonfmu}}}
record: [r.y]
"""
    result, out = run_scenario_text(tmp_path, text)
    assert_clean_error(result, 3, "component 'r': fmi2DoStep returned fatal at t = 0.5 s", "raw pythonfmu exception")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "fatal" and failure["component"] == "r"
    assert any("RuntimeError('raw pythonfmu exception at t=0.6')" in line for line in failure["log"])
    data = assert_rows_until(out, 0.5, 0.1)
    assert np.allclose(data["r.y"], data["time"])


# ---- NaN / Inf ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("fault", ["nan", "inf"])
def test_nonfinite_output_stops_the_run(fault, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _fault(fault))
    assert_clean_error(result, 3, f"component 'f' produced y = {fault}", "at t = 0.5 s")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "nonfinite" and failure["component"] == "f"
    assert failure["time"] == pytest.approx(0.5) and failure["message"] == f"y = {fault}"
    data = assert_rows_until(out, 0.49, H)  # the NaN row is not recorded
    assert np.all(np.isfinite(data["f.y"]))


def test_c_fmu_nan_output(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 5))
    assert_clean_error(result, 3, "component 'c' produced y = nan at t = 0.6 s")
    assert summary_of(out)["failure"]["status"] == "nonfinite"
    assert_rows_until(out, 0.5, 0.1)


# ---- hangs ---------------------------------------------------------------------------------------------
def test_hang_in_process_is_stopped_by_the_timeout(fmu_dir, tmp_path):
    began = time.monotonic()
    result, out = run_scenario_text(tmp_path, _fault("hang", ", timeout: 1.0"), timeout=120)
    assert time.monotonic() - began < 20
    assert_clean_error(result, 3, "fmi2DoStep did not return within 1 s at t = 0.49 s (timeout)", "isolate: true")
    summary = summary_of(out)
    failure = summary["failure"]
    assert summary["status"] == "error"
    assert failure["status"] == "timeout" and failure["component"] == "f" and failure["isolated"] is False
    assert failure["time"] == pytest.approx(0.49) and failure["timeout"] == 1.0
    assert_rows_until(out, 0.49, H)


def test_hang_of_an_isolated_c_fmu_kills_its_worker(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 1, ", isolate: true, timeout: 1.0"), timeout=120)
    assert_clean_error(result, 3, "fmi2DoStep did not return within 1 s at t = 0.5 s", "worker process was killed")
    failure = summary_of(out)["failure"]
    assert failure["status"] == "timeout" and failure["isolated"] is True
    assert any("mode 1 = hang" in line for line in failure["log"])
    assert_rows_until(out, 0.5, 0.1)


def test_hang_of_an_isolated_python_fmu(fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _fault("hang", ", isolate: true, timeout: 1.0"), timeout=120)
    assert_clean_error(result, 3, "did not return within 1 s at t = 0.49 s")
    assert summary_of(out)["failure"]["status"] == "timeout"
    assert_rows_until(out, 0.49, H)


# ---- crashes -------------------------------------------------------------------------------------------
def test_segfault_of_an_isolated_c_fmu_does_not_kill_the_master(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 0, ", isolate: true"))
    assert_clean_error(result, 3, "component 'c': its worker process was killed by SIGSEGV (segmentation fault)")
    summary = summary_of(out)
    failure = summary["failure"]
    assert failure["status"] == "crashed" and failure["signal"] == "SIGSEGV" and failure["exit_code"] == -11
    assert failure["time"] == pytest.approx(0.5) and failure["function"] == "fmi2DoStep"
    assert any("Crasher: failing at t=0.5" in line for line in failure["log"])  # logged just before the crash
    data = assert_rows_until(out, 0.5, 0.1)
    assert np.all(np.isfinite(data["plant.x"]))


def test_fatal_of_an_isolated_c_fmu(crasher, fmu_dir, tmp_path):
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 4, ", isolate: true"))
    assert_clean_error(result, 3, "returned fatal at t = 0.5 s")
    assert summary_of(out)["failure"]["status"] == "fatal"
    assert_rows_until(out, 0.5, 0.1)


def test_error_at_initialisation_exits_2_with_a_summary(crasher, fmu_dir, tmp_path):
    """The Crasher refuses T <= 0 in fmi2SetReal. With the declared min removed, the master cannot see
    that, the FMU reports it: found before stepping, so exit 2 (and a summary naming the failure)."""
    lax = edit_model_description(crasher, tmp_path / "Lax.fmu", lambda xml: xml.replace(' min="1e-9"', ""))
    text = _crasher(lax, 3).replace("T: 0.05", "T: 0.0")
    result, out = run_scenario_text(tmp_path, text)
    assert_clean_error(result, 2, "initialisation failed", "T must be finite and > 0")
    summary = summary_of(out)
    assert summary["status"] == "error" and summary["failure"]["phase"] == "initialisation"
    assert not (out / "results.csv").exists()


EXIT_FMU_SOURCE = '''
import os

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Exiter(Fmi2Slave):
    """A bare pythonfmu FMU that ends the whole process with os._exit(9) at t = 0.5 s."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if current_time + step_size > 0.5 + 1e-12:
            os._exit(9)
        self.y = current_time + step_size
        return True
'''


def _rows_on_disk(out):
    raw = (out / "results.csv").read_text()
    assert raw.endswith("\n")
    lines = raw.splitlines()[1:]
    assert all(len(line.split(",")) == len(lines[0].split(",")) for line in lines)
    return [float(line.split(",")[0]) for line in lines]


def test_an_in_process_crash_keeps_every_row_before_it(crasher, fmu_dir, tmp_path):
    """Issue 14 defect 12: the master dies with an in-process FMU (SIGSEGV: 139), but every row up to the
    last completed communication point is on disk (it was those of the last 512-row block)."""
    result, out = run_scenario_text(tmp_path, _crasher(crasher, 0, step=0.001))
    assert result.returncode == -11, result.stderr
    times = _rows_on_disk(out)
    assert len(times) == 501 and times[-1] == pytest.approx(0.5)  # the step from 0.5 s crashed


def test_os_exit_in_an_in_process_fmu(tmp_path):
    """Issue 14 defect 12: an FMU that calls os._exit(9) ends the master with exit 9 (nothing of the master
    runs after it: no message), with every row up to the last completed communication point on disk."""
    from pythonfmu.builder import FmuBuilder

    script = tmp_path / "Exiter.py"
    script.write_text(EXIT_FMU_SOURCE)
    fmu = Path(FmuBuilder.build_FMU(script, dest=tmp_path))
    text = f"name: exiter\nexperiment: {{stop: 1.0, step: 0.01}}\ncomponents:\n  e: {{fmu: {fmu}}}\n"
    result, out = run_scenario_text(tmp_path, text)
    assert result.returncode == 9, result.stderr
    times = _rows_on_disk(out)
    assert len(times) == 51 and times[-1] == pytest.approx(0.5)  # the step from 0.5 s exited
