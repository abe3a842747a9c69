# The paper's scenario "with load torques" (Figs. 3-6): the full arm, gravity
# on, every joint following theta_d = 0.5 (1 - cos(pi t)) for 2 s. These are
# the defaults, written out so that they can be changed; see
# `drake-ff config --print-defaults` for every key and its meaning.
#
#   drake-ff simulate --config examples/paper.yaml --out results/paper_run
#   drake-ff animate  --config examples/paper.yaml --out results/anim
robot:
  plant: arm

trajectory: !PaperCosine
  # a per joint [rad]
  amplitude: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  # T per joint [s]
  period: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]

controller: !RobustFeedforward
  # constant-disturbance model (p = 1), default pole sets
  p: 1

simulation:
  # simulated time [s]
  duration: 2.0
  # at rest at q = theta_d(0), currents and integrator holding the arm
  # against gravity
  initial_condition: held
