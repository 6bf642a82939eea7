"""Where a native step's time goes, in process: the chain's one C call alone (the FMUs' own work) against the
algorithm's step plus the outputs' finiteness check, for a scenario run with its native twins (issue 18).

    python tools/bench_loop.py [scenarios/vcuuv_tracking.yaml] [--steps 10000] [--repeat 3]

Binds and initialises the scenario (``--native``; the FMUs and the chain library must be built:
``biouuv build --native``), then times ``--steps`` steps each way on fresh instances, alternating. Prints µs per
step; nothing is asserted, nothing is recorded.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biouuv.cosim.engine import RunOptions, bind_scenario  # noqa: E402
from biouuv.cosim.execution import Execution  # noqa: E402
from biouuv.cosim.fmu import FmuInstance  # noqa: E402
from biouuv.scenario import load_scenario  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "vcuuv_tracking.yaml"))
    parser.add_argument("--steps", type=int, default=10000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    options = RunOptions(plot=False, progress=False, native=True, build=False)
    system = bind_scenario(load_scenario(Path(args.scenario)), options)
    h = system.experiment.step

    def fresh() -> Execution:
        execution = Execution(system, lambda c: FmuInstance(c.description, c.name))
        execution.initialise()
        execution.algorithm.step(0, 0.0, execution.values)  # the first step decides the chain
        return execution

    for _ in range(args.repeat):
        ex = fresh()
        chain = ex.algorithm._chain
        if not chain:
            print("no chain: the scenario's step is not eligible (biouuv/cosim/chain.py)")
            return 1
        count = len(chain.nodes)
        t0 = time.perf_counter()
        for k in range(1, args.steps):
            chain._step(chain._table, 0, count, k * h, h, chain._buffer, chain._phase_ref, chain._status_ref)
        c_call = (time.perf_counter() - t0) / (args.steps - 1)
        ex.free()
        ex = fresh()
        step, outputs = ex.algorithm.step, np.ctypeslib.as_array(ex.values)[: ex.layout.n_outputs]
        t0 = time.perf_counter()
        for k in range(1, args.steps):
            step(k, k * h, ex.values)
            np.isfinite(outputs).all()
        loop = (time.perf_counter() - t0) / (args.steps - 1)
        ex.free()
        print(f"chain C call {c_call * 1e6:6.2f} µs/step   algorithm step + finiteness check {loop * 1e6:6.2f} µs/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
