# The paper's "no disturbance" scenario (Fig. 2): the motors drive only their
# own rotors (no arm, no gravity), so the loop is linear and the tracking
# error is the linear error dynamics' response to the initial mismatch.
#
#   drake-ff simulate --config examples/no_load.yaml --out results/no_load
robot:
  plant: rotors_only

trajectory: !PaperCosine
  # a per joint [rad]
  amplitude: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
  # T per joint [s]
  period: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]

simulation:
  # simulated time [s]
  duration: 2.0
