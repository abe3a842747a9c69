"""The 0.1.0 layout of a configuration, read into the loop specification.

0.1.0 files have top-level ``scenario:``, ``motor_file:``, ``design:`` and
``robustness:`` keys and an untagged ``trajectory:`` (eq. 32's amplitude and
period). They keep working: :func:`upgrade` rewrites such a document into
the current layout before it is loaded, and :data:`KEY_MAP` says where each
old key went (``drake-ff config --check`` lists the changes).
"""

from __future__ import annotations

import logging
import re

from drake_ff.errors import ConfigError

log = logging.getLogger("drake_ff")

#: 0.1.0 top-level keys.
LEGACY_TOP = ("scenario", "motor_file", "design", "robustness")
#: 0.1.0 dotted key -> the current one.
KEY_MAP = {
    "scenario": "robot.plant",
    "motor_file": "robot.motor_file",
    "design.p": "controller.p",
    "design.outer_poles": "controller.outer_poles",
    "design.inner_poles": "controller.inner_poles",
    "design.b": "controller.b",
    "robustness.resistance_scale": "deviations.mismatch.resistance_scale",
    "robustness.inductance_scale": "deviations.mismatch.inductance_scale",
    "robustness.torque_constant_scale": "deviations.mismatch.torque_constant_scale",
    "robustness.rotor_inertia_scale": "deviations.mismatch.rotor_inertia_scale",
    "robustness.mass_scale": "deviations.mismatch.mass_scale",
    "robustness.payload_mass": "deviations.payload.mass",
    "robustness.coulomb_friction": "deviations.friction.coulomb",
    "robustness.coulomb_velocity": "deviations.friction.velocity",
    "robustness.voltage_saturation": "deviations.saturation.enabled",
    "robustness.voltage_limit_scale": "deviations.saturation.limit_scale",
    "robustness.anti_windup_time_constant": (
        "deviations.saturation.anti_windup_time_constant"
    ),
    "robustness.sample_rate": "deviations.sampling.rate",
    "robustness.angle_noise_std": "deviations.sensing.angle_noise_std",
    "robustness.velocity_noise_std": "deviations.sensing.velocity_noise_std",
    "robustness.noise_rate": "deviations.sensing.noise_rate",
    "robustness.noise_seed": "deviations.sensing.noise_seed",
    "robustness.acceleration_source": "deviations.sensing.acceleration_source",
    "robustness.estimator_bandwidth": "deviations.sensing.estimator_bandwidth",
}


def _scenario_value(value):
    from drake_ff.config.spec import PLANT_OF_SCENARIO, SCENARIOS

    if not isinstance(value, str) or value not in PLANT_OF_SCENARIO:
        raise ConfigError(
            f"scenario = {value!r}; allowed: {', '.join(SCENARIOS)} (or, in the "
            "current layout, robot.plant: arm | rotors_only)"
        )
    return PLANT_OF_SCENARIO[value]


def new_key(key: str) -> str:
    """The current dotted key of a 0.1.0 one (unchanged when not old)."""
    return KEY_MAP.get(key, key)


def convert_value(key: str, value):
    """An old key's value in the current layout (only ``scenario`` changes)."""
    return _scenario_value(value) if key == "scenario" else value


def _set(data: dict, dotted: str, value, source: str, old: str) -> None:
    node = data
    parts = dotted.split(".")
    for part in parts[:-1]:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(
                f"{source}: '{old}' (0.1.0 layout) and '{part}' both given; "
                f"allowed: one of them ('{old}' is now '{dotted}')"
            )
    if parts[-1] in node:
        raise ConfigError(
            f"{source}: '{old}' (0.1.0 layout) and '{dotted}' both given; "
            f"allowed: one of them ('{old}' is now '{dotted}')"
        )
    node[parts[-1]] = value


def old_names(message: str, data: dict) -> str:
    """``message`` with new keys named as a 0.1.0 document wrote them.

    An error in a 0.1.0 file names the key the user wrote, with its new
    place: ``design.p (now controller.p) = 3; ...``.
    """
    used = [k for k in LEGACY_TOP if k in data]
    pairs = sorted(
        ((new, old) for old, new in KEY_MAP.items() if old.split(".")[0] in used),
        key=lambda p: -len(p[0]),
    )
    for new, old in pairs:
        if new in message and old not in message:
            message = re.sub(
                re.escape(new) + r"((?:\[\d+\])*)",
                lambda m, old=old, new=new: f"{old}{m[1]} (now {new}{m[1]})",
                message,
                count=1,
            )
    return message


def upgrade(data, *, source: str = "config"):
    """A 0.1.0 document rewritten in the current layout (others unchanged).

    Raises:
        ConfigError: an old section is not a mapping, holds an unknown key
            (with the nearest valid one), or clashes with its new place.
    """
    if not isinstance(data, dict) or not any(k in data for k in LEGACY_TOP):
        return data
    from drake_ff.loader import nearest

    out = {k: v for k, v in data.items() if k not in LEGACY_TOP}
    old_keys = []
    for top in LEGACY_TOP:
        if top not in data:
            continue
        value = data[top]
        if top in ("scenario", "motor_file"):
            _set(out, KEY_MAP[top], convert_value(top, value), source, top)
            old_keys.append(top)
            continue
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise ConfigError(
                f"{source}: {top}: expected a mapping of fields, got {value!r}"
            )
        names = [k.split(".", 1)[1] for k in KEY_MAP if k.startswith(f"{top}.")]
        for key, v in value.items():
            if key not in names:
                raise ConfigError(
                    f"{source}: {top}: unknown key {key!r}{nearest(key, names)}; "
                    f"allowed keys: {', '.join(names)}"
                )
            _set(out, KEY_MAP[f"{top}.{key}"], v, source, f"{top}.{key}")
        old_keys.append(top)
    log.debug("%s", layout_note(data, source))
    return out


#: Where each 0.1.0 top-level key went.
NEW_SECTION = {
    "scenario": "robot.plant",
    "motor_file": "robot.motor_file",
    "design": "controller",
    "robustness": "deviations",
}


def layout_note(data, source: str = "config") -> str:
    """One line saying that a document uses the 0.1.0 layout, and the new one
    ('' for a document in the current layout)."""
    if not isinstance(data, dict):
        return ""
    old = [k for k in LEGACY_TOP if k in data]
    if not old:
        return ""
    moves = ", ".join(f"{k}: -> {NEW_SECTION[k]}:" for k in old)
    return (
        f"{source} uses the 0.1.0 layout; it still loads ({moves}; "
        "drake-ff config --print-defaults shows the current one)"
    )
