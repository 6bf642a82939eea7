name: nrl_open_loop_ribs
description: >
  NRL pectoral-fin UUV, open loop (paper Fig. 6): two identified vehicles side by side from rest at 0 m depth,
  the fins flapping at 2 Hz with rigid ribs (delta = 0) and with fully flexible ribs (delta = 1); fin forces
  from the bundled (synthetic) one-stroke time histories, 6-DOF body. The paper reports about twice the
  forward speed with flexible ribs; the identified vehicle gives what its physics gives, 1.57: the rigid-rib
  vehicle sinks in a nose-down glide (theta -17 deg), the flexible one climbs nose-up (+24 deg), since the fin
  lift at delta = 0 and 1 is far from W - B and the glides cost speed (with no fin lift, W = B and the ratio is
  exactly 2: tests/nrl/test_nrl_simulate_open_loop.py). Each body is listed before its fins so that it steps
  first and holds the fin load of the start of each step (zero-order hold at 0.01 s, 50 samples per stroke).
experiment: {start: 0.0, stop: 60.0, step: 0.01, record_interval: 0.05}
components:
  rigid:       {fmu: VehicleBody, parameters: {parameter_set: identified, mode: 6dof}}
  rigid_fins:  {fmu: PectoralFin, parameters: {parameter_set: identified, mode: time_history}, start: {delta_left: 0.0, delta_right: 0.0}}
  flex:        {fmu: VehicleBody, parameters: {parameter_set: identified, mode: 6dof}}
  flex_fins:   {fmu: PectoralFin, parameters: {parameter_set: identified, mode: time_history}, start: {delta_left: 1.0, delta_right: 1.0}}
connections:
  - rigid_fins.tau[1] -> rigid.tau[1]
  - rigid_fins.tau[2] -> rigid.tau[2]
  - rigid_fins.tau[3] -> rigid.tau[3]
  - rigid_fins.tau[4] -> rigid.tau[4]
  - rigid_fins.tau[5] -> rigid.tau[5]
  - rigid_fins.tau[6] -> rigid.tau[6]
  - flex_fins.tau[1] -> flex.tau[1]
  - flex_fins.tau[2] -> flex.tau[2]
  - flex_fins.tau[3] -> flex.tau[3]
  - flex_fins.tau[4] -> flex.tau[4]
  - flex_fins.tau[5] -> flex.tau[5]
  - flex_fins.tau[6] -> flex.tau[6]
record: [rigid.depth, rigid.theta, rigid.u, rigid_fins.delta_left_latched, rigid_fins.thrust, rigid_fins.lift,
         flex.depth, flex.theta, flex.u, flex_fins.delta_left_latched, flex_fins.thrust, flex_fins.lift,
         rigid.v, rigid.phi, rigid.psi, flex.v, flex.phi, flex.psi]
checks:
  # independent references: the steady glides solved from the equilibrium equations
  # (identification.glide_stability, identified set): rigid u 0.3385 m/s, theta -0.3004 rad; flexible u 0.5309 m/s,
  # theta +0.4133 rad (ratio 1.568; reference.open_loop_speed, solve_ivp with the mean forces, ends there too).
  # Measured through the FMUs (time-history forces): 0.3382, 0.5308, ratio 1.569; pitch within 0.8 / 8.9 mrad
  - {name: speed_ratio, signal: flex.u, denominator: rigid.u, after: 40.0, ratio_between: [1.553, 1.584],
     description: "flexible/rigid forward speed once settled, the glide equilibria's 1.568 within 1 % (paper Fig. 6: about 2)"}
  - {name: rigid_speed_settled, signal: rigid.u, after: 40.0, mean_between: [0.3351, 0.3419],
     description: "rigid ribs: the glide equilibrium's 0.3385 m/s within 1 %"}
  - {name: flex_speed_settled, signal: flex.u, after: 40.0, mean_between: [0.5256, 0.5362],
     description: "flexible ribs: the glide equilibrium's 0.5309 m/s within 1 %"}
  - {name: pitch_glide_rigid, signal: rigid.theta, after: 40.0, reference: -0.3004, max_abs_error: 0.002,
     description: "open loop stable in pitch (section 6.2): settles in the nose-down glide, -0.3004 rad"}
  - {name: pitch_glide_flex, signal: flex.theta, after: 40.0, reference: 0.4133, max_abs_error: 0.01,
     description: "settles in the nose-up glide, +0.4133 rad (the slowest mode, -0.11 1/s, is still decaying)"}
  # a real symmetry check (it would catch a misprinted yaw or roll restoring term): symmetric flapping
  - {name: no_sway_rigid, signal: rigid.v, max_abs: 1.0e-9, description: "symmetric flapping: no sway"}
  - {name: no_roll_flex, signal: flex.phi, max_abs: 1.0e-9, description: "symmetric flapping: no roll"}
plots:
  - {title: Forward speed, signals: [rigid.u, flex.u], ylabel: m/s}
  - {title: Depth, signals: [rigid.depth, flex.depth], ylabel: m}
  - {title: Pitch, signals: [rigid.theta, flex.theta], ylabel: rad}
  - {title: Rib deflection, signals: [rigid_fins.delta_left_latched, flex_fins.delta_left_latched], ylabel: "1"}
