"""Dive-plane stability analysis of the NRL vehicle: trim, A/B, depth TF beside the paper's eq. 6.3,
margins, root locus and Bode plots (thin CLI over biouuv.components.nrl.report).

Run: python tools/nrl_stability.py [OUT_DIR] [--kp 5 --ki 0.02 --kd 6] [--design] [--depth-step] [--fin-x-sweep]
                                   [--fin-x X --z-g Z]

--design      the PID grid search of linearise.design_depth_pid (about 30 s) first, then the report with
              the designed gains (the default gains are depth_control.DEFAULT_GAINS)
--depth-step  also the 1 m depth step (paper Fig. 10) with these gains on the nonlinear dive-plane model
              and on its linearisation (reference.depth_step, monolithic reference), then a 2 cm step:
              overshoot, settling, the δ samples at the 0 limit, descent rate and speed from 15 s to 30 s
--fin-x, --z-g another vehicle than the default for the report, --design and --depth-step (e.g. the
              previous default: --fin-x 0 --z-g 0.005 --kp 9.5 --ki 0.1 --kd 3)
--fin-x-sweep the evidence for the fin position and the CG height (parameters.NRLParameters.fin_x, z_G):
              per (fin_x, z_G) the open-loop speed ratio, the trim δ and θ, the linear depth authority, and
              the 1 m step with these gains, nonlinear and linearised (about 1 min)
"""

from biouuv.components.nrl.report import main

if __name__ == "__main__":
    raise SystemExit(main())
