name: spring_pid_actuator
description: >
  The spring_pid loop with a third-party-style actuator in the force path: FirstOrderLag, an FMI 2.0
  co-simulation FMU written in C (tools/c_fmus/FirstOrderLag, built by tools/build_c_fmus.py into
  build/fixtures/). Shows a non-Python FMU mixed with pythonfmu FMUs; tests compare it with the
  monolithic solution (components/demo/reference.py). The step, 0.2 ms = T/100 of the actuator, keeps
  even the Jacobi coupling (a one-step delay through the controller) within 1e-3 of the amplitude of the
  monolithic solution (measured by tests/test_cosim_accuracy.py; at 1 ms Jacobi is 4e-3 off).
experiment: {start: 0.0, stop: 10.0, step: 0.0002}
components:
  plant:    {fmu: MassSpringDamper, parameters: {m: 1.0, c: 0.5, k: 4.0}}
  ctrl:     {fmu: PidController, parameters: {kp: 40.0, ki: 30.0, kd: 8.0, tf: 0.01, u_min: -50, u_max: 50}}
  actuator: {fmu: ../build/fixtures/FirstOrderLag.fmu, parameters: {T: 0.02, K: 1.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> actuator.u
  - actuator.y -> plant.F
record: [plant.x, plant.v, ctrl.u, actuator.y, ctrl.setpoint]
events:
  - {time: 1.0, set: {ctrl.setpoint: 0.5}}
checks:
  - {name: settles, signal: plant.x, after: 8.0, reference: 0.5, max_abs_error: 0.005}
  - {name: overshoot, signal: plant.x, after: 1.0, reference: 0.5, initial: 0.0, overshoot: 0.3}
  - {name: actuator_follows, signal: actuator.y, reference: ctrl.u, after: 5.0, max_abs_error: 0.05}
