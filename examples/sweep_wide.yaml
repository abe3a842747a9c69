# A wide Monte Carlo robustness sweep of the paper scenario (issue 11's target).
#
#   drake-ff sweep --samples 1000 --seed 1 --out results/sweep_wide --config examples/sweep_wide.yaml
#
# The controller keeps the default design for the nominal motors; each sample
# simulates motors far from it: R +-40 % (a cold or hot winding), L +-20 %,
# Km +-15 %, Jm +-30 % per joint, and up to 5 kg at the flange (twice the
# PUMA 560's rated payload). The spreads are assumed worst cases, not sourced
# values. The robust default design's certificate covers Km +-30 %, R +-40 %,
# Jm +-30 %, L +-20 % with 0-2.5 kg; 0.1.0's design diverged in 74 of 100
# samples of this sweep.
scenario: paper
sweep:
  resistance: {kind: uniform, spread: 0.40}        # R, +-40 %
  inductance: {kind: uniform, spread: 0.20}        # L, +-20 %
  torque_constant: {kind: uniform, spread: 0.15}   # Km (and Kb), +-15 %
  rotor_inertia: {kind: uniform, spread: 0.30}     # Jm, +-30 %
  viscous_friction: {kind: uniform, spread: 0.20}  # Bm, +-20 %
  per_joint: true              # an independent factor per joint
  link_mass: {kind: uniform, spread: 0.05}         # each link's mass, +-5 %
  payload_mass: [0.0, 5.0]     # [kg] uniform
  initial_offset: {kind: uniform, spread: 0.0}     # [rad] start exactly on the trajectory
