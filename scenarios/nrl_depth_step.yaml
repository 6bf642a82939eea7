name: nrl_depth_step
description: >
  NRL pectoral-fin UUV, paper Fig. 10: a 1 m depth change under the paper's controller (the proportional gain
  0.498 per m that, with a 0.166 s loop lag, reproduces the paper's margins; K_q = 0.2, 1 s samples taken at
  the sample instant) on three plants side by side: the paper's own discrete plant eq. 6.3 (PaperDivePlane,
  K_q inside, the lag at its input), and our identified vehicle, nonlinear (VehicleBody, dive plane) and
  linearised about level-flight trim (LinearDivePlane, eq. 5.2-5.4), each with its fins (mean + sinusoid,
  2 Hz, the identified actuation lag 0.166 s) and controller. All start at trim (delta = 0.5, theta = 0,
  u = 0.404 m/s); the set point steps from 0 to 1 m at t = 0. Fig. 10's claim is that the nonlinear and
  linearised responses nearly coincide, overshoot and settling included.
experiment: {start: 0.0, stop: 80.0, step: 0.01, record_interval: 0.05}
components:
  paper:      {fmu: PaperDivePlane, parameters: {parameter_set: identified}}
  paper_ctrl: {fmu: DepthController, parameters: {parameter_set: identified, kq: 0.0}}
  nl:         {fmu: VehicleBody, parameters: {parameter_set: identified, mode: dive_plane, start_at_trim: true}}
  nl_ctrl:    {fmu: DepthController, parameters: {parameter_set: identified}}
  nl_fins:    {fmu: PectoralFin, parameters: {parameter_set: identified, mode: mean_sinusoid}}
  lin:        {fmu: LinearDivePlane, parameters: {parameter_set: identified}}
  lin_ctrl:   {fmu: DepthController, parameters: {parameter_set: identified}}
  lin_fins:   {fmu: PectoralFin, parameters: {parameter_set: identified, mode: mean_sinusoid}}
connections:
  - paper.depth -> paper_ctrl.depth
  - paper_ctrl.delta -> paper.delta
  - nl.depth -> nl_ctrl.depth
  - nl.q -> nl_ctrl.q
  - nl_ctrl.delta -> nl_fins.delta_left
  - nl_ctrl.delta -> nl_fins.delta_right
  - nl_fins.tau[1] -> nl.tau[1]
  - nl_fins.tau[3] -> nl.tau[3]
  - nl_fins.tau[5] -> nl.tau[5]
  - lin.depth -> lin_ctrl.depth
  - lin.q -> lin_ctrl.q
  - lin_ctrl.delta -> lin_fins.delta_left
  - lin_ctrl.delta -> lin_fins.delta_right
  - lin_fins.tau[1] -> lin.tau[1]
  - lin_fins.tau[3] -> lin.tau[3]
  - lin_fins.tau[5] -> lin.tau[5]
record: [paper.depth, paper.u, paper_ctrl.delta, nl.depth, nl.theta, nl.u, nl.w, nl.q, nl_ctrl.delta,
         nl_fins.delta_left_latched, nl_fins.delta_left_applied, nl_ctrl.depth_ref, lin.depth, lin.theta, lin.u,
         lin.w, lin.q, lin_ctrl.delta]
events:
  - {time: 0.0, set: {paper_ctrl.depth_ref: 1.0, nl_ctrl.depth_ref: 1.0, lin_ctrl.depth_ref: 1.0}}
checks:
  # the paper's loop through the FMUs against the same loop's closed-loop step computed by python-control
  # (linearise.paper_loop, an independent route: tf algebra, no co-simulation): overshoot 17.38 %, settling
  # (5 cm) 20 s, the last sample outside the band; tests/nrl/test_nrl_master_runs.py compares the samples
  - {name: paper_loop_overshoot, signal: paper.depth, reference: 1.0, initial: 0.0, overshoot: 0.18,
     description: "python-control: 17.38 %"}
  - {name: paper_loop_settling, signal: paper.depth, reference: 1.0, tolerance: 0.05, settling_time: 22.0,
     description: "python-control: the last sample outside 5 cm at 20 s; through the FMUs one sample later (the first sample is at 1 s) and held for it: 21.95 s"}
  # the project's spec for the 1 m step (within 5 cm by 60 s, overshoot at most 30 %), on the identified vehicle: a
  # requirement, not a measurement (measured 10.46 %, 30.35 s); the checks beside it compare with other routes
  - {name: final_depth, signal: nl.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05}
  - {name: overshoot, signal: nl.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: settling, signal: nl.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  # the same vehicle in one monolithic run (reference.depth_step: solve_ivp stroke by stroke at rtol 1e-6, fins
  # mean + sinusoid; an independent integration, tests/nrl/test_nrl_master_runs.py compares the samples):
  # overshoot 10.44 %, the last sample outside 5 cm at 30.35 s. Through the FMUs: 10.46 %, 30.35 s
  - {name: overshoot_as_monolithic, signal: nl.depth, reference: 1.0, initial: 0.0, overshoot: 0.106,
     description: "reference.depth_step: 10.44 %"}
  - {name: settling_as_monolithic, signal: nl.depth, reference: 1.0, tolerance: 0.05, settling_time: 30.5,
     description: "reference.depth_step: 30.35 s"}
  - {name: linear_final_depth, signal: lin.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05}
  - {name: linear_overshoot, signal: lin.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: linear_settling, signal: lin.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  # the linearised loop never reaches a δ limit (δ in [0.001, 0.565]), so it is the sampled linear loop that
  # python-control computes (report.vehicle_loop: the PI × our implemented plant with the exact actuation delay;
  # tf algebra): unit step overshoot 13.42 %, the last sample outside 5 cm at 28 s. Through the FMUs (fin
  # ripple, the controller's first sample at 1 s): 13.20 %, 28.95 s
  - {name: linear_overshoot_as_python_control, signal: lin.depth, reference: 1.0, initial: 0.0, overshoot: 0.144,
     description: "python-control: 13.42 % (+1 point for the fin ripple)"}
  - {name: linear_settling_as_python_control, signal: lin.depth, reference: 1.0, tolerance: 0.05, settling_time: 30.0,
     description: "python-control: 28 s, one sample later through the FMUs"}
  # Fig. 10: the nonlinear and linearised responses nearly coincide (within 15 % of the step all along) and end
  # at the same depth and pitch (the trim of the new depth is the same steady state)
  - {name: fig10_agree_during_the_step, signal: lin.depth, reference: nl.depth, max_abs_error: 0.15}
  - {name: fig10_agree_at_the_end, signal: lin.depth, reference: nl.depth, after: 70.0, max_abs_error: 0.02}
  - {name: fig10_agree_pitch_at_the_end, signal: lin.theta, reference: nl.theta, after: 70.0, max_abs_error: 0.005}
plots:
  - {title: Depth (Fig. 10), signals: [paper.depth, nl.depth, lin.depth, nl_ctrl.depth_ref], ylabel: m}
  - {title: Pitch, signals: [nl.theta, lin.theta], ylabel: rad}
  - {title: Surge speed, signals: [nl.u, lin.u], ylabel: m/s}
  - {title: Rib deflection, signals: [paper_ctrl.delta, nl_ctrl.delta, lin_ctrl.delta], ylabel: "1"}
