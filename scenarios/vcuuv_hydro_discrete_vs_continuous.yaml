name: vcuuv_hydro_discrete_vs_continuous
description: >
  Discrete linkage vs continuous Lighthill hydrodynamics (the documents' comparison). The tail tracks the
  reference trajectory (as in vcuuv_tracking) and TailHydrodynamics gives the discrete model's total joint
  loads (added mass included); SpineWaveLoads integrates the continuous model on the spine wave
  y = (c1 x + c2 x^2) sin(kx - wt) (c1, c2 estimates). Torque amplitudes side by side. The documents report
  the discrete model about 30 % higher; with the estimated parameters we measure about 1.7 (REFERENCE A2
  anticipated this from a quick fit) - the checks state what the model gives, the README discusses it.
experiment: {start: 0.0, stop: 10.0, step: 0.001}
components:
  traj:  {fmu: TailTrajectory}
  plant: {fmu: TailPlant}
  hydro: {fmu: TailHydrodynamics, start: {U: {value: 8.0, unit: ft/s}}}
  ctrl:  {fmu: TailController, start: {U: {value: 8.0, unit: ft/s}}}
  wave:  {fmu: SpineWaveLoads, start: {U: {value: 8.0, unit: ft/s}}}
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
record:
  - plant.q[*]
  - traj.q[*]
  - hydro.tau_total[*]
  - hydro.tau_amplitude[*]
  - wave.tau[*]
  - wave.tau_amplitude[*]
checks:
  - name: tracks
    signal: plant.q[*]
    reference: traj.q[*]
    after: 2.0
    max_abs_error: 0.01
  - name: discrete_over_continuous[1]
    signal: hydro.tau_amplitude[1]
    denominator: wave.tau_amplitude[1]
    after: 3.0
    ratio_between: [1.5, 2.0]
    description: discrete/continuous torque amplitude, joint 1 (documents about 1.3; measured about 1.7)
  - name: discrete_over_continuous[2]
    signal: hydro.tau_amplitude[2]
    denominator: wave.tau_amplitude[2]
    after: 3.0
    ratio_between: [1.5, 2.0]
    description: discrete/continuous torque amplitude, joint 2 (documents about 1.3; measured about 1.7)
  - name: discrete_over_continuous[3]
    signal: hydro.tau_amplitude[3]
    denominator: wave.tau_amplitude[3]
    after: 3.0
    ratio_between: [1.5, 2.0]
    description: discrete/continuous torque amplitude, joint 3 (documents about 1.3; measured about 1.7)
  - name: discrete_over_continuous[4]
    signal: hydro.tau_amplitude[4]
    denominator: wave.tau_amplitude[4]
    after: 3.0
    ratio_between: [1.5, 2.0]
    description: discrete/continuous torque amplitude, joint 4 (documents about 1.3; measured about 1.7)
plots:
  - title: Hydrodynamic joint torque amplitudes, discrete (hydro) vs continuous (wave)
    signals:
      - hydro.tau_amplitude[*]
      - wave.tau_amplitude[*]
    ylabel: in·lbf
    scale: 8.850745791327183
    file: amplitudes_inlbf.png
