"""Benchmark of the native FMUs (issue 18): pythonfmu vs native, side by side, in one run.

    python tools/bench_native.py [--repeat 3] [--sweep-repeat 1] [--samples 32] [--only scenarios,libcosim,sweep]
        [--scenario NAME ...] [--json FILE]

1. ``scenarios`` — ``vcuuv_tracking`` and ``nrl_depth_step`` (each whole, at its own step) run by our master with
   the pythonfmu FMUs and with their native twins (``biouuv run --native``), alternating, in this process: the
   real-time factor (simulated s per wall s of stepping, bind and initialisation excluded) of each and the
   ratio (issue 18's gate: native ≥ 15× faster; target ≥ 50× real time), beside the scenario's monolithic
   reference in Python (``components/tail/reference.py``, ``components/nrl/reference.py``), and the native run of
   the scenario recording nothing (what the master costs without writing results), in the same rotation. A
   scenario with a component that has no native twin is skipped with a note naming it.
2. ``libcosim`` — OSP libcosim (libcosimpy) running the SSP of the same scenario exported with
   ``biouuv export-ssp --native`` (a clean environment: no ``LD_PRELOAD``, no ``PYTHONPATH``), alternating with
   the pythonfmu SSP: libcosim's own stepping time (``tools/libcosim_run.py --json``), every output recorded.
3. ``sweep`` — the 32-run Monte Carlo study of the README (``ctrl.model_error`` uniform in [0.75, 1.25], seed 1,
   ``vcuuv_tracking``) with ``biouuv sweep`` on a local Dask cluster of 2 workers, ``--native`` vs pythonfmu,
   alternating: the wall time of the whole command (cluster start-up included), and whether the two flavours
   gave the same check values in every run.

Every figure is the median of the repeats; each ratio is the median of the ratios of the runs made side by side
(alternately), so a busy machine slows both flavours. The load average (``os.getloadavg``) is printed before and
after each section. Not a test: nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
SCENARIOS = ("vcuuv_tracking", "nrl_depth_step")
SECTIONS = ("scenarios", "libcosim", "sweep")
GATE, TARGET = 15.0, 50.0


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def pair_ratio(slow: list[float], fast: list[float]) -> float:
    """The median of the ratios of the runs made side by side (robust to a load that changes between pairs)."""
    return median([a / b for a, b in zip(slow, fast, strict=True)])


def alternate(repeat: int, cases: dict[str, Callable[[], float]]) -> dict[str, list[float]]:
    """Each case ``repeat`` times, in rotation (a, b, c, a, b, c, …): seconds per run."""
    times: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(repeat):
        for name, case in cases.items():
            times[name].append(case())
    return times


def missing_twins(name: str) -> list[str]:
    """The FMUs of ``scenarios/<name>.yaml`` that have no native twin (empty: it runs natively)."""
    from biouuv.native.build import NATIVE_COMPONENTS
    from biouuv.scenario import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    return sorted({c.fmu for c in scenario.components.values() if c.fmu not in NATIVE_COMPONENTS})


def run_master(name: str, native: bool, record: bool = True) -> float:
    """Stepping seconds of one run of our master (no plots, no progress bar, results in a scratch folder);
    ``record=False``: the same scenario recording nothing (no checks), the master's cost without results."""
    from biouuv.cosim.engine import RunOptions, bind_scenario, run_bound
    from biouuv.scenario import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    if not record:
        scenario.record, scenario.checks, scenario.plots = [], [], []
    with tempfile.TemporaryDirectory() as out:
        options = RunOptions(out_dir=Path(out), plot=False, progress=False, native=native)
        result = run_bound(bind_scenario(scenario, options), options)
        if result.status not in ("ok", "check_failed"):
            raise RuntimeError(f"{name} ({'native' if native else 'pythonfmu'}): {result.summary['error']}")
        return result.summary["timing"]["step_s"]


