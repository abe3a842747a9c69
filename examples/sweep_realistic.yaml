# A Monte Carlo sweep of the paper's run on the realistic servo (its settings:
# examples/realistic.yaml). The realistic servo (issue 12): every effect a real servo
# card and a real motor add, switched on at once. The same as
# drake_ff.studies.servo.REALISTIC and as `--scenario realistic` on the
# command line; `drake-ff paper` runs it beside the ideal scenario.
#   drake-ff simulate --config examples/realistic.yaml --out results/realistic
#   drake-ff compare --scenario realistic --study budget --out results/budget
deviations:
  sampling:
    # the compensator as a sampled law at 1 kHz [Hz]
    rate: 1000.0
    # one sample of computation delay: computed at k, applied at k + 1
    delay: 1
    # designed for the sampled, delayed plant (poles mapped z = exp(s h))
    method: discrete
    # the sampled laws' own poles [1/s] (the continuous design keeps the
    # controller's; the delay pole follows, at the fastest): joint 1 slow
    # enough to keep its current within 4 A (it catches up the warm motor's
    # shortfall gently), joints 2-3 at 0.7 x and the wrist at 0.5 x the
    # controller's (box-stable with the observer in the loop, at 600 rad/s
    # below); drake_ff.studies.servo
    outer_poles:
      joint1: [-200.0, -200.0, -25.0, -25.0]
      joint2: [-280.0, -280.0, -42.0, -42.0]
      joint3: [-280.0, -280.0, -56.0, -56.0]
      joint4: [-1500.0, -150.0, -40.0, -40.0]
      joint5: [-1500.0, -150.0, -40.0, -40.0]
      joint6: [-1500.0, -150.0, -40.0, -40.0]
  sensing:
    # a 1000-line incremental encoder (x4 quadrature) on every motor shaft
    encoder: true
    encoder_lines: 1000.0
    # angle noise before the count, std in counts (per joint, seeded)
    encoder_noise_counts: 1.0
    noise_seed: 0
    # theta' and theta'' from an observer on the design's motor model, driven
    # by the applied voltage, with a load state (drake_ff.systems.encoder);
    # bandwidth [rad/s] (600: every joint box-stable with it in the loop)
    estimator: model
    observer_bandwidth: 600.0
  saturation:
    # the motor file's voltage limit, back-calculation anti-windup [s]
    enabled: true
    limit_scale: 1.0
    anti_windup_time_constant: 0.005
  friction:
    # the motor file's Coulomb friction (Tc+, Tc-) in the plant, with the
    # compensator's feedforward from the same values; ramp of half width
    # velocity [rad/s] through zero speed
    coulomb: true
    shape: ramp
    velocity: 0.01
    coulomb_scale: 1.0
    feedforward: true
  mismatch:
    # a warm motor: R +30 %, Km = Kb -5 % (the design keeps the file's)
    resistance_scale: 1.3
    torque_constant_scale: 0.95
simulation:
  duration: 2.0
  # RK3 at fixed steps of half a sample, logs once per sample (the stiffest
  # mode, the warm wrist's -R/L = -3900 1/s, keeps RK3 from 1 ms steps;
  # radau3 or implicit Euler at 1 ms cost more: drake_ff.studies.servo.servo_spec)
  integrator: runge_kutta3
  error_control: false
  max_step: 0.0005
  log_period: 0.001
# A sweep of the realistic servo (issue 21, point 5): +-10 % uniform on R, L,
# Km = Kb, Jm and the viscous and Coulomb friction (independent per joint,
# the Coulomb factor one for all), a payload of 0-2 kg.
#   drake-ff sweep --config examples/sweep_realistic.yaml --samples 100 --seed 1 --out results/sweep_realistic
sweep:
  resistance: {kind: uniform, spread: 0.1}
  inductance: {kind: uniform, spread: 0.1}
  torque_constant: {kind: uniform, spread: 0.1}
  rotor_inertia: {kind: uniform, spread: 0.1}
  viscous_friction: {kind: uniform, spread: 0.1}
  coulomb_friction: {kind: uniform, spread: 0.1}
  per_joint: true
  payload_mass: [0.0, 2.0]
