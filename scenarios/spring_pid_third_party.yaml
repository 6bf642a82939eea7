name: spring_pid_third_party
description: >
  The spring_pid loop with its controller replaced by a third-party FMU: PositionPid, an FMI 2.0
  co-simulation FMU written in C (tools/c_fmus/PositionPid, built by tools/build_c_fmus.py into
  build/fixtures/) that works in millimetres, names its variables measurement/reference/force and has no
  FMU state support. The master converts plant.x [m] to measurement [mm] from the FMUs' unit definitions;
  the gains are given in PidController's units and converted to the FMU's (N/m -> N/mm). It runs the same
  algorithm as PidController, so the results match spring_pid to round-off (tests/interop/test_third_party.py).
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, c: 0.5, k: 4.0}}
  ctrl:
    fmu: ../build/fixtures/PositionPid.fmu
    refresh_outputs: true    # its force is computed from the current inputs on demand (PositionPid.c)
    parameters:
      Kp: {value: 40.0, unit: N/m}
      Ki: {value: 30.0, unit: N/m.s}
      Kd: {value: 8.0, unit: N.s/m}
      Tf: 0.01
      F_min: -50.0
      F_max: 50.0
connections:
  - plant.x -> ctrl.measurement
  - ctrl.force -> plant.F
record: [plant.x, plant.v, ctrl.force, ctrl.reference]
events:
  - {time: 1.0, set: {ctrl.reference: {value: 0.5, unit: m}}}
checks:
  - {name: settles, signal: plant.x, after: 8.0, reference: 0.5, max_abs_error: 0.005}
  - {name: overshoot, signal: plant.x, after: 1.0, reference: 0.5, initial: 0.0, overshoot: 0.25}
  - {name: effort, signal: ctrl.force, max_abs: 50.0}
