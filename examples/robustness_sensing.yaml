# Realistic sensing: 1e-5 rad (about 2 arcsec) of Gaussian noise on the angles,
# drawn at 1 kHz with a fixed seed, and theta'' estimated by a second-order
# Butterworth differentiator (2000 rad/s) of the measured velocity.
#   drake-ff simulate --config examples/robustness_sensing.yaml --out results/sensing
deviations:
  sensing:
    angle_noise_std: 1.0e-5
    noise_rate: 1000.0
    noise_seed: 0
    acceleration_source: filtered_derivative
    estimator_bandwidth: 2000.0
