"""Writes ``models/puma560/puma560.urdf``, the PUMA 560 arm for drake_ff.

Run from anywhere: ``python models/puma560/make_puma560_urdf.py``. The output is
deterministic, so running it again reproduces the shipped file byte for byte.
The script uses only the standard library (no roboticstoolbox): the numbers
are written out below with their sources.

Sources:

- [C94] P. Corke and B. Armstrong-Helouvry, "A search for consensus among model
  parameters reported for the PUMA 560 robot", Proc. IEEE ICRA 1994,
  pp. 1608-1613: standard DH parameters, link masses, centres of mass and
  inertias (the "consensus" set). The same numbers, including
  d1 = 26.45 inch (pedestal included) and d3 = 0.15005 m, are in Corke's
  Robotics Toolbox, Python ``roboticstoolbox.models.DH.Puma560``
  (roboticstoolbox-python 1.5.0), which the tests use as the reference.
- [WC91] Wang & Chen, "A combined optimization method for solving the inverse
  kinematics problem", IEEE Trans. RA 7(4), 1991: joint limits (as carried by
  the same toolbox model).

Mapping from standard DH to URDF: link i's frame is DH frame i-1 rotated by
q_i about its z axis; joint i+1's origin in link i is xyz = (a_i, 0, d_i),
rpy = (alpha_i, 0, 0); joint 1 sits at the base with identity origin. Link i's
COM r_i and central inertia are given in DH frame i, so the inertial origin is
T(a_i, 0, d_i) Rx(alpha_i) applied to r_i, with rpy = (alpha_i, 0, 0). The
frame ``ee`` (Drake's URDF ``<frame>`` extension) is DH frame 6, the wrist
flange.

Two deliberate changes to [C94] (see LINK1_FIX and LINK3_FIX below and the XML
comments in the output); tests/test_robots_puma560.py checks their effect against the
unmodified toolbox model.
"""

from __future__ import annotations

import math
from pathlib import Path

PI = math.pi
DEG = PI / 180.0
INCH = 0.0254

# Standard DH, [C94]: (d [m], a [m], alpha [rad]) per link 1..6.
DH = [
    (26.45 * INCH, 0.0, PI / 2),  # d1 = 0.67183 m: shoulder height incl. pedestal
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -PI / 2),
    (0.4318, 0.0, PI / 2),
    (0.0, 0.0, -PI / 2),
    (0.0, 0.0, 0.0),
]

# Mass [kg], COM in DH frame i [m], central inertia diag (Ixx, Iyy, Izz) in DH
# frame i [kg m^2], [C94]. Link 1 and link 3 entries are the unmodified values.
MASS = [0.0, 17.4, 4.8, 0.82, 0.34, 0.09]
COM = [
    (0.0, 0.0, 0.0),
    (-0.3638, 0.006, 0.2275),
    (-0.0203, -0.0141, 0.070),
    (0.0, 0.019, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.032),
]
INERTIA = [
    (0.0, 0.35, 0.0),
    (0.13, 0.524, 0.539),
    (0.066, 0.086, 0.0125),
    (1.8e-3, 1.3e-3, 1.8e-3),
    (0.3e-3, 0.4e-3, 0.3e-3),
    (0.15e-3, 0.15e-3, 0.04e-3),
]

# Joint limits [rad], [WC91] via the toolbox model.
QLIM_DEG = [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]

# Placeholders, NOT sourced: the URDF <limit> element requires effort and
# velocity. drake_ff takes torque limits from the motor file and does not use
# these; they are deliberately generous.
EFFORT_PLACEHOLDER = 1000.0  # [N m]
VELOCITY_PLACEHOLDER = 10.0  # [rad/s]

# Fix 1: link 1 has m = 0 and I = (0, 0.35, 0) in [C94], not a physical rigid
# body. Assumed: m = 1 kg with the COM on the joint-1 axis (the DH-frame-1
# origin) and I = (0.18, 0.35, 0.18). Link 1 only rotates about joint 1's axis,
# which is y of DH frame 1, so only Iyy = 0.35 enters any joint torque; a mass
# on that vertical axis adds no gravity or inertia torque. Torques unchanged.
LINK1_FIX = {"mass": 1.0, "inertia": (0.18, 0.35, 0.18)}

