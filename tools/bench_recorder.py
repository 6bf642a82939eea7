"""Cost of writing results.csv row by row (issue 14: every row on disk before the next FMU call) against the
block writes of an earlier recorder, measured side by side (alternating, median of 5) in one run:

    python tools/bench_recorder.py [--base issue12] [--rows 100000] [--columns 8]
    python tools/bench_recorder.py --split results/vcuuv_tracking/results.csv

The earlier recorder is read from git (``git show BASE:biouuv/cosim/recorder.py``). Prints µs per row and
the ratio; nothing is asserted.

``--split CSV``: where this tree's :meth:`CsvRecorder.append` spends its time on the rows of a real
``results.csv`` (issue 18: a native step's cost is mostly recording): the whole ``append`` (one ``write`` per
row), the same rows formatted without writing (``format_numbers``, as ``append`` formats them), a ``write`` per
row of the already formatted lines, and for comparison ``repr`` of every number joined (the recorder before
orjson) and one ``repr`` of a block of 64 rows (list repr: the same digits); median of 5, alternating.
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


def _split(csv_path: Path, folder: Path) -> None:
    import numpy as np

    from biouuv.cosim.recorder import format_numbers, read_results

    data = read_results(csv_path)
    columns = [c for c in data if c != "time"]
    times = data["time"].tolist()
    rows = [tuple(r) for r in np.column_stack([data[c] for c in columns]).tolist()]
    n = len(rows)
    lines = [(",".join(map(repr, [t, *r])) + "\n").encode() for t, r in zip(times, rows, strict=True)]

    def append() -> None:
        recorder = CsvRecorder(folder / "results.csv", columns)
        for t, r in zip(times, rows, strict=True):
            recorder.append(t, r)
        recorder.close()

    arrays = [np.array([t, *r]) for t, r in zip(times, rows, strict=True)]

    def formatting() -> None:
        for line in arrays:
            format_numbers(line) + b"\n"

    def formatting_repr() -> None:
        for t, r in zip(times, rows, strict=True):
            (",".join([repr(t), *map(repr, r)]) + "\n").encode()

    def writes() -> None:
        recorder = CsvRecorder(folder / "results.csv", columns)
        for line in lines:
            recorder._write(line)
        recorder.close()

    def block_repr() -> None:
        for k in range(0, n, 64):
            repr(rows[k : k + 64])

    cases = {"append (format + write)": append, "format only": formatting, "write only": writes}
    cases["repr of each number"] = formatting_repr
    cases["repr of 64-row blocks"] = block_repr
    got: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(5):
        for name, case in cases.items():
            t0 = time.perf_counter()
            case()
            got[name].append((time.perf_counter() - t0) / n * 1e6)
    print(f"{csv_path}: {n} rows, {len(columns) + 1} numbers a row, median of 5 (alternating)")
    for name, values in got.items():
        print(f"  {name:<26} {statistics.median(values):8.2f} µs per row")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", default="issue12")
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--columns", type=int, default=8)
    parser.add_argument("--split", type=Path, metavar="CSV", help="where append's time goes, on this results.csv")
    args = parser.parse_args()
    if args.split is not None:
        with tempfile.TemporaryDirectory() as tmp:
            _split(args.split, Path(tmp))
        return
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
