"""Run every scenario (or the named ones) and record what each produced: SHA-256 of ``results.csv``, rows, status
and check verdicts. For refactors that must not change results: save the digests before, compare after.

Usage::

    python tools/scenario_digests.py --out DIR --save before.json          # every scenario in scenarios/
    python tools/scenario_digests.py --out DIR --compare before.json       # exit 1 if any results.csv differs
    python tools/scenario_digests.py --out DIR spring_pid nrl_depth_step   # only these
    python tools/scenario_digests.py --out DIR --native --compare before.json   # the native twins' runs

Each scenario runs as ``biouuv run SCENARIO --out DIR/<name> --no-plot --no-progress`` in its own process, as
a user runs it; ``DIR`` keeps the results for a closer look (``cmp``, or ``read_results`` and a diff).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def digest(name: str, out: Path, native: bool = False) -> dict:
    """Run ``scenarios/<name>.yaml`` (``--native``: with the native twins) into ``out/<name>`` and describe
    what it wrote."""
    folder = out / name
    started = time.perf_counter()
    scenario = str(ROOT / "scenarios" / f"{name}.yaml")
    flags = ["--native"] if native else []
    proc = subprocess.run(
        [sys.executable, "-m", "biouuv", "run", scenario, "--out", str(folder), "--no-plot", "--no-progress", *flags],
        capture_output=True,
        text=True,
        check=False,
    )
    entry: dict = {"exit_code": proc.returncode, "seconds": round(time.perf_counter() - started, 1)}
    results = folder / "results.csv"
    if results.is_file():
        data = results.read_bytes()
        entry["sha256"] = hashlib.sha256(data).hexdigest()
        entry["rows"] = data.count(b"\n") - 1
    summary = folder / "summary.json"
    if summary.is_file():
        s = json.loads(summary.read_text())
        entry["status"] = s.get("status")
        entry["checks"] = {c["name"]: [c["passed"], c["value"]] for c in s.get("checks", [])}
    if proc.returncode not in (0, 1):
        entry["stderr"] = proc.stderr[-2000:]
    return entry


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="scenario names (default: every scenarios/*.yaml)")
    ap.add_argument("--out", type=Path, required=True, help="folder for the runs' results")
    ap.add_argument("--native", action="store_true", help="run with the native twins (biouuv run --native)")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--save", type=Path, help="write the digests to this JSON file")
    mode.add_argument("--compare", type=Path, help="compare with digests saved earlier; exit 1 on a difference")
    args = ap.parse_args(argv)
    names = args.names or sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))
    before = json.loads(args.compare.read_text()) if args.compare else {}
    digests, differ = {}, []
    for name in names:
        d = digests[name] = digest(name, args.out, args.native)
        line = f"{name:40s} exit {d['exit_code']}  rows {d.get('rows', '-'):>7}  {d.get('sha256', '-')[:16]}"
        line += f"  {d['seconds']:6.1f} s"
        if args.compare:
            old = before.get(name)
            same = old is not None and old.get("sha256") == d.get("sha256") and old.get("checks") == d.get("checks")
            line += "  identical" if same else "  DIFFERS"
            if not same:
                differ.append(name)
        print(line, flush=True)
    if args.save:
        args.save.write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    if args.compare:
        print(f"{len(names) - len(differ)} of {len(names)} identical (results.csv bytes and check verdicts/values)")
        if differ:
            print("differ: " + ", ".join(differ))
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
