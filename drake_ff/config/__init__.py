"""The run configuration: typed dataclasses with the paper scenario as default.

A user's YAML file overrides any subset of the defaults; unknown keys are an
error that names the nearest valid key (drake_ff.config.loader). Print the full
default file with ``drake-ff config --print-defaults``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drake_ff.config.loader import from_dict, read_yaml, to_dict
from drake_ff.config.robustness import RobustnessConfig
from drake_ff.config.sweep import SweepConfig
from drake_ff.errors import ConfigError

N_JOINTS = 6
SCENARIOS = ("paper", "no-load")
INITIAL_CONDITIONS = ("held", "cold")


@dataclass
class TrajectoryConfig:
    """Eq. (32): theta_d = a (1 - cos(pi t / T)), per joint."""

    # a per joint [rad]; the paper uses 0.5 on every joint.
    amplitude: list[float] = field(default_factory=lambda: [0.5] * N_JOINTS)
    # T per joint [s] (> 0); the paper uses 1.
    period: list[float] = field(default_factory=lambda: [1.0] * N_JOINTS)


@dataclass
class DesignConfig:
    """Pole placement (drake_ff.design)."""

    # Disturbance-model order p: 1 (constant disturbance) or 2 (ramp).
    p: int = 1
    # Outer poles per joint [1/s]: a list of p + 3 poles for each joint, each a
    # number or an [re, im] pair; null = the default design.
    outer_poles: list | None = None
    # Inner poles per joint [1/s], 3 each; null = derived from the outer ones.
    inner_poles: list | None = None
    # Disturbance-model coefficients [b1..bp] per joint (eq. 14); null = zeros.
    b: list | None = None


@dataclass
class SimulationConfig:
    """Drake Simulator settings and the initial condition."""

    # Simulated time [s] (> 0).
    duration: float = 2.0
    # Drake integration scheme (pydrake.systems.analysis.GetIntegrationSchemes()).
    integrator: str = "runge_kutta3"
    # Integrator accuracy (relative, error-controlled schemes) (> 0). With RK3
    # and max_step 2 ms, 5e-3 keeps q within 1e-7 rad of a 1e-10 RK5 reference
    # on the paper scenario, the no-load error within 0.6 % of its exact linear
    # response, and 10x tighter moves the max tracking error by under 0.3 %.
    accuracy: float = 5e-3
    # Largest integrator step [s] (> 0). 2 ms: without it the error control
    # lets RK3 stretch to 4 ms where the error is smallest (t = 0.5 s, 1.5 s),
    # which costs the no-load error 6 % of its peak; with it, fewer steps are
    # needed in all than at a tighter accuracy. Per-step logs are then at
    # least every 2 ms.
    max_step: float = 0.002
    # Logging period [s]; 0 logs every integrator step (the default: a fixed
    # period forces the integrator to stop at every sample and costs steps).
    log_period: float = 0.0
    # "held": at rest at q = 0, currents and integrators holding it against
    # gravity; "cold": zero currents and integrators (the arm starts to fall).
    initial_condition: str = "held"


@dataclass
class Config:
    """Everything a run needs. Defaults: the paper's scenario (Figs. 3-6)."""

    # "paper": the full PUMA560 arm; "no-load": the motors drive only their
    # rotors (no arm, no gravity), the paper's Fig. 2.
    scenario: str = "paper"
    # Motor parameter file; "" = the shipped models/puma560_motors.yaml.
    motor_file: str = ""
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    design: DesignConfig = field(default_factory=DesignConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)

    def validate(self) -> None:
        """Raises ConfigError naming the field, value and what is allowed."""
        if self.scenario not in SCENARIOS:
            raise ConfigError(
                f"scenario = {self.scenario!r}; allowed: {', '.join(SCENARIOS)}"
            )
        for name in ("amplitude", "period"):
            v = getattr(self.trajectory, name)
            if len(v) != N_JOINTS:
                raise ConfigError(
                    f"trajectory.{name} has {len(v)} entries; allowed: {N_JOINTS}"
                )
        if any(t <= 0 for t in self.trajectory.period):
            raise ConfigError(
                f"trajectory.period = {self.trajectory.period}; "
                "allowed: numbers > 0 [s]"
            )
        s = self.simulation
        for name in ("duration", "accuracy", "max_step"):
            if not getattr(s, name) > 0:
                raise ConfigError(
                    f"simulation.{name} = {getattr(s, name)!r}; allowed: a number > 0"
                )
        if s.log_period < 0:
            raise ConfigError(
                f"simulation.log_period = {s.log_period!r}; "
                "allowed: >= 0 (0 = every step)"
            )
        from pydrake.systems.analysis import GetIntegrationSchemes

        schemes = GetIntegrationSchemes()
        if s.integrator not in schemes:
            from drake_ff.config.loader import nearest

            raise ConfigError(
                f"simulation.integrator = {s.integrator!r}"
                f"{nearest(s.integrator, schemes)}"
                f"; allowed: {', '.join(schemes)}"
            )
        if s.initial_condition not in INITIAL_CONDITIONS:
            raise ConfigError(
                f"simulation.initial_condition = {s.initial_condition!r}; allowed: "
                f"{', '.join(INITIAL_CONDITIONS)}"
            )
        if self.design.p not in (1, 2):
            raise ConfigError(f"design.p = {self.design.p!r}; allowed: 1 or 2")
        for name in ("outer_poles", "inner_poles", "b"):
            v = getattr(self.design, name)
            if v is not None and len(v) != N_JOINTS:
                raise ConfigError(
                    f"design.{name} has {len(v)} entries; allowed: {N_JOINTS}, one "
                    "list per joint"
                )
        parse_poles(self.design.outer_poles, "design.outer_poles")
        parse_poles(self.design.inner_poles, "design.inner_poles")
        self.robustness.validate()


