name: nrl_open_loop_ribs
description: >
  NRL pectoral-fin UUV, open loop (paper Fig. 6): two vehicles side by side from rest at 0 m depth, the
  fins flapping at 2 Hz with rigid ribs (delta = 0) and with fully flexible ribs (delta = 1); fin forces
  from the bundled (synthetic) one-stroke time histories, 6-DOF body. The flexible ribs give about twice
  the forward speed (measured ratio 2.32 with the default vehicle, REFERENCE B5's fin roots x = +0.03 m
  and the CG 10 mm below the centre of buoyancy; B5's z_G = 5 mm gives 2.72, outside the spec, and the
  fins at the centre of buoyancy 2.31: see components/nrl/parameters.py). Each body is listed before
  its fins so that it steps first and holds the fin load of the start of each step (zero-order hold at
  0.01 s, 50 samples per stroke).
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
  - {name: speed_ratio, signal: flex.u, denominator: rigid.u, after: 40.0, ratio_between: [1.6, 2.4],
     description: "flexible/rigid forward speed once settled (spec 1.6-2.4, paper Fig. 6: about 2)"}
  - {name: rigid_speed_settled, signal: rigid.u, after: 40.0, mean_between: [0.10, 0.14],
     description: "rigid ribs: about 0.118 m/s (reference.open_loop_speed with the mean forces)"}
  - {name: flex_speed_settled, signal: flex.u, after: 40.0, mean_between: [0.25, 0.30],
     description: "flexible ribs: about 0.274 m/s"}
  - {name: pitch_stable_rigid, signal: rigid.theta, max_abs: 0.2, description: "open loop stable in pitch"}
  - {name: pitch_stable_flex, signal: flex.theta, max_abs: 0.2, description: "open loop stable in pitch"}
  - {name: no_sway_rigid, signal: rigid.v, max_abs: 1.0e-9, description: "symmetric flapping: no sway"}
  - {name: no_roll_flex, signal: flex.phi, max_abs: 1.0e-9, description: "symmetric flapping: no roll"}
plots:
  - {title: Forward speed, signals: [rigid.u, flex.u], ylabel: m/s}
  - {title: Depth, signals: [rigid.depth, flex.depth], ylabel: m}
  - {title: Pitch, signals: [rigid.theta, flex.theta], ylabel: rad}
  - {title: Rib deflection, signals: [rigid_fins.delta_left_latched, flex_fins.delta_left_latched], ylabel: "1"}
