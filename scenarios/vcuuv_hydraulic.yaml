name: vcuuv_hydraulic
description: >
  Nominal tracking (vcuuv_tracking: exact measurements, exact model, design gains K_P 3333, K_D 533) through
  HydraulicActuator: per joint a servovalve (90-degree phase point 370 Hz, by Moog's selection rule: 3 x the
  tail's highest hydraulic mode; orifice law), two oil chambers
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
  - ctrl.tau_p[*]
  - ctrl.tau_d[*]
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
  - name: chamber_a_below_supply
    signal: act.p_a[*]
    after: 2.0
    max: 20684271.88
    description: chamber 1 of every cylinder below the 3000 psi supply (20.68 MPa); no relief valve needed
  - name: chamber_b_below_supply
    signal: act.p_b[*]
    after: 2.0
    max: 20684271.88
    description: chamber 2 of every cylinder below the 3000 psi supply (20.68 MPa)
  - name: chamber_a_no_cavitation
    signal: act.p_a[*]
    after: 2.0
    min: 0.0
    description: chamber 1 above the return pressure (gauge 0)
  - name: chamber_b_no_cavitation
    signal: act.p_b[*]
    after: 2.0
    min: 0.0
    description: chamber 2 above the return pressure (gauge 0)
  - name: supply_holds
    signal: act.p_supply
    after: 2.0
    min: 18615844.69
    description: >
      the accumulator keeps the supply above 0.9 P_s (18.62 MPa), the lowest working pressure it was sized for,
      while the pump (1.1 x the mean demand) saturates at the flow peaks
  - name: spool_within_stroke
    signal: act.spool[*]
    after: 2.0
    max_abs: 1.0
    required: false
    description: valve opening |x| <= 1 (a valve at 1 is at its flow limit for the load pressure it sees)
  - name: hydraulic_efficiency
    signal: plant.actuator_power
    denominator: act.power
    after: 2.0
    ratio_between: [0.0, 1.0]
    description: >
      mean mechanical power at the joints (about 98 W) over the mean hydraulic input power P_sup x pump flow:
      energy conservation bounds it by 1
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
