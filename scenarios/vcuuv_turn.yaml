name: vcuuv_turn
description: >
  A 180 degree heading change at cruise. The vehicle starts at its free-swimming cruise speed (hull.u0, the
  steady speed of vcuuv_free_swimming), swims straight for 5 s, then the heading command steps from 0 to pi
  at t = 5 s (event on heading.psi_ref and turn.psi_ref). The heading controller bends the tail (a bias on
  the joint trajectory within the actuators' range) from the one-beat means of heading and yaw rate.
experiment: {start: 0.0, stop: 30.0, step: 0.001, record_interval: 0.01}
components:
  traj:    {fmu: TailTrajectory}
  hull:    {fmu: VcuuvHull, parameters: {u0: 1.15}}
  heading: {fmu: HeadingController}
  plant:   {fmu: TailPlant}
  hydro:   {fmu: TailHydrodynamics}
  ctrl:    {fmu: TailController, parameters: {free_swimming: true}}
  turn:    {fmu: TurnMonitor}
connections:
  # the stroke, biased by the heading controller
  - traj.q[*] -> heading.q_traj[*]
  - traj.qd[*] -> heading.qd_traj[*]
  - traj.qdd[*] -> heading.qdd_traj[*]
  - heading.q_ref[*] -> ctrl.q_ref[*]
  - heading.qd_ref[*] -> ctrl.qd_ref[*]
  - heading.qdd_ref[*] -> ctrl.qdd_ref[*]
  - hull.psi -> heading.psi
  - hull.r -> heading.r
  # the turn's metrics
  - hull.psi -> turn.psi
  - hull.r -> turn.r
  - hull.x -> turn.x
  - hull.y -> turn.y
  - plant.q[*] -> ctrl.q[*]
  - plant.qd[*] -> ctrl.qd[*]
  - ctrl.tau[*] -> plant.tau[*]
  - plant.q[*] -> hydro.q[*]
  - plant.qd[*] -> hydro.qd[*]
  - plant.qdd[*] -> hydro.qdd[*]
  - hydro.tau_hydro[*] -> plant.tau_hydro[*]
  - hydro.Lambda[*] -> plant.Lambda[*]
  # U from the hull
  - hull.u -> hydro.U
  - hull.u -> ctrl.U
  # the hull's motion at the bridge (recoil)
  - hull.bridge_v -> hydro.base_v
  - hull.bridge_rate -> hydro.base_rate
  - hull.bridge_vd -> hydro.base_vd
  - hull.bridge_alpha -> hydro.base_alpha
  - hull.bridge_rate -> plant.base_rate
  - hull.bridge_alpha -> plant.base_alpha
  - hull.bridge_acc[*] -> plant.base_acc[*]
  - hull.bridge_v -> ctrl.base_v
  - hull.bridge_rate -> ctrl.base_rate
  # the tail carried by the hull
  - plant.tail_mass -> hull.tail_mass
  - plant.first_moment[*] -> hull.tail_first_moment[*]
  - plant.inertia -> hull.tail_inertia
  - plant.momentum[*] -> hull.tail_momentum[*]
  - plant.angular_momentum -> hull.tail_angular_momentum
  - hydro.impulse -> hull.tail_impulse
  - hydro.impulse_moment -> hull.tail_impulse_moment
  - hydro.strip_added_mass -> hull.tail_added_mass
  - hydro.strip_added_mass_moment -> hull.tail_added_mass_moment
  - hydro.strip_added_mass_inertia -> hull.tail_added_mass_inertia
  - hydro.bridge_force[*] -> hull.tail_force[*]
  - hydro.bridge_moment -> hull.tail_moment
events:
  - {time: 5.0, set: {heading.psi_ref: 3.141592653589793, turn.psi_ref: 3.141592653589793}}
record:
  - hull.u
  - hull.v
  - hull.r
  - hull.psi
  - hull.x
  - hull.y
  - hull.drag
  - heading.psi_ref
  - heading.psi_avg
  - heading.r_avg
  - heading.bias
  - heading.bias_command
  - heading.q_ref[*]
  - plant.q[*]
  - plant.qd[*]
  - heading.qd_ref[*]
  - ctrl.tau[*]
  - hydro.thrust
  - turn.heading_change
  - turn.turn_time
  - turn.reached
  - turn.peak_yaw_rate
  - turn.peak_mean_yaw_rate
  - turn.radius
checks:
  - {name: position_error, signal: "plant.q[*]", reference: "heading.q_ref[*]", after: 2.0, max_abs_error: 0.01}
