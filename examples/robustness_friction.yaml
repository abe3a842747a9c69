# Coulomb friction in the joints: |G| Tc of the motor file (Corke 1994), Tc+ or
# Tc- by the sign of the motor speed, smoothed by tanh(qdot / 0.01 rad/s).
#   drake-ff simulate --config examples/robustness_friction.yaml --out results/friction
#   drake-ff compare  --config examples/robustness_friction.yaml --out results/friction_cmp
deviations:
  friction:
    coulomb: true
    velocity: 0.01
