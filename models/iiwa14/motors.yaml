# DC motors of the KUKA LBR iiwa 14 R820, one entry per joint, SI units.
#
# Conventions (those of models/puma560/motors.yaml, used in every equation of
# drake_ff):
# - gear_ratio is the MAGNITUDE |G|; voltage, current, torque and angle are
#   all defined in the joint's positive direction. motor_direction is the sign
#   of the sourced G (all positive in [M]); it only decides which motor-side
#   Coulomb value applies to which joint direction.
# - rotor_inertia, viscous_friction and the Coulomb values are motor side. At
#   the joint they become G^2 Jm, G^2 Bm and |G| Tc.
# - torque_constant Km (N m/A) and back_emf_constant Kb (V s/rad) are one
#   constant in SI units; the loader refuses a file where they differ.
# - A value written {value: v, uncertainty: u, source: s} has relative
#   uncertainty u (in [0, 1), a plausible spread, not a measured one) and
#   source s: a key below or "assumed". Plain values carry their source in
#   the trailing comment.
#
# DC-EQUIVALENT MOTOR. The iiwa's drives are three-phase permanent-magnet
# synchronous (brushless) motors ([M]'s README names RoboDrive ILM 85x23,
# 70x18 and 50x08). drake_ff models each as a brushed DC motor: R and L are
# the TERMINAL (line-to-line) values, i is the equivalent DC current (the
# current of a six-step drive, through two phases in series), Km is the torque
# per ampere of that current and Kb = Km the line-to-line back-emf per rad/s.
# v is the equivalent DC voltage the amplifier applies, limited by the bus.
#
# Sources:
# M     RobotLocomotion/models, iiwa_description/urdf/iiwa14_no_collision.urdf
#       and README.md (iiwa files last changed in commit
#       fe6543985266eb4b53123c58441a2a57605aa313; the commit Drake pins,
#       39616e33d0b0953a540f655bed6791e75f233502, has the same files): gear
#       ratio G and rotor inertia Jm (drake:gear_ratio, drake:rotor_inertia),
#       which the README calls ESTIMATES based on the DLR LWR III; the motor
#       sizes per joint; the effort and velocity limits (from KUKA's
#       brochure, per the README) that the assumed current and speed limits
#       below are matched to. models/iiwa14/iiwa14.urdf carries the same G
#       and Jm in its transmissions.
# ASSUMED: KUKA and DLR publish no R, L, Km, bus voltage, current limit,
#       friction or encoder data for the iiwa (none found). Every such value
#       below is assumed, chosen for this project, as follows:
#   BUS  voltage_limit 48 V: a 48 V class DC bus (assumed).
#   WIND Km per motor size, chosen so that the joint's [M] effort limit at
#        its [M] velocity limit needs at most about 40 V of the 48 V bus
#        (R i + Kb G qd): Km 0.16 N m/A for the 85x23 (joints 1-2), 0.13 for
#        the 70x18 (joints 3-5), 0.06 for the 50x08 (joints 6-7). R and L
#        are the secondhand ILM terminal values scaled to that winding by
#        (Km / Kt)^2, as for a rewound motor of the same copper volume:
#        85x23 R 0.34 ohm at Kt 0.229 -> 0.17 ohm; 70x18 R 0.66 ohm, L
#        1.46 mH at Kt 0.187 -> 0.32 ohm, 0.7 mH; 50x08 2 x 0.552 ohm,
#        2 x 0.72 mH per phase at Kt 0.06 -> 1.1 ohm, 1.4 mH. The 85x23's L
#        (not found even secondhand) is set for L/R of about 3 ms (70x18:
#        2.2 ms): 0.5 mH. Order of magnitude from secondhand ILM figures,
#        assumed; no datasheet was read.
#   IMAX current_limit = [M] effort / (G Km), rounded: the current that gives
#        the [M] joint torque limit (12.5, 8.5, 4.2 A).
#   WMAX speed_limit = [M] velocity limit x G, rounded up per motor size (240,
#        280, 380 rad/s): the joint velocity limits stay the binding ones.
#   FRIC harmonic-drive-like friction at the motor: Coulomb 0.05 N m
#        (CSG-32 joints 1-5) and 0.02 N m (CSG-20 joints 6-7), viscous
#        2e-4 and 5e-5 N m s/rad; at the joint 8 N m and 5.1 N m s/rad on
#        joints 1-4. Symmetric (Tc- = -Tc+). Plausible, not identified: no
#        iiwa friction data exist in the material read.
#   JM   the [M] rotor inertia 1.321e-4 is the same for the 85x23 and the
#        70x18 joints; secondhand ILM 70x18 figures are about 4 times
#        smaller (the [M] value may include the gear's wave generator), so
#        joints 3-5 carry a wider uncertainty (0.5) than 1-2 and 6-7 (0.3).
#   ENC  16384 counts per motor revolution (a 14-bit motor-shaft encoder);
#        joint resolution 2 pi / (16384 G) = 2.4e-6 rad (G = 160).
#
# Change log:
# 2026-12-24  first version.
joints:
  - name: iiwa_joint_1                                                            # ILM 85x23 motor [M]
    rotor_inertia: {value: 1.321e-4, uncertainty: 0.3, source: M}                 # Jm [kg m^2], [M] estimate
    viscous_friction: {value: 2.0e-4, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.16, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.16, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 0.17, uncertainty: 0.4, source: assumed}                  # R, terminal [ohm], WIND
    inductance: {value: 0.5e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 12.5                                                           # |i| max [A], assumed, IMAX
    speed_limit: 240.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_2                                                            # ILM 85x23 motor [M]
    rotor_inertia: {value: 1.321e-4, uncertainty: 0.3, source: M}                 # Jm [kg m^2], [M] estimate
    viscous_friction: {value: 2.0e-4, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.16, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.16, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 0.17, uncertainty: 0.4, source: assumed}                  # R, terminal [ohm], WIND
    inductance: {value: 0.5e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 12.5                                                           # |i| max [A], assumed, IMAX
    speed_limit: 240.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_3                                                            # ILM 70x18 motor [M]
    rotor_inertia: {value: 1.321e-4, uncertainty: 0.5, source: M}                 # Jm [kg m^2], [M] estimate, see JM
    viscous_friction: {value: 2.0e-4, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.13, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.13, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 0.32, uncertainty: 0.4, source: assumed}                  # R, terminal [ohm], WIND
    inductance: {value: 0.7e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 8.5                                                            # |i| max [A], assumed, IMAX
    speed_limit: 280.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_4                                                            # ILM 70x18 motor [M]
    rotor_inertia: {value: 1.321e-4, uncertainty: 0.5, source: M}                 # Jm [kg m^2], [M] estimate, see JM
    viscous_friction: {value: 2.0e-4, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.13, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.13, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 0.32, uncertainty: 0.4, source: assumed}                  # R, terminal [ohm], WIND
    inductance: {value: 0.7e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 8.5                                                            # |i| max [A], assumed, IMAX
    speed_limit: 280.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_5                                                            # ILM 70x18 motor [M]
    rotor_inertia: {value: 1.321e-4, uncertainty: 0.5, source: M}                 # Jm [kg m^2], [M] estimate, see JM
    viscous_friction: {value: 2.0e-4, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.05, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.05, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 100.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.13, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.13, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 0.32, uncertainty: 0.4, source: assumed}                  # R, terminal [ohm], WIND
    inductance: {value: 0.7e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 8.5                                                            # |i| max [A], assumed, IMAX
    speed_limit: 280.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_6                                                            # ILM 50x08 motor [M]
    rotor_inertia: {value: 4.54e-5, uncertainty: 0.3, source: M}                  # Jm [kg m^2], [M] estimate
    viscous_friction: {value: 5.0e-5, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.02, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.02, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.06, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.06, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 1.1, uncertainty: 0.4, source: assumed}                   # R, terminal [ohm], WIND
    inductance: {value: 1.4e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 4.2                                                            # |i| max [A], assumed, IMAX
    speed_limit: 380.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
  - name: iiwa_joint_7                                                            # ILM 50x08 motor [M]
    rotor_inertia: {value: 4.54e-5, uncertainty: 0.3, source: M}                  # Jm [kg m^2], [M] estimate
    viscous_friction: {value: 5.0e-5, uncertainty: 0.6, source: assumed}          # Bm [N m s/rad], FRIC
    coulomb_friction_positive: {value: 0.02, uncertainty: 0.6, source: assumed}   # Tc+ [N m], FRIC
    coulomb_friction_negative: {value: -0.02, uncertainty: 0.6, source: assumed}  # Tc- [N m], FRIC
    gear_ratio: 160.0                                                             # |G| [-], [M] estimate
    motor_direction: 1                                                            # sign of the sourced G, [M]
    torque_constant: {value: 0.06, uncertainty: 0.3, source: assumed}             # Km [N m/A], WIND
    back_emf_constant: {value: 0.06, uncertainty: 0.3, source: assumed}           # Kb [V s/rad], = Km
    resistance: {value: 1.1, uncertainty: 0.4, source: assumed}                   # R, terminal [ohm], WIND
    inductance: {value: 1.4e-3, uncertainty: 0.5, source: assumed}                # L, terminal [H], WIND
    voltage_limit: 48.0                                                           # |v| max [V], assumed, BUS
    current_limit: 4.2                                                            # |i| max [A], assumed, IMAX
    speed_limit: 380.0                                                            # |motor speed| [rad/s], assumed, WMAX
    encoder_counts: 16384                                                         # counts per motor rev [-], assumed, ENC
