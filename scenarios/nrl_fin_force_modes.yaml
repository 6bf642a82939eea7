name: nrl_fin_force_modes
description: >
  NRL pectoral-fin UUV, open loop with the three fin-force modes side by side (paper Fig. 8): the
  full one-stroke force time histories (the bundled synthetic CSV, mean + two harmonics), mean +
  sinusoid, and the per-stroke mean alone; same rib deflection delta = 0.6, from rest, dive-plane body.
  The 0.5 s stroke is far faster than the vehicle (surge time constant about 2 s, heave/pitch modes
  about 1.3 s), so the responses nearly coincide: the ripple is a few mm/s in speed and a fraction of a
  millimetre in depth. Bodies step before their fins (zero-order hold of the fin load at 0.01 s).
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
  # the thrust oscillation (p2p 0.46 N at delta = 0.6) on the surge inertia m + A11 = 2.12 kg gives a speed
  # ripple of 0.23 N / (2.12 kg * 4 pi rad/s) = 0.0086 m/s; starting the oscillation from rest adds an
  # offset of the same size that the drag takes out in a few seconds (measured 0.0082 / 0.0086 after 10 s,
  # 0.0147 / 0.0169 from the start)
  - {name: speed_history_vs_mean, signal: hist.u, reference: mean.u, after: 10.0, max_abs_error: 0.01}
  - {name: speed_sinusoid_vs_mean, signal: sine.u, reference: mean.u, after: 10.0, max_abs_error: 0.01}
  - {name: speed_startup_history, signal: hist.u, reference: mean.u, max_abs_error: 0.02}
  - {name: speed_startup_sinusoid, signal: sine.u, reference: mean.u, max_abs_error: 0.02}
  # "nearly the same response": depth within 1 cm and pitch within 0.5 deg over the run (measured 6.0 mm,
  # 4.9 mrad, both from the start-up of the heave/pitch ripple)
  - {name: depth_history_vs_mean, signal: hist.depth, reference: mean.depth, max_abs_error: 0.01}
  - {name: depth_sinusoid_vs_mean, signal: sine.depth, reference: mean.depth, max_abs_error: 0.01}
  - {name: pitch_history_vs_mean, signal: hist.theta, reference: mean.theta, max_abs_error: 0.0087}
  - {name: pitch_sinusoid_vs_mean, signal: sine.theta, reference: mean.theta, max_abs_error: 0.0087}
  # the mean speed is the same to second order in the ripple ((0.0086 / 0.20)^2 = 0.2 % at the 0.204 m/s
  # it reaches; measured 0.013 %)
  - {name: mean_speed_history, signal: hist.u, denominator: mean.u, after: 20.0, ratio_between: [0.995, 1.005]}
  - {name: mean_speed_sinusoid, signal: sine.u, denominator: mean.u, after: 20.0, ratio_between: [0.995, 1.005]}
plots:
  - {title: Forward speed, signals: [hist.u, sine.u, mean.u], ylabel: m/s}
  - {title: Depth, signals: [hist.depth, sine.depth, mean.depth], ylabel: m}
  - {title: Pitch, signals: [hist.theta, sine.theta, mean.theta], ylabel: rad}
  - {title: Fin thrust, signals: [hist_fins.thrust, sine_fins.thrust, mean_fins.thrust], ylabel: N}
