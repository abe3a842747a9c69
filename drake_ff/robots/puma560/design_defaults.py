"""The PUMA560's default designs (presets), read from models/puma560_design.yaml.

Plain data, no Drake: the poles and the design-inertia rule of each preset.
The file's comments say how the poles of the ``robust`` preset were chosen
(a search over the arm's inertia range and a box of motor parameters, with
margins measured continuous and sampled); ``paper-rotor-only`` is the 0.1.0
design (everything at one pole per joint, designed on the rotors alone).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from drake_ff.errors import ConfigError
from drake_ff.robots.puma560.paths import model_file

#: The design file's name in models/.
DESIGN_FILE = "puma560_design.yaml"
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


@lru_cache(maxsize=4)
def load_presets(path=None) -> tuple[str, dict]:
    """``(default preset name, {name: Preset})`` from the design file.

    Raises:
        ConfigError: a missing or malformed file, naming the field.
    """
    from drake_ff.config.loader import read_yaml

    source = str(path or model_file(DESIGN_FILE))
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
    return default, presets


def preset_names() -> list[str]:
    """The names of the shipped presets."""
    return list(load_presets()[1])


def default_preset_name() -> str:
    """The preset used when the configuration names none."""
    return load_presets()[0]


def get_preset(name: str | None = None, where: str = "controller.preset") -> Preset:
    """The preset ``name`` (None: the default one).

    Raises:
        ConfigError: an unknown name, listing the allowed ones.
    """
    default, presets = load_presets()
    name = default if name is None else name
    if name not in presets:
        raise ConfigError(f"{where} = {name!r}; allowed: {', '.join(presets)}")
    return presets[name]


def default_reasons(preset: str | None = None) -> dict:
    """``{joint name: reason}`` of a preset's poles (default: the default preset)."""
    from drake_ff.robots.puma560.defaults import JOINT_NAMES

    chosen = get_preset(preset)
    return {name: chosen.reason(j) for j, name in enumerate(JOINT_NAMES)}