# Fix 2: link 3's principal moments (0.066, 0.086, 0.0125) break the triangle
# inequality (0.066 + 0.0125 < 0.086); Drake's URDF parser warns and replaces
# the inertia with a guess. Izz3 is raised to 0.020 = Iyy3 - Ixx3, the smallest
# value Drake accepts (its tolerance is a few ulps: 0.02 - 3.6e-15 passes,
# anything smaller warns). z of DH frame 3 is joint 4's axis, which is
# perpendicular to joints 2 and 3: of M(q) only M[0, 0] changes; joints 2 and 3
# change through the velocity-product (gyroscopic) terms with the joint-1 speed;
# joints 4-6 not at all (link 3 is proximal to them).
LINK3_IZZ = 0.020
# Measured with tests/test_robots_puma560.py's reference (toolbox, Jm = 0, no friction):
LINK3_EFFECT = (
    "largest |torque change| [N m], joints 1..6: 0.106, 0.032, 0.032, 0, 0, 0",
    "on 200 random states (q within limits, |v| <= 3 rad/s, |vdot| <= 10",
    "rad/s^2; tests/test_robots_puma560.py, seed 560) and 0.037, 0.009, 0.009, 0, 0, 0",
    "on the paper trajectory q_i(t) = 0.5 (1 - cos(pi t)), t in [0, 2] s, all",
    "six joints (peak torques there 14.2, 49.0, 10.3 N m on joints 1-3); of M(q)",
    "only M[0, 0] changes, by at most 0.0075 kg m^2.",
)


def _fmt(x: float) -> str:
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_fmt(x) for x in v)


def _rx(alpha: float, r):
    c, s = math.cos(alpha), math.sin(alpha)
    return (r[0], c * r[1] - s * r[2], s * r[1] + c * r[2])


def _inertial_origin(i: int):
    d, a, alpha = DH[i]
    rr = _rx(alpha, COM[i])
    return (a + rr[0], rr[1], d + rr[2]), (alpha, 0.0, 0.0)


# Visual geometry, rough PUMA-sized shapes in each link's URDF frame:
# (shape, size, xyz, rpy, material).
_CYL_Y = (PI / 2, 0.0, 0.0)  # a cylinder's axis (z) turned onto -y
_CYL_Y_NEG = (-PI / 2, 0.0, 0.0)  # a cylinder's axis turned onto +y
_D1 = DH[0][0]
VISUALS = {
    "base_link": [
        (
            "cylinder",
            (0.10, _D1 - 0.12),
            (0.0, 0.0, (_D1 - 0.12) / 2),
            (0, 0, 0),
            "grey",
        ),
        ("cylinder", (0.18, 0.02), (0.0, 0.0, 0.01), (0, 0, 0), "grey"),
    ],
    "link1": [
        ("cylinder", (0.10, 0.12), (0.0, 0.0, _D1 - 0.06), (0, 0, 0), "blue"),
        ("cylinder", (0.09, 0.26), (0.0, 0.0, _D1), _CYL_Y, "blue"),
    ],
    "link2": [
        ("box", (0.60, 0.12, 0.10), (0.2159, 0.0, 0.2), (0, 0, 0), "blue"),
        ("cylinder", (0.09, 0.14), (0.0, 0.0, 0.19), (0, 0, 0), "blue"),
    ],
    "link3": [
        ("cylinder", (0.07, 0.12), (0.0, 0.0, 0.13), (0, 0, 0), "blue"),
        ("cylinder", (0.05, 0.30), (0.0203, 0.15, 0.15005), _CYL_Y_NEG, "blue"),
    ],
    "link4": [
        ("cylinder", (0.045, 0.11), (0.0, 0.0, 0.355), (0, 0, 0), "grey"),
    ],
    "link5": [
        ("sphere", (0.04,), (0.0, 0.0, 0.0), (0, 0, 0), "grey"),
        ("cylinder", (0.035, 0.09), (0.0, 0.0, 0.0), (0, 0, 0), "grey"),
    ],
    "link6": [
        ("cylinder", (0.03, 0.03), (0.0, 0.0, 0.045), (0, 0, 0), "orange"),
    ],
}
MATERIALS = {
    "grey": "0.6 0.6 0.62 1",
    "blue": "0.25 0.4 0.7 1",
    "orange": "0.95 0.55 0.1 1",
}


