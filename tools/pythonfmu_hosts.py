"""Which Python versions can host our pythonfmu FMUs: run every FMU of ``fmus/`` under other interpreters.

A pythonfmu FMU runs its Python code inside the importing tool's process, in whatever Python 3 the host
loads (a Python host's own interpreter; for a C host, the libpython it is given, see README "Using our
FMUs in other tools"), with the packages of that Python. This tool measures, per interpreter, whether each
FMU runs and gives the same result as in the project's own, locked environment:

1. the reference: each FMU alone, ``fmpy.simulate_fmu`` for ``--steps`` communication steps of its
   DefaultExperiment step, inputs at their start values, in this interpreter (the locked ``.venv``);
2. for each ``--python`` interpreter: a scratch venv under ``--work`` (default ``build/pythonfmu_hosts``)
   with fmpy and the union of the FMUs' ``resources/requirements.txt`` installed *unpinned*, as a user
   following ``pythonfmu deploy`` would get them; the same runs, one process per FMU (pythonfmu 0.7.0 may
   corrupt the heap when two different FMUs share a process, README);
3. a table: ``ok`` (every output within 1e-9 of the reference, relative to the larger of the value and 1e-3 of
   the signal's range and 1e-12), ``differs`` (largest relative
   difference shown) or ``fails`` (the first line of the error), and the package versions installed.

Usage::

    python tools/pythonfmu_hosts.py --python python3.10 --python python3.12 --python python3.13 [--steps 200]
        [--fmu-dir fmus] [--json FILE]

Nothing here is a test: the figures go to the README by hand, with this command beside them.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: run in the host interpreter's venv: simulate one FMU, print its outputs at the end as JSON
RUNNER = r"""
import json, os, sys
import numpy as np
from fmpy import read_model_description, simulate_fmu
path, steps = sys.argv[1], int(sys.argv[2])
md = read_model_description(path)
exp = md.defaultExperiment
start = float(exp.startTime or 0.0) if exp is not None else 0.0
step = float(exp.stepSize) if exp is not None and exp.stepSize else 1e-3
outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Integer", "Boolean")]
res = simulate_fmu(path, start_time=start, stop_time=start + steps * step, output_interval=step,
                   output=outputs, fmi_type="CoSimulation")
print(json.dumps({name: np.asarray(res[name], dtype=float).tolist() for name in outputs}), flush=True)
os._exit(0)  # skip interpreter finalisation: pythonfmu 0.7.0 can corrupt the heap there (seen once here)
"""


def fmu_requirements(fmus: list[Path]) -> list[str]:
    """The union of the FMUs' ``resources/requirements.txt`` lines (package names, unpinned)."""
    names: set[str] = set()
    for fmu in fmus:
        with zipfile.ZipFile(fmu) as zf:
            if "resources/requirements.txt" in zf.namelist():
                text = zf.read("resources/requirements.txt").decode()
                names.update(line.strip() for line in text.splitlines() if line.strip())
    return sorted(names)


