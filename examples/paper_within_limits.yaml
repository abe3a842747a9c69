# Eq. (32) inside the joint limits: the paper's trajectory takes joint 3 to
# 2 a = 1 rad (57 deg), past its +45 deg (0.785 rad) limit; here joint 3
# swings to 0.7 rad (40 deg) and every other joint as in the paper. The
# pre-run check then finds no joint beyond its limits.
#
#   drake-ff simulate --config examples/paper_within_limits.yaml --out results/within
#   drake-ff paper --config examples/paper_within_limits.yaml --out results/paper_within
trajectory: !PaperCosine
  # a per joint [rad]: joint 3 at 0.35 rad, so it peaks at 0.7 rad
  amplitude: [0.5, 0.5, 0.35, 0.5, 0.5, 0.5]
  # T per joint [s]
  period: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
