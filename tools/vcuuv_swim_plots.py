"""Pictures and numbers of a free-swimming VCUUV run, from its results (README "VCUUV free swimming").

    python tools/vcuuv_swim_plots.py RESULTS_DIR [RESULTS_DIR ...] [--every 2]

For each run folder (written by ``biouuv run scenarios/vcuuv_free_swimming.yaml`` and the like; it needs
``hull.x``, ``hull.y``, ``hull.psi`` and ``plant.q[*]`` recorded) this writes into ``RESULTS_DIR/plots/``:

- ``path.png``: the path of O in the x–y plane (east right, north up), start and end marked; for a turn, the
  command's point, the point where the commanded change is reached and the circle fitted to the path between
  them (:mod:`biouuv.components.tail.manoeuvre`);
- ``top_view.png``: the same path with the vehicle drawn to scale every ``--every`` tail beats — the hull's
  planform and the tail's links at their instantaneous angles (:mod:`biouuv.components.tail.top_view`);

and prints the run's numbers beside the documents' (steady speed beside 8 ft/s and 4.8 ft/s; the turn radius,
peak yaw rate and time to the turn beside 8 ft, 75 °/s and 10 s).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from biouuv.components.tail.hull import HullModel
from biouuv.components.tail.manoeuvre import TurnMeter, fit_circle
from biouuv.components.tail.top_view import VehicleDrawing
from biouuv.cosim.recorder import read_results
from biouuv.units import DEG, FOOT

DOCUMENTS = {
    "speed_design": 8.0 * FOOT,
    "speed_measured": 4.8 * FOOT,
    "radius": 8.0 * FOOT,
    "yaw_rate": 75.0 * DEG,
    "time": 10.0,
}
BEAT = 1.0  # s, the reference stroke's period


def turn_metrics(data: dict[str, np.ndarray]):
    """The :class:`~biouuv.components.tail.manoeuvre.TurnState` of a run recording ``heading.psi_ref`` (else None)."""
    if "heading.psi_ref" not in data:
        return None
    t = data["time"]
    meter = TurnMeter(BEAT)
    state = None
    for i in range(len(t) - 1):
        state = meter.add(
            float(t[i]), float(t[i + 1] - t[i]), float(data["hull.psi"][i]), float(data["hull.r"][i]),
            float(data["hull.x"][i]), float(data["hull.y"][i]), float(data["heading.psi_ref"][i]),
        )  # fmt: skip
    return state


def draw(folder: Path, every: float) -> None:
    data = read_results(folder / "results.csv")
    t, north, east, psi = data["time"], data["hull.x"], data["hull.y"], data["hull.psi"]
    plots = folder / "plots"
    plots.mkdir(exist_ok=True)
    turn = turn_metrics(data)

    fig, ax = plt.subplots(figsize=(7, 7))
    ax.plot(east, north, lw=1.2, color="tab:blue", label="path of O (CG, tail straight)")
    ax.plot(east[0], north[0], "go", label=f"start, t = {t[0]:g} s")
    ax.plot(east[-1], north[-1], "rs", label=f"end, t = {t[-1]:g} s")
    if turn is not None and not math.isnan(turn.started):
        i0 = int(np.searchsorted(t, turn.started))
        i1 = int(np.searchsorted(t, turn.started + turn.time))
        ax.plot(east[i0], north[i0], "k^", label=f"heading command, t = {turn.started:g} s")
        ax.plot(
            east[i1], north[i1], "kv", label=f"{np.degrees(abs(turn.heading_change)):.0f}° reached, t = {t[i1]:.2f} s"
        )
        circle = fit_circle(north[i0 : i1 + 1], east[i0 : i1 + 1])
        a = np.linspace(0.0, 2.0 * math.pi, 361)
        ax.plot(circle.y + circle.radius * np.sin(a), circle.x + circle.radius * np.cos(a), "k--", lw=0.8,
                label=f"fitted circle, R = {circle.radius:.2f} m ({circle.radius / FOOT:.1f} ft)")  # fmt: skip
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{folder.name}: path in the x–y plane")
    fig.tight_layout()
    fig.savefig(plots / "path.png", dpi=110)
    plt.close(fig)

    drawing = VehicleDrawing(HullModel())
    q = np.column_stack([data[f"plant.q[{i}]"] for i in range(1, 5)])
    fig, ax = plt.subplots(figsize=(9, 9))
    ax.plot(east, north, lw=0.8, color="0.6")
    marks = np.arange(t[0], t[-1] + 1e-9, every * BEAT)
    for k, tm in enumerate(marks):
        i = min(int(np.searchsorted(t, tm)), len(t) - 1)
        shape = drawing.outline((north[i], east[i], psi[i]), q[i])
        colour = plt.cm.viridis(k / max(len(marks) - 1, 1))
        for polygon in (shape.hull, shape.body):
            ax.fill(polygon[:, 1], polygon[:, 0], color=colour, alpha=0.35, lw=0)
            ax.plot(polygon[:, 1], polygon[:, 0], color=colour, lw=0.6)
        ax.plot(shape.tail[:, 1], shape.tail[:, 0], "-o", color=colour, lw=1.2, ms=2)
        ax.plot(shape.tail[-2:, 1], shape.tail[-2:, 0], "-", color=colour, lw=3.0)  # the caudal fin's chord
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{folder.name}: top view every {every:g} tail beats (colour: time {t[0]:g} → {t[-1]:g} s)")
    fig.tight_layout()
    fig.savefig(plots / "top_view.png", dpi=110)
    plt.close(fig)

    print(f"{folder}: wrote plots/path.png and plots/top_view.png")
    last = t >= t[-1] - 10.0
    speed = float(np.mean(data["hull.u"][last]))
    design, measured = DOCUMENTS["speed_design"] / FOOT, DOCUMENTS["speed_measured"] / FOOT
    print(f"  mean surge speed over the last 10 s: {speed:.3f} m/s = {speed / FOOT:.2f} ft/s")
    print(f"    documents: design {design:.0f} ft/s, measured {measured:.1f} ft/s")
    if turn is not None and not math.isnan(turn.started):
        verdict = "reached" if turn.reached else "NOT reached"
        change = np.degrees(abs(turn.heading_change))
        print(f"  turn from t = {turn.started:g} s: {change:.1f}° {verdict} after {turn.time:.2f} s (documents 10 s)")
        print(f"    radius {turn.radius:.2f} m = {turn.radius / FOOT:.1f} ft (documents 8 ft)")
        rate_mean, rate_peak = np.degrees(turn.peak_mean_rate), np.degrees(turn.peak_rate)
        print(f"    peak yaw rate: beat mean {rate_mean:.1f}°/s, instantaneous {rate_peak:.1f}°/s (documents 75°/s)")
        if "heading.bias" in data:
            full = np.abs(data["heading.bias"]) >= 0.99 * float(np.max(np.abs(data["heading.bias"])))
            if full.sum() > 10:
                steady = fit_circle(north[full], east[full])
                span = t[full][-1] - t[full][0]
                turned = np.degrees(abs(psi[full][-1] - psi[full][0]))
                print(f"    at full bias ({span:.1f} s, {turned:.0f}°): radius {steady.radius:.2f} m "
                      f"= {steady.radius / FOOT:.1f} ft, mean yaw rate {turned / span:.1f}°/s")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders (results.csv inside)")
    parser.add_argument("--every", type=float, default=3.0, help="draw the vehicle every N tail beats")
    args = parser.parse_args(argv)
    for folder in args.runs:
        if not (folder / "results.csv").is_file():
            print(
                f"error: {folder}: no results.csv (run the scenario first: biouuv run scenarios/...yaml)",
                file=sys.stderr,
            )
            return 2
        try:
            draw(folder, args.every)
        except KeyError as exc:
            needed = "hull.x, hull.y, hull.psi, hull.r, hull.u, plant.q[*]"
            print(f"error: {folder}/results.csv does not record {exc} (it needs {needed})", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
