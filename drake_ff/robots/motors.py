"""DC motors' parameters: typed dataclasses, loaded and validated.

A motor file (one per robot folder, e.g. ``models/puma560/motors.yaml``) lists
one motor per driven joint, named as the joint; it says where every value
comes from and which are assumed. A value is a plain number, or a mapping
``{value: 1.6, uncertainty: 0.4, source: assumed}``: ``uncertainty`` is the
relative spread in [0, 1) (the certificate's motor box and the sweep's
default spreads use it), ``source`` a citation key or ``assumed``.
Conventions used in every equation of drake_ff (design, diagram and analysis
alike):

- ``gear_ratio`` is the magnitude ``|G| > 0``. Voltage, current, torque and
  angle are all measured in the joint's positive direction, so the sign of a
  sourced G (a motor turning against the joint) plays no part in the
  dynamics; it is kept in ``motor_direction`` and used only to pick which
  motor-side Coulomb value applies to which joint direction.
- Motor-side rotor inertia ``Jm``, viscous friction ``Bm`` and Coulomb
  friction ``Tc`` become ``G^2 Jm``, ``G^2 Bm`` and ``|G| Tc`` at the joint.
- Per joint: ``L di/dt = v - R i - Kb G qdot``, joint torque ``G Km i``.

Matching a motor file to a model's joints is the robot's job
(:meth:`drake_ff.robots.robot.Robot.load_motors`).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field

from drake_ff.errors import ConfigError
from drake_ff.loader import from_dict, read_yaml

#: Keys of a parameter given as a mapping.
VALUE_KEYS = ("value", "uncertainty", "source")


@dataclass
class MotorParameters:
    """One joint's DC motor and gearbox. SI units throughout."""

    # Name of the joint this motor drives, as in the model file.
    name: str
    # Jm: rotor inertia, motor side [kg m^2].
    rotor_inertia: float
    # Bm: viscous friction, motor side [N m s/rad].
    viscous_friction: float
    # Tc+: Coulomb friction for positive motor speed, motor side [N m] (>= 0).
    coulomb_friction_positive: float
    # Tc-: Coulomb friction for negative motor speed, motor side [N m] (<= 0).
    coulomb_friction_negative: float
    # |G|: gear ratio magnitude, motor angle / joint angle [-] (> 0).
    gear_ratio: float
    # Sign of the sourced gear ratio (+1 or -1), the motor's turning direction.
    motor_direction: int
    # Km: torque constant [N m/A].
    torque_constant: float
    # Kb: back-emf constant [V s/rad]; equal to Km in SI units.
    back_emf_constant: float
    # R: armature resistance [ohm].
    resistance: float
    # L: armature inductance [H].
    inductance: float
    # Largest armature voltage magnitude the amplifier gives [V].
    voltage_limit: float
    # Largest armature current magnitude [A].
    current_limit: float
    # Largest motor speed magnitude, motor side [rad/s].
    speed_limit: float
    # Incremental encoder on the motor shaft: counts per motor revolution
    # (lines x 4 with quadrature) [-] (> 0). The joint angle is measured in
    # steps of 2 pi / (encoder_counts |G|).
    encoder_counts: float = 4000.0
    # Relative uncertainty of parameters, by field name [-] in [0, 1) (from
    # the file's ``{value, uncertainty}`` form; empty: none given).
    uncertainty: dict[str, float] = field(default_factory=dict, compare=False)
    # Source of parameters, by field name (``assumed`` or a citation key).
    sources: dict[str, str] = field(default_factory=dict, compare=False)

    @property
    def encoder_resolution(self) -> float:
        """Joint-angle step of the encoder, ``2 pi / (counts |G|)`` [rad]."""
        return 2.0 * math.pi / (self.encoder_counts * self.gear_ratio)

    def validate(self, where: str = "") -> None:
        """Raises ConfigError naming the joint, field, value and what is allowed."""
        label = where or f"joint '{self.name}'"
        positive = (
            "rotor_inertia",
            "gear_ratio",
            "torque_constant",
            "back_emf_constant",
            "resistance",
            "inductance",
            "voltage_limit",
            "current_limit",
            "speed_limit",
            "encoder_counts",
        )
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(
                    f"{label}: {f.name} = {value!r} is not finite; "
                    "allowed: a finite number"
                )
        for name in positive:
            value = getattr(self, name)
            if not value > 0.0:
                hint = ""
                if name == "gear_ratio" and value < 0:
                    hint = (
                        " (drake_ff takes the magnitude |G|; put the sign of a "
                        "sourced negative G in motor_direction)"
                    )
                raise ConfigError(
                    f"{label}: {name} = {value!r}; allowed: a number > 0{hint}"
                )
        if self.viscous_friction < 0.0:
            raise ConfigError(
                f"{label}: viscous_friction = {self.viscous_friction!r}; "
                "allowed: a number >= 0"
            )
        if self.coulomb_friction_positive < 0.0:
            raise ConfigError(
                f"{label}: coulomb_friction_positive = "
                f"{self.coulomb_friction_positive!r}; allowed: a number >= 0"
            )
        if self.coulomb_friction_negative > 0.0:
            raise ConfigError(
                f"{label}: coulomb_friction_negative = "
                f"{self.coulomb_friction_negative!r}; allowed: a number <= 0"
            )
        if self.motor_direction not in (1, -1):
            raise ConfigError(
                f"{label}: motor_direction = {self.motor_direction!r}; allowed: 1 or -1"
            )
        km, kb = self.torque_constant, self.back_emf_constant
        if abs(km - kb) > 1e-9 * max(abs(km), abs(kb)):
            raise ConfigError(
                f"{label}: back_emf_constant = {kb!r} differs from "
                f"torque_constant = {km!r}; allowed: equal values (Kb = Km in SI "
                "units for a permanent-magnet DC motor)"
            )

    # Joint-side quantities, the forms the plant and the equations use.
    @property
    def reflected_inertia(self) -> float:
        """G^2 Jm [kg m^2], the rotor inertia seen at the joint."""
        return self.gear_ratio**2 * self.rotor_inertia

    @property
    def joint_damping(self) -> float:
        """G^2 Bm [N m s/rad], the viscous friction seen at the joint."""
        return self.gear_ratio**2 * self.viscous_friction


