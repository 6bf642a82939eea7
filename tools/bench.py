"""Benchmarks of the master and the scenarios (issue 8): a table on stdout and JSON on disk.

    python tools/bench.py [--repeat 5] [--out results/bench.json] [--only overhead,scenarios,...]

Every figure is the median of ``--repeat`` runs; every comparison is a ratio of two things measured side by
side in the same run (alternating), so a busy machine slows both. Nothing here is a test: no figure is
asserted anywhere.

1. ``overhead`` — our master on N coupled FMUs (N = 1, 2, 6; trivial pass-through FaultInjectors and the
   real tail FMUs) vs a hand-written fmpy loop making the same FMI calls (setReal inputs, doStep, getReal
   outputs, FMU by FMU in the master's order), no recording: µs per step and the ratio.
2. ``scenarios`` — whole scenarios: the nominal tail tracking (all its FMUs, 1 ms) and the NRL depth step;
   real-time factor (simulated s per wall s of stepping) and the ratio to the monolithic reference of the
   same equations.
3. ``peers`` — the exported SSP of the tail tracking scenario run by OSP libcosim (libcosimpy) and by fmpy's
   ``simulate_ssp`` vs our master on the same FMUs and step.
4. ``scaling`` — cost per step of chains of 1 … 50 FMUs (pass-through), per FMU.
5. ``memory`` — peak RSS of a whole `biouuv run` process recording every output at 1 ms for 10 s vs 100 s.
6. ``native`` — our master on chains of 4 and 6 native C FMUs (the FirstOrderLag fixtures of
   ``tools/c_fmus``, FMI 2.0 and FMI 3.0) vs a raw ctypes loop making the same calls (fmi2SetReal,
   fmi2DoStep, fmi2GetReal or their FMI 3 forms, through ctypes directly on the loaded shared library, not
   through fmpy's API): µs per step (medians) and the median of the ratios of the runs made side by side
   (issue 18's target: at most 1.3), with the master recording only the first and last points, and again
   recording every output at every step (the raw loop records nothing: that row shows what a row costs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from datetime import UTC, datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable


# ---- helpers ------------------------------------------------------------------------------------------
def chain_scenario(n: int, steps: int, step: float = 1e-3, record: bool = False) -> str:
    """N FaultInjectors in a chain: fi1.y -> fi2.u -> ... (pass-through, direct feedthrough)."""
    comps = "\n".join(f"  fi{i}: {{fmu: FaultInjector}}" for i in range(1, n + 1))
    conns = "\n".join(f"  - fi{i}.y -> fi{i + 1}.u" for i in range(1, n)) or "  []"
    text = f"""\
name: chain{n}
experiment: {{start: 0.0, stop: {steps * step!r}, step: {step!r}}}
components:
{comps}
connections:
{conns}
"""
    if not record:
        text += "record: []\n"
    return text.replace("connections:\n  []", "connections: []")


def run_master(path: Path, stop: float | None = None) -> tuple[float, int]:
    """(stepping seconds, steps) of one run of our master, no plots, no progress bar."""
    from biouuv.cosim.engine import RunOptions, bind_scenario, run_bound
    from biouuv.scenario import load_scenario

    with tempfile.TemporaryDirectory() as out:
        options = RunOptions(out_dir=Path(out), plot=False, progress=False, stop=stop)
        result = run_bound(bind_scenario(load_scenario(path), options), options)
        if result.status not in ("ok", "check_failed"):
            raise RuntimeError(f"{path}: {result.summary['error']}")
        return result.summary["timing"]["step_s"], result.summary["steps"]


def run_hand_loop(path: Path, stop: float | None = None) -> tuple[float, int]:
    """The same FMI calls as the master's Gauss-Seidel loop, written directly with fmpy's FMU2Slave."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from biouuv.cosim.engine import RunOptions, bind_scenario
    from biouuv.scenario import load_scenario

    system = bind_scenario(load_scenario(path), RunOptions(plot=False, progress=False, stop=stop))
    plan = system.plan
    h = system.experiment.step
    n_steps = system.experiment.n_steps
    fmus, ins, outs = {}, {}, {}
    for name in plan.order:
        desc = system.descriptions[name]
        md = read_model_description(str(desc.path))
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=extract(str(desc.path)),
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmus[name] = fmu
        ins[name] = [
            (c.target.value_reference, c.source_instance, c.source.value_reference)
            for c in system.connections
            if c.target_instance == name and c.target.type == "Real"
        ]
        src_vrs = {c.source.value_reference for c in system.connections if c.source_instance == name}
        outs[name] = sorted(src_vrs)
    values: dict[tuple[str, int], float] = {}
    for name in plan.order:
        for vr, value in zip(outs[name], fmus[name].getReal(outs[name]), strict=True):
            values[(name, vr)] = value
    t0 = time.perf_counter()
    for n in range(n_steps):
        t = n * h
        for name in plan.order:
            fmu = fmus[name]
            spec = ins[name]
            if spec:
                fmu.setReal([s[0] for s in spec], [values[(s[1], s[2])] for s in spec])
            fmu.doStep(t, h)
            if outs[name]:
                for vr, value in zip(outs[name], fmu.getReal(outs[name]), strict=True):
                    values[(name, vr)] = value
    elapsed = time.perf_counter() - t0
    for fmu in fmus.values():
        fmu.terminate()
        fmu.freeInstance()
    system.close()
    return elapsed, n_steps


