# DC motors of the textbook two-link planar arm, one entry per joint, SI units.
#
# Conventions (those of models/puma560/motors.yaml, used in every equation of
# drake_ff):
# - gear_ratio is the MAGNITUDE |G| (= k_r of S09); voltage, current, torque
#   and angle are all defined in the joint's positive direction.
#   motor_direction is the sign of the sourced k_r (positive); it only decides
#   which motor-side Coulomb value applies to which joint direction.
# - rotor_inertia, viscous_friction and the Coulomb values are motor side. At
#   the joint they become G^2 Jm (100 kg m^2 here), G^2 Bm (100 N m s/rad)
#   and |G| Tc.
# - torque_constant Km (N m/A) and back_emf_constant Kb (V s/rad) are one
#   constant in SI units (k_t = k_v = 2 in S95); the loader refuses a file
#   where they differ.
# - A value written {value: v, uncertainty: u, source: s} has relative
#   uncertainty u (in [0, 1), a plausible spread, not a measured one) and
#   source s: a key below or "assumed". Plain values carry their source in
#   the trailing comment.
#
# Sources:
# S09   Siciliano, Sciavicco, Villani, Oriolo, "Robotics: Modelling, Planning
#       and Control", Springer 2009, companion file param.m, as copied into
#       siddharthjoshi01/Robotics-System-Modelling-and-Control-Graphical-User-
#       Interface, final_controls/final_controls/combined.m, commit
#       2895d57416fb9fef44a1ecfce42785b369cb2db8: rotor inertia I_m = 0.01
#       kg m^2 and gear ratio k_r = 100 for both joints.
# S09F  the 2009 companion file i8_15.m, as copied into
#       eshangaur/Robotics-Toolbox, Operational_Space_Control/i8_15.m,
#       commit b2daa904562e51575c5ab9c221ca9b225b88ea46: motor viscous
#       friction F_v = K_r diag(0.01, 0.01) K_r, i.e. Bm = 0.01 N m s/rad.
# S95   SECONDARY: the older Sciavicco-Siciliano companion file i6_11.m
#       (B. Siciliano, L. Villani, DIS Naples, 1995), seen only as an
#       unattributed copy, not checked against the original: armature
#       resistance R_a = 10 ohm, k_t = 2 N m/A, k_v = 2 V s/rad (the same
#       file also has Bm = 0.01 N m s/rad). Its uncertainties below are
#       wider for that reason.
# ASSUMED: the sources give no inductance, limits, Coulomb friction or
#       encoder. Every such value below is assumed, chosen for this project:
#   L    0.05 H: an electrical time constant L/R of 5 ms for this large
#        (Jm = 0.01 kg m^2) high-voltage-winding motor; S95 uses no L.
#   BUS  voltage_limit 300 V: a 300 V class DC bus (rectified 230 V mains).
#   IMAX current_limit 6 A (12 N m at the motor, 1200 N m at the joint).
#   WMAX speed_limit 120 rad/s (1.2 rad/s at the joint): at 6 A and 120 rad/s
#        R i + Kb w = 60 + 240 = 300 V, the whole bus.
#   FRIC Coulomb 0.05 N m at the motor (5 N m at the joint), symmetric.
#   ENC  4000 counts per motor revolution (1000 lines, x4 quadrature), as
#        assumed for the PUMA 560; joint resolution 1.6e-5 rad.
#
# Change log:
# 2026-12-24  first version.
joints:
  - name: joint1                                                                  # joint 1 (shoulder)
    rotor_inertia: {value: 0.01, uncertainty: 0.1, source: S09}                   # Jm = I_m [kg m^2], [S09]
    viscous_friction: {value: 0.01, uncertainty: 0.3, source: S09F}               # Bm [N m s/rad], [S09F]
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 100.0                                                             # |G| = k_r [-], [S09]
    motor_direction: 1                                                            # sign of the sourced k_r, [S09]
    torque_constant: {value: 2.0, uncertainty: 0.2, source: S95}                  # Km = k_t [N m/A], [S95] secondary
    back_emf_constant: {value: 2.0, uncertainty: 0.2, source: S95}                # Kb = k_v [V s/rad], [S95] secondary
    resistance: {value: 10.0, uncertainty: 0.3, source: S95}                      # R = R_a [ohm], [S95] secondary
    inductance: {value: 0.05, uncertainty: 0.5, source: assumed}                  # L [H], assumed, L
    voltage_limit: 300.0                                                          # |v| max [V], assumed, BUS
    current_limit: 6.0                                                            # |i| max [A], assumed, IMAX
    speed_limit: 120.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 4000                                                          # counts per motor rev [-], assumed, ENC
  - name: joint2                                                                  # joint 2 (elbow)
    rotor_inertia: {value: 0.01, uncertainty: 0.1, source: S09}                   # Jm = I_m [kg m^2], [S09]
    viscous_friction: {value: 0.01, uncertainty: 0.3, source: S09F}               # Bm [N m s/rad], [S09F]
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 100.0                                                             # |G| = k_r [-], [S09]
    motor_direction: 1                                                            # sign of the sourced k_r, [S09]
    torque_constant: {value: 2.0, uncertainty: 0.2, source: S95}                  # Km = k_t [N m/A], [S95] secondary
    back_emf_constant: {value: 2.0, uncertainty: 0.2, source: S95}                # Kb = k_v [V s/rad], [S95] secondary
    resistance: {value: 10.0, uncertainty: 0.3, source: S95}                      # R = R_a [ohm], [S95] secondary
    inductance: {value: 0.05, uncertainty: 0.5, source: assumed}                  # L [H], assumed, L
    voltage_limit: 300.0                                                          # |v| max [V], assumed, BUS
    current_limit: 6.0                                                            # |i| max [A], assumed, IMAX
    speed_limit: 120.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 4000                                                          # counts per motor rev [-], assumed, ENC
