# A sampled-data compensator at 1 kHz: measurements sampled, voltage held
# (zero-order hold), integrators discretized exactly for held inputs.
#   drake-ff compare --config examples/robustness_sampled.yaml --out results/sampled
robustness:
  sample_rate: 1000.0
