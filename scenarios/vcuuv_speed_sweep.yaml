name: vcuuv_speed_sweep
description: >
  Thrust, power and Froude efficiency of the tail over a sweep of forward speed: U steps through 0.5, 1.0,
  1.5, 2.0, 2.5 and 3.0 m/s every 4 s (events on the hydrodynamics' and the controller's U) while the tail
  tracks the 1 Hz reference trajectory. The checks compare the period means in the last 2 s of each interval
  with Lighthill's elongated-body closed form of the reference trajectory (components/tail/elongated_body.py,
  tools/tail_closed_form.py), which knows only the trailing edge's kinematics: T = A - B U^2 with
  A = 1/2 m(L) <h_t^2> = 33.690 N and B = 1/2 m(L) <h_x^2> = 1.0770 kg/m, and eta = T U / (U m(L) <w h_t>).
  The thrust bands are ±1e-4 (relative): the plant's motion is 1.6-2.1e-5 larger in amplitude than the
  reference (max error 4e-6 rad), which the thrust, quadratic in it, doubles (measured +4.1e-5 to +4.3e-5 at
  every speed). The efficiency is a ratio in which that amplitude error cancels (measured within 6.2e-7): its
  bands are ±2e-6, and its power comes from the joint loads (a body integral with the corner forces at the
  joints), not from the trailing edge, so they check the two routes agree.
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
  - {name: tracks, signal: "plant.q[*]", reference: "traj.q[*]", after: 2.0, max_abs_error: 0.01,
     description: "the documents' 0.01 rad spec, a requirement (measured 4.1e-6 rad; the thrust bands below bound the stroke's amplitude to about 5e-5)"}
  - name: thrust_at_0.5
    signal: hydro.mean_thrust
    after: 2.0
    before: 3.999
    mean_between: [33.41789, 33.42457]
    description: Lighthill closed form at U = 0.5 m/s, 33.42123 N (1e-4 relative)
  - name: thrust_at_1.0
    signal: hydro.mean_thrust
    after: 6.0
    before: 7.999
    mean_between: [32.61025, 32.61677]
    description: Lighthill closed form at U = 1.0 m/s, 32.61351 N (1e-4 relative)
  - name: thrust_at_1.5
    signal: hydro.mean_thrust
    after: 10.0
    before: 11.999
    mean_between: [31.26418, 31.27044]
    description: Lighthill closed form at U = 1.5 m/s, 31.26731 N (1e-4 relative)
  - name: thrust_at_2.0
    signal: hydro.mean_thrust
    after: 14.0
    before: 15.999
    mean_between: [29.37969, 29.38557]
    description: Lighthill closed form at U = 2.0 m/s, 29.38263 N (1e-4 relative)
  - name: thrust_at_2.5
    signal: hydro.mean_thrust
    after: 18.0
    before: 19.999
    mean_between: [26.95678, 26.96217]
    description: Lighthill closed form at U = 2.5 m/s, 26.95947 N (1e-4 relative)
  - name: thrust_at_3.0
    signal: hydro.mean_thrust
    after: 22.0
    before: 23.999
    mean_between: [23.99543, 24.00023]
    description: Lighthill closed form at U = 3.0 m/s, 23.99783 N (1e-4 relative)
  - name: efficiency_at_0.5
    signal: hydro.efficiency
    after: 2.0
    before: 3.999
    mean_between: [0.54096107, 0.54096323]
    description: Lighthill closed form T U / P at U = 0.5 m/s, 0.5409622 (2e-6 relative)
  - name: efficiency_at_1.0
    signal: hydro.efficiency
    after: 6.0
    before: 7.999
    mean_between: [0.58050424, 0.58050656]
    description: Lighthill closed form T U / P at U = 1.0 m/s, 0.5805054 (2e-6 relative)
  - name: efficiency_at_1.5
    signal: hydro.efficiency
    after: 10.0
    before: 11.999
    mean_between: [0.61815724, 0.61815972]
    description: Lighthill closed form T U / P at U = 1.5 m/s, 0.6181585 (2e-6 relative)
  - name: efficiency_at_2.0
    signal: hydro.efficiency
    after: 14.0
    before: 15.999
    mean_between: [0.65321416, 0.65321677]
    description: Lighthill closed form T U / P at U = 2.0 m/s, 0.6532155 (2e-6 relative)
  - name: efficiency_at_2.5
    signal: hydro.efficiency
    after: 18.0
    before: 19.999
    mean_between: [0.68456754, 0.68457028]
    description: Lighthill closed form T U / P at U = 2.5 m/s, 0.6845689 (2e-6 relative)
  - name: efficiency_at_3.0
    signal: hydro.efficiency
    after: 22.0
    before: 23.999
    mean_between: [0.71037562, 0.71037847]
    description: Lighthill closed form T U / P at U = 3.0 m/s, 0.7103770 (2e-6 relative)
plots:
  - title: Mean thrust [N] and power [W] vs time (U steps every 4 s)
    signals:
      - hydro.mean_thrust
      - hydro.mean_power
