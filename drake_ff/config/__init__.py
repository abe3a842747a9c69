"""The loop specification and its strict loader.

:mod:`drake_ff.config.spec` defines the typed tree (:class:`LoopSpec`); a
user's YAML file overrides any subset of its defaults. Unknown keys are an
error that names the nearest valid key (:mod:`drake_ff.loader`); relative
file paths in a configuration resolve against the folder of the file that
names them; files in the 0.1.0 layout are read through
:mod:`drake_ff.config.legacy`. Print the full default file with
``drake-ff config --print-defaults``.
"""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

from drake_ff.config import legacy
from drake_ff.config.spec import (
    ACCELERATION_SOURCES,
    CONTROLLER_NAMES,
    CONTROLLERS,
    INITIAL_CONDITIONS,
    PD,
    PLANT_KINDS,
    SCENARIOS,
    SYSTEM_KINDS,
    TRAJECTORIES,
    TRAJECTORY_HOLD,
    ComputedTorque,
    CsvFile,
    Deviations,
    FeedforwardOnly,
    Friction,
    LoopSpec,
    MinimumJerk,
    Mismatch,
    PaperCosine,
    Payload,
    Piecewise,
    PoleDesign,
    RobotSpec,
    RobustFeedforward,
    Sampling,
    Saturation,
    Sensing,
    SimulationConfig,
    Waypoints,
    controller_name,
    controller_of_name,
    parse_poles,
    trajectory_length,
)
from drake_ff.config.sweep import SweepConfig
from drake_ff.errors import ConfigError
from drake_ff.loader import _convert, from_dict, nearest, read_yaml, to_dict

__all__ = [
    "ACCELERATION_SOURCES",
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "INITIAL_CONDITIONS",
    "PD",
    "PLANT_KINDS",
    "SCENARIOS",
    "SYSTEM_KINDS",
    "TRAJECTORIES",
    "TRAJECTORY_HOLD",
    "ComputedTorque",
    "CsvFile",
    "Deviations",
    "FeedforwardOnly",
    "Friction",
    "LoopSpec",
    "MinimumJerk",
    "Mismatch",
    "PaperCosine",
    "Payload",
    "Piecewise",
    "PoleDesign",
    "RobotSpec",
    "RobustFeedforward",
    "Sampling",
    "Saturation",
    "Sensing",
    "SimulationConfig",
    "SweepConfig",
    "Waypoints",
    "config_from_data",
    "config_to_data",
    "controller_name",
    "controller_of_name",
    "defaults_for",
    "load_config",
    "parse_poles",
    "replace",
    "trajectory_length",
]

#: The top-level keys a file may hold (the 0.1.0 ones too, for the hints).
_TOP_KEYS = [f.name for f in dataclasses.fields(LoopSpec)]


def config_from_data(
    data, *, source: str = "config", base_dir=None, scenario=None
) -> LoopSpec:
    """A validated LoopSpec from plain data; missing keys keep their defaults.

    ``scenario``, a function of the robot's default specification (e.g. the
    realistic servo's settings), makes the base that ``data`` overrides field
    by field: a scenario never resets a field the data sets.

    Args:
        data: the parsed YAML document (mappings, lists, scalars; ``!Tag``
            mappings as :class:`drake_ff.loader.Tagged`).
        source: names the document in error messages.
        base_dir: folder that relative file paths resolve against (the YAML
            file's folder); None leaves them relative to the working folder.
    """
    if data is None:
        data = {}
    try:
        if isinstance(data, dict):
            for key in data:
                if key not in _TOP_KEYS and key not in legacy.LEGACY_TOP:
                    raise ConfigError(
                        f"LoopSpec: unknown key {key!r}"
                        f"{nearest(key, _TOP_KEYS + list(legacy.LEGACY_TOP))}; "
                        f"allowed keys: {', '.join(_TOP_KEYS)}"
                    )
        else:
            raise ConfigError(f"Config: expected a mapping of sections, got {data!r}")
        sweep = data.get("sweep")
        if isinstance(sweep, dict) and "error_bound" in sweep:
            raise ConfigError(
                f"sweep.error_bound = {sweep['error_bound']!r}: the bound moved to "
                "simulation.error_bound (one bound for every run's verdict and "
                "the sweep's fractions); allowed: simulation.error_bound"
            )
        upgraded = legacy.upgrade(data, source=source)
        base = defaults_for(upgraded.get("robot"), base_dir=base_dir)
        if scenario is not None:
            # A scenario validates its base (and so fixes its duration to the
            # default trajectory's): the file's trajectory sets it again.
            base = scenario(base)
            base.simulation.duration = None
        cfg = from_dict(LoopSpec, upgraded, defaults=base, base_dir=base_dir)
        cfg.validate()
    except ConfigError as e:
        message = str(e)
        if isinstance(data, dict):
            message = legacy.old_names(message, data)
        raise ConfigError(f"{source}: {message}") from None
    return cfg


