"""Writes ``models/iiwa14/iiwa14.urdf``, the KUKA LBR iiwa 14 R820 for drake_ff.

Run from anywhere: ``python models/iiwa14/make_iiwa14_urdf.py``. The output is
deterministic, so running it again reproduces the shipped file byte for byte.
The script uses only the standard library; every number is written out below
with its source.

Sources:

- [M] RobotLocomotion/models, ``iiwa_description/urdf/iiwa14_no_collision.urdf``
  and ``iiwa_description/README.md`` (iiwa files last changed in commit
  fe6543985266eb4b53123c58441a2a57605aa313, 2024-04-01; read at HEAD
  4723170e1c8ee8bc59c342bb5c491ab8f263f1fb, with no change under
  ``iiwa_description/`` since the commit Drake pins,
  39616e33d0b0953a540f655bed6791e75f233502): joint origins, axes, position,
  velocity and effort limits, link masses, centres of mass and inertias, and
  the per-joint ``drake:gear_ratio`` and ``drake:rotor_inertia``. The README
  says the velocity and effort limits are from KUKA's brochure "KUKA Sensitive
  robotics_LBR iiwa" (p. 30) and that the gear ratios and rotor inertias are
  estimates based on the DLR LWR III. The masses are a plausible stand-in,
  not identified data (the same file's comments quote different CAD masses).
  Only the numbers are used here; no text or markup of [M] is copied.

Frames: each link's frame is the child frame of the joint that moves it; the
joint origin is that frame's pose in the parent link (xyz in m, fixed-axis
roll-pitch-yaw in rad), and every joint turns about the child's +z axis.
iiwa_link_0 is the root and has no joint to the world: the user welds it.

Changes against [M] (see the XML comments in the output):

- Joint damping is 0 here ([M]'s URDF has 0.5 N m s/rad on every joint, a
  placeholder; its SDF has 0). drake_ff takes all friction from
  ``motors.yaml`` (viscous_friction, Coulomb values), so it is counted once.
- The visual geometry is simple cylinders and spheres sized by eye
  (assumed, for drawing only), not [M]'s meshes; there is no collision
  geometry.
- The end effector is a Drake ``<frame>`` named ``ee`` on iiwa_link_7 at the
  media flange, 0.045 m along z ([M]'s ``iiwa_joint_ee`` / ``tool0_joint``
  offset), with iiwa_link_7's axes, instead of [M]'s extra fixed links.
"""

from __future__ import annotations

import math
from pathlib import Path

PI = math.pi
HALF_PI = PI / 2
DEG = PI / 180.0

# Joints 1..7, [M] section "joints": (xyz [m], rpy [rad]) of the child link's
# frame in the parent link's frame.
JOINT_ORIGINS = [
    ((0.0, 0.0, 0.1575), (0.0, 0.0, 0.0)),  # iiwa_link_0 -> iiwa_link_1, [M]
    ((0.0, 0.0, 0.2025), (HALF_PI, 0.0, PI)),  # iiwa_link_1 -> iiwa_link_2, [M]
    ((0.0, 0.2045, 0.0), (HALF_PI, 0.0, PI)),  # iiwa_link_2 -> iiwa_link_3, [M]
    ((0.0, 0.0, 0.2155), (HALF_PI, 0.0, 0.0)),  # iiwa_link_3 -> iiwa_link_4, [M]
    ((0.0, 0.1845, 0.0), (-HALF_PI, PI, 0.0)),  # iiwa_link_4 -> iiwa_link_5, [M]
    ((0.0, 0.0, 0.2155), (HALF_PI, 0.0, 0.0)),  # iiwa_link_5 -> iiwa_link_6, [M]
    ((0.0, 0.081, 0.0), (-HALF_PI, PI, 0.0)),  # iiwa_link_6 -> iiwa_link_7, [M]
]

# Position limits [deg], symmetric (+-), [M] (written there in rad:
# 2.96705972839, 2.09439510239, ..., 3.05432619099).
QLIM_DEG = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0]

# Velocity limits [deg/s], [M] (from KUKA's brochure per [M]'s README;
# written there in rad/s, e.g. 1.4835298641951802 = 85 deg/s).
VELOCITY_DEG = [85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0]

# Effort limits [N m], [M] (from KUKA's brochure per [M]'s README).
EFFORT = [320.0, 320.0, 176.0, 176.0, 110.0, 40.0, 40.0]

