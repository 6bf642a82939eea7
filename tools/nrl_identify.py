"""NRL system identification against the paper's eq. 6.3 (thin CLI over biouuv.components.nrl.identification):
the estimated and identified parameter table, the residuals in frequency response, gain and poles, a fresh fit
from the estimated set (about 1 minute), the identifiability report and the heave-inertia evidence.

Run: python tools/nrl_identify.py [--no-fit] [--relaxed] [--plot FILE.png] [--json FILE]
"""

from biouuv.components.nrl.identification import main

if __name__ == "__main__":
    raise SystemExit(main())
