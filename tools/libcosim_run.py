"""Run an SSP archive in OSP libcosim (through libcosimpy) and write its results as a biouuv-style CSV.

Meant to run in its own process (a crash of the foreign engine must not take the caller down): the tests
and benchmarks start it with ``subprocess``. libcosim steps in integer nanoseconds; the base step is
rounded to the nearest nanosecond and the run refuses a step that is not a whole number of nanoseconds
(the comparison with biouuv would be meaningless otherwise).

Usage::

    python tools/libcosim_run.py FILE.ssp --out results.csv [--stop T] [--step H] [--record INST.VAR ...]
        [--event T:INST.VAR=VALUE ...] [--json timing.json]

``--stop``/``--step`` default to the SSP's DefaultExperiment and its OSP ``FixedStepAlgorithm`` annotation.
``--record`` defaults to every output of every component. ``--event`` applies a timed ``set`` through
libcosim's override manipulator at the first communication point at or after T: the value reaches the FMU
at the start of the next step (libcosim's own semantics, which differ from biouuv's event semantics — see
the README, "Interoperability").

The CSV has the column ``time`` (seconds) and one column per recorded ``instance.variable``, one row per
communication point including the start: the values libcosim's time-series observer saw after each step
(for an input: the value set at the start of that step).
"""

from __future__ import annotations

import argparse
import csv
import ctypes
import json
import math
import os
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
OSP = "{http://opensimulationplatform.com/SSP/OSPAnnotations}"


def default_experiment(ssp: Path) -> tuple[float, float | None, float | None]:
    """(start, stop, base step) from the SSP's SystemStructure.ssd (None when absent)."""
    if ssp.is_dir():
        data = (ssp / "SystemStructure.ssd").read_bytes()
    else:
        with zipfile.ZipFile(ssp) as zf:
            data = zf.read("SystemStructure.ssd")
    if b"<!DOCTYPE" in data.upper() or b"<!ENTITY" in data.upper():
        raise SystemExit(f"{ssp}: refused: the SSD declares a DTD or entities")
    root = ET.fromstring(data)
    exp = root.find(f"{SSD}DefaultExperiment")
    start, stop, step = 0.0, None, None
    if exp is not None:
        start = float(exp.get("startTime", 0.0))
        stop = float(exp.get("stopTime")) if exp.get("stopTime") else None
        alg = exp.find(f".//{OSP}FixedStepAlgorithm")
        if alg is not None and alg.get("baseStepSize"):
            step = float(alg.get("baseStepSize"))
    return start, stop, step


def to_ns(seconds: float, what: str) -> int:
    ns = round(seconds * 1e9)
    if ns <= 0 or abs(ns - seconds * 1e9) > 1e-6 * max(1.0, abs(seconds * 1e9)):
        raise SystemExit(f"{what} = {seconds!r} s is not a whole number of nanoseconds (libcosim steps in ns)")
    return ns