def run_fmu(python: str, fmu: Path, steps: int) -> dict[str, list[float]] | str:
    """The FMU's outputs over the run as {name: values}, or the error's first line."""
    proc = subprocess.run([python, "-c", RUNNER, str(fmu), str(steps)], capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        lines = [line for line in (proc.stderr or proc.stdout).strip().splitlines() if line.strip()]
        return lines[-1] if lines else f"exit {proc.returncode}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def largest_relative_difference(ours: dict[str, list[float]], theirs: dict[str, list[float]]) -> tuple[float, str]:
    """(max |a − b| / scale, the output where it is) over every output and sample, with scale = max(|a|,
    1e-3 · range of the signal, 1e-12): issue 18's agreement criterion, so a signal passing through zero is
    not judged against its own zero crossing, and one that is zero to round-off is judged absolutely.
    (inf, name) when an output is missing or its length differs."""
    worst, where = 0.0, ""
    for name, values in ours.items():
        other = theirs.get(name)
        if other is None or len(other) != len(values):
            return float("inf"), name
        floor = max(1e-3 * (max(values) - min(values)), 1e-12) if values else 1e-12
        for a, b in zip(values, other, strict=True):
            if a != b and abs(a - b) / max(abs(a), floor) > worst:
                worst, where = abs(a - b) / max(abs(a), floor), name
    return worst, where


def make_venv(python: str, work: Path, packages: list[str]) -> tuple[str, str, dict[str, str]]:
    """A scratch venv for ``python`` with fmpy and ``packages``: (its python, its version, package versions)."""
    version = subprocess.run(
        [python, "-c", "import platform; print(platform.python_version())"], capture_output=True, text=True, check=True
    ).stdout.strip()
    venv = work / f"py{version}"
    exe = venv / "bin" / "python"
    if not exe.exists():
        subprocess.run([python, "-m", "venv", str(venv)], check=True)
    pip = subprocess.run([str(exe), "-m", "pip", "install", "-q", "fmpy", *packages], capture_output=True, text=True)
    if pip.returncode != 0:
        raise OSError(f"pip install failed: {pip.stderr.strip().splitlines()[-1:]}")
    freeze = subprocess.run([str(exe), "-m", "pip", "freeze"], capture_output=True, text=True, check=True).stdout
    wanted = {"fmpy", *packages}
    versions = {}
    for line in freeze.splitlines():
        name, _, ver = line.partition("==")
        if name.lower() in wanted:
            versions[name.lower()] = ver
    return str(exe), version, versions


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python", action="append", required=True, help="an interpreter to try (repeat)")
    parser.add_argument("--steps", type=int, default=200, help="communication steps per FMU (default 200)")
    parser.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus")
    parser.add_argument("--work", type=Path, default=ROOT / "build" / "pythonfmu_hosts")
    parser.add_argument("--json", type=Path, help="also write the table as JSON")
    args = parser.parse_args(argv)

    fmus = sorted(args.fmu_dir.glob("*.fmu"))
    if not fmus:
        print(f"error: no FMU in {args.fmu_dir} (run `biouuv build` first)", file=sys.stderr)
        return 2
    args.work.mkdir(parents=True, exist_ok=True)
    reference = {fmu.stem: run_fmu(sys.executable, fmu, args.steps) for fmu in fmus}
    failed_reference = {name: r for name, r in reference.items() if isinstance(r, str)}
    if failed_reference:
        print(f"error: the reference runs failed: {failed_reference}", file=sys.stderr)
        return 1

    table: dict[str, dict[str, str]] = {}
    hosts: dict[str, dict[str, str]] = {}
    for python in args.python:
        try:
            exe, version, versions = make_venv(python, args.work, fmu_requirements(fmus))
        except (OSError, subprocess.CalledProcessError) as exc:
            print(f"error: cannot set up a venv with {python}: {exc}", file=sys.stderr)
            return 2
        hosts[version] = versions
        column = table.setdefault(version, {})
        for fmu in fmus:
            result = run_fmu(exe, fmu, args.steps)
            if isinstance(result, str):
                column[fmu.stem] = f"fails: {result}"
                continue
            diff, where = largest_relative_difference(reference[fmu.stem], result)  # type: ignore[arg-type]
            column[fmu.stem] = "ok" if diff <= 1e-9 else f"differs: {diff:.2e} ({where})"
        print(f"Python {version}: " + ", ".join(f"{k} {v}" for k, v in sorted(versions.items())), flush=True)

    versions = list(table)
    print(f"\n{args.steps} steps per FMU, reference Python {sys.version.split()[0]} (the locked .venv)")
    print("| FMU | " + " | ".join(f"Python {v}" for v in versions) + " |")
    print("|---|" + "---|" * len(versions))
    for fmu in fmus:
        print(f"| {fmu.stem} | " + " | ".join(table[v][fmu.stem] for v in versions) + " |")
    if args.json:
        args.json.write_text(json.dumps({"hosts": hosts, "results": table}, indent=2))
    return 0 if all(v == "ok" for col in table.values() for v in col.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
