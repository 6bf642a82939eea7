name: vcuuv_loose_gains_minus25
description: >
  The design that misses the spec, kept as evidence for the choice of gains: the Bryson limits set to the
  documents' looser specification (e_max 0.01 rad, ed_max 0.1 rad/s: K_P = 1000, K_D = 110) instead of the
  design spec (0.003 rad, 0.019 rad/s: K_P = 3333, K_D = 533), at -25 % model error. The caudal joint then
  misses the 0.01 rad position spec (REFERENCE A3 estimates about 0.017 rad). The checks state what this design
  achieves; the required-spec check is reported, not required. vcuuv_model_minus25 is the design that meets it.
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}, parameters: {model_error: 0.75, e_max: 0.01, ed_max: 0.1}}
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
record:
  - plant.q[*]
  - plant.qd[*]
  - traj.q[*]
  - traj.qd[*]
  - ctrl.tau[*]
  - ctrl.e[*]
  - ctrl.ed[*]
  - ctrl.tau_p[*]
  - ctrl.tau_d[*]
  - ctrl.tau_ff[*]
  - hydro.thrust
  - hydro.power
  - hydro.mean_thrust
  - hydro.mean_power
  - hydro.efficiency
  - hydro.tau_amplitude[*]
checks:
  - name: position_error_achieved
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.02
    description: what the loose design achieves at -25 % model error
  - name: position_spec
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.01
    required: false
    description: the documents' 0.01 rad spec, missed at the caudal joint by this design
  - name: velocity_error
    signal: plant.qd[*]
    reference: traj.qd[*]
    after: 2.0
    mean_abs_error: 0.1
plots:
  - title: Joint torques
    signals:
      - ctrl.tau[*]
    ylabel: in·lbf
    scale: 8.850745791327183
    file: torques_inlbf.png
  - title: Position error seen by the controller (q_ref - q measured)
    signals:
      - ctrl.e[*]
    ylabel: rad
    file: position_error.png
  - title: Velocity error seen by the controller
    signals:
      - ctrl.ed[*]
    ylabel: rad/s
    file: velocity_error.png
  - title: Proportional control effort
    signals:
      - ctrl.tau_p[*]
    ylabel: N·m
    file: proportional_effort.png
  - title: Derivative control effort
    signals:
      - ctrl.tau_d[*]
    ylabel: N·m
    file: derivative_effort.png
