"""Writes ``models/planar2/planar2.urdf``, the textbook two-link arm for drake_ff.

Run from anywhere: ``python models/planar2/make_planar2_urdf.py``. The output
is deterministic, so running it again reproduces the shipped file byte for
byte. The script uses only the standard library; every number is written out
below with its source or marked assumed.

Sources:

- [S09] B. Siciliano, L. Sciavicco, L. Villani and G. Oriolo, "Robotics:
  Modelling, Planning and Control", Springer 2009, companion MATLAB file
  ``param.m`` ("augmented link parameters", Villani, Oriolo, Siciliano,
  February 2009), as copied into
  siddharthjoshi01/Robotics-System-Modelling-and-Control-Graphical-User-Interface,
  ``final_controls/final_controls/combined.m``, commit
  2895d57416fb9fef44a1ecfce42785b369cb2db8: link lengths, link masses, COM
  distances, link inertias about the COM, and the mass of the motor of joint
  2, which link 1 carries at distance a1 from joint 1.

The arm moves in a VERTICAL plane: both joint axes are horizontal, so gravity
loads both joints. The joint-1 frame is the base frame turned by +90 deg
about x, so that in every link frame the arm lies in the x-y plane, x runs
along the link, z is the joint axis (world -y) and gravity is -y at q = 0.
q = (0, 0) is the arm stretched out horizontally along world +x; a positive
angle raises the link (counterclockwise seen from world -y, looking along
+y). base_link is the root, with no joint to the world: the user welds it.

How [S09]'s model maps onto the URDF:

- Link 1's inertial is link 1 (m_l1 at l1) together with the stator of motor
  2 (m_m2 at a1) as one rigid body: mass, COM and the inertia about the
  joint axis at the combined COM (parallel-axis theorem, computed below).
  The motor of joint 1 sits on the base and adds no load.
- The rotors are not in the URDF: drake_ff adds each motor's reflected
  inertia k_r^2 I_m on the mass-matrix diagonal from models/planar2/motors.yaml
  (as Drake's JointActuator does). [S09]'s smaller rotor terms off that
  diagonal are left out: I_m2 = 0.01 kg m^2 in b11 (rotor 2 turning with
  link 1) and k_r2 I_m2 = 1 kg m^2 in b12 (b12 itself is 22.5 + 25 cos q2
  kg m^2 with the numbers below).
- The inertias about the two in-plane axes do not enter a planar arm's
  dynamics; they are assumed (a slender link: about its length axis a small
  value, across it the in-plane value), chosen to keep each inertia
  physically valid.
- Joint limits, effort and velocity limits are assumed (see below); [S09]
  gives none.
"""

from __future__ import annotations

import math
from pathlib import Path

PI = math.pi
DEG = PI / 180.0

# [S09], param.m, per link 1, 2.
LINK_LENGTH = (1.0, 1.0)  # a1, a2 [m], [S09]
LINK_MASS = (50.0, 50.0)  # m_l1, m_l2 [kg], [S09]
COM_DISTANCE = (0.5, 0.5)  # l1, l2 from the joint axis along the link [m], [S09]
LINK_INERTIA = (10.0, 10.0)  # I_l1, I_l2 about the COM, joint-axis direction
#                              [kg m^2], [S09]
MOTOR2_MASS = 5.0  # m_m2 [kg], carried by link 1 at a1, [S09]

# Inertia about the link's own length axis (x) [kg m^2], assumed: it does not
# enter the planar dynamics. About the other in-plane axis (y) the value
# across the link, I_l, is used (slender link), also without effect.
LENGTH_AXIS_INERTIA = 1.0

# Joint limits [deg], assumed (symmetric, +-).
QLIM_DEG = (170.0, 150.0)
# URDF <limit> effort [N m] and velocity [rad/s], assumed: G Km i_max and
# speed_limit / G of models/planar2/motors.yaml (100 * 2 N m/A * 6 A and
# 120 rad/s / 100). drake_ff takes torque and speed limits from the motor file.
EFFORT = (1200.0, 1200.0)
VELOCITY = (1.2, 1.2)

# Joint damping written into the URDF [N m s/rad]: 0; the motor file's
# viscous_friction is the one source of friction.
JOINT_DAMPING = 0.0

# Visual geometry, assumed (drawing only): a box per link and a cylinder per
# motor on its joint axis.
LINK_BOX = (0.12, 0.12)  # cross-section [m] (y, z), assumed
MOTOR_CYLINDER = (0.1, 0.2)  # radius, length [m], assumed
LINK2_VISUAL_OFFSET = 0.22  # link 2 drawn this far along its z [m], assumed,
#                             so the two links do not overlap in the picture
BASE_BOX = (0.3, 0.3, 0.3)  # [m], assumed, under the joint-1 axis

JOINTS = ("joint1", "joint2")
LINKS = ("link1", "link2")
MATERIALS = {
    "grey": "0.6 0.6 0.62 1",
    "blue": "0.25 0.4 0.7 1",
    "dark": "0.2 0.2 0.2 1",
}


def _fmt(x: float) -> str:
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_fmt(x) for x in v)


def link_inertials():
    """Per link: (mass [kg], COM x [m], Izz about the COM [kg m^2])."""
    m1, m2 = LINK_MASS
    l1, l2 = COM_DISTANCE
    a1 = LINK_LENGTH[0]
    mass1 = m1 + MOTOR2_MASS
    c1 = (m1 * l1 + MOTOR2_MASS * a1) / mass1
    izz1 = LINK_INERTIA[0] + m1 * (l1 - c1) ** 2 + MOTOR2_MASS * (a1 - c1) ** 2
    return ((mass1, c1, izz1), (m2, l2, LINK_INERTIA[1]))