# Drive data on each <transmission><actuator>, [M]; [M]'s README calls them
# estimates from the DLR LWR III. models/iiwa14/motors.yaml carries the same
# numbers (gear_ratio, rotor_inertia).
GEAR_RATIO = [160.0, 160.0, 160.0, 160.0, 100.0, 160.0, 160.0]  # [-], [M]
ROTOR_INERTIA = [
    1.321e-4,
    1.321e-4,
    1.321e-4,
    1.321e-4,
    1.321e-4,
    4.54e-5,
    4.54e-5,
]  # [kg m^2], motor side, [M]

# Links 0..7, [M]: mass [kg], COM in the link frame [m] (inertial rpy 0), and
# the diagonal of the inertia about the COM in link-frame axes [kg m^2] (all
# products of inertia are 0 in [M]).
MASS = [5.0, 5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2]
COM = [
    (-0.1, 0.0, 0.07),
    (0.0, -0.03, 0.12),
    (0.0003, 0.059, 0.042),
    (0.0, 0.03, 0.13),
    (0.0, 0.067, 0.034),
    (0.0001, 0.021, 0.076),
    (0.0, 0.0006, 0.0004),
    (0.0, 0.0, 0.02),
]
INERTIA = [
    (0.05, 0.06, 0.03),
    (0.033, 0.0333, 0.0123),
    (0.0305, 0.011, 0.0304),
    (0.025, 0.0238, 0.0076),
    (0.017, 0.006, 0.0164),
    (0.01, 0.0087, 0.00449),
    (0.0049, 0.0047, 0.0036),
    (0.001, 0.001, 0.001),
]

# Joint damping written into the URDF [N m s/rad]: 0 on purpose ([M]'s URDF
# has 0.5, a placeholder); the motor file's viscous_friction is the one source.
JOINT_DAMPING = 0.0

# End effector: the media flange, 0.045 m along iiwa_link_7's z, [M]
# (iiwa_joint_ee and tool0_joint both sit at xyz 0 0 0.045); axes those of
# iiwa_link_7 (a choice here, not [M]'s rotated iiwa_link_ee).
EE_XYZ = (0.0, 0.0, 0.045)
EE_RPY = (0.0, 0.0, 0.0)

# Visual geometry, assumed (by eye, drawing only): each link gets a cylinder
# from its origin to the next joint's origin and a sphere at that joint.
# Radius [m] per link 0..7, assumed.
VISUAL_RADIUS = [0.09, 0.07, 0.07, 0.065, 0.065, 0.06, 0.055, 0.045]
FLANGE_LENGTH = EE_XYZ[2]  # link 7's cylinder ends at the flange, [M]

LINKS = [f"iiwa_link_{i}" for i in range(8)]
JOINTS = [f"iiwa_joint_{i}" for i in range(1, 8)]
MATERIALS = {
    "grey": "0.7 0.7 0.72 1",
    "orange": "0.95 0.45 0.1 1",
}


def _fmt(x: float) -> str:
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_fmt(x) for x in v)


def _segment_visuals(i: int):
    """(shape, size, xyz, rpy, material) for link i."""
    r = VISUAL_RADIUS[i]
    mat = "orange" if i in (2, 4, 6) else "grey"
    if i < 7:
        end = JOINT_ORIGINS[i][0]
    else:
        end = (0.0, 0.0, FLANGE_LENGTH)
    length = math.sqrt(sum(c * c for c in end))
    mid = tuple(c / 2 for c in end)
    # The segment runs along z or along y of the link frame.
    rpy = (0.0, 0.0, 0.0) if abs(end[1]) < 1e-12 else (-HALF_PI, 0.0, 0.0)
    out = [("cylinder", (r, length), mid, rpy, mat)]
    if i < 7:
        out.append(("sphere", (r,), end, (0.0, 0.0, 0.0), mat))
    return out


def _visual_xml(i: int) -> list[str]:
    link = LINKS[i]
    out = []
    for k, (shape, size, xyz, rpy, mat) in enumerate(_segment_visuals(i)):
        if shape == "cylinder":
            geom = f'<cylinder radius="{_fmt(size[0])}" length="{_fmt(size[1])}"/>'
        else:
            geom = f'<sphere radius="{_fmt(size[0])}"/>'
        out += [
            f'    <visual name="{link}_visual{k}">',
            f'      <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
            f"      <geometry>{geom}</geometry>",
            f'      <material name="{mat}"/>',
            "    </visual>",
        ]
    return out


