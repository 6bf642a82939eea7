"""NRL dive-plane stability analysis: the mass budget, trim, A/B, our plant beside the paper's eq. 6.3, margins,
the paper's loop reproduced, the 1 m depth step (thin CLI over biouuv.components.nrl.report).

Run: python tools/nrl_stability.py [OUT_DIR] [--parameter-set identified|estimated] [--kp K --ki K --kd K]
                                   [--paper-loop [--json FILE] [--ki-max]] [--depth-step] [--budget] [--design]
                                   [--fin-x X]

--paper-loop  fit (Kp, Ki, τ) of a PI with a loop lag on eq. 6.3 to the paper's margins (GM 17.2 dB at
              0.681 rad/s, PM 50.3° at 0.192 rad/s), print it beside the stored PAPER_LOOP and the margins of the
              stored loop; --json FILE writes those as {"gm_db", "gm_freq", "pm_deg", "pm_freq"} (dB, rad/s, deg);
              --ki-max also the largest integral gain within the tolerances (about half a minute)
--depth-step  the 1 m depth step (paper Fig. 10) with these gains, nonlinear and linearised (monolithic
              reference), then a 2 cm step, and the paper's loop on eq. 6.3
--budget      the mass budget of the parameter set: parts, W, B, the three centres, the inertia
--design      our own PID grid search (linearise.design_depth_pid) on this vehicle first (about 30 s)
OUT_DIR       root-locus plots and bode_loops.png (the paper's loop beside ours, the paper's margins marked)
"""

from biouuv.components.nrl.report import main

if __name__ == "__main__":
    raise SystemExit(main())
