"""Robots: the motor data loader and, per robot, its model, data and defaults.

The rest of the package names no robot: it asks this package for the default
robot's defaults (:data:`defaults`), plant builders (:func:`add_plant`,
:func:`make_plant`, ...) and data files, and takes the joint count from the
motor set. The one robot shipped is the PUMA560 (``drake_ff.robots.puma560``).
"""

from drake_ff.robots.puma560 import defaults

#: The default robot's plant functions, imported on first use (they need
#: Drake and the motor loader, which imports the configuration loader).
_PLANT_API = {
    "add_plant": "add_puma560",
    "make_plant": "make_plant",
    "joint_positions_limits": "joint_positions_limits",
    "end_effector_frame": "end_effector_frame",
    "bare_arm_inverse_dynamics": "bare_arm_inverse_dynamics",
    "summary_text": "summary_text",
    "link_names": "ARM_LINKS",
}

#: The default robot's design presets and arm-inertia tools (plain data or Drake).
_DESIGN_API = {
    "get_preset": ("design_defaults", "get_preset"),
    "INERTIA_RULES": ("design_defaults", "INERTIA_RULES"),
    "default_reasons": ("design_defaults", "default_reasons"),
    "arm_inertia": ("inertia", "arm_inertia"),
}

__all__ = ["defaults", "model_file", *_PLANT_API, *_DESIGN_API]


def model_file(name: str):
    """A shipped data file of the default robot (models/...)."""
    from drake_ff.robots.puma560.paths import model_file as _model_file

    return _model_file(name)


def default_motor_file():
    """The default robot's shipped motor file."""
    from drake_ff.robots.puma560.paths import MOTOR_FILE

    return model_file(MOTOR_FILE)


def __getattr__(name):
    if name in _DESIGN_API:
        import importlib

        module, attr = _DESIGN_API[name]
        return getattr(
            importlib.import_module(f"drake_ff.robots.puma560.{module}"), attr
        )
    if name in _PLANT_API:
        from drake_ff.robots.puma560 import plant

        return getattr(plant, _PLANT_API[name])
    raise AttributeError(f"module 'drake_ff.robots' has no attribute {name!r}")
