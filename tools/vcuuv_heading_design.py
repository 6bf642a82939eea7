"""The heading controller's design on the VCUUV's linear sway–yaw model (README "VCUUV free swimming").

    python tools/vcuuv_heading_design.py [--design-speed 1.12] [--speeds 0.85 1.12 2.44]

Prints the linear model at each speed (Nomoto gain K and time constant T, the steady turn at full bias), then
the gains of ``design_gains`` over a grid of closed-loop bandwidths and damping ratios at the design speed,
each with the phase and gain margins the one-beat running mean and the bias filter leave at every speed
(:func:`biouuv.components.tail.heading.loop_margins`). The shipped default is ω_n = 0.6 rad/s, ζ = 0.7,
ω_f = 4 rad/s at the free-swimming cruise: the largest ω_n (0.1 steps) at ζ = 0.7 whose margins stay
≥ 40° and ≥ 10 dB from the cruise down to the slowest speed of the turn.
"""

from __future__ import annotations

import argparse

import numpy as np

from biouuv.components.tail.heading import DEFAULT_BIAS_LIMIT, design_gains, loop_margins, nomoto_model
from biouuv.components.tail.hull import HullModel
from biouuv.components.tail.lighthill import DiscreteLighthill
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.units import FOOT


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design-speed", type=float, default=1.12, help="m/s (default: the free-swimming cruise)")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.85, 1.12, 2.4384], help="m/s")
    parser.add_argument("--filter-omega", type=float, default=4.0, help="rad/s")
    args = parser.parse_args(argv)
    hull, hydro = HullModel(), DiscreteLighthill(DEFAULT_TAIL)
    models = {u: nomoto_model(hull, hydro, u) for u in sorted({*args.speeds, args.design_speed})}
    print(f"linear sway-yaw model, full bias δ_max = {DEFAULT_BIAS_LIMIT:.3f} rad:")
    print("  U [m/s]   K [1/s]   T [s]   eigenvalues [1/s]          steady r at δ_max [deg/s]   radius [m] ([ft])")
    for u, m in models.items():
        rate = m.gain * DEFAULT_BIAS_LIMIT
        eig = ", ".join(f"{e.real:.3f}" for e in m.eigenvalues)
        print(f"  {u:7.3f}  {m.gain:8.4f}  {m.time_constant:6.3f}   {eig:25s}  {np.degrees(rate):8.2f}"
              f"                  {u / rate:.3f} ({u / rate / FOOT:.1f})")  # fmt: skip
    design = models[args.design_speed]
    print(f"\ndesign at U = {args.design_speed} m/s, ω_f = {args.filter_omega} rad/s, one-beat mean (1 s):")
    header = "  ".join(f"PM/GM at {u:.2f}" for u in args.speeds)
    print(f"  ω_n   ζ     K_ψ     K_r     {header}")
    for wn in (0.4, 0.5, 0.6, 0.7):
        for zeta in (0.7, 0.8, 0.9):
            g = design_gains(design, wn, zeta, filter_omega=args.filter_omega)
            cells = []
            for u in args.speeds:
                mg = loop_margins(models[u], g)
                cells.append(f"{mg.phase_margin:5.1f}°/{mg.gain_margin:4.1f} dB")
            print(f"  {wn:.1f}  {zeta:.1f}  {g.k_psi:6.3f}  {g.k_r:6.3f}   " + "   ".join(cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