def _real_samples(observer, slave: int, vr: int, n: int):
    """(times ns, values) of a time-series observer (libcosimpy 0.0.6 drops a sample: call libcosimc)."""
    from libcosimpy._internal import libcosimc

    fn = libcosimc().cosim_observer_slave_get_real_samples
    fn.restype = ctypes.c_int64
    values = (ctypes.c_double * n)()
    steps = (ctypes.c_int64 * n)()
    times = (ctypes.c_int64 * n)()
    got = fn(
        observer.ptr(),
        ctypes.c_int(slave),
        ctypes.c_uint32(vr),
        ctypes.c_int64(0),
        ctypes.c_size_t(n),
        values,
        steps,
        times,
    )
    if got < 0:
        raise RuntimeError(f"libcosim returned no samples for slave {slave}, value reference {vr}")
    return list(times[:got]), list(values[:got])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("ssp", type=Path)
    parser.add_argument("--out", type=Path, required=True, help="results CSV")
    parser.add_argument("--stop", type=float)
    parser.add_argument("--step", type=float)
    parser.add_argument("--record", nargs="*", default=None, metavar="INST.VAR")
    parser.add_argument("--event", action="append", default=[], metavar="T:INST.VAR=VALUE")
    parser.add_argument("--json", type=Path, help="write timings and libcosim's version here")
    parser.add_argument("--clean-exit", action="store_true", help="run libcosim's teardown at exit (may abort)")
    args = parser.parse_args(argv)

    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    start, ssd_stop, ssd_step = default_experiment(args.ssp)
    stop = args.stop if args.stop is not None else ssd_stop
    step = args.step if args.step is not None else ssd_step
    if stop is None or step is None:
        raise SystemExit("the SSP names no stop time or step: give --stop and --step")
    step_ns = to_ns(step, "step")
    n_steps = round((stop - start) / step)
    if not math.isclose(n_steps * step, stop - start, rel_tol=1e-9, abs_tol=1e-12):
        raise SystemExit(f"stop - start = {stop - start} is not a whole number of steps of {step}")

    t0 = time.perf_counter()
    execution = CosimExecution.from_ssp_file(str(args.ssp), step_size=step_ns)
    slaves = {info.name.decode(): info.index for info in execution.slave_infos()}
    variables = {}
    for name, index in slaves.items():
        for v in execution.slave_variables(index):
            variables[(name, v.name.decode())] = (index, v.reference, v.type, v.causality)
    if args.record is None:
        record = sorted(
            f"{n}.{var}"
            for (n, var), (_, _, typ, caus) in variables.items()
            if caus == CosimVariableCausality.OUTPUT.value and typ == CosimVariableType.REAL.value
        )
    else:
        record = args.record
    observer = CosimObserver.create_time_series(buffer_size=n_steps + 16)
    execution.add_observer(observer)
    wanted = []
    for text in record:
        inst, var = text.split(".", 1)
        if (inst, var) not in variables:
            raise SystemExit(f"libcosim: no variable {text} (slaves: {', '.join(sorted(slaves))})")
        index, vr, typ, _ = variables[(inst, var)]
        if typ != CosimVariableType.REAL.value:
            raise SystemExit(f"{text}: only Real variables are recorded")
        observer.start_time_series(index, vr, CosimVariableType.REAL)
        wanted.append((text, index, vr))
    events = []
    for text in args.event:
        when, _, assignment = text.partition(":")
        target, _, value = assignment.partition("=")
        inst, var = target.split(".", 1)
        index, vr, _typ, _ = variables[(inst, var)]
        events.append((math.ceil(round((float(when) - start) / step, 9)), index, vr, float(value)))
    events.sort()
    manipulator = None
    if events:
        manipulator = CosimManipulator.create_override()
        execution.add_manipulator(manipulator)
    t_setup = time.perf_counter() - t0

    t1 = time.perf_counter()
    done = 0
    for at, index, vr, value in [*events, (n_steps, None, None, None)]:
        if at > done:
            if not execution.step(at - done):
                from libcosimpy._internal import get_last_error_message

                print(f"libcosim: step failed at step {done}: {get_last_error_message()}", file=sys.stderr)
                return 3
            done = at
        if index is not None:
            manipulator.slave_real_values(index, [vr], [value])
    t_run = time.perf_counter() - t1

    # one row per base step; a component with a longer step (StepSizeHint) is observed only at its own
    # communication points: its value is held in between (the last sample at or before each time)
    times_ns = [round(start * 1e9) + i * step_ns for i in range(n_steps + 1)]
    columns = []
    for _text, index, vr in wanted:
        t_ns, values = _real_samples(observer, index, vr, n_steps + 16)
        held, j = [], -1
        for t in times_ns:
            while j + 1 < len(t_ns) and t_ns[j + 1] <= t:
                j += 1
            held.append(values[j] if j >= 0 else math.nan)
        columns.append(held)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", encoding="utf-8", newline="") as fh:
        # names such as Lambda[1,2] hold commas: the header is quoted as the csv module (and our recorder) does
        csv.writer(fh, lineterminator="\n").writerow(["time", *[w[0] for w in wanted]])
        for i, t_ns in enumerate(times_ns):
            fh.write(",".join([repr(t_ns / 1e9), *[repr(c[i]) for c in columns]]) + "\n")
    if args.json:
        from libcosimpy._internal import libcosimc

        class _Version(ctypes.Structure):
            _fields_ = [("major", ctypes.c_int), ("minor", ctypes.c_int), ("patch", ctypes.c_int)]

        fn = libcosimc().cosim_libcosim_version
        fn.restype = _Version
        v = fn()
        args.json.write_text(
            json.dumps(
                {
                    "setup_s": t_setup,
                    "step_s": t_run,
                    "steps": n_steps,
                    "step_ns": step_ns,
                    "libcosim": f"{v.major}.{v.minor}.{v.patch}",
                },
                indent=2,
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    try:
        code = main()
    except SystemExit as exc:  # argparse and our own checks: keep their message, still skip the teardown
        if isinstance(exc.code, int):
            code = exc.code
        else:
            print(f"libcosim_run: {exc.code}", file=sys.stderr)
            code = 2
    sys.stdout.flush()
    sys.stderr.flush()
    if "--clean-exit" not in sys.argv:
        # libcosim 0.11.2 with pythonfmu FMUs intermittently aborts ("corrupted double-linked list") while the
        # interpreter shuts down, after every result is written: skip the foreign teardown.
        os._exit(code)
    sys.exit(code)
