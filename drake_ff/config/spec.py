"""The loop specification: one typed tree that says what a run is.

Every command reads a :class:`LoopSpec` and builds its Drake diagram through
the factories of :mod:`drake_ff.sim.factories`, one per part, so no part of
the specification can be accepted and then left out of a run:

- ``robot``: the model and motor files and the plant kind (the full arm, or
  the motors driving only their rotors: the paper's no-load scenario);
- ``trajectory``: the desired motion, one of :data:`TRAJECTORIES`;
- ``controller``: the control law, one of :data:`CONTROLLERS`;
- ``deviations``: how the simulated plant differs from the one the
  controller was designed for (model mismatch, payload, friction, actuator
  saturation, sampled control, sensing);
- ``simulation``: integrator, duration and initial condition;
- ``sweep``: the distributions of a Monte Carlo sweep (``drake-ff sweep``).

Alternatives are tagged unions: in YAML ``trajectory: !Waypoints {...}`` (the
tag is the class name) or, equivalently, ``trajectory: {kind: Waypoints,
...}``; an untagged mapping keeps the default's kind and changes its fields.
The comment above each field is its documentation: ``drake-ff config
--print-defaults`` prints it.

The defaults are the paper's scenario (Figs. 3-6) on the default robot
(:mod:`drake_ff.robots`). This module holds data and its checks only; it
builds no Drake system.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Union

import numpy as np

from drake_ff.config.bounds import PAPER_BOUND
from drake_ff.config.sweep import SweepConfig
from drake_ff.errors import ConfigError


def _default_robot(name: str):
    """A default of the default robot (read when a default is made, so that
    this module needs no robot to be imported)."""
    from drake_ff.robots import default_robot as defaults

    return getattr(defaults, name)


#: The plant kinds of ``robot.plant``.
PLANT_KINDS = ("arm", "rotors_only")
#: The scenario names of 0.1.0, by plant kind (kept in results and messages).
SCENARIO_OF_PLANT = {"arm": "paper", "rotors_only": "no-load"}
PLANT_OF_SCENARIO = {v: k for k, v in SCENARIO_OF_PLANT.items()}
SCENARIOS = tuple(PLANT_OF_SCENARIO)
INITIAL_CONDITIONS = ("held", "cold")
#: Smoothing shapes of the simulated Coulomb friction (``deviations.friction``).
FRICTION_SHAPES = ("tanh", "ramp")
#: Designs of the sampled compensator (``deviations.sampling.method``).
SAMPLED_METHODS = ("emulated", "discrete")
#: The kinds of the card's three systems (``simulation.systems``).
SYSTEM_KINDS = ("compiled", "leaf")
#: Acceleration sources of the state feedback (``deviations.sensing``).
ACCELERATION_SOURCES = ("measured", "filtered_derivative")
#: Estimators of the encoder sensing (drake_ff.systems.encoder.ESTIMATORS).
ESTIMATORS = ("kinematic", "model")


def _path_field(default: str = ""):
    """A file path: relative paths resolve against the YAML file naming them."""
    return field(default=default, metadata={"path": True})


# --------------------------------------------------------------------------
# The robot.


@dataclass
class RobotSpec:
    """The robot: which arm, its motors, and which plant is simulated."""

    # A shipped robot by name (drake-ff summary lists them); "" = the default
    # robot. model_file / motor_file, where given, replace its files.
    name: str = ""
    # A robot folder of your own (its robot.yaml names the model and motor
    # files, frames, default move and design file); "" = the named robot.
    # A relative path is relative to the configuration file that names it.
    folder: str = _path_field()
    # Multibody model (URDF or SDFormat) of your own arm; "" = the robot's
    # own. Its revolute joints are the driven joints (model order), the
    # motors are matched to them by name. A robot.yaml beside a model file
    # of your own is its descriptor. Relative to the configuration file.
    model_file: str = _path_field()
    # Motor parameter file; "" = the robot's own (sourced value by value).
    # One motor per model joint, named as the joint. Relative to the
    # configuration file.
    motor_file: str = _path_field()
    # "arm": the full arm, gravity on (the paper's Figs. 3-6); "rotors_only":
    # the motors drive only their rotors, no arm and no gravity (Fig. 2).
    plant: str = "arm"

    def resolve(self):
        """The Robot this section names (drake_ff.robots.robot.Robot), cached.

        Raises:
            ConfigError: an unknown name, a missing or unparsable file.
        """
        from drake_ff.robots import robot_from_files

        base = self.named()
        if not self.model_file and not self.motor_file:
            return base
        return robot_from_files(
            self.model_file or base.model_path,
            self.motor_file or base.motor_path,
            like=base,
        )

    def named(self):
        """The robot that ``name`` or ``folder`` names, before ``model_file``
        and ``motor_file`` replace its files (its design file's reasons were
        measured on its own motors)."""
        from drake_ff.robots import get_robot, robot_from_folder

        if self.folder:
            return robot_from_folder(self.folder)
        return get_robot(self.name or None)

    def load_motors(self):
        """The MotorSet of the robot's motor file, matched to its model.

        Raises:
            ConfigError: the file is missing, unreadable or invalid; the
                message names ``robot.motor_file`` when the file itself is the
                problem.
        """
        path = self.motor_file
        try:
            return self.resolve().load_motors()
        except ConfigError as e:
            if path and "motor file" not in str(e) and "model file" not in str(e):
                raise ConfigError(
                    f"robot.motor_file = {path!r}: {e}; allowed: the path of a "
                    "readable motor YAML file, or '' for the robot's shipped one"
                ) from None
            raise

    def validate(self, where: str = "robot") -> None:
        if self.plant not in PLANT_KINDS:
            from drake_ff.loader import nearest

            raise ConfigError(
                f"{where}.plant = {self.plant!r}{nearest(self.plant, PLANT_KINDS)}; "
                f"allowed: {', '.join(PLANT_KINDS)}"
            )


# --------------------------------------------------------------------------
# Trajectories.


@dataclass
class PaperCosine:
    """Eq. (32): theta_d = a (1 - cos(pi t / T)) per joint, from rest at 0."""

    # a per joint [rad]; the paper uses 0.5 on every joint.
    amplitude: list[float] = field(
        default_factory=lambda: list(_default_robot("PAPER_AMPLITUDE"))
    )
    # T per joint [s] (> 0): the joint goes from 0 to 2a in T; the paper uses 1.
    period: list[float] = field(
        default_factory=lambda: list(_default_robot("PAPER_PERIOD"))
    )

    def validate(self, n: int, where: str = "trajectory") -> None:
        _check_joint_list(self.amplitude, n, f"{where}.amplitude", "[rad]")
        _check_joint_list(self.period, n, f"{where}.period", "[s]", positive=True)


@dataclass
class Waypoints:
    """Joint angles at given times, joined by a quintic spline (C4).

    Interpolation: the degree-5 B-spline through every waypoint with zero
    velocity and acceleration at the first and last one. The compensator
    feeds theta_d''' forward into the voltage, so the jerk must exist and is
    best continuous: a cubic spline's jerk jumps at every waypoint (a step
    in the voltage), the quintic's does not. With two waypoints it is the
    minimum-jerk move. After the last time the trajectory holds its last
    angles.
    """

    # Times of the waypoints [s]: strictly increasing, the first one 0.
    times: list[float] = field(default_factory=lambda: [0.0, 1.0])
    # Joint angles at each time [rad]: one list per waypoint, one angle per
    # joint (the default: rest at 0, then every joint to 0.5 rad).
    positions: list[list[float]] = field(
        default_factory=lambda: [
            [0.0] * _default_robot("JOINT_COUNT"),
            [0.5] * _default_robot("JOINT_COUNT"),
        ]
    )

    def validate(self, n: int, where: str = "trajectory") -> None:
        check_samples(
            np.asarray(self.times, dtype=float),
            self.positions,
            n,
            f"{where}.times",
            f"{where}.positions",
        )


@dataclass
class CsvFile:
    """Joint angles sampled in a CSV file, joined as Waypoints are.

    One row per sample: ``t, q1, ..., qn`` (time [s], then one angle per joint
    [rad]); an optional first row of column names; ``#`` starts a comment.
    Times strictly increasing, the first one 0; the same quintic spline as
    Waypoints, so jerk is continuous; after the last time the last angles
    are held.
    """

    # The CSV file; a relative path is relative to the configuration file.
    path: str = _path_field()

    def validate(self, n: int, where: str = "trajectory") -> None:
        if not self.path:
            raise ConfigError(
                f"{where}.path = ''; allowed: the path of a CSV file of rows t, q1..qn"
            )


@dataclass
class MinimumJerk:
    """A point-to-point move of minimum jerk (Flash & Hogan 1985).

    theta_d = q0 + (q1 - q0) (10 s^3 - 15 s^4 + 6 s^5), s = (t - start) / T:
    at rest at both ends with zero acceleration; before ``start_time`` the
    arm waits at ``start``, after it holds ``goal``.
    """

    # Joint angles at the start [rad], one per joint.
    start: list[float] = field(
        default_factory=lambda: [0.0] * _default_robot("JOINT_COUNT")
    )
    # Joint angles at the goal [rad], one per joint.
    goal: list[float] = field(default_factory=lambda: list(_default_robot("MOVE_GOAL")))
    # Duration T of the move [s] (> 0).
    move_time: float = 1.0
    # When the move begins [s] (>= 0).
    start_time: float = 0.0

    def validate(self, n: int, where: str = "trajectory") -> None:
        _check_joint_list(self.start, n, f"{where}.start", "[rad]")
        _check_joint_list(self.goal, n, f"{where}.goal", "[rad]")
        if not self.move_time > 0:
            raise ConfigError(
                f"{where}.move_time = {self.move_time!r}; allowed: a number > 0 [s]"
            )
        if not self.start_time >= 0:
            raise ConfigError(
                f"{where}.start_time = {self.start_time!r}; allowed: >= 0 [s]"
            )


@dataclass
class Piecewise:
    """Any Drake PiecewisePolynomial (from the Python API only, not from YAML).

    Its value is the desired angles (n x 1) and it needs derivatives up to
    the third; after its end time the last angles are held.
    """

    # A pydrake.trajectories.PiecewisePolynomial with n rows (Python API only).
    polynomial: Any = None

    def validate(self, n: int, where: str = "trajectory") -> None:
        from pydrake.trajectories import PiecewisePolynomial

        if not isinstance(self.polynomial, PiecewisePolynomial):
            raise ConfigError(
                f"{where}.polynomial = {self.polynomial!r}; allowed: a "
                "pydrake.trajectories.PiecewisePolynomial (Python API only)"
            )
        if self.polynomial.rows() != n or self.polynomial.cols() != 1:
            raise ConfigError(
                f"{where}.polynomial is {self.polynomial.rows()} x "
                f"{self.polynomial.cols()}; allowed: {n} x 1 (one row per joint)"
            )

    def to_data(self) -> dict:
        """A description for result files (the polynomial itself is not data)."""
        p = self.polynomial
        if p is None:
            return {"polynomial": None}
        return {
            "polynomial": f"PiecewisePolynomial, {p.get_number_of_segments()} "
            f"segments on [{p.start_time():g}, {p.end_time():g}] s"
        }


#: The trajectory kinds, by tag.
TRAJECTORIES = (PaperCosine, Waypoints, CsvFile, MinimumJerk, Piecewise)
#: The hold after a move's end that a run of the trajectory's own length
#: adds [s]: long enough to see the error settle at the goal.
TRAJECTORY_HOLD = 0.5


def trajectory_length(spec, n: int) -> float:
    """The trajectory's own length [s]: eq. (32)'s 2 T (one cycle, back at
    rest), or the move's end plus :data:`TRAJECTORY_HOLD`."""
    if isinstance(spec, PaperCosine):
        return 2.0 * max(float(t) for t in spec.period)
    if isinstance(spec, MinimumJerk):
        end = spec.start_time + spec.move_time
    elif isinstance(spec, Waypoints):
        end = float(spec.times[-1])
    elif isinstance(spec, CsvFile):
        from drake_ff.config.csv_trajectory import read_trajectory_csv

        end = float(read_trajectory_csv(spec.path, n)[0][-1])
    elif isinstance(spec, Piecewise):
        end = float(spec.polynomial.end_time())
    else:
        raise ConfigError(f"trajectory {spec!r} has no length")
    return end + TRAJECTORY_HOLD


Trajectory = Union[PaperCosine, Waypoints, CsvFile, MinimumJerk, Piecewise]  # noqa: UP007


# --------------------------------------------------------------------------
# Controllers.


@dataclass
class PoleDesign:
    """Pole placement of the paper's compensator (drake_ff.design)."""

    # Disturbance-model order p: 1 (constant disturbance) or 2 (ramp).
    p: int = 1
    # Outer poles per joint [1/s]: a list of p + 3 poles for each joint, each a
    # number or an [re, im] pair; null = the default design.
    outer_poles: list | None = None
    # Inner poles per joint [1/s], 3 each; null = derived from the outer ones.
    inner_poles: list | None = None
    # Disturbance-model coefficients [b1..bp] per joint (eq. 14); null = zeros.
    b: list | None = None
    # Named default design (the robot's design file): "robust" (keeps its
    # margins over the arm's inertia and a +-20-40 % motor box) or
    # "paper-rotor-only" (the 0.1.0 design); null = the robot's default preset.
    preset: str | None = None
    # Inertia the gains are computed on, per joint at the joint side:
    # "rotor" (G^2 Jm, the paper), "rotor+arm-mean" (plus the arm's mean M_jj
    # along the trajectory), or a list of arm inertias [kg m^2] (one per
    # joint) added to G^2 Jm; null = the preset's rule for the preset's poles,
    # "rotor" for poles given in outer_poles.
    inertia: str | list | None = None
    # Simulate a design that is unstable on the arm (otherwise refused, naming
    # the joint and the eigenvalue).
    allow_unstable: bool = False

    def validate(self, n: int, where: str = "controller") -> None:
        if self.p not in (1, 2):
            raise ConfigError(f"{where}.p = {self.p!r}; allowed: 1 or 2")
        self._check_design_choice(n, where)
        for name in ("outer_poles", "inner_poles", "b"):
            v = getattr(self, name)
            if v is not None and len(v) != n:
                raise ConfigError(
                    f"{where}.{name} has {len(v)} entries; allowed: {n}, one "
                    "list per joint"
                )
        parse_poles(self.outer_poles, f"{where}.outer_poles")
        parse_poles(self.inner_poles, f"{where}.inner_poles")

    def _check_design_choice(self, n: int, where: str) -> None:
        """inertia names something that exists (the preset: at design time)."""
        from drake_ff.robots import INERTIA_RULES

        v = self.inertia
        if v is None or (isinstance(v, str) and v in INERTIA_RULES):
            return
        if (
            isinstance(v, list)
            and len(v) == n
            and all(
                isinstance(x, int | float)
                and not isinstance(x, bool)
                and math.isfinite(x)
                and x >= 0
                for x in v
            )
        ):
            return
        raise ConfigError(
            f"{where}.inertia = {v!r}; allowed: "
            f"{', '.join(map(repr, INERTIA_RULES))}, a list of {n} arm inertias "
            ">= 0 [kg m^2], or null"
        )


@dataclass
class RobustFeedforward(PoleDesign):
    """The paper's robust feedforward compensator (Fig. 1, eqs. 3, 26, 28)."""


@dataclass
class FeedforwardOnly(PoleDesign):
    """The paper's feedforward and inner state feedback, without the mu loop.

    The poles are those of the full design (the inner loop's gains and the
    feedforward come from them).
    """


@dataclass
class ComputedTorque:
    """Computed torque (inverse dynamics of the nominal arm) + PI current loop."""

    # Natural frequency w_n of the critically damped outer error dynamics
    # [rad/s] (> 0).
    bandwidth: float = 100.0
    # Bandwidth w_c of the armature current loop [rad/s] (> 0); 20x w_n.
    current_bandwidth: float = 2000.0

    def validate(self, n: int, where: str = "controller") -> None:
        for name in ("bandwidth", "current_bandwidth"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number > 0")


@dataclass
class PD(PoleDesign):
    """Independent-joint PD on the voltage; no model, feedforward or integral.

    Gains per joint: a pole pair of damping ``damping`` at the outer
    bandwidth of the pole design given by the other fields (the paper
    design's, by default); see drake_ff.systems.baselines.
    """

    # Damping ratio of the dominant pole pair [-] (> 0).
    damping: float = 0.7

    def validate(self, n: int, where: str = "controller") -> None:
        super().validate(n, where)
        if not self.damping > 0:
            raise ConfigError(
                f"{where}.damping = {self.damping!r}; allowed: a number > 0"
            )


#: The controller kinds, by tag (compare runs all four, in this order).
CONTROLLERS = (RobustFeedforward, FeedforwardOnly, ComputedTorque, PD)
Controller = Union[RobustFeedforward, FeedforwardOnly, ComputedTorque, PD]  # noqa: UP007
#: The names compare and the result files use for each controller kind.
CONTROLLER_NAMES = {
    RobustFeedforward: "robust_feedforward",
    FeedforwardOnly: "feedforward_only",
    ComputedTorque: "computed_torque",
    PD: "pd_voltage",
}


def controller_name(spec) -> str:
    """The result-file name of a controller spec (robust_feedforward, ...)."""
    return CONTROLLER_NAMES[type(spec)]


def controller_of_name(name: str, like=None):
    """The controller spec of ``name``; design fields copied from ``like``.

    Compare runs every controller on one configuration: the configured
    controller as given, the others with their defaults and the configured
    pole design (so that all use the same design).
    """
    by_name = {cname: c for c, cname in CONTROLLER_NAMES.items()}
    if name not in by_name:
        raise ConfigError(
            f"controller = {name!r}; allowed: {', '.join(CONTROLLER_NAMES.values())}"
        )
    cls = by_name[name]
    if type(like) is cls:
        return like
    out = cls()
    if isinstance(out, PoleDesign) and isinstance(like, PoleDesign):
        for f in dataclasses.fields(PoleDesign):
            setattr(out, f.name, getattr(like, f.name))
    return out


# --------------------------------------------------------------------------
# Deviations of the simulated plant from the nominal one.


@dataclass
class Mismatch:
    """Model mismatch: the design keeps the nominal values, the plant scales them.

    Each factor is one number for all joints (links) or a list, one per joint
    (link); 1 = nominal.
    """

    # Armature resistance R of the simulated motors [-, factor > 0].
    resistance_scale: float | list[float] = 1.0
    # Armature inductance L of the simulated motors [-, factor > 0].
    inductance_scale: float | list[float] = 1.0
    # Torque constant Km and back-emf constant Kb (one constant in SI units) of
    # the simulated motors [-, factor > 0].
    torque_constant_scale: float | list[float] = 1.0
    # Rotor inertia Jm of the simulated motors [-, factor > 0].
    rotor_inertia_scale: float | list[float] = 1.0
    # Viscous friction Bm of the simulated motors [-, factor > 0].
    viscous_friction_scale: float | list[float] = 1.0
    # Mass and rotational inertia of every link of the simulated arm [-, > 0].
    mass_scale: float | list[float] = 1.0

    def validate(self, n: int, where: str = "deviations.mismatch") -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            label = f"{where}.{f.name}"
            values = v if isinstance(v, list) else [v]
            if isinstance(v, list) and len(v) != n:
                raise ConfigError(
                    f"{label} has {len(v)} entries; allowed: one number, or {n} "
                    "(one per joint or link)"
                )
            if not all(x > 0 for x in values):
                raise ConfigError(f"{label} = {v!r}; allowed: factors > 0")

    def per_joint(self, name: str, n: int) -> np.ndarray:
        v = getattr(self, name)
        return np.asarray(v if isinstance(v, list) else [v] * n, dtype=float)


@dataclass
class Payload:
    """A point-like payload at the wrist flange of the simulated arm."""

    # Payload mass [kg] (>= 0); the design does not know it.
    mass: float = 0.0

    def validate(self, where: str = "deviations.payload") -> None:
        if not self.mass >= 0:
            raise ConfigError(f"{where}.mass = {self.mass!r}; allowed: >= 0 [kg]")


@dataclass
class Friction:
    """Coulomb friction in the simulated joints (the design has none)."""

    # Add Coulomb friction: |G| Tc of the motor file at the joint, Tc+ or Tc-
    # picked by the sign of the motor speed motor_direction * qdot, smoothed
    # by tanh(qdot / velocity).
    coulomb: bool = False
    # Smoothing velocity of the Coulomb friction [rad/s, joint side] (> 0).
    velocity: float = 0.01
    # How the sign is smoothed: "tanh" (tanh(qdot / velocity), a symbolic
    # system) or "ramp" (clip(qdot / velocity, -1, 1), C++ blocks, faster).
    shape: str = "tanh"
    # Factor on the motor file's Tc+ and Tc- in the simulated plant (> 0);
    # the compensator's feedforward keeps the file's values.
    coulomb_scale: float = 1.0
    # The sampled compensator's Coulomb feedforward R Tc / (|G| Km), a ramp
    # of the desired velocity of half width `velocity` (needs sampling.rate
    # > 0 and a RobustFeedforward or FeedforwardOnly controller).
    feedforward: bool = False

    def validate(self, where: str = "deviations.friction") -> None:
        for name in ("velocity", "coulomb_scale"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number > 0")
        if self.shape not in FRICTION_SHAPES:
            raise ConfigError(
                f"{where}.shape = {self.shape!r}; allowed: {', '.join(FRICTION_SHAPES)}"
            )


@dataclass
class Saturation:
    """Amplifier voltage limits."""

    # Clip every voltage to +-limit_scale * the motor file's voltage_limit,
    # with back-calculation anti-windup of the compensator's integrators.
    enabled: bool = False
    # Fraction of the motor file's voltage_limit that the amplifier gives [-].
    limit_scale: float = 1.0
    # Back-calculation time constant of the anti-windup [s] (> 0).
    anti_windup_time_constant: float = 0.005

    def validate(self, where: str = "deviations.saturation") -> None:
        for name in ("limit_scale", "anti_windup_time_constant"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number > 0")


@dataclass
class Sampling:
    """Sampled-data control."""

    # Controller sample rate [Hz] (>= 0); 0 = continuous. The measurements are
    # sampled and the voltage held (zero-order hold) at this rate; the paper's
    # compensator then runs as the sampled law of
    # drake_ff.systems.discrete_compensator.
    rate: float = 0.0
    # Computation delay [samples]: 0, or 1 (the voltage computed from the
    # sample at k is applied at k + 1).
    delay: int = 0
    # Design of the sampled compensator: "emulated" (the continuous gains,
    # integrators discretized exactly) or "discrete" (designed for the
    # sampled, delayed plant: poles mapped z = exp(s h)).
    method: str = "emulated"
    # The discrete design's own outer poles [1/s] for the named joints
    # ({shoulder: [-280, -280, -60, -60]}: p + 3 poles each, numbers or [re,
    # im]): the sampled loop of that joint is placed at exp(s h) of these
    # instead of the controller's poles (the continuous design, the ideal
    # runs and the joints not named keep the controller's); null = none.
    # Only with method "discrete" (drake_ff.systems.discrete_compensator.
    # with_sampled_poles).
    outer_poles: dict[str, list] | None = None

    def validate(self, where: str = "deviations.sampling") -> None:
        if not self.rate >= 0:
            raise ConfigError(f"{where}.rate = {self.rate!r}; allowed: >= 0 [Hz]")
        if self.delay not in (0, 1) or isinstance(self.delay, bool):
            raise ConfigError(
                f"{where}.delay = {self.delay!r}; allowed: 0 or 1 [samples]"
            )
        if self.delay and self.rate == 0:
            raise ConfigError(
                f"{where}.delay = {self.delay!r} with rate = 0; allowed: a delay "
                "only with a sample rate > 0"
            )
        if self.method not in SAMPLED_METHODS:
            raise ConfigError(
                f"{where}.method = {self.method!r}; allowed: "
                f"{', '.join(SAMPLED_METHODS)}"
            )
        if self.outer_poles:
            if self.method != "discrete" or self.rate == 0:
                raise ConfigError(
                    f"{where}.outer_poles set with method = {self.method!r}, "
                    f"rate = {self.rate!r}; allowed: only for method = 'discrete' "
                    "with a sample rate > 0"
                )
            for name, poles in self.outer_poles.items():
                label = f"{where}.outer_poles.{name}"
                (row,) = parse_poles([poles], label)
                if not row or any(z.real >= 0 for z in row):
                    raise ConfigError(
                        f"{label} = {poles!r}; allowed: a list of poles with "
                        "negative real parts [1/s]"
                    )


@dataclass
class Sensing:
    """What the controller measures: noise and the acceleration source."""

    # Standard deviation of white Gaussian noise on the measured joint
    # angles [rad] (>= 0), drawn at noise_rate and held in between.
    angle_noise_std: float = 0.0
    # Standard deviation of noise on the measured joint velocities [rad/s].
    velocity_noise_std: float = 0.0
    # Rate at which new noise samples are drawn [Hz] (> 0).
    noise_rate: float = 1000.0
    # Seed of the noise generator (numpy default_rng).
    noise_seed: int = 0
    # Where the state feedback's theta'' comes from: "measured" (the plant's
    # acceleration, the default) or "filtered_derivative" (a second-order
    # Butterworth differentiator of the measured velocity).
    acceleration_source: str = "measured"
    # Bandwidth of the filtered differentiator [rad/s] (> 0).
    estimator_bandwidth: float = 2000.0
    # Incremental encoders on the motor shafts (needs sampling.rate > 0): the
    # angle is counted in steps of 2 pi / (counts |G|), theta' and theta''
    # come from a kinematic observer on the counts (drake_ff.systems.encoder).
    encoder: bool = False
    # Encoder lines per motor revolution (x4 quadrature); 0 = the motor
    # file's encoder_counts.
    encoder_lines: float = 0.0
    # Std of the angle noise added before the count, in counts (>= 0), per
    # joint (so per joint a different angle); seeded by noise_seed.
    encoder_noise_counts: float = 0.0
    # Bandwidth w_o of the observer [rad/s] (> 0): its poles at exp(-w_o h).
    observer_bandwidth: float = 1000.0
    # Estimator of theta' and theta'' from the counts: "kinematic" (a triple
    # integrator, no model) or "model" (the design's motor model driven by
    # the applied voltage, with a load state; drake_ff.systems.encoder).
    estimator: str = "kinematic"

    def validate(self, where: str = "deviations.sensing") -> None:
        for name in ("encoder_lines", "encoder_noise_counts"):
            v = getattr(self, name)
            if not v >= 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number >= 0")
        if not self.observer_bandwidth > 0:
            raise ConfigError(
                f"{where}.observer_bandwidth = {self.observer_bandwidth!r}; "
                "allowed: a number > 0 [rad/s]"
            )
        if self.estimator not in ESTIMATORS:
            raise ConfigError(
                f"{where}.estimator = {self.estimator!r}; allowed: "
                f"{', '.join(ESTIMATORS)}"
            )
        if self.encoder and (
            self.angle_noise_std > 0
            or self.velocity_noise_std > 0
            or self.acceleration_source != "measured"
        ):
            raise ConfigError(
                f"{where}.encoder = true with angle_noise_std / velocity_noise_std "
                "/ acceleration_source set; allowed: the encoder's own noise "
                "(encoder_noise_counts) and observer, or the noise model without "
                "the encoder"
            )
        for name in ("noise_rate", "estimator_bandwidth"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number > 0")
        for name in ("angle_noise_std", "velocity_noise_std"):
            v = getattr(self, name)
            if not v >= 0:
                raise ConfigError(f"{where}.{name} = {v!r}; allowed: a number >= 0")
        if self.acceleration_source not in ACCELERATION_SOURCES:
            raise ConfigError(
                f"{where}.acceleration_source = {self.acceleration_source!r}; "
                f"allowed: {', '.join(ACCELERATION_SOURCES)}"
            )

    def active(self) -> bool:
        """True when the controller sees anything but the exact state."""
        return (
            self.angle_noise_std > 0
            or self.velocity_noise_std > 0
            or self.acceleration_source != "measured"
            or self.encoder
        )


@dataclass
class Deviations:
    """How the simulated plant differs from the one the controller assumes."""

    mismatch: Mismatch = field(default_factory=Mismatch)
    payload: Payload = field(default_factory=Payload)
    friction: Friction = field(default_factory=Friction)
    saturation: Saturation = field(default_factory=Saturation)
    sampling: Sampling = field(default_factory=Sampling)
    sensing: Sensing = field(default_factory=Sensing)

    def validate(self, n: int, plant: str, where: str = "deviations") -> None:
        self.mismatch.validate(n, f"{where}.mismatch")
        self.payload.validate(f"{where}.payload")
        self.friction.validate(f"{where}.friction")
        self.saturation.validate(f"{where}.saturation")
        self.sampling.validate(f"{where}.sampling")
        self.sensing.validate(f"{where}.sensing")
        if self.sensing.encoder and self.sampling.rate == 0:
            raise ConfigError(
                f"{where}.sensing.encoder = true with {where}.sampling.rate = 0; "
                "allowed: the encoder with a sample rate > 0 (its observer runs at "
                "the controller's rate)"
            )
        if self.friction.feedforward and self.sampling.rate == 0:
            raise ConfigError(
                f"{where}.friction.feedforward = true with {where}.sampling.rate "
                "= 0; allowed: the feedforward with a sample rate > 0 (it is part "
                "of the sampled compensator)"
            )
        masses = self.mismatch.per_joint("mass_scale", n)
        if plant != "arm" and (np.any(masses != 1.0) or self.payload.mass != 0.0):
            raise ConfigError(
                f"{where}.mismatch.mass_scale = {self.mismatch.mass_scale!r}, "
                f"{where}.payload.mass = {self.payload.mass!r} with robot.plant = "
                f"{plant!r}, which has no arm; allowed: mass_scale 1 and payload "
                "mass 0, or robot.plant 'arm'"
            )

    def is_nominal(self) -> bool:
        """True when every field keeps its no-deviation default (any seed)."""
        other = dataclasses.replace(
            self,
            sensing=dataclasses.replace(self.sensing, noise_seed=0),
        )
        return other == Deviations()


# --------------------------------------------------------------------------
# Simulation settings.


@dataclass
class SimulationConfig:
    """Drake Simulator settings and the initial condition."""

    # Simulated time [s] (> 0). A file that leaves it out (or sets null)
    # runs the trajectory's own length: eq. (32)'s period 2 T (it ends at
    # rest), or a move's end (a CSV file's or the waypoints' last time, the
    # minimum-jerk move's start plus its time) plus TRAJECTORY_HOLD.
    duration: float | None = 2.0
    # The tracking-error bound of the run's verdict and of a sweep's
    # fractions [rad] (> 0): max |theta - theta_d| on every joint within it
    # meets it (default: the paper's published figure).
    error_bound: float = PAPER_BOUND
    # Drake integration scheme (pydrake.systems.analysis.GetIntegrationSchemes()),
    # or "auto": radau3 (3rd-order implicit) for a continuous loop, whose
    # motors' fast electrical poles (about -R/L) would hold an explicit
    # scheme's step down; runge_kutta3 with steps of at most 2 ms for a loop
    # with discrete events (a sampled compensator, noise samples), where every
    # event would restart an implicit step. The measured steps, errors and
    # times of each scheme: the manual's performance page.
    integrator: str = "auto"
    # Integrator accuracy (relative, error-controlled schemes) (> 0). With
    # radau3 at the 4 ms step cap it mostly sets the Newton tolerance; 5e-3
    # is the loosest value at which 10x tighter moves no joint's max error by
    # more than the summaries' precision (the manual's performance page).
    accuracy: float = 5e-3
    # Largest integrator step [s] (> 0). The tracking errors are about 1e-6 of
    # the angles, below what the error control weighs, so the step cap sets
    # their accuracy (the no-load error follows its exact linear response to
    # within 1 % of its peak at 4 ms; the manual's performance page).
    max_step: float = 0.004
    # Logging period [s]; 0 logs every integrator step (the default: a fixed
    # period forces the integrator to stop at every sample and costs steps).
    log_period: float = 0.0
    # "held": at rest at q(0) = theta_d(0) + initial_offset, the currents
    # holding the arm against gravity and every controller's state set so that
    # its voltage at t = 0 is that holding voltage; "cold": zero currents and
    # controller states (the arm starts to fall).
    initial_condition: str = "held"
    # Offset of q(0) from theta_d(0) per joint [rad]; null = none.
    initial_offset: list[float] | None = None
    # Error control of the integrator; false = fixed steps of max_step (the
    # realistic servo: RK3 at half a sample stays close to an error-controlled
    # run at a fraction of its steps, since error control shrinks every step
    # after a voltage step; the manual's performance page).
    error_control: bool = True
    # The kind of the card's three systems (DC motors, eq. 32 trajectory
    # generator, robust feedforward compensator): "compiled", Diagrams of
    # Drake's C++ blocks (no Python per step); "leaf", pure-Python
    # LeafSystems with the equations written out (same ports, held start and
    # results to 1e-9 rad; slower, Python runs at every derivative). "leaf"
    # needs a !PaperCosine trajectory and a !RobustFeedforward or
    # !FeedforwardOnly controller without saturation, sampling or sensing
    # (those have no leaf kind).
    systems: str = "compiled"

    def validate(self, n: int, where: str = "simulation") -> None:
        for name in ("error_bound", "duration", "accuracy", "max_step"):
            if not getattr(self, name) > 0:
                raise ConfigError(
                    f"{where}.{name} = {getattr(self, name)!r}; allowed: a number > 0"
                )
        if self.log_period < 0:
            raise ConfigError(
                f"{where}.log_period = {self.log_period!r}; "
                "allowed: >= 0 (0 = every step)"
            )
        from pydrake.systems.analysis import GetIntegrationSchemes

        schemes = ["auto", *GetIntegrationSchemes()]
        if self.integrator not in schemes:
            from drake_ff.loader import nearest

            raise ConfigError(
                f"{where}.integrator = {self.integrator!r}"
                f"{nearest(self.integrator, schemes)}"
                f"; allowed: {', '.join(schemes)}"
            )
        if self.initial_condition not in INITIAL_CONDITIONS:
            raise ConfigError(
                f"{where}.initial_condition = {self.initial_condition!r}; allowed: "
                f"{', '.join(INITIAL_CONDITIONS)}"
            )
        if self.initial_offset is not None:
            _check_joint_list(self.initial_offset, n, f"{where}.initial_offset", "rad")
        if self.systems not in SYSTEM_KINDS:
            from drake_ff.loader import nearest

            raise ConfigError(
                f"{where}.systems = {self.systems!r}"
                f"{nearest(str(self.systems), SYSTEM_KINDS)}"
                f"; allowed: {', '.join(SYSTEM_KINDS)}"
            )


# --------------------------------------------------------------------------
# The whole specification.


@dataclass
class LoopSpec:
    """Everything a run needs. Defaults: the paper's scenario (Figs. 3-6)."""

    robot: RobotSpec = field(default_factory=RobotSpec)
    # The desired trajectory: !PaperCosine (eq. 32), !Waypoints, !CsvFile,
    # !MinimumJerk (or, from Python, !Piecewise).
    trajectory: Trajectory = field(default_factory=PaperCosine)
    # The control law: !RobustFeedforward (the paper's), !FeedforwardOnly,
    # !ComputedTorque or !PD.
    controller: Controller = field(default_factory=RobustFeedforward)
    deviations: Deviations = field(default_factory=Deviations)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    sweep: SweepConfig = field(default_factory=SweepConfig)

    @property
    def scenario(self) -> str:
        """The 0.1.0 name of the plant kind: "paper" (arm) or "no-load"."""
        return SCENARIO_OF_PLANT.get(self.robot.plant, self.robot.plant)

    def joint_count(self) -> int:
        """The number of joints: the number of motors in the motor file."""
        return len(self.robot.load_motors())

    def validate(self) -> None:
        """Raises ConfigError naming the field, value and what is allowed."""
        self.robot.validate()
        n = self.joint_count()
        self._check_preset()
        if self.simulation.duration is None:
            if isinstance(self.trajectory, TRAJECTORIES):
                self.trajectory.validate(n)
            self.simulation.duration = trajectory_length(self.trajectory, n)
        if not isinstance(self.trajectory, TRAJECTORIES):
            raise ConfigError(
                f"trajectory = {self.trajectory!r}; allowed: "
                + ", ".join(f"!{c.__name__}" for c in TRAJECTORIES)
            )
        if not isinstance(self.controller, CONTROLLERS):
            raise ConfigError(
                f"controller = {self.controller!r}; allowed: "
                + ", ".join(f"!{c.__name__}" for c in CONTROLLERS)
            )
        self.trajectory.validate(n)
        self.controller.validate(n)
        self.deviations.validate(n, self.robot.plant)
        self.simulation.validate(n)
        self.sweep.validate(plant=self.robot.plant, n=n)
        if self.simulation.systems == "leaf":
            self._check_leaf_parts()

    def _check_preset(self) -> None:
        """``controller.preset`` names a preset of the robot's design file."""
        c = self.controller
        if not isinstance(c, PoleDesign) or c.preset is None:
            return
        presets = self.robot.resolve().presets
        rule = "motor-rule"
        if c.preset == rule:
            return
        if presets is None:
            raise ConfigError(
                f"controller.preset = {c.preset!r}, but robot "
                f"'{self.robot.resolve().name}' has no design file; allowed: "
                f"null or {rule!r} (the rule relative to each motor's model)"
            )
        presets.get(c.preset, where="controller.preset")

    def _check_leaf_parts(self) -> None:
        """The parts ``simulation.systems: leaf`` has a LeafSystem for."""
        value = "simulation.systems = 'leaf'"
        if not isinstance(self.trajectory, PaperCosine):
            raise ConfigError(
                f"{value} with trajectory !{type(self.trajectory).__name__}: "
                "the leaf trajectory generator is eq. (32); allowed: trajectory "
                "!PaperCosine, or simulation.systems: compiled"
            )
        if not isinstance(self.controller, RobustFeedforward | FeedforwardOnly):
            raise ConfigError(
                f"{value} with controller !{type(self.controller).__name__}: "
                "allowed: controller !RobustFeedforward or !FeedforwardOnly, or "
                "simulation.systems: compiled"
            )
        d = self.deviations
        for name, active in (
            ("saturation", d.saturation.enabled),
            ("sampling", d.sampling.rate > 0),
            ("sensing", d.sensing.active()),
        ):
            if active:
                raise ConfigError(
                    f"{value} with deviations.{name}: the leaf compensator is the "
                    f"continuous paper law; allowed: no deviations.{name}, or "
                    "simulation.systems: compiled"
                )


# --------------------------------------------------------------------------
# Checks shared by the sections.


def _check_joint_list(values, n: int, where: str, unit: str, *, positive=False):
    if len(values) != n:
        raise ConfigError(
            f"{where} has {len(values)} entries; allowed: {n}, one per joint"
        )
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{where} = {values}; allowed: finite numbers {unit}")
    if positive and any(v <= 0 for v in values):
        raise ConfigError(f"{where} = {values}; allowed: numbers > 0 {unit}")


def check_samples(t: np.ndarray, positions, n: int, t_where: str, q_where: str):
    """Checks trajectory samples; returns the (m, n) angle array.

    Raises:
        ConfigError: fewer than 2 samples, times not finite, not strictly
            increasing or not starting at 0, rows of the wrong length, or
            angles that are not finite numbers.
    """
    if t.ndim != 1 or t.size < 2:
        raise ConfigError(
            f"{t_where} has {t.size} entries; allowed: at least 2 samples"
        )
    if len(positions) != t.size:
        raise ConfigError(
            f"{q_where} has {len(positions)} rows but {t_where} {t.size}; "
            "allowed: one row of angles per time"
        )
    for k, row in enumerate(positions):
        if len(row) != n:
            raise ConfigError(
                f"{q_where}[{k}] has {len(row)} angles; allowed: {n}, one per joint"
            )
    q = np.asarray(positions, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ConfigError(f"{t_where} = {t.tolist()}; allowed: finite times [s]")
    if t[0] != 0.0:
        raise ConfigError(
            f"{t_where}[0] = {t[0]:g}; allowed: 0 (the run starts at t = 0)"
        )
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ConfigError(
            f"{t_where} are not strictly increasing: {t[k]:g} then {t[k + 1]:g} "
            f"s at samples {k}, {k + 1}; allowed: strictly increasing times"
        )
    if not np.all(np.isfinite(q)):
        k, j = np.argwhere(~np.isfinite(q))[0]
        raise ConfigError(
            f"{q_where}[{k}][{j}] = {q[k, j]!r}; allowed: finite angles [rad]"
        )
    return q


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
