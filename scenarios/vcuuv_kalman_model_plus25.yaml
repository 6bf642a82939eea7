name: vcuuv_kalman_model_plus25
description: >
  +25 % model error (model_error 1.25) in the controller and in the JointKalmanFilter (the controller's wrong model); sensor noise on (seed 1). Checks on the true state from t = 2 s, the design spec required.
experiment: {start: 0.0, stop: 5.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  sensor: {fmu: JointSensor, parameters: {seed: 1}}
  kf:    {fmu: JointKalmanFilter, start: {U: {value: 8.0, unit: ft/s}}, parameters: {model_error: 1.25}}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}, parameters: {model_error: 1.25}}
connections:
  - traj.q[*] -> ctrl.q_ref[*]
  - traj.qd[*] -> ctrl.qd_ref[*]
  - traj.qdd[*] -> ctrl.qdd_ref[*]
  - plant.q[*] -> sensor.q_true[*]
  - plant.qd[*] -> sensor.qd_true[*]
  - sensor.q[*] -> kf.q_meas[*]
  - sensor.qd[*] -> kf.qd_meas[*]
  - ctrl.tau[*] -> kf.tau[*]
  - kf.q[*] -> ctrl.q[*]
  - kf.qd[*] -> ctrl.qd[*]
  - kf.tau_dist[*] -> ctrl.tau_dist[*]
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
  - sensor.q[*]
  - sensor.qd[*]
  - kf.q[*]
  - kf.qd[*]
  - kf.tau_dist[*]
  - kf.sigma_q[*]
  - kf.sigma_qd[*]
  - kf.sigma_dist[*]
  - kf.nis
  - ctrl.tau[*]
  - ctrl.tau_p[*]
  - ctrl.tau_d[*]
  - hydro.mean_thrust
checks:
  - name: design_position_error
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.003
    description: design spec on the true state, max |q - q_ref| from 2 s (0.3 rad caudal max x 1 %)
  - name: design_velocity_error
    signal: plant.qd[*]
    reference: traj.qd[*]
    after: 2.0
    mean_abs_error: 0.019
    description: design spec on the true state, mean |qd - qd_ref| from 2 s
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
  - name: rate_estimate_beats_the_sensor
    signal: kf.qd[*]
    reference: plant.qd[*]
    after: 2.0
    mean_abs_error: 0.00977
    required: false
    description: >
      mean |estimated - true rate| below the raw rate sensor's own mean error, N*Delta/2 = 10 x 1.953e-3 / 2
      = 0.00977 rad/s (uniform noise of +-10 levels);
      with the controller's wrong model the estimate of joint 1 lags and can miss it
  - name: mean_thrust
    signal: hydro.mean_thrust
    after: 3.0
    mean_between: [26.87778, 27.69640]
    description: >-
      Lighthill's closed form of the reference trajectory, T = 1/2 m(L) <h_t^2 - U^2 h_x^2> = 27.28709 N
      (components/tail/elongated_body.py, tools/tail_closed_form.py), within 0.015 relative: |mean| + 4 sd
      of T/closed form - 1 over sensor seeds 1-8 (mean -5.77e-03, sd 2.06e-03; re-measured with the native twins, `biouuv sweep --native
      scenarios/vcuuv_kalman_model_plus25.yaml --param sensor.seed=1:8:8`), the spread that the tracking error from the +25 % model behind the filter
      gives the thrust.
plots:
  - title: Caudal joint angle - true, measured (quantised, noisy), estimated
    signals: ['plant.q[4]', 'sensor.q[4]', 'kf.q[4]']
    ylabel: rad
    file: caudal_angle_estimate.png
  - title: Caudal joint rate - true, measured, estimated
    signals: ['plant.qd[4]', 'sensor.qd[4]', 'kf.qd[4]']
    ylabel: rad/s
    file: caudal_rate_estimate.png
  - title: Estimated unknown joint loads (tau_dist)
    signals: ['kf.tau_dist[*]']
    ylabel: N·m
    file: load_estimate.png
  - title: Joint torques
    signals: ['ctrl.tau[*]']
    ylabel: in·lbf
    scale: 8.850745791327183
    file: torques_inlbf.png