def defaults_for(robot_data=None, *, base_dir=None) -> LoopSpec:
    """The default specification of the robot a ``robot`` section names.

    Its trajectory is the robot's default move (its descriptor's, or a short
    move inside the joint limits) and its duration null (the trajectory's own
    length, resolved by validation); every other field is the plain default.
    """
    robot = from_dict(
        RobotSpec, robot_data, where="robot", defaults=RobotSpec(), base_dir=base_dir
    )
    spec = LoopSpec(robot=robot)
    # A file that sets no duration runs its trajectory's own length.
    spec.simulation.duration = None
    if robot == RobotSpec():
        return spec
    resolved = robot.resolve()
    folder = resolved.folder or Path(resolved.model_path).parent
    spec.trajectory = _convert(
        resolved.default_move_data(),
        typing.get_type_hints(LoopSpec)["trajectory"],
        f"robot '{resolved.name}': default_move",
        None,
        folder,
    )
    return spec


def load_config(path=None, *, scenario=None) -> LoopSpec:
    """Loads a YAML configuration (None: the defaults) and validates it.

    Relative paths inside the file (``robot.motor_file``, ``robot.model_file``,
    a CSV trajectory's ``path``) resolve against the file's folder.
    ``scenario`` as for :func:`config_from_data`: the base the file overrides.
    """
    if path is None:
        if scenario is None:
            cfg = LoopSpec()
            cfg.validate()
            return cfg
        return config_from_data({}, source="scenario", scenario=scenario)
    return config_from_data(
        read_yaml(path),
        source=f"config '{path}'",
        base_dir=Path(path).resolve().parent,
        scenario=scenario,
    )


def config_to_data(cfg: LoopSpec) -> dict:
    """The plain-data form (tagged unions as ``kind:`` keys), for result files."""
    return to_dict(cfg)


def _replace_path(obj, parts: list[str], value, key: str):
    name = parts[0]
    fields = (
        {f.name: f for f in dataclasses.fields(obj)}
        if dataclasses.is_dataclass(obj)
        else {}
    )
    if name not in fields:
        where = key[: key.index(name) + len(name)] if name in key else key
        raise ConfigError(
            f"replace: '{where}' in '{key}' is not a field of "
            f"{type(obj).__name__}{nearest(name, fields)}; allowed: "
            f"{', '.join(fields) or '(no fields)'}"
        )
    current = getattr(obj, name)
    if len(parts) == 1:
        tp = typing.get_type_hints(type(obj))[name]
        new = (
            _convert(value, tp, key, current) if not _is_instance(value, tp) else value
        )
    else:
        new = _replace_path(current, parts[1:], value, key)
    return dataclasses.replace(obj, **{name: new})


def _is_instance(value, tp) -> bool:
    """True when ``value`` is already a dataclass the field can hold."""
    if not dataclasses.is_dataclass(value):
        return False
    args = typing.get_args(tp) or (tp,)
    return any(isinstance(a, type) and isinstance(value, a) for a in args)


def replace(cfg: LoopSpec, **changes) -> LoopSpec:
    """A validated copy with fields changed by dotted path.

    E.g. ``replace(cfg, **{"simulation.duration": 0.5})`` or
    ``replace(cfg, trajectory=Waypoints(...))``. Values are plain data
    (converted and checked as the loader does) or dataclass instances. The
    0.1.0 keys (``scenario``, ``design.p``, ``robustness.payload_mass``, ...)
    are accepted and mapped (:data:`drake_ff.config.legacy.KEY_MAP`). The
    original is untouched.
    """
    out = cfg
    for key, value in changes.items():
        new = legacy.new_key(key)
        if new != key:
            value = legacy.convert_value(key, value)
        out = _replace_path(out, new.split("."), value, new)
    out.validate()
    return out
