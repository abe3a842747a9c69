# A payload at the wrist flange [kg]; the design does not know it.
#   drake-ff simulate --config examples/robustness_payload.yaml --out results/payload
deviations:
  payload:
    mass: 2.5
