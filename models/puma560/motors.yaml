# DC motors of the PUMA 560, one entry per joint, SI units.
#
# Conventions (used in every equation of drake_ff, design and simulation alike):
# - gear_ratio is the MAGNITUDE |G| of the sourced gear ratio. Voltage, current,
#   torque and angle are all defined in the joint's positive direction, so the
#   motor's turning direction plays no part in the dynamics. The sign of the
#   sourced G (negative on joints 1 and 3) is kept in motor_direction, which only
#   decides which motor-side Coulomb value applies to which joint direction.
# - rotor_inertia, viscous_friction and the Coulomb values are motor side, as
#   sourced. At the joint they become G^2 Jm, G^2 Bm and |G| Tc.
# - torque_constant Km (N m/A) and back_emf_constant Kb (V s/rad) are one
#   constant in SI units for a permanent-magnet DC motor; the loader refuses a
#   file where they differ.
#
# Sources:
# [C94] P. Corke and B. Armstrong-Helouvry, "A search for consensus among model
#       parameters reported for the PUMA 560 robot", ICRA 1994 (the "consensus"
#       set; the same numbers are in Corke's Robotics Toolbox, MATLAB
#       mdl_puma560.m and Python roboticstoolbox.models.DH.Puma560: Jm, B, Tc, G).
# [RVC] P. Corke, "Robotics, Vision and Control", 3rd ed., Python code vloop.py:
#       Km = 0.228 N m/A and a motor torque limit of about 0.9 N m for the
#       joint-2 motor.
# ASSUMED: no readable source gives R, L, Kb, the wrist motors' Km or any of the
#       limits. The values marked "assumed" below are plausible for motors of
#       this size (a 200e-6 kg m^2 rotor for joints 1-3, 33e-6 for the wrist),
#       chosen for this project. Replace them with measured values when you
#       have them: everything downstream reads this file.
# ENC:  assumed: 1000 lines with x4 quadrature decoding on every motor shaft; the
#       PUMA560's incremental encoders had 250-1000 lines (arm-dependent), so 4000
#       is the best case. Joint resolution 2 pi / (4000 |G|) = 2.1e-5 to 2.9e-5 rad.
# W:    the wrist motors' R and Km are chosen so that the paper's own gains
#       (Tables 1-2, models/puma560/paper_gains.yaml) give stable loops: Table 1 needs
#       R/Km above about 56-67 ohm A/(N m) on joints 4-6 for the inner loop to
#       be stable (shared reference analysis, section 3); 6.0/0.08 = 75.
#
# Change log:
# 2026-12-13  first version (drake_ff 0.1.0).
# 2026-12-16  encoder_counts (assumed, ENC).
joints:
  - name: joint1
    rotor_inertia: 200.0e-6            # Jm [kg m^2], [C94]
    viscous_friction: 1.48e-3          # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 0.395   # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -0.435  # Tc- [N m], motor side, [C94]
    gear_ratio: 62.6111                # |G| [-], [C94] (sourced G = -62.6111)
    motor_direction: -1                # sign of the sourced G, [C94]
    torque_constant: 0.228             # Km [N m/A], assumed equal to joint 2's [RVC]
    back_emf_constant: 0.228           # Kb [V s/rad], = Km in SI units
    resistance: 1.6                    # R [ohm], assumed
    inductance: 4.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 4.0                 # |i| max [A], assumed = 0.9 N m / Km [RVC]
    speed_limit: 300.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
  - name: joint2
    rotor_inertia: 200.0e-6            # Jm [kg m^2], [C94]
    viscous_friction: 0.817e-3         # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 0.126   # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -0.071  # Tc- [N m], motor side, [C94]
    gear_ratio: 107.815                # |G| [-], [C94]
    motor_direction: 1                 # sign of the sourced G, [C94]
    torque_constant: 0.228             # Km [N m/A], [RVC]
    back_emf_constant: 0.228           # Kb [V s/rad], = Km in SI units
    resistance: 1.6                    # R [ohm], assumed
    inductance: 4.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 4.0                 # |i| max [A], 0.9 N m / Km [RVC]
    speed_limit: 300.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
  - name: joint3
    rotor_inertia: 200.0e-6            # Jm [kg m^2], [C94]
    viscous_friction: 1.38e-3          # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 0.132   # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -0.105  # Tc- [N m], motor side, [C94]
    gear_ratio: 53.7063                # |G| [-], [C94] (sourced G = -53.7063)
    motor_direction: -1                # sign of the sourced G, [C94]
    torque_constant: 0.228             # Km [N m/A], assumed equal to joint 2's [RVC]
    back_emf_constant: 0.228           # Kb [V s/rad], = Km in SI units
    resistance: 1.6                    # R [ohm], assumed
    inductance: 4.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 4.0                 # |i| max [A], assumed = 0.9 N m / Km [RVC]
    speed_limit: 300.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
  - name: joint4
    rotor_inertia: 33.0e-6             # Jm [kg m^2], [C94]
    viscous_friction: 71.2e-6          # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 11.2e-3 # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -16.9e-3  # Tc- [N m], motor side, [C94]
    gear_ratio: 76.0364                # |G| [-], [C94]
    motor_direction: 1                 # sign of the sourced G, [C94]
    torque_constant: 0.08              # Km [N m/A], assumed (smaller wrist motor, see W)
    back_emf_constant: 0.08            # Kb [V s/rad], = Km in SI units
    resistance: 6.0                    # R [ohm], assumed, see W
    inductance: 2.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 2.0                 # |i| max [A], assumed
    speed_limit: 400.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
  - name: joint5
    rotor_inertia: 33.0e-6             # Jm [kg m^2], [C94]
    viscous_friction: 82.6e-6          # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 9.26e-3 # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -14.5e-3  # Tc- [N m], motor side, [C94]
    gear_ratio: 71.923                 # |G| [-], [C94]
    motor_direction: 1                 # sign of the sourced G, [C94]
    torque_constant: 0.08              # Km [N m/A], assumed (smaller wrist motor, see W)
    back_emf_constant: 0.08            # Kb [V s/rad], = Km in SI units
    resistance: 6.0                    # R [ohm], assumed, see W
    inductance: 2.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 2.0                 # |i| max [A], assumed
    speed_limit: 400.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
  - name: joint6
    rotor_inertia: 33.0e-6             # Jm [kg m^2], [C94]
    viscous_friction: 36.7e-6          # Bm [N m s/rad], motor side, [C94]
    coulomb_friction_positive: 3.96e-3 # Tc+ [N m], motor side, [C94]
    coulomb_friction_negative: -10.5e-3  # Tc- [N m], motor side, [C94]
    gear_ratio: 76.686                 # |G| [-], [C94]
    motor_direction: 1                 # sign of the sourced G, [C94]
    torque_constant: 0.08              # Km [N m/A], assumed (smaller wrist motor, see W)
    back_emf_constant: 0.08            # Kb [V s/rad], = Km in SI units
    resistance: 6.0                    # R [ohm], assumed, see W
    inductance: 2.0e-3                 # L [H], assumed
    voltage_limit: 60.0                # |v| max [V], assumed amplifier supply
    current_limit: 2.0                 # |i| max [A], assumed
    speed_limit: 400.0                 # |motor speed| max [rad/s], assumed
    encoder_counts: 4000               # counts per motor revolution [-], assumed, ENC
