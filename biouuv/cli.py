"""``biouuv`` command line: build | validate | info | run (verbs mirror the library, as fmpy's do).

Exit codes: 0 success / all checks pass; 1 a check failed (or an FMU is not clean, for ``validate``);
2 bad input found before stepping (scenario, FMU, arguments); 3 the simulation failed while stepping
(partial results kept); 130/143 interrupted by SIGINT/SIGTERM. Problems print one paragraph, no
traceback unless ``--debug``. Output into a closed pipe (``biouuv info X.fmu | head``) ends quietly.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path

EXIT_INTERNAL = 4


class UsageError(Exception):
    """A command-line problem (exit 2)."""


class _TerminatedError(Exception):
    """SIGTERM outside a run's stepping loop (which handles it itself)."""


_stdout_closed = False


def _out(text: str = "") -> None:
    """Print to stdout; once the reader has gone (a closed pipe), print nothing more and stay quiet."""
    global _stdout_closed
    if _stdout_closed:
        return
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        _stdout_closed = True
        _silence_stdout()


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's final flush does not complain either."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _cmd_build(args: argparse.Namespace) -> int:
    from biouuv.build import build

    if args.native:
        from biouuv.native.build import build_native

        out = Path(args.out) / "native"
        for name, path, rebuilt in build_native(args.names or None, out, force=args.force):
            _out(f"{'built  ' if rebuilt else 'current'} {name:24s} {path}")
        return 0
    for name, path, rebuilt in build(args.names or None, Path(args.out), force=args.force):
        _out(f"{'built  ' if rebuilt else 'current'} {name:24s} {path}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from biouuv.validate import validate

    dirty = 0
    for path in args.fmus:
        problems, notes = validate(Path(path))
        status = "clean" if not problems else f"{len(problems)} problem(s)"
        _out(f"{path}: {status}")
        for problem in problems:
            _out(f"  problem: {problem}")
        for note in notes:
            _out(f"  note: {note}")
        dirty += bool(problems)
    return 1 if dirty else 0


def _cmd_info(args: argparse.Namespace) -> int:
    from biouuv.cosim.fmu import FmuDescription

    desc = FmuDescription.load(Path(args.fmu))
    try:
        md = desc.model
        _out(f"{desc.path}")
        _out(f"  model:       {md.modelName}  (FMI {md.fmiVersion}, co-simulation, {md.generationTool or '?'})")
        if md.description:
            _out(f"  description: {md.description}")
        _out(
            f"  state:       get/set {'yes' if desc.can_get_set_state else 'no'}, serialize "
            f"{'yes' if desc.can_serialize_state else 'no'}; variable step "
            f"{'yes' if desc.can_handle_variable_step else 'no'}"
        )
        if desc.default_step:
            _out(f"  default step: {desc.default_step:g} s")
        rows = [("name", "causality", "variability", "type", "unit", "start", "depends on / description")]
        for var in desc.variables.values():
            if var.causality == "local" and not args.all:
                continue
            extra = var.description
            if var.causality == "output" and var.dependencies is not None:
                extra = f"[{', '.join(var.dependencies) or 'no input'}] {extra}"
            start = "" if var.start is None else repr(var.start)
            rows.append((var.name, var.causality, var.variability, var.fmi_type, var.unit or "", start, extra))
        widths = [max(len(r[i]) for r in rows) for i in range(6)]
        for row in rows:
            _out("  " + "  ".join(c.ljust(w) for c, w in zip(row[:6], widths, strict=True)) + "  " + row[6])
    finally:
        desc.close()
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from biouuv.cosim.engine import RunOptions, bind_scenario, run_bound
    from biouuv.cosim.single import is_fmu_file, scenario_for_fmu
    from biouuv.scenario import load_scenario
    from biouuv.ssp import NothingToSimulateError, is_ssp, load_ssp, warn_stderr

    ssp_report: list[str] = []  # the start values an SSP resolves, with their sources (printed by --plan)
    if is_ssp(args.scenario):  # an SSP archive: converted to a Scenario, run by the same engine
        try:
            scenario = load_ssp(
                Path(args.scenario), args.set, warn=warn_stderr, step=args.step, stop=args.stop_time, report=ssp_report
            )
        except NothingToSimulateError as exc:
            if not args.plan:
                raise
            _out("\n".join(exc.report))
            _out("nothing to simulate: the SSP has no components")
            return 0
    elif is_fmu_file(args.scenario):  # one FMU alone, on its DefaultExperiment
        scenario = scenario_for_fmu(Path(args.scenario), args.set, step=args.step, warn=warn_stderr)
    else:
        scenario = load_scenario(Path(args.scenario), args.set)
    options = RunOptions(
        out_dir=Path(args.out) if args.out else None,
        fmu_dir=Path(args.fmu_dir) if args.fmu_dir else None,
        stop=args.stop_time,
        step=args.step,
        algorithm=args.algorithm,
        plot=not args.no_plot,
        progress=False if args.no_progress else None,
        build=not args.no_build,
        native=args.native,
        chain=False if args.python_stepping else None,
    )
    system = bind_scenario(scenario, options)
    if args.plan:
        system.close()
        if ssp_report:
            _out("\n".join(ssp_report))
        _out(system.plan.describe(system.experiment.step))
        return 0
    result = run_bound(system, options)
    summary = result.summary
    out = result.out_dir
    timing = summary["timing"]
    _out(
        f"{scenario.name}: {result.status} — {summary['steps']} steps to t = {summary['time_reached']:g} s "
        f"(init {timing['init_s']:.2f} s, stepping {timing['step_s']:.2f} s)"
    )
    for check in result.checks:
        mark = "PASS" if check.passed else ("FAIL" if check.required else "miss")
        info = "" if check.required else " (reported, not required)"
        if check.value is None or math.isnan(check.value):
            why = "no recorded sample in its window" if check.samples == 0 else "a NaN or Inf in its window"
            _out(f"  {mark}  {check.name}: {check.metric} not evaluated: {why} (limit {check.limit}){info}")
            continue
        _out(f"  {mark}  {check.name}: {check.metric} = {check.value:.4g} (limit {check.limit}){info}")
    if summary.get("termination"):
        _out(f"  terminated early: {summary['termination']['message']}")
    for warning in summary.get("warnings", [])[:10]:
        print(f"warning: {warning}", file=sys.stderr)
    if summary.get("error"):
        print(f"error: {summary['error']}", file=sys.stderr)
    written = [
        f"{label}: {path}" for label, path in (("results", out / "results.csv"), ("summary", out / "summary.json"))
    ]
    if not (out / "results.csv").exists():  # the run failed before its first row
        written.pop(0)
    _out("  ".join(written))
    return result.exit_code


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="biouuv",
        description="FMI co-simulation of bio-inspired underwater vehicles (VCUUV tail, NRL pectoral-fin UUV).",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build component FMUs from components/ into fmus/")
    p.add_argument("names", nargs="*", help="component names (default: all)")
    p.add_argument("--out", default="fmus", help="output folder (default: fmus/)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument(
        "--native",
        action="store_true",
        help="build the native (C, no Python) twins into <out>/native/ (needs casadi and gcc)",
    )
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("validate", help="validate FMU files (ours or third-party); exit 0 only when clean")
    p.add_argument("fmus", nargs="+", help="FMU files")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("info", help="list an FMU's variables")
    p.add_argument("fmu")
    p.add_argument("--all", action="store_true", help="include local variables")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser("run", help="run a scenario file, an SSP archive, or one FMU alone")
    p.add_argument("scenario", help="a scenario (.yaml), an SSP (.ssp, .ssd) or an FMU (.fmu: run alone)")
    p.add_argument("--out", help="results folder (default: results/<scenario name>/)")
    p.add_argument("--fmu-dir", help="folder of named FMUs (default: the project's fmus/)")
    p.add_argument("--stop-time", type=float)
    p.add_argument("--step", type=float, help="base communication step [s]")
    add_algorithm_option(p)
    p.add_argument("--set", action="append", default=[], metavar="INSTANCE.VAR=VALUE", help="override a value")
    p.add_argument("--no-plot", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--no-build", action="store_true", help="do not rebuild stale component FMUs")
    p.add_argument(
        "--native",
        action="store_true",
        help="run named components as their native twins (fmus/native/; results in results/<name>_native/)",
    )
    p.add_argument(
        "--python-stepping",
        action="store_true",
        help="with --native: call the FMUs from the master's Python loop, not in one C call per step (comparison)",
    )
    p.add_argument("--plan", action="store_true", help="print the coupling plan and exit")
    p.set_defaults(func=_cmd_run)

    from biouuv.interop_cli import register

    register(sub)  # export-ssp, export-fmu, sweep
    return parser


def add_algorithm_option(parser: argparse.ArgumentParser, help: str = "coupling algorithm") -> None:
    """``--algorithm``, with the choices of the registry (:mod:`biouuv.cosim.algorithms`)."""
    from biouuv.cosim.algorithms import ALGORITHMS, algorithm_names

    lines = "; ".join(f"{name}: {ALGORITHMS[name].summary}" for name in algorithm_names())
    parser.add_argument("--algorithm", choices=algorithm_names(), help=f"{help} ({lines})")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``biouuv`` console script."""
    from biouuv.build import BuildError
    from biouuv.cosim.fmu import FmuError
    from biouuv.scenario import ScenarioError

    global _stdout_closed
    _stdout_closed = False
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    if threading_main():
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return int(args.func(args))
    except (ScenarioError, FmuError, BuildError, UsageError) as exc:
        if args.debug:
            traceback.print_exc()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except _TerminatedError:
        print("terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:  # a write to stdout outside _out(): the reader has gone, stay quiet
        _silence_stdout()
        return 141
    except Exception as exc:
        if args.debug:
            traceback.print_exc()
        print(
            f"internal error: {type(exc).__name__}: {exc}\n(this is a bug in biouuv; rerun with --debug for the "
            "traceback and report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _raise_terminated(signum: int, frame: object) -> None:
    raise _TerminatedError()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
