"""NRL sensitivity map: the margins of the paper's controller on our loop, the depth rate and the rigid/flexible
speed ratio against z_G (the trim lead's height), W - B (the budget's hover δ) and the fin root x (thin CLI over
biouuv.components.nrl.report.sensitivity_main; about 2 minutes for 7 points per unknown).

Run: python tools/nrl_sensitivity.py [--parameter-set identified|estimated] [--points 7] [--plot FILE.png]
                                     [--json FILE]
"""

from biouuv.components.nrl.report import sensitivity_main

if __name__ == "__main__":
    raise SystemExit(sensitivity_main())
