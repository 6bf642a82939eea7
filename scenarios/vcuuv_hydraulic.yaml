name: vcuuv_hydraulic
description: >
  Nominal tracking (vcuuv_tracking: exact measurements, exact model, design gains K_P 3333, K_D 533) through
  HydraulicActuator: per joint a servovalve (90-degree phase point 100 Hz, orifice law), two oil chambers
  (bulk modulus 100 000 psi), a double-rod cylinder on a crank, leakage, an inner pressure loop; one
  pressure-compensated pump at 3000 psi with an accumulator. Cylinders, valves, pump and accumulator are
  sized for the reference motion's torques on joints 1-3 and the slides' 1000 in-lbf on the caudal joint.
  Checks on the true tracking error from t = 2 s, and the actuators' pressures, flows and power.
experiment: {start: 0.0, stop: 4.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  act:   {fmu: HydraulicActuator}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}}
connections:
  - traj.q[*] -> ctrl.q_ref[*]
  - traj.qd[*] -> ctrl.qd_ref[*]
  - traj.qdd[*] -> ctrl.qdd_ref[*]
  - plant.q[*] -> ctrl.q[*]
  - plant.qd[*] -> ctrl.qd[*]
  - ctrl.tau[*] -> act.tau_cmd[*]
  - plant.q[*] -> act.q[*]
  - plant.qd[*] -> act.qd[*]
  - act.tau[*] -> plant.tau[*]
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
  - act.tau[*]
  - act.p_load[*]
  - act.p_a[*]
  - act.p_b[*]
  - act.flow[*]
  - act.spool[*]
  - act.p_supply
  - act.pump_flow
  - act.power
  - act.flow_limit[*]
  - plant.actuator_power
  - hydro.mean_power
  - hydro.mean_thrust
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
plots:
  - title: Caudal cylinder chamber pressures and supply pressure [MPa]
    signals: ['act.p_a[4]', 'act.p_b[4]', act.p_supply]
    ylabel: MPa
    scale: 1.0e-6
    file: caudal_pressures.png
  - title: Load flow through each valve [L/min]
    signals: ['act.flow[*]']
    ylabel: L/min
    scale: 60000.0
    file: valve_flows.png
  - title: Torque command vs delivered torque [N·m]
    signals: ['ctrl.tau[*]', 'act.tau[*]']
    ylabel: N·m
    file: torques.png
  - title: Hydraulic input power vs mechanical power at the joints [W]
    signals: [act.power, plant.actuator_power]
    ylabel: W
    file: power.png
