name: vcuuv_free_swimming
description: >
  The free-swimming VCUUV from rest: the tail beats the documents' nominal 1 Hz stroke (no heading control)
  and the vehicle accelerates until thrust equals drag. hull.u drives the hydrodynamics and the controller
  (nothing sets U); the hull's sway and yaw feed back into the tail (recoil).
experiment: {start: 0.0, stop: 90.0, step: 0.002, record_interval: 0.01}
components:
  traj:  {fmu: TailTrajectory}
  hull:  {fmu: VcuuvHull}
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
  - hydro.thrust
  - hydro.mean_thrust
  - hydro.mean_power
  - hydro.efficiency
  - plant.q[*]
  - traj.q[*]
  - plant.qd[*]
  - traj.qd[*]
  - ctrl.tau[*]
checks:
  - {name: position_error, signal: "plant.q[*]", reference: "traj.q[*]", after: 2.0, max_abs_error: 0.01}
