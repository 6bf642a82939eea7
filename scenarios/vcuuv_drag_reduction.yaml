name: vcuuv_drag_reduction
description: >
  The free-swimming run of vcuuv_free_swimming with the swimming drag reduction switched on: RoboTuna's
  "dead-body resistance decreases from swimming motion (70 %)" as hull.drag_reduction = 0.7, so the
  swimming vehicle's resistance is 0.3 of the dead body's. From rest the speed settles with a time constant
  of about 25 s, so the run from rest takes 200 s (biouuv run scenarios/vcuuv_drag_reduction.yaml
  --set hull.u0=0 --stop-time 200: 1.870 m/s at 190-200 s); to keep CI short this scenario starts at that
  speed, hull.u0 = 1.87 m/s, with the tail at rest, and shows 60 s of the equilibrium. README "VCUUV free
  swimming" compares the steady speed with vcuuv_free_swimming's.
experiment: {start: 0.0, stop: 60.0, step: 0.002, record_interval: 0.01}
components:
  traj:  {fmu: TailTrajectory}
  hull:  {fmu: VcuuvHull, parameters: {drag_reduction: 0.7, u0: 1.87}}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics}
  ctrl:  {fmu: TailController, parameters: {free_swimming: true}}
connections:
  - traj.q[*] -> ctrl.q_ref[*]
  - traj.qd[*] -> ctrl.qd_ref[*]
  - traj.qdd[*] -> ctrl.qdd_ref[*]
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
record:
  - hull.u
  - hull.v
  - hull.r
  - hull.psi
  - hull.x
  - hull.y
  - hull.drag
  - hull.propulsion
  - hydro.thrust
  - hydro.mean_thrust
  - hydro.mean_power
  - plant.q[*]
  - traj.q[*]
  - plant.qd[*]
  - traj.qd[*]
  - ctrl.tau[*]
checks:
  - name: position_error
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.01
    description: the documents' tracking spec, the tail started on a hull at 1.87 m/s (U from hull.u)
  - name: velocity_error
    signal: plant.qd[*]
    reference: traj.qd[*]
    after: 2.0
    mean_abs_error: 0.1
  - name: design_position_error
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.003
    required: false
  - name: design_velocity_error
    signal: plant.qd[*]
    reference: traj.qd[*]
    after: 2.0
    mean_abs_error: 0.019
    required: false
  - name: thrust_equals_drag
    signal: hull.propulsion
    denominator: hull.drag
    after: 50.0
    ratio_between: [0.99, 1.01]
    description: >
      at the steady speed the propulsion (the tail's thrust plus the recoil's surge term r p_y) equals the drag
      (period means over the last 10 s)
  - name: lighthill_thrust_over_drag
    signal: hydro.thrust
    denominator: hull.drag
    after: 50.0
    ratio_between: [1.0, 1.1]
    required: false
    description: Lighthill's thrust in the recoiling hull's frame, beside the drag (the difference is r p_y)
  - name: straight_course
    signal: hull.r
    after: 10.0
    mean_between: [-5.0e-5, 5.0e-5]
    description: >
      the symmetric stroke sheds no mean side force: no mean yaw rate once started (the start-up ramp's
      asymmetry leaves a fixed heading offset, 0.08 deg from rest)
  - name: speed_vs_design_8ft_s
    signal: hull.u
    after: 50.0
    mean_between: [2.3165, 2.5603]
    required: false
    description: the documents' design speed 8 ft/s (2.438 m/s) +-5 %
  - name: speed_vs_measured_4.8ft_s
    signal: hull.u
    after: 50.0
    mean_between: [1.3899, 1.5362]
    required: false
    description: the documents' measured speed 4.8 ft/s (1.463 m/s) +-5 %
plots:
  - title: Path of O in the x-y plane (north up)
    signals: [hull.x]
    x: hull.y
    ylabel: north x [m]
    xlabel: east y [m]
    file: xy_path.png
  - title: Speed build-up
    signals: [hull.u]
    ylabel: m/s
    file: speed.png
  - title: Thrust (Lighthill, period mean), propulsion and drag
    signals: [hydro.mean_thrust, hull.propulsion, hull.drag]
    ylabel: N
    file: thrust_drag.png
  - title: Heading (recoil at the tail-beat frequency)
    signals: [hull.psi]
    ylabel: deg
    scale: 57.29577951308232
    file: heading.png
  - title: Yaw rate
    signals: [hull.r]
    ylabel: deg/s
    scale: 57.29577951308232
    file: yaw_rate.png
  - title: Joint angles 1 and 4 (caudal), plant and trajectory
    signals: ["plant.q[1]", "plant.q[4]", "traj.q[1]", "traj.q[4]"]
    ylabel: rad
    file: joint_angles.png