def monolithic(name: str, stop: float) -> Callable[[], float] | None:
    """The scenario's monolithic reference in Python (seconds of one run), or None when it has none here."""
    if name == "vcuuv_tracking":

        def tail() -> float:
            """The same tail, trajectory and Bryson-gain controller as one ODE (scipy DOP853 at rtol 1e-10,
            the controller's torque held per 1 ms step)."""
            import numpy as np

            from biouuv.components.tail.control import ComputedTorqueController, bryson_lqr_gains
            from biouuv.components.tail.model import TailModel
            from biouuv.components.tail.parameters import DEFAULT_SPEED
            from biouuv.components.tail.reference import simulate_monolithic
            from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY

            model = TailModel()
            kp, kd = bryson_lqr_gains(0.003, 0.019, 10.0)
            ctrl = ComputedTorqueController(model, DEFAULT_TRAJECTORY, DEFAULT_SPEED, kp, kd)
            t0 = time.perf_counter()
            simulate_monolithic(stop, 1e-3, ctrl, model, DEFAULT_SPEED, np.zeros(4), np.zeros(4))
            return time.perf_counter() - t0

        return tail
    if name == "nrl_depth_step":

        def nrl() -> float:
            """The scenario's two vehicles (nonlinear dive plane, linearised) as monolithic runs, stroke by stroke
            with solve_ivp at rtol 1e-6 (its third loop, the paper's discrete eq. 6.3, is not included)."""
            from biouuv.components.nrl.linearise import linearise_dive_plane
            from biouuv.components.nrl.parameters import parameter_set
            from biouuv.components.nrl.reference import depth_step

            params = parameter_set("identified")
            t0 = time.perf_counter()
            depth_step(params, step=1.0, plant="dive", t_final=stop)
            depth_step(params, step=1.0, plant="linear", t_final=stop, lin=linearise_dive_plane(params))
            return time.perf_counter() - t0

        return nrl
    return None


def bench_scenarios(names: list[str], repeat: int) -> list[dict]:
    from biouuv.scenario import load_scenario

    rows = []
    for name in names:
        missing = missing_twins(name)
        if missing:
            rows.append({"scenario": name, "note": f"skipped: no native twin of {', '.join(missing)}"})
            continue
        stop = load_scenario(ROOT / "scenarios" / f"{name}.yaml").stop
        run_master(name, False), run_master(name, True)  # build what is stale, warm both paths (not timed)
        cases = {
            "pythonfmu": lambda n=name: run_master(n, False),
            "native": lambda n=name: run_master(n, True),
            "native_unrecorded": lambda n=name: run_master(n, True, record=False),
        }
        mono = monolithic(name, stop)
        if mono is not None:
            cases["monolithic"] = mono
        before = load()
        times = alternate(repeat, cases)
        py, c = median(times["pythonfmu"]), median(times["native"])
        row = {
            "scenario": name,
            "simulated_s": stop,
            "pythonfmu_step_s": py,
            "native_step_s": c,
            "pythonfmu_rtf": stop / py,
            "native_rtf": stop / c,
            "speedup": pair_ratio(times["pythonfmu"], times["native"]),
            "native_unrecorded_step_s": median(times["native_unrecorded"]),
            "native_unrecorded_rtf": stop / median(times["native_unrecorded"]),
            "runs": times,
            "load_before": before,
            "load_after": load(),
        }
        if mono is not None:
            m = median(times["monolithic"])
            row |= {"monolithic_s": m, "monolithic_rtf": stop / m, "native_over_monolithic": c / m}
        rows.append(row)
    return rows


def clean_env() -> dict[str, str]:
    """What a C host would get: no LD_PRELOAD, no PYTHONPATH (libcosimpy itself is found by our interpreter)."""
    return {"PATH": "/usr/bin:/bin", "HOME": str(Path.home()), "LANG": "C.UTF-8"}


