# The two-link planar arm in a vertical plane (models/planar2), the smallest
# case, on its default move: a 3 s minimum-jerk move against gravity.
#   drake-ff design --config examples/planar2.yaml
#   drake-ff simulate --config examples/planar2.yaml --out results/planar2
robot:
  name: planar2
simulation:
  # the move's 3 s and half a second of hold [s]
  duration: 3.5
