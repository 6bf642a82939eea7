"""Per-step cost of one FMU alone, pythonfmu vs native (issue 18): set the Real inputs, one ``doStep``, read the
Real outputs, through fmpy (no master, no recording).

    python tools/bench_component_step.py [NAME] [--steps 1000] [--repeat 3]

NAME defaults to ``JointKalmanFilter``; the FMUs are ``fmus/NAME.fmu`` and ``fmus/native/NAME.fmu`` (``biouuv
build`` and ``biouuv build --native``). The inputs are smooth functions of time (0.2 sin(6t + i)), h = 1 ms.
Prints µs per step of each flavour, alternating, and the load average. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parents[1]


def per_step(path: Path, steps: int) -> float:
    """µs per (set inputs, doStep, get outputs) of the FMU at ``path``, its parameters at their defaults."""
    md = read_model_description(str(path))
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    with tempfile.TemporaryDirectory(prefix="bench_step_") as tmp:
        fmu = FMU2Slave(
            guid=md.guid, unzipDirectory=extract(str(path), tmp), modelIdentifier=md.coSimulation.modelIdentifier
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        t, h = 0.0, 1e-3
        start = time.perf_counter()
        for _ in range(steps):
            fmu.setReal(inputs, [0.2 * math.sin(6.0 * t + i) for i in range(len(inputs))])
            fmu.doStep(t, h)
            fmu.getReal(outputs)
            t += h
        elapsed = time.perf_counter() - start
        fmu.terminate()
        fmu.freeInstance()
    return elapsed / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("name", nargs="?", default="JointKalmanFilter")
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    python_fmu, native_fmu = ROOT / "fmus" / f"{args.name}.fmu", ROOT / "fmus" / "native" / f"{args.name}.fmu"
    print(f"{args.name}: load {os.getloadavg()}")
    for _ in range(args.repeat):
        py = per_step(python_fmu, args.steps)
        c = per_step(native_fmu, 5 * args.steps)
        print(f"  pythonfmu {py:8.1f} µs/step   native {c:6.1f} µs/step   ratio {py / c:5.1f}")
    print(f"  load {os.getloadavg()}")


if __name__ == "__main__":
    main()
