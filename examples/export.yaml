# The compensator sampled at 1 kHz with saturation at half the motor file's
# 60 V (30 V binds on joint 2) and back-calculation anti-windup: the sampled
# law that `drake-ff export` writes as C (until the realistic scenario lands).
#   drake-ff export --config examples/export.yaml --out results/controller --allow-uncertified
# The design is the 0.1.0 one (preset paper-rotor-only): it fails the
# robustness certificate (wrist phase margin 11.8 deg), so this example shows
# the --allow-uncertified path, and it saturates in the realistic scenario.
# Without the `controller:` section the robust default is exported; it passes.
controller:
  preset: paper-rotor-only
deviations:
  sampling:
    rate: 1000.0
  saturation:
    enabled: true
    limit_scale: 0.5
    anti_windup_time_constant: 0.005
