name: vcuuv_linear_vs_nonlinear
description: >
  Linear vs nonlinear rigid dynamics of the tail (the documents' "Linear vs. Nonlinear simulations"): two
  complete loops side by side, each plant (nonlinear H(q) with Coriolis / linear H(0) without) under a
  computed-torque controller with the matching model. Both track; the actuator torques they need differ by
  the Coriolis and configuration terms, which the documents put below 1 % of the load.
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  traj: {fmu: TailTrajectory}
  plant_nl: {fmu: TailPlant, parameters: {linear: false}}
  hydro_nl: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl_nl:  {fmu: TailController, parameters: {linear: false}, start: {U: {value: 8.0, unit: ft/s}}}
  plant_lin: {fmu: TailPlant, parameters: {linear: true}}
  hydro_lin: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl_lin:  {fmu: TailController, parameters: {linear: true}, start: {U: {value: 8.0, unit: ft/s}}}
connections:
  - traj.q[*] -> ctrl_nl.q_ref[*]
  - traj.qd[*] -> ctrl_nl.qd_ref[*]
  - traj.qdd[*] -> ctrl_nl.qdd_ref[*]
  - plant_nl.q[*] -> ctrl_nl.q[*]
  - plant_nl.qd[*] -> ctrl_nl.qd[*]
  - ctrl_nl.tau[*] -> plant_nl.tau[*]
  - plant_nl.q[*] -> hydro_nl.q[*]
  - plant_nl.qd[*] -> hydro_nl.qd[*]
  - plant_nl.qdd[*] -> hydro_nl.qdd[*]
  - hydro_nl.tau_hydro[*] -> plant_nl.tau_hydro[*]
  - hydro_nl.Lambda[*] -> plant_nl.Lambda[*]
  - traj.q[*] -> ctrl_lin.q_ref[*]
  - traj.qd[*] -> ctrl_lin.qd_ref[*]
  - traj.qdd[*] -> ctrl_lin.qdd_ref[*]
  - plant_lin.q[*] -> ctrl_lin.q[*]
  - plant_lin.qd[*] -> ctrl_lin.qd[*]
  - ctrl_lin.tau[*] -> plant_lin.tau[*]
  - plant_lin.q[*] -> hydro_lin.q[*]
  - plant_lin.qd[*] -> hydro_lin.qd[*]
  - plant_lin.qdd[*] -> hydro_lin.qdd[*]
  - hydro_lin.tau_hydro[*] -> plant_lin.tau_hydro[*]
  - hydro_lin.Lambda[*] -> plant_lin.Lambda[*]
record:
  - traj.q[*]
  - plant_nl.q[*]
  - plant_lin.q[*]
  - ctrl_nl.tau[*]
  - ctrl_lin.tau[*]
checks:
  - {name: nonlinear_tracks, signal: "plant_nl.q[*]", reference: "traj.q[*]", after: 2.0, max_abs_error: 0.01}
  - {name: linear_tracks, signal: "plant_lin.q[*]", reference: "traj.q[*]", after: 2.0, max_abs_error: 0.01}
  - name: torque_difference
    signal: ctrl_lin.tau[*]
    reference: ctrl_nl.tau[*]
    after: 2.0
    rms_error: 1.0
    description: RMS difference of the actuator torques [N.m], about 0.5 % of joint 1's RMS torque (amplitude 260 N.m)
plots:
  - title: Actuator torques, nonlinear vs linear rigid model
    signals:
      - ctrl_nl.tau[*]
      - ctrl_lin.tau[*]
    ylabel: N·m
