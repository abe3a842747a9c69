# A point-to-point move of minimum jerk (Flash & Hogan 1985): from rest at
# `start` to rest at `goal` in `move_time`, beginning at `start_time`.
#
#   drake-ff simulate --config examples/minimum_jerk.yaml --out results/min_jerk --plots
trajectory: !MinimumJerk
  start: [0.0, 0.2, -0.2, 0.0, 0.0, 0.0]   # [rad]
  goal: [0.8, -0.3, 0.6, 1.0, -0.5, 1.2]   # [rad]
  move_time: 1.2                           # [s]
  start_time: 0.3                          # [s]

simulation:
  duration: 2.0