def export(name: str, out: Path, native: bool) -> Path:
    ssp = out / f"{name}{'_native' if native else ''}.ssp"
    cmd = [PYTHON, "-m", "biouuv", "export-ssp", str(ROOT / "scenarios" / f"{name}.yaml"), "-o", str(ssp)]
    r = subprocess.run([*cmd, *(["--native"] if native else [])], capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise RuntimeError(f"export-ssp {name}: {(r.stderr or r.stdout).strip()[-400:]}")
    return ssp


def libcosim(ssp: Path, env: dict[str, str] | None) -> float:
    """libcosim's stepping seconds for the whole SSP (tools/libcosim_run.py in a process of its own)."""
    csv, info = ssp.with_suffix(".csv"), ssp.with_suffix(".json")
    cmd = [PYTHON, str(ROOT / "tools" / "libcosim_run.py"), str(ssp), "--out", str(csv), "--json", str(info)]
    r = subprocess.run(cmd, capture_output=True, text=True, check=False, env=env, timeout=1800, cwd=ssp.parent)
    if r.returncode != 0:
        raise RuntimeError(f"libcosim on {ssp.name}: exit {r.returncode}: {r.stderr.strip()[-400:]}")
    return json.loads(info.read_text())["step_s"]


def bench_libcosim(names: list[str], repeat: int, tmp: Path) -> list[dict]:
    from biouuv.scenario import load_scenario

    rows = []
    for name in names:
        missing = missing_twins(name)
        if missing:
            rows.append({"scenario": name, "note": f"skipped: no native twin of {', '.join(missing)}"})
            continue
        stop = load_scenario(ROOT / "scenarios" / f"{name}.yaml").stop
        native, python = export(name, tmp, True), export(name, tmp, False)
        before = load()
        times = alternate(
            repeat,
            {"pythonfmu": lambda p=python: libcosim(p, None), "native": lambda p=native: libcosim(p, clean_env())},
        )
        py, c = median(times["pythonfmu"]), median(times["native"])
        rows.append(
            {
                "scenario": name,
                "simulated_s": stop,
                "pythonfmu_step_s": py,
                "native_step_s": c,
                "pythonfmu_rtf": stop / py,
                "native_rtf": stop / c,
                "speedup": pair_ratio(times["pythonfmu"], times["native"]),
                "runs": times,
                "load_before": before,
                "load_after": load(),
            }
        )
    return rows


def sweep(out: Path, native: bool, samples: int, workers: int) -> tuple[float, dict]:
    """(wall seconds of the whole ``biouuv sweep`` command, {run: (status, check values)})."""
    cmd = [PYTHON, "-m", "biouuv", "sweep", str(ROOT / "scenarios" / "vcuuv_tracking.yaml")]
    cmd += ["--param", "ctrl.model_error=0.75:1.25", "--samples", str(samples), "--seed", "1"]
    cmd += ["--workers", str(workers), "--out", str(out), "--no-plot", "--no-progress"]
    cmd += ["--native"] if native else []
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, check=False, timeout=7200)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 1):
        raise RuntimeError(f"sweep{' --native' if native else ''}: exit {r.returncode}: {r.stderr.strip()[-400:]}")
    outcome = {}
    for run in sorted((out / "runs").iterdir()):
        summary = json.loads((run / "summary.json").read_text())
        outcome[run.name] = (summary["status"], [(c["name"], c["value"]) for c in summary["checks"]])
    return wall, outcome


def bench_sweep(repeat: int, samples: int, workers: int, tmp: Path) -> list[dict]:
    before = load()
    walls: dict[str, list[float]] = {"native": [], "pythonfmu": []}
    outcomes: dict[str, dict] = {}
    for i in range(repeat):
        for flavour in ("native", "pythonfmu"):
            wall, outcomes[flavour] = sweep(tmp / f"sweep_{flavour}_{i}", flavour == "native", samples, workers)
            walls[flavour].append(wall)
    py, c = median(walls["pythonfmu"]), median(walls["native"])
    same = outcomes["native"] == outcomes["pythonfmu"]
    return [
        {
            "study": f"vcuuv_tracking, ctrl.model_error U[0.75, 1.25], seed 1, {samples} runs, {workers} workers",
            "pythonfmu_wall_s": py,
            "native_wall_s": c,
            "speedup": pair_ratio(walls["pythonfmu"], walls["native"]),
            "same_check_values": same,
            "runs": walls,
            "load_before": before,
            "load_after": load(),
        }
    ]


def machine() -> dict:
    """The machine (``bench_sweep.machine``: CPUs, model, Python, date) and the load now."""
    from bench_sweep import machine as describe  # tools/ is on sys.path when this script runs

    return {**describe(), "load": load()}


