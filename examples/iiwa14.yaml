# The KUKA LBR iiwa 14 (7 joints, models/iiwa14) on its default move: a
# 2 s minimum-jerk reach inside the joint limits, with the arm's load.
#   drake-ff design --config examples/iiwa14.yaml
#   drake-ff simulate --config examples/iiwa14.yaml --out results/iiwa14
robot:
  name: iiwa14
simulation:
  # the move's 2 s and half a second of hold [s]
  duration: 2.5
