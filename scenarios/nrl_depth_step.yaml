name: nrl_depth_step
description: >
  NRL pectoral-fin UUV, closed loop (paper Fig. 10): a 1 m depth change on the nonlinear dive-plane model
  (VehicleBody, mode dive_plane) and, side by side, on its linearisation about level-flight trim
  (LinearDivePlane, paper eq. 5.2-5.4), each with its own fins (mean + sinusoid, 2 Hz) and depth
  controller (PID + pitch-rate feedback K_q = 0.2 through delta, 1 s samples of stroke-averaged depth and
  pitch rate, gains depth_control.DEFAULT_GAINS designed on the linear model). Both start in steady level
  flight at trim (fin roots 3 cm ahead of the centre of buoyancy, CG 10 mm below it: delta = 0.342,
  theta = 2.87 deg, u = 0.162 m/s; the controllers' delta_init defaults to that trim delta); the set
  point steps from 0 to 1 m at t = 0. The step is authority-limited (delta sits at its 0 limit for about
  44 s nonlinear, 50 s linear), but with the fin lift's pitch moment the linear model's descent at
  delta = 0 stays close to the nonlinear one (0.019 against 0.022 m/s): both meet the spec and they
  nearly coincide, as in Fig. 10 (measured: overshoot 0.50 % / 0.24 %, settling 46.0 s / 52.3 s,
  depths within 0.12 m during the step).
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
     description: "nonlinear: within 5 cm of the target from t = 60 s on (measured 1.4 mm)"}
  - {name: overshoot, signal: nl.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: settling, signal: nl.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  - {name: linear_final_depth_by_60s, signal: lin.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05,
     description: "linearised: within 5 cm of the target from t = 60 s on (measured 2.4 mm)"}
  - {name: linear_overshoot, signal: lin.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: linear_settling, signal: lin.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  # paper Fig. 10, linear and nonlinear nearly the same: similar overshoot (both below 2 %), similar
  # settling (neither in the 5 cm band before 40 s, both settled by 60 s: measured 46.0 s and 52.3 s) and
  # depths within 0.15 m of each other all along (measured 0.120 m at 46 s, where the nonlinear run enters
  # the band first: it descends at 0.022 against 0.019 m/s while delta sits at 0)
  - {name: fig10_overshoot, signal: nl.depth, reference: 1.0, initial: 0.0, overshoot: 0.02,
     description: "measured 0.50 %"}
  - {name: fig10_linear_overshoot, signal: lin.depth, reference: 1.0, initial: 0.0, overshoot: 0.02,
     description: "measured 0.24 %"}
  - {name: fig10_not_settled_before_40s, signal: nl.depth, before: 40.0, max: 0.95,
     description: "with the settling check: settles between 40 and 60 s (measured 0.815 m by 40 s)"}
  - {name: fig10_linear_not_settled_before_40s, signal: lin.depth, before: 40.0, max: 0.95,
     description: "with linear_settling: settles between 40 and 60 s (measured 0.714 m by 40 s)"}
  - {name: agree_during_the_step, signal: lin.depth, reference: nl.depth, max_abs_error: 0.15,
     description: "Fig. 10: the depth histories nearly coincide (measured 0.120 m)"}
  - {name: agree_at_the_end, signal: lin.depth, reference: nl.depth, after: 90.0, max_abs_error: 0.02,
     description: "nonlinear and linearised reach the same depth"}
  - {name: agree_pitch_at_the_end, signal: lin.theta, reference: nl.theta, after: 90.0, max_abs_error: 0.01}
plots:
  - {title: Depth, signals: [nl.depth, lin.depth, nl_ctrl.depth_ref], ylabel: m}
  - {title: Pitch, signals: [nl.theta, lin.theta], ylabel: rad}
  - {title: Surge speed, signals: [nl.u, lin.u], ylabel: m/s}
  - {title: Rib deflection, signals: [nl_ctrl.delta, lin_ctrl.delta], ylabel: "1"}
