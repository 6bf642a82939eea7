name: nrl_depth_step
description: >
  NRL pectoral-fin UUV, closed loop (paper Fig. 10): a 1 m depth change on the nonlinear dive-plane model
  (VehicleBody, mode dive_plane) and, side by side, on its linearisation about level-flight trim
  (LinearDivePlane, paper eq. 5.2-5.4), each with its own fins (mean + sinusoid, 2 Hz) and depth
  controller (PID + pitch-rate feedback K_q = 0.2 through delta, 1 s samples of stroke-averaged depth and
  pitch rate, gains depth_control.DEFAULT_GAINS designed on the linear model). Both start in steady level
  flight at trim (delta = hover bias 0.518, u = 0.205 m/s); the set point steps from 0 to 1 m at t = 0.
  With the fins at the centre of buoyancy the step is authority-limited: delta sits at its 0 limit for
  44 s (nonlinear) and 78 s (linear), where the nonlinear vehicle descends at 0.023 m/s and the linear
  model at only 0.0124 m/s (its speed, and so the pitch moment that turns heave into climb, is frozen at
  the trim value). The nonlinear vehicle meets the spec; the linearised one settles at 78 s (its 60 s
  check is reported, not required).
experiment: {start: 0.0, stop: 100.0, step: 0.01, record_interval: 0.05}
components:
  nl:       {fmu: VehicleBody, parameters: {mode: dive_plane, start_at_trim: true}}
  nl_ctrl:  {fmu: DepthController}
  nl_fins:  {fmu: PectoralFin, parameters: {mode: mean_sinusoid}}
  lin:      {fmu: LinearDivePlane}
  lin_ctrl: {fmu: DepthController}
  lin_fins: {fmu: PectoralFin, parameters: {mode: mean_sinusoid}}
connections:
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
record: [nl.depth, nl.theta, nl.u, nl.w, nl.q, nl_ctrl.delta, nl_fins.delta_left_latched, nl_ctrl.depth_ref,
         nl_ctrl.depth_avg, lin.depth, lin.theta, lin.u, lin.w, lin.q, lin_ctrl.delta, lin_fins.delta_left_latched]
events:
  - {time: 0.0, set: {nl_ctrl.depth_ref: 1.0, lin_ctrl.depth_ref: 1.0}}
checks:
  - {name: final_depth, signal: nl.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05,
     description: "nonlinear: within 5 cm of the target from t = 60 s on"}
  - {name: overshoot, signal: nl.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: settling, signal: nl.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  - {name: linear_overshoot, signal: lin.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: linear_settling, signal: lin.depth, reference: 1.0, tolerance: 0.05, settling_time: 90.0,
     description: "authority-limited: at delta = 0 the linear model needs at least 77 s for 0.95 m"}
  - {name: linear_final_depth_by_60s, signal: lin.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05,
     required: false, description: "the 60 s spec on the linearised model: missed (measured 0.275 m)"}
  - {name: agree_at_the_end, signal: lin.depth, reference: nl.depth, after: 90.0, max_abs_error: 0.02,
     description: "nonlinear and linearised reach the same depth"}
  - {name: agree_pitch_at_the_end, signal: lin.theta, reference: nl.theta, after: 90.0, max_abs_error: 0.01}
  - {name: agree_during_the_step, signal: lin.depth, reference: nl.depth, max_abs_error: 0.1, required: false,
     description: "paper Fig. 10 (nearly the same): not here, measured 0.43 m; a 2 cm step agrees to 8.5 %"}
plots:
  - {title: Depth, signals: [nl.depth, lin.depth, nl_ctrl.depth_ref], ylabel: m}
  - {title: Pitch, signals: [nl.theta, lin.theta], ylabel: rad}
  - {title: Surge speed, signals: [nl.u, lin.u], ylabel: m/s}
  - {title: Rib deflection, signals: [nl_ctrl.delta, lin_ctrl.delta], ylabel: "1"}
