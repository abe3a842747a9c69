# Voltage saturation at half the motor file's 60 V limit (30 V binds on joint 2,
# which needs about 41 V), with back-calculation anti-windup (T_t = 5 ms).
#   drake-ff simulate --config examples/robustness_saturation.yaml --out results/sat
deviations:
  saturation:
    enabled: true
    limit_scale: 0.5
    anti_windup_time_constant: 0.005
