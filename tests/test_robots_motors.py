"""Tests of the motor file and its loaders (robots.motors, loader)."""

from __future__ import annotations

import copy
import math
import re

import pytest
import yaml

from drake_ff.errors import ConfigError
from drake_ff.robots import get_robot, load_motors, model_file
from drake_ff.robots.motors import MotorParameters

PUMA560_JOINTS = get_robot("puma560").joint_names

MOTOR_FILE = "motors.yaml"


def shipped_data() -> dict:
    return yaml.safe_load(model_file(MOTOR_FILE).read_text())


def _set(field, value, joint=0):
    def mutate(data):
        data["joints"][joint][field] = value

    return mutate


def _delete(field, joint=0):
    def mutate(data):
        del data["joints"][joint][field]

    return mutate


def _rename(old, new, joint=0):
    def mutate(data):
        entry = data["joints"][joint]
        entry[new] = entry.pop(old)

    return mutate


def _drop_joint(data):
    del data["joints"][5]


def _extra_joint(data):
    data["joints"].append(copy.deepcopy(data["joints"][5]))
    data["joints"][6]["name"] = "joint7"


def _both_constants(value, joint=0):
    def mutate(data):
        data["joints"][joint]["torque_constant"] = value
        data["joints"][joint]["back_emf_constant"] = value

    return mutate


# (case id, mutation, words every message must contain: joint, field, value,
# what is allowed)
BAD_FILES = [
    ("missing field", _delete("resistance", 1), ["joint2", "resistance", "missing"]),
    (
        "unknown field",
        _rename("resistance", "resistence", 2),
        ["joint3", "resistence", "did you mean 'resistance'", "allowed keys"],
    ),
    ("zero R", _set("resistance", 0.0), ["joint1", "resistance", "0.0", "> 0"]),
    (
        "negative R",
        _set("resistance", -1.6, 3),
        ["joint4", "resistance", "-1.6", "> 0"],
    ),
    ("zero L", _set("inductance", 0.0, 4), ["joint5", "inductance", "0.0", "> 0"]),
    (
        "negative L",
        _set("inductance", -4e-3, 5),
        ["joint6", "inductance", "-0.004", "> 0"],
    ),
    ("zero Jm", _set("rotor_inertia", 0.0), ["joint1", "rotor_inertia", "0.0", "> 0"]),
    (
        "negative Jm",
        _set("rotor_inertia", -2e-4, 1),
        ["joint2", "rotor_inertia", "-0.0002", "> 0"],
    ),
    (
        "zero Km and Kb",
        _both_constants(0.0, 2),
        ["joint3", "torque_constant", "0.0", "> 0"],
    ),
    (
        "negative Km and Kb",
        _both_constants(-0.228, 3),
        ["joint4", "torque_constant", "-0.228", "> 0"],
    ),
    (
        "zero gear ratio",
        _set("gear_ratio", 0.0),
        ["joint1", "gear_ratio", "0.0", "> 0"],
    ),
    (
        "negative gear ratio",
        _set("gear_ratio", -62.6111),
        ["joint1", "gear_ratio", "-62.6111", "> 0", "motor_direction"],
    ),
    (
        "NaN",
        _set("resistance", float("nan"), 2),
        ["joint3", "resistance", "nan", "finite"],
    ),
    (
        "inf",
        _set("inductance", float("inf"), 4),
        ["joint5", "inductance", "inf", "finite"],
    ),
    (
        "-inf",
        _set("viscous_friction", float("-inf")),
        ["joint1", "viscous_friction", "-inf", "finite"],
    ),
    (
        "five joints",
        _drop_joint,
        ["do not match", "missing joint6", "joint1, joint2, joint3, joint4, joint5,"],
    ),
    ("seven joints", _extra_joint, ["do not match", "not in the model", "joint6)"]),
    (
        "unknown joint name",
        _set("name", "elbow", 2),
        ["elbow", "not in the model: elbow", "missing joint3", "joint6"],
    ),
    ("duplicate joint", _set("name", "joint1", 1), ["'joint1'", "twice", "once"]),
    (
        "Kb != Km",
        _set("back_emf_constant", 0.3, 1),
        ["joint2", "back_emf_constant", "0.3", "torque_constant", "0.228", "equal"],
    ),
    (
        "string for number",
        _set("resistance", "1.6 ohm", 3),
        ["joint4", "resistance", "'1.6 ohm'", "number"],
    ),
    (
        "bool for number",
        _set("inductance", True, 5),
        ["joint6", "inductance", "True", "number"],
    ),
    (
        "negative viscous friction",
        _set("viscous_friction", -1e-3),
        ["joint1", "viscous_friction", "-0.001", ">= 0"],
    ),
    (
        "positive Tc-",
        _set("coulomb_friction_negative", 0.1, 2),
        ["joint3", "coulomb_friction_negative", "0.1", "<= 0"],
    ),
    (
        "motor direction 2",
        _set("motor_direction", 2),
        ["joint1", "motor_direction", "2", "1 or -1"],
    ),
    (
        "zero voltage limit",
        _set("voltage_limit", 0, 1),
        ["joint2", "voltage_limit", "0", "> 0"],
    ),
]


