"""Cost of writing results.csv row by row (issue 14: every row on disk before the next FMU call) against the
block writes of an earlier recorder, measured side by side (alternating, median of 5) in one run:

    python tools/bench_recorder.py [--base issue12] [--rows 100000] [--columns 8]

The earlier recorder is read from git (``git show BASE:biouuv/cosim/recorder.py``). Prints µs per row and
the ratio; nothing is asserted.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from biouuv.cosim.recorder import CsvRecorder  # noqa: E402


def _old_recorder(base: str, folder: Path) -> type:
    source = subprocess.run(
        ["git", "show", f"{base}:biouuv/cosim/recorder.py"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    path = folder / "recorder_base.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("recorder_base", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.CsvRecorder


def _us_per_row(cls: type, folder: Path, rows: int, columns: int) -> float:
    row = [0.123456789 * i for i in range(columns)]
    recorder = cls(folder / "results.csv", [f"c{i}" for i in range(columns)])
    t0 = time.perf_counter()
    for i in range(rows):
        recorder.append(i * 1e-3, row)
    recorder.close()
    return (time.perf_counter() - t0) / rows * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="issue12")
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--columns", type=int, default=8)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        old = _old_recorder(args.base, folder)
        times: dict[str, list[float]] = {"block": [], "row": []}
        for _ in range(5):
            times["block"].append(_us_per_row(old, folder, args.rows, args.columns))
            times["row"].append(_us_per_row(CsvRecorder, folder, args.rows, args.columns))
    block, row = statistics.median(times["block"]), statistics.median(times["row"])
    print(f"{args.columns} columns, {args.rows} rows, median of 5 (alternating)")
    print(f"  block writes ({args.base}): {block:8.2f} µs per row")
    print(f"  row writes (this tree):  {row:8.2f} µs per row   ratio {row / block:.2f}")


if __name__ == "__main__":
    main()
