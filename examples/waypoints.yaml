# Joint angles at given times, joined by a quintic spline (C4) that starts
# and ends at rest. The run starts held at the first waypoint.
#
#   drake-ff simulate --config examples/waypoints.yaml --out results/waypoints --plots
trajectory: !Waypoints
  # [s], strictly increasing, the first one 0
  times: [0.0, 0.7, 1.4, 2.0]
  # [rad], one row per time, one angle per joint
  positions:
    - [0.0, -0.3, 0.2, 0.0, 0.0, 0.0]
    - [0.4, 0.0, 0.5, 0.3, -0.4, 0.5]
    - [0.8, 0.2, 0.3, 0.6, 0.2, 1.0]
    - [0.5, 0.1, 0.0, 0.3, 0.0, 0.5]

simulation:
  duration: 2.0
