"""Co-simulation vs the monolithic solution of the same equations (components/demo/reference.py).

- spring_pid (plant + PID, pythonfmu): with Gauss-Seidel the plant sees exactly the held controller output
  the monolithic model holds, so the two agree to rounding; Jacobi adds a one-step delay through the
  controller (O(h)).
- spring_pid_actuator (plus the C actuator FMU): the actuator's output reaches the plant sampled, so both
  algorithms differ from the monolithic solution by O(h): the difference must shrink at least linearly
  with the step and stay below 1e-3 of the signal's amplitude at the scenario's default step.
"""

from __future__ import annotations

import numpy as np
import pytest
from support import SCENARIOS

from biouuv.components.demo.oscillator import Oscillator
from biouuv.components.demo.pid import PidGains
from biouuv.components.demo.reference import simulate_monolithic
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

GAINS = PidGains(40.0, 30.0, 8.0, 0.01, -50.0, 50.0)
PLANT = Oscillator(1.0, 0.5, 4.0)


def setpoint(t: float) -> float:
    return 0.5 if t >= 1.0 - 1e-12 else 0.0


def relative_error(scenario: str, algorithm: str, step: float, tmp_path, actuator) -> float:
    out = tmp_path / f"{scenario}_{algorithm}_{step}"
    result = run_scenario(
        load_scenario(SCENARIOS / f"{scenario}.yaml"),
        RunOptions(out_dir=out, plot=False, progress=False, step=step, algorithm=algorithm),
    )
    assert result.status == "ok", result.summary["error"]
    cosim = read_results(out / "results.csv", ["plant.x"])
    mono = simulate_monolithic(10.0, step, PLANT, GAINS, setpoint, actuator=actuator)
    assert np.allclose(cosim["time"], mono["time"], rtol=0, atol=1e-12)
    return float(np.max(np.abs(cosim["plant.x"] - mono["x"])) / np.max(np.abs(mono["x"])))


def test_gauss_seidel_reproduces_the_sampled_monolithic_loop(fmu_dir, tmp_path):
    assert relative_error("spring_pid", "gauss-seidel", 1e-3, tmp_path, None) < 1e-10


def test_jacobi_delay_is_first_order(fmu_dir, tmp_path):
    coarse = relative_error("spring_pid", "jacobi", 2e-3, tmp_path, None)
    fine = relative_error("spring_pid", "jacobi", 1e-3, tmp_path, None)
    assert fine < coarse / 1.8
    assert fine < 1e-2


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_mixed_c_and_python_fmus_converge_to_the_monolithic_solution(algorithm, fmu_dir, c_fixtures, tmp_path):
    default_step = load_scenario(SCENARIOS / "spring_pid_actuator.yaml").step
    fine = relative_error("spring_pid_actuator", algorithm, default_step, tmp_path, (0.02, 1.0))
    coarse = relative_error("spring_pid_actuator", algorithm, 2 * default_step, tmp_path, (0.02, 1.0))
    assert fine < 1e-3
    assert fine <= coarse / 1.8  # at least linear: halving the step (nearly) halves the difference