@pytest.mark.parametrize(
    "mutate, words", [c[1:] for c in BAD_FILES], ids=[c[0] for c in BAD_FILES]
)
def test_bad_motor_file(tmp_path, mutate, words):
    data = shipped_data()
    mutate(data)
    path = tmp_path / "motors.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as info:
        load_motors(path)
    message = str(info.value)
    for word in words:
        assert word in message, f"'{word}' not in the message: {message}"
    assert str(path) in message, f"the file is not named: {message}"
    assert "\n" not in message, f"message should be one line: {message!r}"


@pytest.mark.parametrize(
    "text, words",
    [
        (
            "joints:\n  - name: joint1\n    resistance: [1.6\n",
            ["malformed YAML", "line"],
        ),
        ("joints: {name: joint1", ["malformed YAML"]),
        ("\tjoints: []\n", ["malformed YAML", "line 1"]),
        ("- 1\n- 2\n", ["expected a mapping", "joints"]),
        ("motors: []\n", ["missing required key 'joints'"]),
        ("joints: 3\n", ["joints must be a list", "3"]),
    ],
    ids=[
        "unclosed list",
        "unclosed mapping",
        "tab",
        "top-level list",
        "no joints",
        "joints not a list",
    ],
)
def test_malformed_motor_file(tmp_path, text, words):
    path = tmp_path / "motors.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_motors(path)
    for word in words:
        assert word in str(info.value), f"'{word}' not in: {info.value}"


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_motors(tmp_path / "nope.yaml")


def test_unknown_top_level_key(tmp_path):
    data = shipped_data()
    data["jionts"] = []
    path = tmp_path / "motors.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="unknown key 'jionts'"):
        load_motors(path)


def test_shipped_file_loads():
    motors = load_motors()
    assert motors.names == list(PUMA560_JOINTS), f"joint names {motors.names}"
    g = motors.column("gear_ratio")
    expected = [62.6111, 107.815, 53.7063, 76.0364, 71.923, 76.686]
    assert g == expected, f"|G| = {g}, expected the magnitudes of [C94]'s G"
    assert motors.column("motor_direction") == [-1, 1, -1, 1, 1, 1], "signs of G"
    reflected = [round(m.reflected_inertia, 3) for m in motors]
    assert reflected == [0.784, 2.325, 0.577, 0.191, 0.171, 0.194], (
        f"G^2 Jm = {reflected}, expected the reference's values"
    )
    for m in motors:
        assert m.torque_constant == m.back_emf_constant, f"{m.name}: Kb != Km"


def test_load_motors_does_not_share_state():
    a, b = load_motors(), load_motors()
    a.joints[0].resistance = 99.0
    assert b.joints[0].resistance != 99.0, "two loads share a MotorParameters"
    c = b.replace(resistance=2.0)
    assert c[0].resistance == 2 * b[0].resistance, "replace scales"
    assert b[0].resistance != c[0].resistance, "replace must not change the original"


_VALUE_LINE = re.compile(r"^\s+(?:-\s+)?(\w+):\s*([^#\s][^#]*?)\s*(?:#\s*(.*))?$")
_SOURCE_TAGS = ("[C94]", "[RVC]")


def _value_lines():
    """(line number, joint, field, value text, comment) of every joint value."""
    out = []
    joint = None
    lines = model_file(MOTOR_FILE).read_text().splitlines()
    for n, line in enumerate(lines, start=1):
        m = _VALUE_LINE.match(line)
        if not m:
            continue
        field, value, comment = m.group(1), m.group(2), m.group(3) or ""
        if field == "name":
            joint = value
            continue
        out.append((n, joint, field, value, comment))
    return out


def test_every_value_is_sourced_or_marked_assumed():
    rows = _value_lines()
    fields = [
        f.name
        for f in MotorParameters.__dataclass_fields__.values()
        if f.name not in ("uncertainty", "sources")
    ]
    assert len(rows) == 6 * (len(fields) - 1), (
        f"expected one commented line per joint and field, parsed {len(rows)}"
    )
    for n, joint, field, value, comment in rows:
        low = comment.lower()
        sourced = any(tag in comment for tag in _SOURCE_TAGS)
        derived = field == "back_emf_constant" and "= km" in low
        assert sourced or "assumed" in low or derived, (
            f"line {n} ({joint}.{field} = {value}): comment '{comment}' neither "
            f"cites a source {_SOURCE_TAGS} nor says 'assumed'"
        )
        # An assumption must not pass as a bare citation of a value it is not.
        if field in ("resistance", "inductance", "voltage_limit", "speed_limit"):
            assert "assumed" in low, (
                f"line {n} ({joint}.{field}): no source gives this value; its "
                f"comment '{comment}' must say 'assumed'"
            )
        if field == "torque_constant" and joint != "joint2":
            assert "assumed" in low, (
                f"line {n} ({joint}.{field}): only joint 2's Km is sourced [RVC]"
            )


def test_shipped_values_are_finite_and_positive():
    for m in load_motors():
        for name in ("rotor_inertia", "gear_ratio", "resistance", "inductance"):
            value = getattr(m, name)
            assert math.isfinite(value) and value > 0, f"{m.name}.{name} = {value}"