def parse_poles(per_joint, where: str):
    """Per-joint pole lists from YAML (numbers or [re, im] pairs), as complex."""
    if per_joint is None:
        return None
    out = []
    for j, poles in enumerate(per_joint):
        if not isinstance(poles, list):
            raise ConfigError(f"{where}[{j}] = {poles!r}; allowed: a list of poles")
        row = []
        for k, z in enumerate(poles):
            label = f"{where}[{j}][{k}]"
            if isinstance(z, bool):
                raise ConfigError(f"{label} = {z!r}; allowed: a number or [re, im]")
            if isinstance(z, int | float):
                row.append(complex(z, 0.0))
            elif (
                isinstance(z, list)
                and len(z) == 2
                and all(
                    isinstance(c, int | float) and not isinstance(c, bool) for c in z
                )
            ):
                row.append(complex(z[0], z[1]))
            else:
                raise ConfigError(f"{label} = {z!r}; allowed: a number or [re, im]")
            if not np.isfinite(row[-1]):
                raise ConfigError(f"{label} = {z!r}; allowed: finite values")
        out.append(row)
    return out


def default_config() -> Config:
    return Config()


def config_from_data(data, *, source: str = "config") -> Config:
    """A validated Config from plain data; missing keys keep their defaults."""
    if data is None:
        data = {}
    try:
        cfg = from_dict(Config, data, defaults=Config())
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    try:
        cfg.validate()
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    return cfg


def load_config(path=None) -> Config:
    """Loads a YAML configuration (None: the defaults) and validates it."""
    if path is None:
        cfg = Config()
        cfg.validate()
        return cfg
    return config_from_data(read_yaml(path), source=f"config '{path}'")


def config_to_data(cfg: Config) -> dict:
    return to_dict(cfg)


def replace(cfg: Config, **changes) -> Config:
    """A copy with top-level or dotted-path fields changed, e.g.
    ``replace(cfg, **{"simulation.duration": 0.5})``. The original is untouched.
    """
    data = config_to_data(cfg)
    for key, value in changes.items():
        node = data
        parts = key.split(".")
        for i, part in enumerate(parts[:-1]):
            if not isinstance(node, dict) or part not in node:
                from drake_ff.config.loader import nearest

                where = ".".join(parts[: i + 1])
                choices = list(node) if isinstance(node, dict) else []
                raise ConfigError(
                    f"replace: {where} in '{key}' is not a section of the "
                    f"configuration{nearest(part, choices)}; allowed: "
                    f"{', '.join(k for k in choices if isinstance(node[k], dict))}"
                )
            node = node[part]
        node[parts[-1]] = value
    return config_from_data(data)
