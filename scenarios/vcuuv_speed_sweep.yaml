name: vcuuv_speed_sweep
description: >
  Thrust, power and Froude efficiency of the tail over a sweep of forward speed: U steps through 0.5, 1.0,
  1.5, 2.0, 2.5 and 3.0 m/s every 4 s (events on the hydrodynamics' and the controller's U) while the tail
  tracks the 1 Hz reference trajectory. The checks compare the period-mean thrust in the last 2 s of each
  interval with the steady values tools/tail_report.py computes from the same physics (within 5 %), and
  require the efficiency to rise with speed as Lighthill's theory predicts.
experiment: {start: 0.0, stop: 24.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: 0.5}}
  ctrl:  {fmu: TailController, start: {U: 0.5}}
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
events:
  - {time: 4.0, set: {hydro.U: 1.0, ctrl.U: 1.0}}
  - {time: 8.0, set: {hydro.U: 1.5, ctrl.U: 1.5}}
  - {time: 12.0, set: {hydro.U: 2.0, ctrl.U: 2.0}}
  - {time: 16.0, set: {hydro.U: 2.5, ctrl.U: 2.5}}
  - {time: 20.0, set: {hydro.U: 3.0, ctrl.U: 3.0}}
record:
  - hydro.U
  - hydro.thrust
  - hydro.power
  - hydro.mean_thrust
  - hydro.mean_power
  - hydro.efficiency
  - plant.q[*]
  - traj.q[*]
checks:
  - {name: tracks, signal: "plant.q[*]", reference: "traj.q[*]", after: 2.0, max_abs_error: 0.01}
  - name: thrust_at_0.5
    signal: hydro.mean_thrust
    after: 2.0
    before: 3.999
    mean_between: [31.75, 35.09]
    description: mean thrust at U = 0.5 m/s (period means of the reference motion, tools/tail_report.py gives 33.42 N)
  - name: thrust_at_1.0
    signal: hydro.mean_thrust
    after: 6.0
    before: 7.999
    mean_between: [30.98, 34.24]
    description: mean thrust at U = 1.0 m/s (period means of the reference motion, tools/tail_report.py gives 32.61 N)
  - name: thrust_at_1.5
    signal: hydro.mean_thrust
    after: 10.0
    before: 11.999
    mean_between: [29.71, 32.83]
    description: mean thrust at U = 1.5 m/s (period means of the reference motion, tools/tail_report.py gives 31.27 N)
  - name: thrust_at_2.0
    signal: hydro.mean_thrust
    after: 14.0
    before: 15.999
    mean_between: [27.91, 30.85]
    description: mean thrust at U = 2.0 m/s (period means of the reference motion, tools/tail_report.py gives 29.38 N)
  - name: thrust_at_2.5
    signal: hydro.mean_thrust
    after: 18.0
    before: 19.999
    mean_between: [25.61, 28.31]
    description: mean thrust at U = 2.5 m/s (period means of the reference motion, tools/tail_report.py gives 26.96 N)
  - name: thrust_at_3.0
    signal: hydro.mean_thrust
    after: 22.0
    before: 23.999
    mean_between: [22.8, 25.2]
    description: mean thrust at U = 3.0 m/s (period means of the reference motion, tools/tail_report.py gives 24.0 N)
  - {name: efficiency_low_speed, signal: hydro.efficiency, after: 2.0, before: 3.999, mean_between: [0.50, 0.58]}
  - {name: efficiency_high_speed, signal: hydro.efficiency, after: 22.0, mean_between: [0.68, 0.74]}
plots:
  - title: Mean thrust [N] and power [W] vs time (U steps every 4 s)
    signals:
      - hydro.mean_thrust
      - hydro.mean_power
