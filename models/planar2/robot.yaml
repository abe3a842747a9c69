# The two-link planar arm of Siciliano, Sciavicco, Villani & Oriolo's
# textbook (2009), moving in a VERTICAL plane so that gravity loads both
# joints, each driven by a DC motor through a 100:1 gear.
#
# Sources: link and rotor data [S09] (planar2.urdf, motors.yaml); motor R, Km
# = Kb [S95], SECONDARY (seen only in an unattributed copy); Bm [S09F]. Joint
# limits, inductance, bus voltage, current and speed limits, Coulomb friction
# and encoder counts are assumed (see the two files). The default move below
# is chosen here (assumed, not from a source): with the cited R = 10 ohm and
# k_t = k_v = 2, every rad/s at the joint costs 200 V of back-emf, so the
# move is slow and stays low (holding the arm out horizontally would need
# about 5 A on joint 1 and 1030 N m).
#
# Change log:
# 2026-12-24  first version.
name: planar2
title: "Two-link planar arm (Siciliano et al. 2009), vertical plane"
model_file: planar2.urdf
motor_file: motors.yaml
base_frame: base_link
end_effector_frame: ee
default_move: !MinimumJerk
  start: [-1.4, 0.4]
  goal: [-0.8, 1.6]
  move_time: 3.0
  start_time: 0.0
citations:
  - "[S09] B. Siciliano, L. Sciavicco, L. Villani, G. Oriolo, Robotics: Modelling, Planning and Control, Springer 2009, companion file param.m (augmented link parameters, Villani, Oriolo, Siciliano, Feb. 2009), as copied into siddharthjoshi01/Robotics-System-Modelling-and-Control-Graphical-User-Interface, final_controls/final_controls/combined.m, commit 2895d57416fb9fef44a1ecfce42785b369cb2db8: a = 1 m, m_l = 50 kg, l = 0.5 m, I_l = 10 kg m^2, m_m = 5 kg, I_m = 0.01 kg m^2, k_r = 100."
  - "[S09F] the 2009 companion file i8_15.m, as copied into eshangaur/Robotics-Toolbox, Operational_Space_Control/i8_15.m, commit b2daa904562e51575c5ab9c221ca9b225b88ea46: F_v = K_r diag(0.01, 0.01) K_r (motor viscous friction 0.01 N m s/rad)."
  - "[S95] SECONDARY: B. Siciliano, L. Villani, companion file i6_11.m (DIS Naples, 1995) of Sciavicco & Siciliano's textbook, seen only as an unattributed copy: R_a = 10 ohm, k_t = 2 N m/A, k_v = 2 V s/rad."
  - "assumed: joint limits, inductance, bus voltage, current and speed limits, Coulomb friction, encoder counts, the inertias about the links' length axes, the visual shapes and the default move."
notes:
  - "link1's inertial is link 1 plus the stator of motor 2 (5 kg at a1 = 1 m) as one body. The rotor terms off the mass-matrix diagonal of [S09] (I_m2 in b11, k_r2 I_m2 = 1 kg m^2 in b12) are left out; drake_ff adds G^2 Jm on the diagonal."
  - "Joint damping is 0 in the URDF; friction comes from motors.yaml only (G^2 Bm = 100 N m s/rad at each joint)."
# Default designs (drake-ff tune --save-preset).
design_file: design.yaml
