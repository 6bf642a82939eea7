"""The interoperability subcommands of ``biouuv``: ``export-ssp``, ``export-fmu`` and ``sweep``.

``register(subparsers)`` adds them to the parser of :mod:`biouuv.cli`; errors use the same exit codes
(2 for a bad scenario, bad arguments or an unsupported feature).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def _warn(message: str) -> None:
    from biouuv.ssp import warn_stderr

    warn_stderr(message)


def _options(args: argparse.Namespace) -> Any:
    from biouuv.cosim.engine import RunOptions

    return RunOptions(
        fmu_dir=Path(args.fmu_dir) if args.fmu_dir else None,
        stop=args.stop_time,
        step=args.step,
        algorithm=getattr(args, "algorithm", None),
        plot=False,
        progress=False,
        build=not args.no_build,
        native=getattr(args, "native", False),
    )


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    from biouuv.ssp import export_ssp, load_any

    scenario = load_any(args.scenario, args.set, warn=_warn)
    result = export_ssp(scenario, Path(args.output), _options(args), warn=_warn)
    print(
        f"{scenario.name}: wrote {result.path} ({len(result.fmus)} components, "
        f"{len(result.parameter_files)} parameter files)"
    )
    return 0


def _cmd_export_fmu(args: argparse.Namespace) -> int:
    from biouuv.container import export_fmu
    from biouuv.ssp import load_any

    scenario = load_any(args.scenario, args.set, warn=_warn)
    result = export_fmu(
        scenario, Path(args.output), _options(args), outputs=args.outputs or None, parallel=args.parallel, warn=_warn
    )
    print(f"{scenario.name}: wrote {result.path} — container FMU (FMI 2.0 co-simulation), step {result.step:g} s")
    print(f"  inputs:     {', '.join(result.inputs) or 'none'}")
    print(f"  parameters: {', '.join(result.parameters) or 'none'}")
    print(f"  outputs:    {', '.join(result.outputs)}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from biouuv.cli import UsageError
    from biouuv.cosim.engine import bind_scenario
    from biouuv.ssp import load_any
    from biouuv.sweep import SweepError, grid_runs, monte_carlo_runs, parse_param, run_sweep

    try:
        params = [parse_param(text) for text in args.param]
        if args.samples is not None:
            runs = monte_carlo_runs(params, args.samples, args.seed)
            kind = "monte-carlo"
        else:
            if args.seed is not None:
                raise SweepError("--seed is for Monte Carlo sweeps: give --samples N too")
            runs = grid_runs(params)
            kind = "grid"
    except SweepError as exc:
        raise UsageError(str(exc)) from None
    if args.workers < 1:
        raise UsageError(f"--workers must be at least 1, found {args.workers}")
    # check the scenario and the swept names once, before launching anything
    scenario = load_any(args.scenario, args.set, warn=_warn)
    system = bind_scenario(scenario, _options(args))
    system.close()
    for p in params:
        inst, var_name = p.target.split(".", 1)
        desc = system.descriptions.get(inst)
        var = None if desc is None else desc.variables.get(var_name)
        if var is None or not (var.causality == "parameter" or var_name in scenario.components[inst].start):
            raise UsageError(
                f"--param {p.target}: not a parameter of the scenario's components (nor an input the scenario "
                "gives a start value)"
            )
    extra: list[str] = [f"--set={text}" for text in args.set]
    for flag, value in (
        ("--stop-time", args.stop_time),
        ("--step", args.step),
        ("--algorithm", args.algorithm),
        ("--fmu-dir", args.fmu_dir),
    ):
        if value is not None:
            extra += [flag, str(value)]
    # the check above built every stale FMU of the scenario: the runs use them as they are (no up-to-date check
    # and no import of components/ per run, and no two workers rebuilding the same FMU)
    extra.append("--no-build")
    if args.native:
        extra.append("--native")
    default = f"sweep_{scenario.name}" + ("_native" if args.native else "")
    out = Path(args.out) if args.out else Path("results") / default
    result = run_sweep(
        args.scenario,
        runs,
        out,
        scheduler=args.scheduler,
        workers=args.workers,
        extra_args=extra,
        timeout=args.timeout,
        progress=False if args.no_progress else None,
        plot=not args.no_plot,
        definition={
            "kind": kind,
            "params": args.param,
            "samples": args.samples,
            "seed": args.seed,
            "set": args.set,
            "native": args.native,
        },
    )
    c = result.counts
    print(
        f"sweep {scenario.name}: {len(result.rows)} runs ({kind}) in {result.wall_s:.1f} s on {result.scheduler}: "
        f"{c['ok']} ok, {c['check_failed']} check failed, {c['failed']} failed"
    )
    print(f"table: {result.table}" + (f"  plot: {result.plot}" if result.plot else ""))
    return 0 if c["failed"] == 0 and c["check_failed"] == 0 else 1


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (.yaml) or SSP (.ssp)")
    p.add_argument("--set", action="append", default=[], metavar="INSTANCE.VAR=VALUE", help="override a value")
    p.add_argument("--fmu-dir", help="folder of named FMUs (default: the project's fmus/)")
    p.add_argument("--no-build", action="store_true", help="do not rebuild stale component FMUs")
    p.add_argument("--stop-time", type=float)
    p.add_argument("--step", type=float, help="base communication step [s]")


def _native_option(p: argparse.ArgumentParser, text: str) -> None:
    p.add_argument(
        "--native",
        action="store_true",
        help=text + "; a component without a native twin is an error naming it (built when missing or stale)",
    )


def register(subparsers: Any) -> None:
    """Add ``export-ssp``, ``export-fmu`` and ``sweep`` to ``biouuv``'s subcommands."""
    from biouuv.cli import add_algorithm_option

    p = subparsers.add_parser("export-ssp", help="write a scenario as an SSP 1.0 archive (.ssp)")
    _common(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE.ssp")
    p.add_argument(
        "--native", action="store_true", help="package the native twins (fmus/native/) of the named components"
    )
    add_algorithm_option(p, "recorded in the biouuv annotation")
    p.set_defaults(func=_cmd_export_ssp)

    p = subparsers.add_parser("export-fmu", help="write a whole scenario as one container FMU (FMI 2.0 CS)")
    _common(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE.fmu")
    p.add_argument("--outputs", nargs="+", metavar="INST.VAR", help="exposed outputs (default: the recorded ones)")
    p.add_argument("--parallel", action="store_true", help="let the container step components in parallel")
    p.set_defaults(func=_cmd_export_fmu)

    p = subparsers.add_parser("sweep", help="parameter grid or Monte Carlo runs on Dask distributed")
    _common(p)
    p.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="INSTANCE.VAR=LO:HI:N",
        help="a swept parameter (grid: N values; Monte Carlo: uniform in [LO, HI])",
    )
    p.add_argument("--samples", type=int, help="Monte Carlo: number of runs")
    p.add_argument("--seed", type=int, help="Monte Carlo: random seed")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler of your cluster (default: a local one)")
    p.add_argument("--workers", type=int, default=2, help="local cluster: worker processes (default 2)")
    p.add_argument("--out", help="output folder (default: results/sweep_<scenario name>[_native]/)")
    add_algorithm_option(p)
    p.add_argument("--timeout", type=float, help="seconds after which a run is killed and marked failed")
    _native_option(p, "every run uses the native (C, no Python) twins (biouuv run --native)")
    p.add_argument("--no-plot", action="store_true")
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_sweep)
