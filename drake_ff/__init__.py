"""drake_ff: the paper's robust feedforward compensator, on Drake.

An arm (the default robot: drake_ff.robots) driven through the armature
voltages of its DC motors, with no computed-torque term: per joint an inner
state feedback (K, k0), a feedforward branch that inverts it, and an outer
loop (mu, disturbance model of order p) that rejects the arm's load torques.
See README.md and docs/design.md.

The public API is importable from here (loaded on first use, so that
``import drake_ff`` stays cheap)::

    from drake_ff import MinimumJerk, load_config, replace, simulate
    cfg = replace(load_config(), trajectory=MinimumJerk(move_time=0.8))
    results = simulate(cfg)
"""

__version__ = "0.1.0"

#: Public names and the module each lives in.
_API = {
    "drake_ff.config": (
        "LoopSpec",
        "load_config",
        "config_from_data",
        "config_to_data",
        "replace",
        "RobotSpec",
        "PaperCosine",
        "Waypoints",
        "CsvFile",
        "MinimumJerk",
        "Piecewise",
        "RobustFeedforward",
        "FeedforwardOnly",
        "ComputedTorque",
        "PD",
        "Deviations",
        "SimulationConfig",
        "SweepConfig",
    ),
    "drake_ff.sim.closed_loop": (
        "ClosedLoop",
        "Results",
        "build_closed_loop",
        "simulate",
        "make_simulator",
    ),
    "drake_ff.sim.factories": ("design_for", "nominal_motors", "make_controller"),
    "drake_ff.design": ("Design", "design_all"),
    "drake_ff.robots.motors": ("MotorSet", "load_motors"),
    "drake_ff.errors": (
        "DrakeFFError",
        "ConfigError",
        "DesignError",
        "SimulationError",
    ),
}
_WHERE = {name: module for module, names in _API.items() for name in names}

__all__ = ["__version__", *_WHERE]


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'drake_ff' has no attribute {name!r}")
