# Default designs of the PUMA 560's robust feedforward compensator, by preset.
# Read by drake_ff.robots.puma560.design_defaults; the configuration picks one with
# `controller.preset` (default `robust`) and may override its poles and inertia.
#
# Fields of a preset:
#   inertia: the inertia the gains are computed on (the "design inertia"), per joint
#     at the joint side:
#       rotor           G^2 Jm only: the paper's procedure, the arm is a disturbance;
#       rotor+arm-mean  G^2 Jm + the mean of the arm's M_jj(q) along the configured
#                       trajectory (0 on the rotors-only plant);
#   outer_poles: per disturbance-model order p, one list of p + 3 poles [1/s] per
#     joint (numbers, or [re, im] pairs). The inner poles follow the rule of
#     drake_ff.design.inner_poles_for (half the geometric mean of the outer ones).
#
# How the `robust` poles were chosen (measured 2026-12-16 on drake_ff 0.1.0 with
# models/puma560/motors.yaml; R, L and the wrist Km there are ASSUMED values, so
# these poles are only as good as those assumptions):
#   Per joint, the loop broken at the armature voltage, over the arm's reflected
#   inertia range (0-2.5 kg payload, the joint-limit workspace and the paper
#   trajectory; 9 points) and every corner of Km +-30 %, R +-40 %, Jm +-30 %,
#   L +-20 % (Kb = Km). A search over [-f, -a, -c, -c] (p = 1) and
#   [-f, -a, -c, -c, -c] (p = 2) with f 300-3000, a 100-600, c 40-130 1/s kept the
#   sets with phase margin >= 45 deg, gain margins >= 6 dB up and down, damping
#   >= 0.35 and delay margin >= 1 ms everywhere; at 1 kHz with zero-order hold a
#   phase margin >= 45 deg; with one sample of computation delay the discrete
#   design (poles z = exp(s h)) stable on the whole box with >= 30 deg and 4 dB at
#   nominal parameters. Among those, the largest pole product (integral
#   stiffness: the load-torque error) with >= 5 % slack on every target.
#   - Joints 1-3: slowest poles -60/-80 (p = 1). The faster sets (-100 to -130)
#     pass the Km/R/Jm box but lose the phase or delay margin with L +-20 %.
#   - Wrist 4-6: the fast pole sits at the motors' electrical pole R/L = 3000 1/s,
#     so the controller does not have to slow it (0.1.0 moved it to -150 and kept
#     11.8 deg of phase margin); the second at -300 keeps the crossover low enough
#     for a 1 ms delay margin (with -500 it is 0.48 ms).
#   Worst figures of the chosen p = 1 sets (continuous): phase margin 47.3 deg
#   (joint 1), lower gain margin 14.8 dB, upper infinite, damping 0.43, delay
#   margin 1.07 ms; paper scenario max error 2.3e-5 rad (0.1.0: 8.5e-5).
#   p = 2 needs slower poles (only 5 of 376 sets pass on joint 1): its slowest
#   poles are 1.3-2x slower than p = 1's; the paper error is about the same.
# The `paper-rotor-only` preset is the 0.1.0 default (all outer poles of a joint
# at one point, designed on the rotors alone): kept for comparison; it is unstable
# on the arm for p = 2 and has 11.8 deg on the wrist.
default_preset: robust
presets:
  robust:
    inertia: rotor+arm-mean
    reasons:
      - "arm inertia 1.6-6.2 kg m^2 (0-2.5 kg) against the rotor's 0.78: designed on the rotor plus the arm's mean; slowest poles -60 keep PM >= 47 deg and 1.07 ms of delay margin over that range and the Km/R/Jm/L box"
      - "largest load (gravity up to 49 N m) and arm inertia 1.5-4.7 kg m^2: as joint 1, PM >= 52 deg"
      - "load up to 10 N m, arm inertia 0.36-0.83 kg m^2: slowest poles -80 (-60 gave 2.8e-5 rad on the paper run, -80 2.3e-5)"
      - "wrist: fast pole at the motor's electrical pole R/L = 3000 1/s (not slowed down: 0.1.0 kept 11.8 deg), second at -300 for a 1 ms delay margin"
      - "wrist, as joint 4"
      - "wrist, as joint 4"
    outer_poles:
      1:
        - [-400, -400, -60, -60]      # joint1
        - [-400, -400, -60, -60]      # joint2
        - [-400, -400, -80, -80]      # joint3
        - [-3000, -300, -80, -80]     # joint4
        - [-3000, -300, -80, -80]     # joint5
        - [-3000, -300, -80, -80]     # joint6
      2:
        - [-400, -400, -35, -35, -35]   # joint1
        - [-600, -300, -40, -40, -40]   # joint2
        - [-600, -300, -60, -60, -60]   # joint3
        - [-3000, -300, -40, -40, -40]  # joint4
        - [-3000, -300, -40, -40, -40]  # joint5
        - [-3000, -300, -40, -40, -40]  # joint6
  paper-rotor-only:
    inertia: rotor
    reasons:
      - "0.1.0: four poles at -300 on the rotor alone (unstable on the arm's inertia at several corners of the motor box)"
      - "0.1.0: four poles at -200 on the rotor alone"
      - "0.1.0: four poles at -200 on the rotor alone"
      - "0.1.0: four poles at -150 on the rotor alone (11.8 deg of phase margin: the electrical pole slowed 20x)"
      - "0.1.0: as joint 4"
      - "0.1.0: as joint 4"
    outer_poles:
      1:
        - [-300, -300, -300, -300]
        - [-200, -200, -200, -200]
        - [-200, -200, -200, -200]
        - [-150, -150, -150, -150]
        - [-150, -150, -150, -150]
        - [-150, -150, -150, -150]
      2:
        - [-300, -300, -300, -300, -300]
        - [-200, -200, -200, -200, -200]
        - [-200, -200, -200, -200, -200]
        - [-150, -150, -150, -150, -150]
        - [-150, -150, -150, -150, -150]
        - [-150, -150, -150, -150, -150]
# The realistic servo's sampled laws (deviations.sampling.outer_poles of
# `--scenario realistic`, drake_ff.studies.servo.REALISTIC; the continuous
# design keeps the controller's poles): joint 1 at [-200, -200, -25, -25] (its
# fast pair at half the controller's, its slow pair at 0.42x: the catch-up of
# the warm motor's shortfall slow enough to keep its current within 4 A),
# joints 2-3 at 0.7x and the wrist at 0.5x the controller's poles. With the
# model observer at 600 rad/s every joint is box-stable with the observer in
# the certificate's loop (drake_ff.studies.servo.estimator_certificate).
sampled_outer_poles:
  joint1: [-200.0, -200.0, -25.0, -25.0]
  joint2: [-280.0, -280.0, -42.0, -42.0]
  joint3: [-280.0, -280.0, -56.0, -56.0]
  joint4: [-1500.0, -150.0, -40.0, -40.0]
  joint5: [-1500.0, -150.0, -40.0, -40.0]
  joint6: [-1500.0, -150.0, -40.0, -40.0]