@dataclass
class MotorSet:
    """The motors of all joints, in the model's joint order."""

    joints: list[MotorParameters] = field(default_factory=list)
    # The robot the set was loaded for (drake_ff.robots.robot.Robot), or None.
    robot: object = field(default=None, compare=False, repr=False)

    @property
    def names(self) -> list[str]:
        return [m.name for m in self.joints]

    def __len__(self) -> int:
        return len(self.joints)

    def __iter__(self):
        return iter(self.joints)

    def __getitem__(self, i) -> MotorParameters:
        return self.joints[i]

    def validate(self, source: str = "motor file") -> None:
        """Checks every motor and that each joint appears once."""
        if not self.joints:
            raise ConfigError(
                f"{source}: joints is empty; allowed: one motor per joint"
            )
        seen = set()
        for i, m in enumerate(self.joints):
            if m.name in seen:
                raise ConfigError(
                    f"{source}: joints[{i}].name = '{m.name}' appears twice; "
                    "allowed: each joint once"
                )
            seen.add(m.name)
            m.validate(where=f"{source}: joint '{m.name}'")

    @classmethod
    def from_entries(cls, entries, *, source: str = "motor file", robot=None):
        """A validated set from the file's joint entries (plain data)."""
        motors = []
        for i, entry in enumerate(entries):
            name = entry.get("name", f"#{i}") if isinstance(entry, dict) else f"#{i}"
            where = f"{source}: joint '{name}'"
            values, spread, sources = _split_values(entry, where)
            m = from_dict(MotorParameters, values, where=where)
            m.uncertainty, m.sources = spread, sources
            motors.append(m)
        result = cls(joints=motors, robot=robot)
        result.validate(source=source)
        return result

    def assumed_fields(self) -> dict[str, list[str]]:
        """Per joint, the fields whose source is ``assumed``."""
        return {
            m.name: [k for k, v in m.sources.items() if "assumed" in v.lower()]
            for m in self.joints
        }

    def column(self, name: str):
        """One parameter of every joint, as a list (e.g. ``column('resistance')``)."""
        return [getattr(m, name) for m in self.joints]

    def replace(self, **scales) -> MotorSet:
        """A copy with parameters multiplied per name, e.g. ``resistance=1.1``.

        A scale may be a number (all joints) or a sequence (one per joint).
        The original set is never changed.
        """
        out = []
        for j, m in enumerate(self.joints):
            changes = {}
            for name, s in scales.items():
                factor = s[j] if isinstance(s, list | tuple) else s
                changes[name] = getattr(m, name) * factor
            out.append(dataclasses.replace(m, **changes))
        return MotorSet(joints=out, robot=self.robot)


