"""A robot's default designs (presets), read from its design file.

Plain data, no Drake: the poles and the design-inertia rule of each preset,
one row of poles per joint in the model's joint order. A robot folder names
its design file in its descriptor (``design_file``); the file's comments say
how its poles were chosen (e.g. ``models/puma560/design.yaml``). A robot
without one gets its gains from the rule relative to each motor's model
(:func:`drake_ff.design.motor_rule_poles`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

from drake_ff.errors import ConfigError

#: The design-inertia rules a preset (or ``controller.inertia``) may name.
INERTIA_RULES = ("rotor", "rotor+arm-mean")


@dataclass(frozen=True)
class Preset:
    """One named default design.

    Attributes:
        name: the preset's name (``controller.preset``).
        inertia: the design-inertia rule, one of :data:`INERTIA_RULES`.
        outer_poles: ``{p: [[pole, ...] per joint]}`` [1/s], complex.
    """

    name: str
    inertia: str
    outer_poles: dict
    reasons: tuple = ()

    def reason(self, joint: int) -> str:
        """Why joint ``joint``'s poles are where they are (from the design file)."""
        if joint < len(self.reasons):
            return self.reasons[joint]
        return f"preset {self.name!r} of the robot's design file"

    def poles(self, p: int) -> list:
        """Per joint the p + 3 outer poles [1/s] of this preset."""
        if p not in self.outer_poles:
            raise ConfigError(
                f"design preset {self.name!r} has no poles for p = {p}; allowed: "
                f"p in {sorted(self.outer_poles)}"
            )
        return [list(row) for row in self.outer_poles[p]]


def _pole(z, where: str) -> complex:
    if isinstance(z, bool):
        raise ConfigError(f"{where} = {z!r}; allowed: a number or [re, im]")
    if isinstance(z, int | float):
        return complex(z, 0.0)
    if isinstance(z, list) and len(z) == 2:
        return complex(float(z[0]), float(z[1]))
    raise ConfigError(f"{where} = {z!r}; allowed: a number or [re, im]")


@dataclass(frozen=True)
class Presets:
    """The presets of one design file.

    Attributes:
        default: the preset used when the configuration names none.
        by_name: ``{name: Preset}``.
        source: the design file.
    """

    default: str
    by_name: dict
    source: str
    # The realistic servo's sampled laws ``{joint: [poles [1/s]]}`` (the
    # design file's ``sampled_outer_poles``; empty: the controller's poles).
    sampled_outer_poles: dict = field(default_factory=dict)

    def names(self) -> list[str]:
        return list(self.by_name)

    def get(self, name: str | None = None, where: str = "controller.preset"):
        """The preset ``name`` (None: the default one).

        Raises:
            ConfigError: an unknown name, listing the allowed ones.
        """
        name = self.default if name is None else name
        if name not in self.by_name:
            raise ConfigError(f"{where} = {name!r}; allowed: {', '.join(self.by_name)}")
        return self.by_name[name]


@lru_cache(maxsize=8)
def load_presets(path) -> Presets:
    """The presets of the design file at ``path``.

    Raises:
        ConfigError: a missing or malformed file, naming the field.
    """
    from drake_ff.loader import read_yaml

    source = str(path)
    data = read_yaml(source)
    if not isinstance(data, dict) or not isinstance(data.get("presets"), dict):
        raise ConfigError(f"design file '{source}': expected a mapping 'presets'")
    presets = {}
    for name, entry in data["presets"].items():
        where = f"design file '{source}': presets.{name}"
        if not isinstance(entry, dict):
            raise ConfigError(f"{where}: expected a mapping")
        rule = entry.get("inertia")
        if rule not in INERTIA_RULES:
            raise ConfigError(
                f"{where}.inertia = {rule!r}; allowed: {', '.join(INERTIA_RULES)}"
            )
        poles = {}
        for p, rows in (entry.get("outer_poles") or {}).items():
            if not isinstance(rows, list):
                raise ConfigError(f"{where}.outer_poles.{p}: expected a list per joint")
            poles[int(p)] = tuple(
                tuple(
                    _pole(z, f"{where}.outer_poles.{p}[{j}][{k}]")
                    for k, z in enumerate(row)
                )
                for j, row in enumerate(rows)
            )
        reasons = tuple(str(r) for r in (entry.get("reasons") or []))
        presets[str(name)] = Preset(
            name=str(name), inertia=rule, outer_poles=poles, reasons=reasons
        )
    default = data.get("default_preset")
    if default not in presets:
        raise ConfigError(
            f"design file '{source}': default_preset = {default!r}; allowed: "
            f"{', '.join(presets)}"
        )
    sampled = data.get("sampled_outer_poles") or {}
    if not isinstance(sampled, dict):
        raise ConfigError(
            f"design file '{source}': sampled_outer_poles = {sampled!r}; "
            "allowed: a mapping {joint: [poles]}"
        )
    return Presets(
        default=default,
        by_name=presets,
        source=source,
        sampled_outer_poles={str(k): [float(z) for z in v] for k, v in sampled.items()},
    )
