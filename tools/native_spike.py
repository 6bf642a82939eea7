"""The issue-18 spike, repeatable: generated C vs the numpy physics, per call, for the four tail components.

For each component (TailTrajectory, TailPlant, TailHydrodynamics, TailController) at its default parameters and a
fixed set of inputs and state:

- **numpy**: the pythonfmu code path in this process — ``step(t, h)`` and ``compute_outputs(t)`` of the wrapper
  class (no FMI, no pythonfmu), best of 5 repetitions of a timed loop;
- **C**: the generated ``<Name>_step`` and ``<Name>_outputs`` (biouuv.native.build.generate, gcc -O2), called from a
  C timing loop (clock_gettime), best of 5;
- **size**: SX instructions of each function (after hoisting), bytes of the generated C;
- **agreement** of one step and one outputs call, numpy vs C (max relative difference; 0 = the same bits).

Usage::

    python tools/native_spike.py [--calls N]

Prints one table. Needs gcc and casadi. It measures the physics only: the FMI call overhead of the master is the
other half of a co-simulation step (``biouuv run`` summary.json timing).
"""

from __future__ import annotations

import argparse
import copy
import ctypes
import importlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

MODULES = {
    "TailTrajectory": "tail_trajectory_fmu",
    "TailPlant": "tail_plant_fmu",
    "TailHydrodynamics": "tail_hydrodynamics_fmu",
    "TailController": "tail_controller_fmu",
}

BENCH_C = r"""#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "{name}_model.h"
static double now(void) {{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}}
/* one call of each function on the given arguments (for the agreement), and the mean time per call [s] */
int bench(const double *t, const double *h, const double *x, const double *v, const double *d, const double *wm,
          const double *wa, double *x1, double *sample, double *y, long calls, double *t_step, double *t_out) {{
    static casadi_real w[{sz_w}];
    static casadi_int iw[{sz_iw}];
    const casadi_real *arg[{sz_arg}];
    casadi_real *res[{sz_res}];
    long i;
    double t0;
    arg[0] = t; arg[1] = h; arg[2] = x; arg[3] = v; arg[4] = d; res[0] = x1; res[1] = sample;
    t0 = now();
    for (i = 0; i < calls; i++) if ({name}_step(arg, res, iw, w, 0)) return 1;
    *t_step = (now() - t0) / calls;
    arg[0] = t; arg[1] = x; arg[2] = v; arg[3] = d; arg[4] = wm; arg[5] = wa; res[0] = y;
    t0 = now();
    for (i = 0; i < calls; i++) if ({name}_outputs(arg, res, iw, w, 0)) return 1;
    *t_out = (now() - t0) / calls;
    return 0;
}}
int init(const double *v, double *x0, double *dur, double *d) {{
    static casadi_real w[{sz_w}];
    static casadi_int iw[{sz_iw}];
    const casadi_real *arg[{sz_arg}];
    casadi_real *res[{sz_res}];
    arg[0] = v; res[0] = x0; res[1] = dur; res[2] = d;
    return {name}_init(arg, res, iw, w, 0);
}}
"""


def _instance(name: str):
    cls = getattr(importlib.import_module(f"biouuv.components.tail.{MODULES[name]}"), name)
    slave = cls(instance_name="spike")
    slave._ensure_setup()
    rng = np.random.default_rng(7)
    for ref, var in enumerate(cls.VARIABLES):  # moderate inputs: angles ~0.1 rad, rates ~1 rad/s, loads ~10 N m
        if var.causality == "input" and var.type == "Real" and not var.name.startswith(("base", "U", "Lambda")):
            slave.values[ref] = float(rng.normal()) * (0.1 if var.name.startswith("q") else 1.0)
    if name == "TailPlant":
        from biouuv.components.tail.lighthill import DiscreteLighthill
        from biouuv.components.tail.parameters import DEFAULT_TAIL

        slave.set("Lambda", DiscreteLighthill(DEFAULT_TAIL).Lambda)
    return cls, slave


def _best(fn, calls: int) -> float:
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return min(times)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    if a.size == 0:
        return 0.0
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-300)
    return float(np.max(np.where(a == b, 0.0, np.abs(a - b) / scale)))