def _split_values(entry, where: str):
    """``(plain values, uncertainties, sources)`` of one joint's entry."""
    if not isinstance(entry, dict):
        raise ConfigError(f"{where}: expected a mapping of fields, got {entry!r}")
    values, spread, sources = {}, {}, {}
    for key, v in entry.items():
        if isinstance(v, dict):
            unknown = set(v) - set(VALUE_KEYS)
            if unknown or "value" not in v:
                raise ConfigError(
                    f"{where}: {key} = {v!r}; allowed: a number, or a mapping "
                    "with 'value' and optionally 'uncertainty' (relative, in "
                    "[0, 1)) and 'source'"
                )
            u = v.get("uncertainty")
            if u is not None:
                if (
                    isinstance(u, bool)
                    or not isinstance(u, int | float)
                    or not 0.0 <= u < 1.0
                ):
                    raise ConfigError(
                        f"{where}: {key}.uncertainty = {u!r}; allowed: a "
                        "relative uncertainty in [0, 1)"
                    )
                spread[key] = float(u)
            if v.get("source") is not None:
                sources[key] = str(v["source"])
            values[key] = v["value"]
        else:
            values[key] = v
    return values, spread, sources


_COMMENT = re.compile(r"\s*(-\s*)?(\w+):\s*[^#]*#(.*)")


def _comment_sources(path) -> dict[str, dict[str, str]]:
    """Per joint, the fields whose trailing comment says ``assumed``."""
    out: dict[str, dict[str, str]] = {}
    joint = None
    with open(path) as f:
        for line in f:
            m = re.match(r"\s*-\s*name:\s*(\S+)", line)
            if m:
                joint = m.group(1)
                out[joint] = {}
                continue
            m = _COMMENT.match(line)
            if joint and m and "assumed" in m.group(3).lower():
                out[joint][m.group(2)] = "assumed"
    return out


def _check_document(data, source: str) -> None:
    """A motor file's document is a mapping with one list, ``joints``."""
    if not isinstance(data, dict):
        raise ConfigError(
            f"{source}: expected a mapping with key 'joints', got {data!r}"
        )
    if "joints" not in data:
        raise ConfigError(f"{source}: missing required key 'joints'")
    if not isinstance(data["joints"], list):
        raise ConfigError(f"{source}: joints must be a list, got {data['joints']!r}")
    unknown = set(data) - {"joints"}
    if unknown:
        raise ConfigError(
            f"{source}: unknown key {sorted(map(repr, unknown))[0]}; "
            "allowed keys: joints"
        )


def load_motor_data(path) -> list:
    """The joint entries of a motor file (plain data, not yet validated).

    A field whose comment says ``assumed`` gets that as its source.
    """
    data = read_yaml(path)
    _check_document(data, f"motor file '{path}'")
    comments = _comment_sources(path)
    out = []
    for entry in data["joints"]:
        if isinstance(entry, dict):
            entry = dict(entry)
            for key in comments.get(str(entry.get("name")), {}):
                if key in entry and not isinstance(entry[key], dict):
                    entry[key] = {"value": entry[key], "source": "assumed"}
        out.append(entry)
    return out


def motors_from_data(data, *, source: str = "motor file") -> MotorSet:
    """Builds and validates a MotorSet from plain data (as read from YAML)."""
    _check_document(data, source)
    return MotorSet.from_entries(data["joints"], source=source)