def median_pair(repeat: int, first, second) -> tuple[float, float]:
    """Medians of alternating runs of two callables returning seconds."""
    a, b = [], []
    for _ in range(repeat):
        a.append(first())
        b.append(second())
    return statistics.median(a), statistics.median(b)


# ---- sections -----------------------------------------------------------------------------------------
def bench_overhead(repeat: int, tmp: Path) -> list[dict]:
    rows = []
    cases = []
    for n in (1, 2, 6):
        path = tmp / f"chain{n}.yaml"
        path.write_text(chain_scenario(n, 5000))
        cases.append((f"{n} pass-through FMU{'s' if n > 1 else ''}", path, None))
    # real components: the tail plant under its controller's torque (1), the demo plant + PID loop (2), the
    # tail with sensor and disturbance (6 FMUs)
    one = (ROOT / "scenarios" / "vcuuv_tracking.yaml").read_text().split("components:")[0] + (
        "components:\n  plant: {fmu: TailPlant}\nconnections: []\nrecord: []\n"
    )
    (tmp / "real1.yaml").write_text(one)
    cases.append(("1 real FMU (TailPlant)", tmp / "real1.yaml", 1.0))
    for n, scenario, label in (
        (2, ROOT / "scenarios" / "spring_pid.yaml", "2 real FMUs (spring_pid)"),
        (6, ROOT / "scenarios" / "vcuuv_noise_disturbance.yaml", "6 real tail FMUs (vcuuv_noise_disturbance)"),
    ):
        text = scenario.read_text().split("record:")[0] + "record: []\n"
        path = tmp / f"real{n}.yaml"
        path.write_text(text)
        cases.append((label, path, 1.0 if n == 6 else None))
    for label, path, stop in cases:
        ours, hand = median_pair(
            repeat,
            lambda p=path, s=stop: (lambda r: r[0] / r[1])(run_master(p, s)),
            lambda p=path, s=stop: (lambda r: r[0] / r[1])(run_hand_loop(p, s)),
        )
        rows.append(
            {"case": label, "master_us_per_step": ours * 1e6, "fmpy_loop_us_per_step": hand * 1e6, "ratio": ours / hand}
        )
    return rows