def report(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"machine: {m['nproc']} CPU(s), {m['cpu']}, Python {m['python']}, {m['date']}, load {m['load']}",
        f"medians of {result['repeat']} alternating runs (sweep: {result['sweep_repeat']}); rtf = simulated s / wall s",
    ]
    for section, title in (
        (
            "scenarios",
            f"1. our master, stepping (gate: native ≥ {GATE:g}× faster; target: native ≥ {TARGET:g}× real time)",
        ),
        ("libcosim", "2. OSP libcosim on the exported SSP (libcosim's stepping; native: clean environment)"),
    ):
        if section not in result:
            continue
        head = f"{'scenario':<22}{'pythonfmu s':>12}{'rtf':>7}{'native s':>10}{'rtf':>7}{'ratio':>8}"
        if section == "scenarios":
            head += f"{'monolithic s':>14}{'rtf':>7}  {'gate':<5}{'target':<8}"
        head += "  load (1 min)"
        lines += ["", title, head, "-" * len(head)]
        for row in result[section]:
            if "note" in row:
                lines.append(f"{row['scenario']:<22}{row['note']}")
                continue
            text = (
                f"{row['scenario']:<22}{row['pythonfmu_step_s']:12.2f}{row['pythonfmu_rtf']:7.2f}"
                f"{row['native_step_s']:10.3f}{row['native_rtf']:7.1f}{row['speedup']:7.1f}×"
            )
            if section == "scenarios":
                if "monolithic_s" in row:
                    text += f"{row['monolithic_s']:14.2f}{row['monolithic_rtf']:7.2f}"
                else:
                    text += f"{'-':>14}{'-':>7}"
                gate = "pass" if row["speedup"] >= GATE else "FAIL"
                target = "met" if row["native_rtf"] >= TARGET else "not met"
                text += f"  {gate:<5}{target:<8}"
            lines.append(text + f"  {row['load_before'][0]:.1f} → {row['load_after'][0]:.1f}")
            if "native_unrecorded_step_s" in row:
                lines.append(
                    f"{'':<22}native recording nothing (no checks): {row['native_unrecorded_step_s']:.3f} s, "
                    f"{row['native_unrecorded_rtf']:.1f}× real time"
                )
    if "sweep" in result:
        lines += ["", "3. Monte Carlo study: biouuv sweep on a local Dask cluster (wall time of the whole command)"]
        for row in result["sweep"]:
            lines += [
                f"{row['study']}",
                f"  pythonfmu {row['pythonfmu_wall_s']:.1f} s, native {row['native_wall_s']:.1f} s: "
                f"{row['speedup']:.1f}× faster; same check values in every run: {row['same_check_values']}; "
                f"load {row['load_before'][0]:.1f} → {row['load_after'][0]:.1f}",
            ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="alternating runs per case (scenarios, libcosim)")
    parser.add_argument("--sweep-repeat", type=int, default=1, help="alternating runs of each sweep")
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", default=",".join(SECTIONS), help=f"comma-separated subset of {', '.join(SECTIONS)}")
    parser.add_argument(
        "--scenario", action="append", metavar="NAME", help=f"scenarios/NAME.yaml (default: {', '.join(SCENARIOS)})"
    )
    parser.add_argument("--json", type=Path, help="also write the figures (and every run's time) here")
    args = parser.parse_args(argv)
    only = [s.strip() for s in args.only.split(",") if s.strip()]
    unknown = sorted(set(only) - set(SECTIONS))
    if unknown:
        parser.error(f"--only: unknown section(s) {', '.join(unknown)} (known: {', '.join(SECTIONS)})")
    names = args.scenario or list(SCENARIOS)
    for name in names:
        if not (ROOT / "scenarios" / f"{name}.yaml").is_file():
            parser.error(f"--scenario {name}: no scenarios/{name}.yaml")
    result: dict = {"machine": machine(), "repeat": args.repeat, "sweep_repeat": args.sweep_repeat}
    print(f"load {result['machine']['load']}; sections: {', '.join(only)}", file=sys.stderr)
    with tempfile.TemporaryDirectory(prefix="bench_native_") as tmp:
        if "scenarios" in only:
            result["scenarios"] = bench_scenarios(names, args.repeat)
            print(f"scenarios done, load {load()}", file=sys.stderr)
        if "libcosim" in only:
            result["libcosim"] = bench_libcosim(names, args.repeat, Path(tmp))
            print(f"libcosim done, load {load()}", file=sys.stderr)
        if "sweep" in only:
            result["sweep"] = bench_sweep(args.sweep_repeat, args.samples, args.workers, Path(tmp))
    result["load_end"] = load()
    print(report(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
