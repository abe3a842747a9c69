# Default designs of Two-link planar arm (Siciliano et al. 2009), vertical plane, written by drake-ff tune (--save-preset); a preset per name, the default one first used.
presets:
  tuned:
    inertia: rotor+arm-mean
    reasons:
    - 'drake-ff tune: every target met; predicted error 1.68e-06 rad'
    - 'drake-ff tune: every target met; predicted error 3.18e-07 rad'
    outer_poles:
      1:
      - - -200.0
        - -200.0
        - -60.0
        - -60.0
      - - -300.0
        - -300.0
        - -80.0
        - -80.0
default_preset: tuned
sampled_outer_poles:
  joint1:
  - -140.0
  - -140.0
  - -42.0
  - -42.0
  joint2:
  - -180.0
  - -180.0
  - -48.0
  - -48.0