def bench_scenarios(repeat: int) -> list[dict]:
    import numpy as np

    rows = []
    tail = ROOT / "scenarios" / "vcuuv_tracking.yaml"

    def tail_mono() -> float:
        from biouuv.components.tail.control import ComputedTorqueController, bryson_lqr_gains
        from biouuv.components.tail.model import TailModel
        from biouuv.components.tail.parameters import DEFAULT_SPEED
        from biouuv.components.tail.reference import simulate_monolithic
        from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY

        model = TailModel()
        kp, kd = bryson_lqr_gains(0.003, 0.019, 10.0)
        ctrl = ComputedTorqueController(model, DEFAULT_TRAJECTORY, DEFAULT_SPEED, kp, kd)
        t0 = time.perf_counter()
        simulate_monolithic(10.0, 1e-3, ctrl, model, DEFAULT_SPEED, np.zeros(4), np.zeros(4))
        return time.perf_counter() - t0

    ours, mono = median_pair(repeat, lambda: run_master(tail)[0], tail_mono)
    rows.append(
        {
            "scenario": "vcuuv_tracking (4 FMUs, 1 ms, 10 s)",
            "stepping_s": ours,
            "real_time_factor": 10.0 / ours,
            "monolithic_s": mono,
            "ratio_to_monolithic": ours / mono,
        }
    )
    nrl = ROOT / "scenarios" / "nrl_depth_step.yaml"
    if nrl.is_file():
        from biouuv.scenario import load_scenario

        stop = load_scenario(nrl).stop

        def nrl_mono() -> float:
            """The scenario's two vehicles (nonlinear dive plane and linearised) as monolithic runs (its third loop,
            the paper's discrete eq. 6.3 under its controller, is not included: a 1 s difference equation)."""
            from biouuv.components.nrl.linearise import linearise_dive_plane
            from biouuv.components.nrl.parameters import parameter_set
            from biouuv.components.nrl.reference import depth_step

            params = parameter_set("identified")
            t0 = time.perf_counter()
            depth_step(params, step=1.0, plant="dive", t_final=stop)
            depth_step(params, step=1.0, plant="linear", t_final=stop, lin=linearise_dive_plane(params))
            return time.perf_counter() - t0

        ours, mono = median_pair(repeat, lambda: run_master(nrl)[0], nrl_mono)
        rows.append(
            {
                "scenario": f"nrl_depth_step (2 vehicles, fins, controllers, + eq. 6.3; {stop:g} s)",
                "stepping_s": ours,
                "real_time_factor": stop / ours,
                "monolithic_s": mono,
                "ratio_to_monolithic": ours / mono,
            }
        )
    return rows


def bench_peers(repeat: int, tmp: Path) -> list[dict]:
    """Our master vs libcosim and fmpy.simulate_ssp on the exported SSP of the tail tracking scenario."""
    scenario = ROOT / "scenarios" / "vcuuv_tracking.yaml"
    ssp = tmp / "tail.ssp"
    out = subprocess.run(
        [PYTHON, "-m", "biouuv", "export-ssp", str(scenario), "-o", str(ssp)],
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        return [{"peer": "unavailable", "note": (out.stderr or out.stdout).strip()[:200]}]
    stop = 2.0
    libcosim = textwrap.dedent(
        f"""
        import time
        from libcosimpy.CosimExecution import CosimExecution
        ex = CosimExecution.from_ssp_file({str(ssp)!r}, step_size={int(1e6)})
        t0 = time.perf_counter(); ex.simulate_until({int(stop * 1e9)}); print("ELAPSED", time.perf_counter() - t0)
        import os, sys; sys.stdout.flush(); os._exit(0)  # libcosim 0.11 can abort in its teardown
        """
    )
    simulate_ssp = textwrap.dedent(
        f"""
        import time
        from fmpy.ssp.simulation import simulate_ssp
        t0 = time.perf_counter()
        simulate_ssp({str(ssp)!r}, stop_time={stop}, step_size=1e-3)
        print("ELAPSED", time.perf_counter() - t0)
        """
    )

    def child(code: str) -> float:
        res = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=False, timeout=900)
        if res.returncode != 0:
            raise RuntimeError(res.stderr.strip()[-300:])
        elapsed = [line.split()[1] for line in res.stdout.splitlines() if line.startswith("ELAPSED ")]
        return float(elapsed[-1])  # the engines print their own log lines too

    rows = []
    for peer, code in (("OSP libcosim (libcosimpy)", libcosim), ("fmpy simulate_ssp", simulate_ssp)):
        try:
            ours, theirs = median_pair(repeat, lambda: run_master(scenario, stop)[0], lambda c=code: child(c))
        except Exception as exc:
            rows.append({"peer": peer, "note": f"failed: {exc}"[:300]})
            continue
        rows.append(
            {
                "peer": peer,
                "ours_s": ours,
                "theirs_s": theirs,
                "ratio_ours_over_theirs": ours / theirs,
                "simulated_s": stop,
            }
        )
    return rows


def bench_scaling(repeat: int, tmp: Path) -> list[dict]:
    rows = []
    for n in (1, 2, 5, 10, 20, 50):
        path = tmp / f"scale{n}.yaml"
        path.write_text(chain_scenario(n, 2000))
        times = [(lambda r: r[0] / r[1])(run_master(path)) for _ in range(repeat)]
        us = statistics.median(times) * 1e6
        rows.append({"fmus": n, "connections": n - 1, "us_per_step": us, "us_per_fmu_step": us / n})
    return rows