def _visual(name, shape, size, xyz, mat) -> list[str]:
    if shape == "box":
        geom = f'<box size="{_vec(size)}"/>'
    else:
        geom = f'<cylinder radius="{_fmt(size[0])}" length="{_fmt(size[1])}"/>'
    return [
        f'    <visual name="{name}">',
        f'      <origin xyz="{_vec(xyz)}" rpy="0 0 0"/>',
        f"      <geometry>{geom}</geometry>",
        f'      <material name="{mat}"/>',
        "    </visual>",
    ]


def make_urdf() -> str:
    """The URDF text."""
    inertials = link_inertials()
    lines = [
        '<?xml version="1.0"?>',
        "<!--",
        "  Two-link planar arm in a vertical plane, generated by",
        "  models/planar2/make_planar2_urdf.py: do not edit by hand, change the",
        "  script and run it again.",
        "",
        "  Source [S09]: Siciliano, Sciavicco, Villani, Oriolo, 'Robotics:",
        "  Modelling, Planning and Control', Springer 2009, companion file",
        "  param.m: a = 1 m, m_l = 50 kg, l = 0.5 m, I_l = 10 kg m^2 per link,",
        "  motor-2 mass m_m = 5 kg carried by link 1 at a1. SI units.",
        "",
        "  Joint axes are horizontal (link-frame z = world -y), gravity is world",
        "  -z. q = 0: arm horizontal along world +x; positive q raises a link.",
        "  base_link is the root, with no joint to the world: weld it. Frame",
        "  'ee' is the tip of link 2.",
        "",
        "  link1's inertial is link 1 plus the motor-2 stator as one body",
        "  (combined mass, COM and parallel-axis inertia). No rotors, actuators",
        "  or damping here: drake_ff adds k_r^2 I_m and the friction from",
        "  models/planar2/motors.yaml. ASSUMED (not in [S09]): the inertias",
        f"  about the links' length axes ({LENGTH_AXIS_INERTIA!r} kg m^2) and the",
        "  second in-plane axes (= Izz), neither of which enters a planar arm's",
        "  dynamics; the joint limits; the <limit> effort and velocity (= the",
        "  motor file's G Km i_max and speed_limit / G); and the visual shapes",
        "  (drawing only; no collision geometry).",
        "-->",
        '<robot name="planar2">',
    ]
    for name, rgba in MATERIALS.items():
        lines.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>')
    bx, by, bz = BASE_BOX
    lines += [
        '  <link name="base_link">',
        *_visual("base_link_visual0", "box", BASE_BOX, (0.0, 0.0, -bz / 2), "grey"),
        "  </link>",
    ]
    r, h = MOTOR_CYLINDER
    wy, wz = LINK_BOX
    for i, link in enumerate(LINKS):
        mass, cx, izz = inertials[i]
        a = LINK_LENGTH[i]
        z = LINK2_VISUAL_OFFSET if i == 1 else 0.0
        note = (
            "link 1 + motor-2 stator (m_m2 at a1), [S09]" if i == 0 else "link 2, [S09]"
        )
        box = (a, wy, wz)
        visuals = _visual(f"{link}_visual0", "box", box, (a / 2, 0.0, z), "blue")
        visuals += _visual(f"{link}_visual1", "cylinder", (r, h), (0.0, 0.0, z), "dark")
        lines += [
            f'  <link name="{link}">',
            "    <inertial>",
            f"      <!-- {note}; Ixx assumed, Iyy = Izz (no effect) -->",
            f'      <origin xyz="{_vec((cx, 0.0, 0.0))}" rpy="0 0 0"/>',
            f'      <mass value="{_fmt(mass)}"/>',
            f'      <inertia ixx="{_fmt(LENGTH_AXIS_INERTIA)}" iyy="{_fmt(izz)}" '
            f'izz="{_fmt(izz)}" ixy="0" ixz="0" iyz="0"/>',
            "    </inertial>",
            *visuals,
            "  </link>",
        ]
    origins = (
        ((0.0, 0.0, 0.0), (PI / 2, 0.0, 0.0)),
        ((LINK_LENGTH[0], 0.0, 0.0), (0.0, 0.0, 0.0)),
    )
    parents = ("base_link", "link1")
    for j, joint in enumerate(JOINTS):
        xyz, rpy = origins[j]
        q = QLIM_DEG[j] * DEG
        lines += [
            f'  <joint name="{joint}" type="revolute">',
            f'    <parent link="{parents[j]}"/>',
            f'    <child link="{LINKS[j]}"/>',
            f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_fmt(-q)}" upper="{_fmt(q)}" '
            f'effort="{_fmt(EFFORT[j])}" velocity="{_fmt(VELOCITY[j])}"/>',
            "    <!-- assumed limits; friction comes from the motor file only -->",
            f'    <dynamics damping="{_fmt(JOINT_DAMPING)}" friction="0"/>',
            "  </joint>",
        ]
    lines += [
        "  <!-- tip of link 2 (end effector); Drake URDF extension -->",
        f'  <frame name="ee" link="link2" xyz="{_vec((LINK_LENGTH[1], 0.0, 0.0))}" '
        'rpy="0 0 0"/>',
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    out = Path(__file__).resolve().parent / "planar2.urdf"
    out.write_text(make_urdf())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
