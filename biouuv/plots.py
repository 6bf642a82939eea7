"""PNG plots of a run's recorded signals (matplotlib, no screen needed).

Default figures: one per component instance, one panel per variable group (``q[1]..q[4]`` share a panel),
units in the axis labels. A scenario's ``plots:`` entries add figures of chosen signals (with an optional
``scale`` for display units, e.g. N·m → in·lbf), against time or, with ``x``, against another signal drawn to
the same scale (a path in a plane).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from biouuv.cosim.recorder import read_results
from biouuv.outputs import output_path
from biouuv.scenario import PlotSpec

MAX_PANELS = 8
MAX_POINTS = 20_000  # decimate longer series for drawing


def _group(name: str) -> str:
    return re.sub(r"\[[^\]]*\]$", "", name)


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def _decimate(n: int) -> slice:
    return slice(None, None, max(1, math.ceil(n / MAX_POINTS)))


def plot_results(
    out_dir: Path,
    record_names: Sequence[str],
    specs: Sequence[PlotSpec],
    title: str,
    units: dict[str, str] | None = None,
) -> list[Path]:
    """Draw the default and the scenario's figures from ``out_dir/results.csv`` into ``out_dir/plots``."""
    units = units or {}
    data = read_results(out_dir / "results.csv")
    t = data["time"]
    every = _decimate(len(t))
    plot_dir = output_path(out_dir, "plots")
    plot_dir.mkdir(exist_ok=True)
    written: list[Path] = []

    by_instance: dict[str, dict[str, list[str]]] = {}
    for name in record_names:
        inst, var = name.split(".", 1)
        by_instance.setdefault(inst, {}).setdefault(_group(var), []).append(name)
    for inst, groups in by_instance.items():
        items = list(groups.items())
        for part in range(0, len(items), MAX_PANELS):
            chunk = items[part : part + MAX_PANELS]
            fig, axes = plt.subplots(len(chunk), 1, figsize=(9, 1.9 * len(chunk) + 1), sharex=True, squeeze=False)
            for ax, (group, names) in zip(axes[:, 0], chunk, strict=True):
                for name in names:
                    ax.plot(t[every], data[name][every], lw=1.0, label=name.split(".", 1)[1])
                unit = units.get(names[0], "")
                ax.set_ylabel(f"{group}" + (f" [{unit}]" if unit and unit != "1" else ""), fontsize=8)
                ax.grid(True, alpha=0.3)
                if len(names) > 1:
                    ax.legend(fontsize=7, ncol=min(len(names), 4), loc="upper right")
            axes[-1, 0].set_xlabel("time [s]")
            suffix = f"_{part // MAX_PANELS + 1}" if len(items) > MAX_PANELS else ""
            fig.suptitle(f"{title}: {inst}{suffix}")
            fig.tight_layout()
            path = output_path(out_dir, f"plots/{_safe(inst)}{suffix}.png")
            fig.savefig(path, dpi=90)
            plt.close(fig)
            written.append(path)

    for spec in specs:
        # against time, or (``x`` given) a path in a plane: both axes in the same scaled unit, drawn to scale
        fig, ax = plt.subplots(figsize=(9, 4) if spec.x is None else (7, 7))
        horizontal = t[every] if spec.x is None else data[spec.x][every] * spec.scale
        for name in spec.signals:
            ax.plot(horizontal, data[name][every] * spec.scale, lw=1.0, label=name)
        if spec.x is not None:  # the first signal's start and end
            vertical, times = data[spec.signals[0]][every] * spec.scale, t[every]
            ax.plot(horizontal[0], vertical[0], "go", label=f"t = {times[0]:g} s")
            ax.plot(horizontal[-1], vertical[-1], "rs", label=f"t = {times[-1]:g} s")
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(spec.title)
        ax.set_xlabel("time [s]" if spec.x is None else spec.xlabel or spec.x)
        ax.set_ylabel(spec.ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        path = output_path(out_dir, f"plots/{spec.file or _safe(spec.title) + '.png'}")
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written