def bench_memory(tmp: Path) -> list[dict]:
    rows = []
    scenario = ROOT / "scenarios" / "spring_pid.yaml"
    for stop in (10.0, 100.0):
        code = textwrap.dedent(
            f"""
            import resource, tempfile
            from pathlib import Path
            from biouuv.cosim.engine import RunOptions, run_scenario
            from biouuv.scenario import load_scenario
            sc = load_scenario({str(scenario)!r})
            sc.record = None  # every output
            with tempfile.TemporaryDirectory() as out:
                r = run_scenario(sc, RunOptions(out_dir=Path(out), plot=False, progress=False, stop={stop}))
                rows = r.summary["rows"]
            print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, rows)
            """
        )
        res = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=True)
        rss_kb, rows_written = res.stdout.split()
        rows.append(
            {
                "scenario": "spring_pid, every output",
                "simulated_s": stop,
                "rows": int(rows_written),
                "peak_rss_MiB": int(rss_kb) / 1024,
            }
        )
    return rows


def native_chain_scenario(fmu: Path, n: int, steps: int, step: float = 1e-3, record_all: bool = False) -> str:
    """N native FirstOrderLag FMUs in a chain, lag1.y -> lag2.u -> ...; each starts from y0 = 1 (so the
    values are not all zero). Recorded: the last lag's output at the start and the end only, or every
    output at every step (``record_all``)."""
    comps = "\n".join(f"  lag{i}: {{fmu: {str(fmu)!r}, parameters: {{y0: 1.0}}}}" for i in range(1, n + 1))
    conns = "\n".join(f"  - lag{i}.y -> lag{i + 1}.u" for i in range(1, n))
    stop = steps * step
    record = [f"lag{i}.y" for i in range(1, n + 1)] if record_all else [f"lag{n}.y"]
    interval = "" if record_all else f", record_interval: {stop!r}"
    return (
        f"name: native_chain{n}\nexperiment: {{start: 0.0, stop: {stop!r}, step: {step!r}{interval}}}\n"
        f"components:\n{comps}\nconnections:\n{conns}\nrecord: [{', '.join(record)}]\n"
    )


