"""Dive-plane stability analysis of the NRL vehicle: trim, A/B, depth TF beside the paper's eq. 6.3,
margins, root locus and Bode plots (thin CLI over biouuv.components.nrl.linearise.stability_analysis).

Run: python tools/nrl_stability.py [OUT_DIR] [--kp 2 --ki 0.005 --kd 2] [--design]
"""

from __future__ import annotations

import argparse
import warnings

from biouuv.components.nrl.depth_control import DEFAULT_GAINS
from biouuv.components.nrl.linearise import design_depth_pid, format_report, stability_analysis


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="NRL dive-plane stability analysis (paper eq. 5.2-6.3)")
    ap.add_argument("out_dir", nargs="?", default=None, help="folder for the PNG plots (none if omitted)")
    ap.add_argument("--kp", type=float, default=DEFAULT_GAINS[0])
    ap.add_argument("--ki", type=float, default=DEFAULT_GAINS[1])
    ap.add_argument("--kd", type=float, default=DEFAULT_GAINS[2])
    ap.add_argument("--design", action="store_true", help="run the PID grid search (about 20 s) first")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore", module="control")
    gains = (a.kp, a.ki, a.kd)
    if a.design:
        d = design_depth_pid()
        m, s = d["margins"], d["step"]
        gains = d["gains"]
        print(
            f"design: Kp, Ki, Kd = {gains} of {d['n_candidates']} candidates; linear 1 m step overshoot "
            f"{s['overshoot_pct']:.2f} %, settling {s['settling_s']:.0f} s; GM {m['gm_db']:.2f} dB, "
            f"PM {m['pm_deg']:.2f} deg"
        )
    r = stability_analysis(gains=gains, out_dir=a.out_dir)
    print(format_report(r))
    for f in r.get("plots", []):
        print("plot:", f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
