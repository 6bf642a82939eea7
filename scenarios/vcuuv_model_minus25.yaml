name: vcuuv_model_minus25
description: >
  Nominal tracking with a -25 % model error in the controller (model_error 0.75: every mass, inertia and the
  density of its model times 0.75), the plant unchanged. Checks on the true tracking error from t = 2 s.
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}, parameters: {model_error: 0.75}}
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
  - name: position_error
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.01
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
  - name: mean_thrust
    signal: hydro.mean_thrust
    after: 3.0
    mean_between: [27.01422, 27.55996]
    description: >-
      Lighthill's closed form of the reference trajectory, T = 1/2 m(L) <h_t^2 - U^2 h_x^2> = 27.28709 N
      (components/tail/elongated_body.py, tools/tail_closed_form.py), within 0.01 relative. Measured
      -7.2e-03: the -25 % model makes the tail swing narrower (max error 4.0e-3 rad);
      rms h_t and h_x at the trailing edge -5.3e-3 and -1.2e-2 of the reference's.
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