def run_raw_ctypes_loop(path: Path) -> tuple[float, int, float]:
    """The master's Gauss-Seidel calls on a chain of native FMUs, written as a raw ctypes loop: the FMI
    functions are looked up on the shared library with ``ctypes.CDLL`` and called directly with
    preallocated arrays (fmpy only instantiates, initialises and frees). Every status is checked, as the
    master does. Returns (loop seconds, steps, the last FMU's last output)."""
    import ctypes

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    from biouuv.cosim.engine import RunOptions, bind_scenario
    from biouuv.cosim.fmu import binary_path
    from biouuv.scenario import load_scenario

    system = bind_scenario(load_scenario(path), RunOptions(plot=False, progress=False))
    h, n_steps, start = system.experiment.step, system.experiment.n_steps, system.experiment.start
    c_double, c_uint, c_size_t, c_void_p, c_bool = (
        ctypes.c_double,
        ctypes.c_uint,
        ctypes.c_size_t,
        ctypes.c_void_p,
        ctypes.c_bool,
    )
    slaves, chain, previous_out = [], [], None
    for name in system.plan.order:
        desc = system.descriptions[name]
        md = read_model_description(str(desc.path))
        unzip = extract(str(desc.path))
        kwargs = dict(guid=md.guid, unzipDirectory=unzip, modelIdentifier=desc.model_identifier, instanceName=name)
        major = desc.fmi_major
        slave = FMU2Slave(**kwargs) if major == 2 else FMU3Slave(**kwargs)
        slave.instantiate()
        for var_name, value in system.components[name].values.items():
            var = desc.variables[var_name]
            (slave.setReal if major == 2 else slave.setFloat64)([var.value_reference], [float(value)])
        if major == 2:
            slave.setupExperiment(startTime=start)
            slave.enterInitializationMode()
        else:
            slave.enterInitializationMode(startTime=start)
        slave.exitInitializationMode()
        slaves.append(slave)
        lib = ctypes.CDLL(str(binary_path(Path(unzip), major, desc.model_identifier)))
        f = "fmi2" if major == 2 else "fmi3"
        set_f = getattr(lib, f"{f}SetReal" if major == 2 else "fmi3SetFloat64")
        get_f = getattr(lib, f"{f}GetReal" if major == 2 else "fmi3GetFloat64")
        step_f = getattr(lib, f"{f}DoStep")
        arrays = [c_void_p, ctypes.POINTER(c_uint), c_size_t, ctypes.POINTER(c_double)]
        set_f.argtypes = get_f.argtypes = arrays if major == 2 else [*arrays, c_size_t]
        bools = [ctypes.POINTER(c_bool)] * 3
        step_f.argtypes = (
            [c_void_p, c_double, c_double, ctypes.c_int]
            if major == 2
            else [c_void_p, c_double, c_double, c_bool, *bools, ctypes.POINTER(c_double)]
        )
        set_f.restype = get_f.restype = step_f.restype = ctypes.c_int
        u = desc.variables["u"].value_reference
        y = desc.variables["y"].value_reference
        in_vr, out_vr = (c_uint * 1)(u), (c_uint * 1)(y)
        in_val, out_val = (c_double * 1)(), (c_double * 1)()
        if get_f(*([slave.component, out_vr, 1, out_val] + ([] if major == 2 else [1]))) > 1:
            raise RuntimeError(f"{name}: the first get failed")
        chain.append((major, slave.component, set_f, step_f, get_f, in_vr, in_val, out_vr, out_val, previous_out))
        previous_out = out_val
    event, terminate, early, last = c_bool(), c_bool(), c_bool(), c_double()
    refs = (ctypes.byref(event), ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last))
    t0 = time.perf_counter()
    for n in range(n_steps):
        t = start + n * h
        for major, comp, set_f, step_f, get_f, in_vr, in_val, out_vr, out_val, source in chain:
            if major == 2:
                if source is not None:
                    in_val[0] = source[0]
                    if set_f(comp, in_vr, 1, in_val) > 1:
                        raise RuntimeError("fmi2SetReal failed")
                if step_f(comp, t, h, 1) > 1:
                    raise RuntimeError("fmi2DoStep failed")
                if get_f(comp, out_vr, 1, out_val) > 1:
                    raise RuntimeError("fmi2GetReal failed")
            else:
                if source is not None:
                    in_val[0] = source[0]
                    if set_f(comp, in_vr, 1, in_val, 1) > 1:
                        raise RuntimeError("fmi3SetFloat64 failed")
                if step_f(comp, t, h, True, *refs) > 1 or terminate.value or early.value:
                    raise RuntimeError("fmi3DoStep failed")
                if get_f(comp, out_vr, 1, out_val, 1) > 1:
                    raise RuntimeError("fmi3GetFloat64 failed")
    elapsed = time.perf_counter() - t0
    final = chain[-1][8][0]
    for slave in slaves:
        slave.terminate()
        slave.freeInstance()
    system.close()
    return elapsed, n_steps, final


def run_master_last(path: Path, chain: bool = False) -> tuple[float, int, float]:
    """(stepping seconds, steps, the last recorded value of the last column) of one run of our master; with
    ``chain``, a step's FMI calls are one C call (biouuv/cosim/chain.py)."""
    from biouuv.cosim.engine import RunOptions, bind_scenario, run_bound
    from biouuv.cosim.recorder import read_results
    from biouuv.scenario import load_scenario

    with tempfile.TemporaryDirectory() as out:
        options = RunOptions(out_dir=Path(out), plot=False, progress=False, chain=chain)
        result = run_bound(bind_scenario(load_scenario(path), options), options)
        if result.status not in ("ok", "check_failed"):
            raise RuntimeError(f"{path}: {result.summary['error']}")
        columns = read_results(Path(out) / "results.csv")
        last = float(list(columns.values())[-1][-1])
        return result.summary["timing"]["step_s"], result.summary["steps"], last