def measure(name: str, calls: int, work: Path) -> dict:
    from biouuv.build import discover_components
    from biouuv.native.build import generate, native_hash
    from biouuv.native.trace import trace_component

    component = discover_components()[name]
    generated = generate(component, native_hash(component))
    cls, slave = _instance(name)
    trace = trace_component(cls)
    folder = work / name
    folder.mkdir()
    for file_name, text in generated.sources.items():
        (folder / file_name).write_text(text)
    tables = generated.sources["model_tables.h"]
    sizes = {
        key: int(tables.split(f"#define {key} ")[1].split()[0]) for key in ("SZ_ARG", "SZ_RES", "SZ_IW", "SZ_W", "N_D")
    }
    (folder / "bench.c").write_text(
        BENCH_C.format(
            name=name,
            sz_w=max(1, sizes["SZ_W"]),
            sz_iw=max(1, sizes["SZ_IW"]),
            sz_arg=max(1, sizes["SZ_ARG"]),
            sz_res=max(1, sizes["SZ_RES"]),
        )
    )
    lib = folder / "bench.so"
    subprocess.run(
        [
            "gcc",
            "-std=c11",
            "-O2",
            "-shared",
            "-fPIC",
            "-w",
            str(folder / "bench.c"),
            str(folder / f"{name}_model.c"),
            "-o",
            str(lib),
            "-lm",
        ],
        check=True,
    )
    dll = ctypes.CDLL(str(lib))

    def arr(values, n=None) -> ctypes.Array:
        values = list(values)
        size = max(1, n if n is not None else len(values))
        out = (ctypes.c_double * size)()
        for i, val in enumerate(values):
            out[i] = val
        return out

    v_values = [float(x) for x in slave.values]
    nx = trace.n_states
    width = sum(w.width for w in trace.windows)
    v = arr(v_values)
    x0, dur, d = arr([], nx), arr([], len(trace.windows)), arr([], sizes["N_D"])
    if dll.init(v, x0, dur, d):
        raise RuntimeError(f"{name}_init failed")
    state = np.concatenate([np.ravel(getattr(slave, s.name)) for s in trace.states]) if nx else np.zeros(0)
    x = arr(state, nx)
    t, h = ctypes.c_double(0.5), ctypes.c_double(1e-3)
    x1, sample = arr([], nx), arr([], width)
    n_out = len(trace.output_refs)
    y = arr([], n_out)
    zeros = arr([], width)
    t_step, t_out = ctypes.c_double(), ctypes.c_double()
    best_step, best_out = [], []
    for _ in range(5):
        if dll.bench(
            ctypes.byref(t),
            ctypes.byref(h),
            x,
            v,
            d,
            zeros,
            zeros,
            x1,
            sample,
            y,
            ctypes.c_long(calls * 20),
            ctypes.byref(t_step),
            ctypes.byref(t_out),
        ):
            raise RuntimeError(f"{name}: generated function failed")
        best_step.append(t_step.value)
        best_out.append(t_out.value)
    # numpy: the wrapper's own step (on a copy, stepping on from its own state: the cost does not depend on it)
    runner = copy.deepcopy(slave)
    numpy_step = _best(lambda: runner.step(0.5, 1e-3), max(1, calls // 10))
    numpy_out = _best(lambda: slave.compute_outputs(0.5), calls // 10 or 1)
    # agreement of one call each
    one = copy.deepcopy(slave)
    one.compute_outputs(0.5)
    y_py = np.array([float(one.values[r]) for r in trace.output_refs])
    one.step(0.5, 1e-3)
    x_py = np.concatenate([np.ravel(getattr(one, s.name)) for s in trace.states]) if nx else np.zeros(0)
    return {
        "name": name,
        "numpy_step_us": 1e6 * numpy_step,
        "c_step_us": 1e6 * min(best_step),
        "numpy_out_us": 1e6 * numpy_out,
        "c_out_us": 1e6 * min(best_out),
        "instructions": generated.instructions,
        "c_bytes": len(generated.sources[f"{name}_model.c"]),
        "step_rel": _rel(x_py, np.array(list(x1)[:nx])),
        "out_rel": _rel(y_py, np.array(list(y)[:n_out])),
        "hoisted": sizes["N_D"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="numpy calls per repetition (C: 20x as many)")
    args = parser.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="biouuv_spike_") as tmp:
        for name in MODULES:
            rows.append(measure(name, args.calls, Path(tmp)))
    print(
        f"{'component':18s} {'step numpy':>11s} {'step C':>9s} {'out numpy':>10s} {'out C':>8s}  "
        f"{'SX instr init/step/out':>24s} {'C bytes':>8s} {'hoisted':>7s} {'rel diff step/out':>18s}"
    )
    for r in rows:
        ins = r["instructions"]
        step_numpy = r["numpy_step_us"]
        print(
            f"{r['name']:18s} {step_numpy:9.1f}µs {r['c_step_us']:7.2f}µs {r['numpy_out_us']:8.1f}µs "
            f"{r['c_out_us']:6.2f}µs  {ins['init']:>7d}/{ins['step']:>6d}/{ins['outputs']:>6d}  {r['c_bytes']:8d} "
            f"{r['hoisted']:7d} {r['step_rel']:8.1e}/{r['out_rel']:8.1e}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
