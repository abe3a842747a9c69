# The planar2 on its default move through the realistic 1 kHz servo (the
# deviations of examples/realistic.yaml: encoder, one sample of delay,
# saturation, friction with its feedforward, a warm motor), the design and
# the sampled laws tuned by drake-ff tune (models/planar2/design.yaml).
#   drake-ff simulate --config examples/planar2_servo.yaml --out results/planar2_servo
#   drake-ff export --config examples/planar2_servo.yaml --out results/planar2_c
robot:
  name: planar2
deviations:
  sampling:
    # the compensator as a sampled law at 1 kHz [Hz]
    rate: 1000.0
    # one sample of computation delay: computed at k, applied at k + 1
    delay: 1
    # designed for the sampled, delayed plant (poles mapped z = exp(s h))
    method: discrete
    # the sampled laws' own poles [1/s], from drake-ff tune (also in
    # models/planar2/design.yaml: 0.7x and 0.6x the controller's poles)
    outer_poles:
      joint1: [-140.0, -140.0, -42.0, -42.0]
      joint2: [-180.0, -180.0, -48.0, -48.0]
  sensing:
    # a 1000-line incremental encoder (x4 quadrature) on every motor shaft
    encoder: true
    encoder_lines: 1000.0
    # angle noise before the count, std in counts (per joint, seeded)
    encoder_noise_counts: 1.0
    noise_seed: 0
    # theta' and theta'' from an observer on the design's motor model, driven
    # by the applied voltage, with a load state (drake_ff.systems.encoder);
    # bandwidth [rad/s] (1000: drake-ff tune's choice, box-stable in the loop)
    estimator: model
    observer_bandwidth: 1000.0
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
  duration: 3.5
  # RK3 at fixed steps of half a sample, logs once per sample (the stiffest
  # mode, the warm wrist's -R/L = -3900 1/s, keeps RK3 from 1 ms steps;
  # radau3 or implicit Euler at 1 ms cost more: drake_ff.studies.servo.servo_spec)
  integrator: runge_kutta3
  error_control: false
  max_step: 0.0005
  log_period: 0.001
