"""The free-swimming tail's thrust against speed, beside the hull's drag: what the VCUUV model needs to reach a
speed (README "VCUUV free swimming").

    python tools/vcuuv_thrust_curve.py [--speeds 0.8 1.12 1.4630 2.0 2.4384] [--out results/vcuuv_thrust_curve]

For each speed U this runs ``scenarios/vcuuv_free_swimming.yaml`` with the hull towed at U (``hull.towed``: a
carriage holds the surge speed, sway and yaw stay free, so the tail's thrust includes the recoil) for 6 s at
the scenario's step, and takes period means over the last 2 s of the tail's Lighthill thrust T and of the
propulsion P = T + r p_y (the surge force that balances the drag, ``hull.propulsion``). Beside them: the
towing-tank thrust of the same stroke with the hull held still (:func:`biouuv.components.tail.report.tail_report`),
the dead-body resistance D(U) (:class:`biouuv.components.tail.hull.HullModel`), and the factors that would make
P = D at U: the drag the vehicle could afford, P/D (1 − the drag reduction it needs), or the propulsion it
would need, D/P.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from biouuv.components.tail.hull import HullModel
from biouuv.components.tail.report import tail_report
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario
from biouuv.units import FOOT

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "vcuuv_free_swimming.yaml"


def free_thrust(speed: float, out: Path, duration: float = 6.0) -> tuple[float, float]:
    """Period-mean thrust and propulsion [N] over the last 2 s of a towed run at ``speed`` [m/s]."""
    text = SCENARIO.read_text().replace(
        "  hull:  {fmu: VcuuvHull}", f"  hull:  {{fmu: VcuuvHull, parameters: {{towed: true, u0: {speed}}}}}"
    )
    path = out / f"towed_{speed}.yaml"
    path.write_text(text.replace("name: vcuuv_free_swimming", "name: vcuuv_towed"))
    result = run_scenario(
        load_scenario(path), RunOptions(out_dir=out / f"towed_{speed}", plot=False, progress=False, stop=duration)
    )
    if result.status not in ("ok", "check_failed"):
        raise RuntimeError(f"towed run at {speed} m/s: {result.summary.get('error')}")
    data = read_results(out / f"towed_{speed}" / "results.csv", ["hydro.thrust", "hull.propulsion"])
    t = data["time"]
    last = (t >= duration - 2.0) & (t < duration)
    return float(np.mean(data["hydro.thrust"][last])), float(np.mean(data["hull.propulsion"][last]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.8, 1.12, 1.4630, 2.0, 2.4384])
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "vcuuv_thrust_curve")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    hull = HullModel()
    towed = {row["U"]: row["thrust"] for row in tail_report(speeds=args.speeds)["sweep"]}
    print("  U [m/s] (ft/s)   free T [N]   propulsion P [N]   towing tank [N]   T/tank   dead-body D [N]", end="")
    print("   P/D    D/P")
    for speed in args.speeds:
        thrust, propulsion = free_thrust(speed, args.out)
        drag = hull.dead_body_resistance(speed)
        tank = towed[speed]
        row = f"  {speed:6.3f} ({speed / FOOT:4.2f})  {thrust:10.3f}  {propulsion:17.3f}  {tank:16.3f}"
        print(row + f"  {thrust / tank:7.3f}  {drag:16.3f}  {propulsion / drag:5.3f}  {drag / propulsion:5.2f}")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
