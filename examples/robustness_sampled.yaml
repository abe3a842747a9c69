# A sampled-data controller at 1 kHz: measurements sampled, voltage held
# (zero-order hold); the paper compensator's integrators discretized exactly
# for held inputs.
#   drake-ff simulate --config examples/robustness_sampled.yaml --out results/sampled
deviations:
  sampling:
    rate: 1000.0