def _visual_xml(link: str) -> list[str]:
    out = []
    for k, (shape, size, xyz, rpy, mat) in enumerate(VISUALS[link]):
        if shape == "cylinder":
            geom = f'<cylinder radius="{_fmt(size[0])}" length="{_fmt(size[1])}"/>'
        elif shape == "box":
            geom = f'<box size="{_vec(size)}"/>'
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
        "  PUMA 560, generated by models/puma560/make_puma560_urdf.py: do not edit by",
        "  hand, change the script and run it again.",
        "",
        "  Source [C94]: P. Corke and B. Armstrong-Helouvry, 'A search for consensus",
        "  among model parameters reported for the PUMA 560 robot', ICRA 1994",
        "  (standard DH, masses, COMs, inertias; = roboticstoolbox-python's",
        "  models.DH.Puma560). Joint limits: Wang & Chen, IEEE Trans. RA 7(4) 1991,",
        "  as in the same toolbox model. SI units.",
        "",
        "  Standard DH mapping: link i's frame is DH frame i-1 rotated by q_i about",
        "  z; joint i+1's origin is (a_i, 0, d_i), rpy (alpha_i, 0, 0). Frame 'ee'",
        "  is DH frame 6 (wrist flange). No collision geometry; the visuals are",
        "  rough shapes for drawing only. No actuators, no damping, no rotor",
        "  inertia here: drake_ff/robot.py adds them from the motor file.",
        "",
        "  Deliberate changes to [C94]:",
        "  1. link1: [C94] gives m = 0, I = (0, 0.35, 0), not a physical body.",
        "     ASSUMED m = 1 kg, COM on the joint-1 axis, I = (0.18, 0.35, 0.18).",
        "     Only Iyy (about the joint-1 axis) enters any joint torque, so the",
        "     torques are unchanged (tested against the unmodified toolbox).",
        "  2. link3: [C94]'s principal moments (0.066, 0.086, 0.0125) break the",
        "     triangle inequality; Drake would warn and substitute a guess.",
        f"     Izz3 raised to {LINK3_IZZ!r} = Iyy3 - Ixx3, the smallest value Drake",
        "     accepts without a warning (tolerance a few ulps). Of M(q) only",
        "     M[0, 0] changes; joints 2, 3 change only through velocity products",
        "     with the joint-1 speed; joints 4-6 not at all. Measured against the",
        "     unmodified toolbox:",
        *("     " + line for line in LINK3_EFFECT),
        "",
        f"  <limit> effort ({EFFORT_PLACEHOLDER!r} N m) and velocity",
        f"  ({VELOCITY_PLACEHOLDER!r} rad/s) are generous PLACEHOLDERS, not sourced;",
        "  torque limits come from models/puma560/motors.yaml.",
        "-->",
        '<robot name="puma560">',
    ]
    for name, rgba in MATERIALS.items():
        lines.append(f'  <material name="{name}"><color rgba="{rgba}"/></material>')
    lines += ['  <link name="base_link">', *_visual_xml("base_link"), "  </link>"]
    for i in range(6):
        link = f"link{i + 1}"
        mass, inertia = MASS[i], INERTIA[i]
        note = None
        if i == 0:
            mass, inertia = LINK1_FIX["mass"], LINK1_FIX["inertia"]
            note = (
                "fix 1: [C94] m = 0, I = (0, 0.35, 0); ASSUMED m = 1, "
                "Ixx = Izz = 0.18 (no effect on torques)"
            )
        if i == 2:
            inertia = (inertia[0], inertia[1], LINK3_IZZ)
            note = (
                f"fix 2: [C94] Izz = 0.0125 breaks the triangle inequality; "
                f"raised to {LINK3_IZZ!r}"
            )
        xyz, rpy = _inertial_origin(i)
        lines.append(f'  <link name="{link}">')
        lines.append("    <inertial>")
        if note:
            lines.append(f"      <!-- {note} -->")
        lines += [
            f'      <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
            f'      <mass value="{_fmt(mass)}"/>',
            f'      <inertia ixx="{_fmt(inertia[0])}" iyy="{_fmt(inertia[1])}" '
            f'izz="{_fmt(inertia[2])}" ixy="0" ixz="0" iyz="0"/>',
            "    </inertial>",
            *_visual_xml(link),
            "  </link>",
        ]
    for i in range(6):
        parent = "base_link" if i == 0 else f"link{i}"
        if i == 0:
            xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        else:
            d, a, alpha = DH[i - 1]
            xyz, rpy = (a, 0.0, d), (alpha, 0.0, 0.0)
        lo, hi = QLIM_DEG[i]
        lines += [
            f'  <joint name="joint{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i + 1}"/>',
            f'    <origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_fmt(lo * DEG)}" upper="{_fmt(hi * DEG)}" '
            f'effort="{_fmt(EFFORT_PLACEHOLDER)}" '
            f'velocity="{_fmt(VELOCITY_PLACEHOLDER)}"/>',
            "  </joint>",
        ]
    d6, a6, alpha6 = DH[5]
    lines += [
        "  <!-- DH frame 6 (wrist flange, end effector); Drake URDF extension -->",
        f'  <frame name="ee" link="link6" xyz="{_vec((a6, 0.0, d6))}" '
        f'rpy="{_vec((alpha6, 0.0, 0.0))}"/>',
        "</robot>",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    out = Path(__file__).resolve().parent / "puma560.urdf"
    out.write_text(make_urdf())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
