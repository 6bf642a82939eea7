name: vcuuv_noise
description: >
  Nominal tracking (vcuuv_tracking) with the controller reading a JointSensor instead of the true state:
  12-bit angle converters over +-0.3 rad with uniform noise of up to 20 quantisation levels (about +-0.003 rad),
  rate sensors of their own (12 bits over +-4 rad/s, 10 levels; estimates), seed 1. Documents: "reject noise to
  20 quantization levels". Checks on the true tracking error (plant minus trajectory) from t = 2 s.
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}}
  sensor: {fmu: JointSensor, parameters: {seed: 1}}
connections:
  - traj.q[*] -> ctrl.q_ref[*]
  - traj.qd[*] -> ctrl.qd_ref[*]
  - traj.qdd[*] -> ctrl.qdd_ref[*]
  - plant.q[*] -> sensor.q_true[*]
  - plant.qd[*] -> sensor.qd_true[*]
  - sensor.q[*] -> ctrl.q[*]
  - sensor.qd[*] -> ctrl.qd[*]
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
  - sensor.q[*]
  - sensor.qd[*]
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
    mean_between: [27.18886, 27.38532]
    description: >-
      Lighthill's closed form of the reference trajectory, T = 1/2 m(L) <h_t^2 - U^2 h_x^2> = 27.28709 N
      (components/tail/elongated_body.py, tools/tail_closed_form.py), within 0.0036 relative: |mean| + 4 sd
      of T/closed form - 1 over sensor seeds 1-8 (mean +7.50e-04, sd 7.02e-04; `biouuv sweep
      scenarios/vcuuv_noise.yaml --param sensor.seed=1:8:8`), the spread that the tracking error from the sensor noise
      gives the thrust.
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
