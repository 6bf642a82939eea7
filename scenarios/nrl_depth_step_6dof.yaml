name: nrl_depth_step_6dof
description: >
  NRL pectoral-fin UUV, closed loop on the full 6-DOF model (VehicleBody, mode 6dof): the 1 m depth change
  of nrl_depth_step with the sway, roll and yaw states present, fin forces from the bundled (synthetic)
  one-stroke time histories including each fin's lateral force. With both fins commanded alike, the
  lateral forces, roll and yaw moments of the two fins cancel (eq. 4.8) and the x-z symmetric hull
  (Fossen's restoring vector, not the paper's misprinted N_HS) couples nothing into the lateral plane, so
  sway, roll and yaw must stay at zero while the vehicle dives. Starts in steady level flight at trim.
experiment: {start: 0.0, stop: 80.0, step: 0.01, record_interval: 0.05}
components:
  body: {fmu: VehicleBody, parameters: {parameter_set: identified, mode: 6dof, start_at_trim: true}}
  ctrl: {fmu: DepthController, parameters: {parameter_set: identified}}
  fins: {fmu: PectoralFin, parameters: {parameter_set: identified, mode: time_history}}
connections:
  - body.depth -> ctrl.depth
  - body.q -> ctrl.q
  - ctrl.delta -> fins.delta_left
  - ctrl.delta -> fins.delta_right
  - fins.tau[1] -> body.tau[1]
  - fins.tau[2] -> body.tau[2]
  - fins.tau[3] -> body.tau[3]
  - fins.tau[4] -> body.tau[4]
  - fins.tau[5] -> body.tau[5]
  - fins.tau[6] -> body.tau[6]
record: [body.depth, body.theta, body.u, body.w, body.q, ctrl.delta, fins.delta_left_latched, ctrl.depth_ref,
         body.y, body.v, body.phi, body.p, body.psi, body.r, "fins.tau[2]", "fins.tau[4]", "fins.tau[6]"]
events:
  - {time: 0.0, set: {ctrl.depth_ref: 1.0}}
checks:
  - {name: final_depth, signal: body.depth, after: 60.0, reference: 1.0, max_abs_error: 0.05,
     description: "within 5 cm of the target from t = 60 s on"}
  # the project's spec (a requirement, not a measurement: measured 10.27 %, 30.2 s) ...
  - {name: overshoot, signal: body.depth, reference: 1.0, initial: 0.0, overshoot: 0.30}
  - {name: settling, signal: body.depth, reference: 1.0, tolerance: 0.05, settling_time: 60.0}
  # ... and the same 6-DOF vehicle in one monolithic run (reference.depth_step, plant 6dof, fins time_history,
  # solve_ivp at rtol 1e-6): 10.25 %, the last sample outside 5 cm at 30.2 s
  - {name: overshoot_as_monolithic, signal: body.depth, reference: 1.0, initial: 0.0, overshoot: 0.104,
     description: "reference.depth_step: 10.25 %"}
  - {name: settling_as_monolithic, signal: body.depth, reference: 1.0, tolerance: 0.05, settling_time: 30.5,
     description: "reference.depth_step: 30.2 s"}
  # symmetric flapping: the lateral states stay at zero (a real symmetry check, it catches a misprinted N_HS)
  - {name: sway_quiet, signal: body.v, max_abs: 1.0e-9}
  - {name: lateral_position_quiet, signal: body.y, max_abs: 1.0e-9}
  - {name: roll_quiet, signal: body.phi, max_abs: 1.0e-9}
  - {name: roll_rate_quiet, signal: body.p, max_abs: 1.0e-9}
  - {name: yaw_quiet, signal: body.psi, max_abs: 1.0e-9}
  - {name: yaw_rate_quiet, signal: body.r, max_abs: 1.0e-9}
plots:
  - {title: Depth, signals: [body.depth, ctrl.depth_ref], ylabel: m}
  - {title: Pitch, signals: [body.theta], ylabel: rad}
  - {title: Surge speed, signals: [body.u], ylabel: m/s}
  - {title: Rib deflection, signals: [ctrl.delta, fins.delta_left_latched], ylabel: "1"}
  - {title: Lateral states, signals: [body.v, body.phi, body.psi], ylabel: "m/s, rad"}
