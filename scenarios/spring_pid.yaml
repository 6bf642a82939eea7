name: spring_pid
description: >
  Mass-spring-damper held at a set point by a PID controller (the platform's proof). The set point
  steps from 0 to 0.5 m at t = 1 s; the PID (kp 40 N/m, ki 30 N/(m.s), kd 8 N.s/m) settles it.
experiment: {start: 0.0, stop: 10.0, step: 0.001, algorithm: gauss-seidel}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, c: 0.5, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 40.0, ki: 30.0, kd: 8.0, tf: 0.01, u_min: -50, u_max: 50}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, plant.v, ctrl.u, ctrl.setpoint]
events:
  - {time: 1.0, set: {ctrl.setpoint: 0.5}}
checks:
  - {name: settles, signal: plant.x, after: 8.0, reference: 0.5, max_abs_error: 0.005}
  - {name: overshoot, signal: plant.x, after: 1.0, reference: 0.5, initial: 0.0, overshoot: 0.25}
  - {name: effort, signal: ctrl.u, max_abs: 50.0}
