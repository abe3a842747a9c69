# A payload at the wrist flange [kg]; the design does not know it.
#   drake-ff compare --config examples/robustness_payload.yaml --out results/payload
robustness:
  payload_mass: 2.5