def bench_native(repeat: int, tmp: Path, steps: int = 20000) -> list[dict]:
    """Section 6 (see the module docstring). The last FMU's final output of the master and of the raw loop
    must agree exactly (the same calls on the same FMUs give the same numbers), else the row says so."""
    sys.path.insert(0, str(ROOT / "tools"))
    from build_c_fmus import build_c_fmus

    fixtures = build_c_fmus(tmp / "fixtures", ["FirstOrderLag", "FirstOrderLag3"])
    rows = []
    for name, fmi in (("FirstOrderLag", "FMI 2.0"), ("FirstOrderLag3", "FMI 3.0")):
        for n in (4, 6):
            for record_all in (False, True):
                path = tmp / f"native_{name}_{n}_{int(record_all)}.yaml"
                path.write_text(native_chain_scenario(fixtures[name], n, steps, record_all=record_all))
                finals: dict[str, float] = {}

                def ours(p: Path = path, finals: dict = finals) -> float:
                    elapsed, done, finals["master"] = run_master_last(p)
                    return elapsed / done

                def chained(p: Path = path, finals: dict = finals) -> float:
                    elapsed, done, finals["chain"] = run_master_last(p, chain=True)
                    return elapsed / done

                def raw(p: Path = path, finals: dict = finals) -> float:
                    elapsed, done, finals["raw"] = run_raw_ctypes_loop(p)
                    return elapsed / done

                runs = [(ours(), chained(), raw()) for _ in range(repeat)]  # alternating: load slows all three
                rows.append(
                    {
                        "case": f"{n} C FMUs ({fmi}), {'every output recorded' if record_all else 'no recording'}",
                        "master_us_per_step": statistics.median(a for a, _, _ in runs) * 1e6,
                        "chain_us_per_step": statistics.median(c for _, c, _ in runs) * 1e6,
                        "raw_ctypes_us_per_step": statistics.median(b for _, _, b in runs) * 1e6,
                        "ratio": statistics.median(a / b for a, _, b in runs),  # of each set run side by side
                        "chain_ratio": statistics.median(c / b for _, c, b in runs),
                        "same_result": finals.get("master") == finals.get("raw") == finals.get("chain"),
                    }
                )
    return rows


def table(title: str, rows: list[dict]) -> str:
    if not rows:
        return f"{title}: nothing measured\n"
    keys = list(dict.fromkeys(k for r in rows for k in r))
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    widths = [max(len(k), *(len(fmt(r.get(k, ""))) for r in rows)) for k in keys]
    lines = [title, "  " + "  ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True))]
    for r in rows:
        lines.append("  " + "  ".join(fmt(r.get(k, "")).ljust(w) for k, w in zip(keys, widths, strict=True)))
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--out", default=str(ROOT / "results" / "bench.json"))
    parser.add_argument("--only", default="overhead,scenarios,peers,scaling,memory,native")
    args = parser.parse_args(argv)
    sections = args.only.split(",")
    from biouuv.build import build

    build(None, ROOT / "fmus")  # built once, outside every timing
    machine = {
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "processor": platform.processor() or platform.machine(),
    }
    report: dict = {"machine": machine, "repeat": args.repeat}
    t_start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        if "overhead" in sections:
            report["overhead"] = bench_overhead(args.repeat, tmp)
            print(
                table(
                    "1. master overhead vs a hand-written fmpy loop (same FMI calls, no recording)", report["overhead"]
                )
            )
        if "scenarios" in sections:
            report["scenarios"] = bench_scenarios(max(1, args.repeat // 2))
            print(
                table("2. whole scenarios: real-time factor and ratio to the monolithic reference", report["scenarios"])
            )
        if "peers" in sections:
            report["peers"] = bench_peers(max(1, args.repeat // 2), tmp)
            print(table("3. peers on the same exported SSP (tail tracking, 1 ms, 2 s)", report["peers"]))
        if "scaling" in sections:
            report["scaling"] = bench_scaling(args.repeat, tmp)
            print(table("4. scaling: chains of pass-through FMUs", report["scaling"]))
        if "memory" in sections:
            report["memory"] = bench_memory(tmp)
            print(table("5. memory: peak RSS of a whole run, every output recorded at 1 ms", report["memory"]))
        if "native" in sections:
            report["native"] = bench_native(args.repeat, tmp)
            print(table("6. master vs a raw ctypes loop on chains of native C FMUs (1 ms)", report["native"]))
    report["wall_s"] = time.perf_counter() - t_start
    print(f"machine: {machine}; benchmark wall time {report['wall_s']:.0f} s")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
