name: vcuuv_turn
description: >
  A 180 degree heading change at cruise. The vehicle starts at its free-swimming cruise speed (hull.u0 =
  1.122 m/s, the steady speed of vcuuv_free_swimming), swims straight for 5 s, then the heading command steps
  from 0 to pi at t = 5 s (event on heading.psi_ref and turn.psi_ref; TurnMonitor measures from there). The heading controller bends the tail (a bias on
  the joint trajectory within the actuators' range) from the one-beat means of heading and yaw rate.
experiment: {start: 0.0, stop: 30.0, step: 0.002, record_interval: 0.01}
components:
  traj:    {fmu: TailTrajectory}
  hull:    {fmu: VcuuvHull, parameters: {u0: 1.122}}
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
  - name: position_error
    signal: plant.q[*]
    reference: heading.q_ref[*]
    after: 2.0
    max_abs_error: 0.01
    description: the documents' tracking spec on the biased reference, through the turn
  - name: velocity_error
    signal: plant.qd[*]
    reference: heading.qd_ref[*]
    after: 2.0
    mean_abs_error: 0.1
  - name: design_position_error
    signal: plant.q[*]
    reference: heading.q_ref[*]
    after: 2.0
    max_abs_error: 0.003
    required: false
  - name: joint_range
    signal: heading.q_ref[*]
    max_abs: 0.3
    description: the bias keeps every joint's reference within the actuators' range (0.3 rad)
  - name: turn_reached
    signal: turn.reached
    final: 1.0
    tolerance: 0.0
    description: the heading change reaches the commanded 180 degrees
  - name: heading_reached
    signal: heading.psi_avg
    reference: 3.141592653589793
    after: 27.0
    max_abs_error: 0.0349
    description: the beat-mean heading within 2 degrees of the command at the end
  - name: cruise_before_the_command
    signal: hull.u
    after: 3.0
    before: 5.0
    mean_between: [1.10, 1.145]
    description: >
      the speed at the command is the free-swimming cruise (1.122 m/s) within 2 % (the tail's 1 s start-up
      ramp costs about 1.6 %, recovered with the 12 s time constant of the surge)
  - name: time_to_180_vs_documents
    signal: turn.turn_time
    final: 10.0
    tolerance: 1.0
    required: false
    description: the documents' 180 degree turn in 10 s (+-1 s), measured from the command's step
  - name: radius_vs_documents
    signal: turn.radius
    final: 2.4384
    tolerance: 0.2438
    required: false
    description: the documents' 8 ft turn radius (+-10 %), circle fitted to the path from the command to 180 degrees
  - name: peak_yaw_rate_vs_documents
    signal: turn.peak_yaw_rate
    final: 1.309
    tolerance: 0.131
    required: false
    description: the documents' 75 deg/s peak yaw rate (+-10 %), instantaneous (with the recoil)
  - name: peak_mean_yaw_rate_vs_documents
    signal: turn.peak_mean_yaw_rate
    final: 1.309
    tolerance: 0.131
    required: false
    description: the same, one-beat mean yaw rate (the turn without the recoil's swing)
plots:
  - title: Path of O in the x-y plane (north up)
    signals: [hull.x]
    x: hull.y
    ylabel: north x [m]
    xlabel: east y [m]
    file: xy_path.png
  - title: Speed
    signals: [hull.u]
    ylabel: m/s
    file: speed.png
  - title: Heading, its beat mean and the command
    signals: [hull.psi, heading.psi_avg, heading.psi_ref]
    ylabel: deg
    scale: 57.29577951308232
    file: heading.png
  - title: Yaw rate and its beat mean
    signals: [hull.r, heading.r_avg]
    ylabel: deg/s
    scale: 57.29577951308232
    file: yaw_rate.png
  - title: Trailing-edge slope bias (command and filtered)
    signals: [heading.bias_command, heading.bias]
    ylabel: rad
    file: bias.png
  - title: Joint references (biased stroke)
    signals: ["heading.q_ref[*]"]
    ylabel: rad
    file: joint_references.png
