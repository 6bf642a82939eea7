name: nrl_fin_force_modes
description: >
  NRL pectoral-fin UUV, open loop with the three fin-force modes side by side (paper Fig. 8): the
  full one-stroke force time histories (the bundled synthetic CSV, mean + two harmonics), mean +
  sinusoid, and the per-stroke mean alone; same rib deflection delta = 0.6, from rest, dive-plane body,
  identified vehicle. The 0.5 s stroke is far faster than the vehicle, so the responses nearly coincide:
  the ripple is a few cm/s in speed (the identified thrust scale k_T = 4 makes the thrust ripple four times
  REFERENCE B5's) and the start-up of the pitch ripple leaves a couple of centimetres in depth. Bodies step
  before their fins (zero-order hold of the fin load at 0.01 s).
experiment: {start: 0.0, stop: 40.0, step: 0.01, record_interval: 0.02}
components:
  hist:      {fmu: VehicleBody, parameters: {parameter_set: identified, mode: dive_plane}}
  hist_fins: {fmu: PectoralFin, parameters: {parameter_set: identified, mode: time_history}, start: {delta_left: 0.6, delta_right: 0.6}}
  sine:      {fmu: VehicleBody, parameters: {parameter_set: identified, mode: dive_plane}}
  sine_fins: {fmu: PectoralFin, parameters: {parameter_set: identified, mode: mean_sinusoid}, start: {delta_left: 0.6, delta_right: 0.6}}
  mean:      {fmu: VehicleBody, parameters: {parameter_set: identified, mode: dive_plane}}
  mean_fins: {fmu: PectoralFin, parameters: {parameter_set: identified, mode: mean}, start: {delta_left: 0.6, delta_right: 0.6}}
connections:
  - hist_fins.tau[1] -> hist.tau[1]
  - hist_fins.tau[3] -> hist.tau[3]
  - hist_fins.tau[5] -> hist.tau[5]
  - sine_fins.tau[1] -> sine.tau[1]
  - sine_fins.tau[3] -> sine.tau[3]
  - sine_fins.tau[5] -> sine.tau[5]
  - mean_fins.tau[1] -> mean.tau[1]
  - mean_fins.tau[3] -> mean.tau[3]
  - mean_fins.tau[5] -> mean.tau[5]
record: [hist.depth, hist.theta, hist.u, hist_fins.delta_left_latched, hist_fins.thrust, hist_fins.lift,
         sine.depth, sine.theta, sine.u, sine_fins.delta_left_latched, sine_fins.thrust, sine_fins.lift,
         mean.depth, mean.theta, mean.u, mean_fins.delta_left_latched, mean_fins.thrust, mean_fins.lift]
checks:
  # speed: the thrust ripple on the surge inertia m + A11 = 2.197 kg, integrated without damping (the drag's time
  # constant is seconds, the stroke 0.5 s), gives a velocity ripple of amplitude a = 0.0330 m/s for the
  # sinusoid (k_T p2p_T(0.6) / 2 = 0.912 N over 2.197 kg x 4 pi rad/s) and half-p2p 0.0311 m/s for the time
  # history (its one-stroke table integrated); limits 1.1 a (measured 0.0336 / 0.0315 after 10 s). Started from
  # rest, the ripple carries an offset that the drag takes out: at most the ripple's p2p, 2 a = 0.0661 and
  # 0.0623 m/s (measured 0.0643 / 0.0566 from the start)
  - {name: speed_history_vs_mean, signal: hist.u, reference: mean.u, after: 10.0, max_abs_error: 0.0342}
  - {name: speed_sinusoid_vs_mean, signal: sine.u, reference: mean.u, after: 10.0, max_abs_error: 0.0363}
  - {name: speed_startup_history, signal: hist.u, reference: mean.u, max_abs_error: 0.0623}
  - {name: speed_startup_sinusoid, signal: sine.u, reference: mean.u, max_abs_error: 0.0661}
  # depth and pitch: the start-up offset of the pitch ripple, times the forward speed, moves the depth. The
  # monolithic reference (reference.simulate, solve_ivp at rtol 1e-8, stroke by stroke) gives 26.0 / 27.9 mm and
  # 14.1 / 14.2 mrad (sinusoid / history against mean); the FMUs within 10 % of it (measured 25.9 / 28.5 mm,
  # 14.1 / 14.5 mrad)
  - {name: depth_history_vs_mean, signal: hist.depth, reference: mean.depth, max_abs_error: 0.0307}
  - {name: depth_sinusoid_vs_mean, signal: sine.depth, reference: mean.depth, max_abs_error: 0.0286}
  - {name: pitch_history_vs_mean, signal: hist.theta, reference: mean.theta, max_abs_error: 0.0156}
  - {name: pitch_sinusoid_vs_mean, signal: sine.theta, reference: mean.theta, max_abs_error: 0.0155}
  # the mean speed is the same to second order in the ripple: (a / u)^2 / 2 = (0.033 / 0.427)^2 / 2 = 0.3 % at the
  # 0.427 m/s it reaches (measured 0.06 % / 0.08 %)
  - {name: mean_speed_history, signal: hist.u, denominator: mean.u, after: 20.0, ratio_between: [0.997, 1.003]}
  - {name: mean_speed_sinusoid, signal: sine.u, denominator: mean.u, after: 20.0, ratio_between: [0.997, 1.003]}
plots:
  - {title: Forward speed, signals: [hist.u, sine.u, mean.u], ylabel: m/s}
  - {title: Depth, signals: [hist.depth, sine.depth, mean.depth], ylabel: m}
  - {title: Pitch, signals: [hist.theta, sine.theta, mean.theta], ylabel: rad}
  - {title: Fin thrust, signals: [hist_fins.thrust, sine_fins.thrust, mean_fins.thrust], ylabel: N}
