# KUKA LBR iiwa 14 R820: a 7-joint torque-controlled lightweight arm (14 kg
# payload class, 820 mm reach), driven through harmonic drives by brushless
# motors that drake_ff models as DC motors (see motors.yaml, DC-EQUIVALENT).
#
# Sources: the model (kinematics, masses, inertias, limits, G and Jm) is [M];
# every electrical, friction and encoder value in motors.yaml is assumed (no
# public data; see its header). The default move below is chosen here
# (assumed, not from a source): a 2 s reach with every joint at least 50 deg
# inside its [M] position limit and at most 57 % of its [M] velocity limit.
#
# Change log:
# 2026-12-24  first version.
name: iiwa14
title: "KUKA LBR iiwa 14 R820"
model_file: iiwa14.urdf
motor_file: motors.yaml
base_frame: iiwa_link_0
end_effector_frame: ee
default_move: !MinimumJerk
  start: [0.0, 0.4, 0.0, -1.2, 0.0, 0.6, 0.0]
  goal: [0.9, 0.8, -0.5, -0.8, 0.6, 1.0, 0.8]
  move_time: 2.0
  start_time: 0.0
citations:
  - "[M] RobotLocomotion/models, iiwa_description (urdf/iiwa14_no_collision.urdf, README.md); iiwa files last changed in commit fe6543985266eb4b53123c58441a2a57605aa313 (2024-04-01), unchanged at the commit Drake pins, 39616e33d0b0953a540f655bed6791e75f233502. Kinematics, link masses, COMs, inertias, position/velocity/effort limits (the last two from KUKA's brochure 'KUKA Sensitive robotics_LBR iiwa', p. 30, per the README), gear ratios and rotor inertias (estimates based on the DLR LWR III, per the README)."
  - "assumed: R, L, Km = Kb, bus voltage, current and speed limits, friction and encoder counts of every motor (motors.yaml header); the visual shapes; the default move."
notes:
  - "Joint damping is 0 in the URDF (the source URDF has a 0.5 N m s/rad placeholder); friction comes from motors.yaml only."
  - "The link masses and inertias of [M] are a plausible stand-in, not identified data; [M]'s own comments quote different CAD masses."
