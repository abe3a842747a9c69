# A Monte Carlo robustness sweep of the paper scenario.
#
#   drake-ff sweep --samples 1000 --seed 1 --out results/sweep --config examples/sweep.yaml
#
# The controller keeps the design for the nominal motors of the motor file; each
# sample simulates a perturbed system. Relative spreads multiply the nominal
# value by 1 + deviation: "uniform" draws the deviation in [-spread, spread],
# "normal" with standard deviation spread, truncated at 3 sigma. The spreads
# below are assumed, plausible manufacturing and identification tolerances, not
# sourced values.
robot:
  plant: arm
sweep:
  resistance: {kind: uniform, spread: 0.10}        # R, +-10 % (winding temperature)
  inductance: {kind: uniform, spread: 0.10}        # L, +-10 %
  torque_constant: {kind: normal, spread: 0.03}    # Km (and Kb), 3 % sigma
  rotor_inertia: {kind: uniform, spread: 0.05}     # Jm, +-5 %
  viscous_friction: {kind: uniform, spread: 0.20}  # Bm, +-20 %
  per_joint: true              # an independent factor per joint
  link_mass: {kind: uniform, spread: 0.05}         # each link's mass, +-5 %
  payload_mass: [0.0, 2.5]     # [kg] uniform; 2.5 kg is the PUMA 560's rated payload
  initial_offset: {kind: uniform, spread: 0.0}     # [rad] start exactly on the trajectory