def make_urdf() -> str:
    """The URDF text."""
    lines = [
        '<?xml version="1.0"?>',
        "<!--",
        "  KUKA LBR iiwa 14 R820, generated by models/iiwa14/make_iiwa14_urdf.py:",
        "  do not edit by hand, change the script and run it again.",
        "",
        "  Source [M]: RobotLocomotion/models iiwa_description (iiwa files last",
        "  changed in commit fe6543985266eb4b53123c58441a2a57605aa313): joint",
        "  origins and axes, position/velocity/effort limits, link masses, COMs,",
        "  inertias, drake:gear_ratio and drake:rotor_inertia. [M]'s README takes",
        "  the velocity and effort limits from KUKA's brochure and calls the gear",
        "  ratios and rotor inertias estimates (from the DLR LWR III); the masses",
        "  are a stand-in, not identified data. SI units.",
        "",
        "  iiwa_link_0 is the root, with no joint to the world: weld it. Every",
        "  joint turns about its child frame's +z. Frame 'ee' is the media flange",
        "  (0.045 m along iiwa_link_7's z, axes of iiwa_link_7).",
        "",
        "  Differences from [M]: joint damping is 0 (the motor file's",
        "  viscous_friction is the one source of friction, so it is not counted",
        "  twice); the visuals are rough cylinders and spheres for drawing only",
        "  (assumed sizes), no meshes and no collision geometry.",
        "",
        "  Each joint has a transmission whose actuator carries drake:gear_ratio",
        "  and drake:rotor_inertia from [M]; Drake parses them into a",
        "  JointActuator (effort limit = the joint's <limit effort>).",
        "  models/iiwa14/motors.yaml carries the same gear ratios and rotor",
        "  inertias.",
        "-->",
        '<robot name="iiwa14" xmlns:drake="http://drake.mit.edu">',
    ]
    for name, rgba in MATERIALS.items():
        lines.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>')
    for i, link in enumerate(LINKS):
        ixx, iyy, izz = INERTIA[i]
        lines += [
            f'  <link name="{link}">',
            "    <inertial>",
            f'      <origin xyz="{_vec(COM[i])}" rpy="0 0 0"/>',
            f'      <mass value="{_fmt(MASS[i])}"/>',
            f'      <inertia ixx="{_fmt(ixx)}" iyy="{_fmt(iyy)}" izz="{_fmt(izz)}" '
            'ixy="0" ixz="0" iyz="0"/>',
            "    </inertial>",
            *_visual_xml(i),
            "  </link>",
        ]
    for j, joint in enumerate(JOINTS):
        xyz, rpy = JOINT_ORIGINS[j]
        q = QLIM_DEG[j] * DEG
        lines += [
            f'  <joint name="{joint}" type="revolute">',
            f'    <parent link="{LINKS[j]}"/>',
            f'    <child link="{LINKS[j + 1]}"/>',
            f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_fmt(-q)}" upper="{_fmt(q)}" '
            f'effort="{_fmt(EFFORT[j])}" velocity="{_fmt(VELOCITY_DEG[j] * DEG)}"/>',
            "    <!-- 0, not [M]'s 0.5: friction comes from the motor file only -->",
            f'    <dynamics damping="{_fmt(JOINT_DAMPING)}" friction="0"/>',
            "  </joint>",
        ]
    effort_if = "hardware_interface/EffortJointInterface"
    iface = f"<hardwareInterface>{effort_if}</hardwareInterface>"
    for j, joint in enumerate(JOINTS):
        n = j + 1
        lines += [
            f'  <transmission name="iiwa_tran_{n}">',
            "    <type>transmission_interface/SimpleTransmission</type>",
            f'    <joint name="{joint}">{iface}</joint>',
            f'    <actuator name="iiwa_motor_{n}">',
            f"      {iface}",
            "      <mechanicalReduction>1</mechanicalReduction>",
            f'      <drake:gear_ratio value="{_fmt(GEAR_RATIO[j])}"/>',
            f'      <drake:rotor_inertia value="{_fmt(ROTOR_INERTIA[j])}"/>',
            "    </actuator>",
            "  </transmission>",
        ]
    lines += [
        "  <!-- media flange (end effector); Drake URDF extension -->",
        f'  <frame name="ee" link="{LINKS[7]}" xyz="{_vec(EE_XYZ)}" '
        f'rpy="{_vec(EE_RPY)}"/>',
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    out = Path(__file__).resolve().parent / "iiwa14.urdf"
    out.write_text(make_urdf())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
