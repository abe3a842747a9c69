# Model mismatch, all together: the design keeps the nominal motors and arm,
# the simulated plant has R +30 %, L +30 %, Km = Kb -10 %, Jm +20 %, link
# masses +20 % and a 2.5 kg payload at the wrist.
#   drake-ff simulate --config examples/robustness_mismatch.yaml --out results/mismatch
#   drake-ff compare  --config examples/robustness_mismatch.yaml --out results/mismatch_cmp
deviations:
  mismatch:
    resistance_scale: 1.3
    inductance_scale: 1.3
    torque_constant_scale: 0.9
    rotor_inertia_scale: 1.2
    mass_scale: 1.2
  payload:
    mass: 2.5
