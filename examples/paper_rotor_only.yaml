# The paper scenario with the 0.1.0 design (preset `paper-rotor-only` of
# models/puma560/design.yaml): all outer poles of a joint at one point
# (-300, -200, -200, -150, -150, -150 1/s), the gains computed on the rotor
# alone (G^2 Jm), as the paper does. Kept to set beside the robust default:
# its certificate fails (joint 1 and the wrist are unstable at corners of the
# Km/R/Jm/L box, 11.8 degrees of phase margin on the wrist), which `simulate`
# and `compare` report as a warning before they run.
#
#   drake-ff design  --config examples/paper_rotor_only.yaml
#   drake-ff compare --config examples/paper_rotor_only.yaml --out DIR --cases --study all
controller: !RobustFeedforward
  p: 1
  preset: paper-rotor-only
