"""Configuration of Monte Carlo sweeps (the ``sweep:`` section).

Kept apart from drake_ff.config; drake_ff.config imports this module, never
the other way round. The sweep itself is :mod:`drake_ff.studies.sweep`.

Every sample keeps the controller designed for the nominal motors of the
configuration and simulates a perturbed system: on top of the
configuration's ``deviations:``, motor parameters and link masses multiplied
by random factors, a random payload at the wrist, and a random initial offset
of the joint angles. Every default means "no
variation", so a sweep without a ``sweep:`` section repeats the nominal run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from drake_ff.errors import ConfigError

#: Shapes a :class:`Distribution` can take.
DISTRIBUTIONS = ("uniform", "normal")
#: Normal draws beyond this many standard deviations are drawn again.
NORMAL_TRUNCATION = 3.0
#: Motor parameters a sweep can perturb (names of drake_ff.robots.motors fields).
MOTOR_PARAMETERS = (
    "resistance",
    "inductance",
    "torque_constant",
    "rotor_inertia",
    "viscous_friction",
)


@dataclass
class Distribution:
    """A random deviation: ``spread * U(-1, 1)`` or ``spread * N(0, 1)``.

    The normal shape is truncated at ``NORMAL_TRUNCATION`` standard
    deviations (draws beyond are drawn again), so a relative factor
    ``1 + deviation`` stays positive when ``spread`` is small enough.
    """

    # "uniform" (spread is the half-width) or "normal" (spread is the
    # standard deviation, truncated at 3 sigma).
    kind: str = "uniform"
    # Size of the deviation: a fraction of the nominal value [-] for motor
    # parameters and link masses, an angle [rad] for initial offsets (>= 0;
    # 0 = no variation). null (motor parameters only) = each joint's
    # relative uncertainty in the motor file (0 where it gives none).
    spread: float | None = 0.0

    def reach(self, spread: float | None = None) -> float:
        """The largest |deviation| this distribution can draw (with
        ``spread`` in place of its own, e.g. a motor file's uncertainty)."""
        spread = self.spread if spread is None else spread
        return (spread or 0.0) * (NORMAL_TRUNCATION if self.kind == "normal" else 1.0)

    def validate(self, where: str, *, relative: bool, file_spread=False) -> None:
        """Raises ConfigError naming the field, the value and what is allowed."""
        if self.kind not in DISTRIBUTIONS:
            raise ConfigError(
                f"{where}.kind = {self.kind!r}; allowed: {', '.join(DISTRIBUTIONS)}"
            )
        if self.spread is None:
            if not file_spread:
                raise ConfigError(
                    f"{where}.spread = null; allowed: a number >= 0 (null, the "
                    "motor file's uncertainty, only for motor parameters)"
                )
            return
        if not self.spread >= 0.0:
            raise ConfigError(f"{where}.spread = {self.spread!r}; allowed: >= 0")
        if relative and self.reach() >= 1.0:
            limit = (
                f"< {1 / NORMAL_TRUNCATION:.4g} (3 sigma below 1)"
                if self.kind == "normal"
                else "< 1"
            )
            raise ConfigError(
                f"{where}.spread = {self.spread!r} ({self.kind}) could make a "
                f"factor 1 + deviation <= 0; allowed: {limit}"
            )


def _dist() -> Distribution:
    return Distribution()


def _file_dist() -> Distribution:
    return Distribution(spread=None)


@dataclass
class SweepConfig:
    """Parameter distributions of a Monte Carlo sweep.

    Relative distributions multiply the nominal value by ``1 + deviation``.
    The motor parameters' default spread is the motor file's uncertainty of
    each joint (``spread: null``; none where the file gives none).
    """

    # Armature resistance R of the simulated motors, relative [-].
    resistance: Distribution = field(default_factory=_file_dist)
    # Armature inductance L, relative [-].
    inductance: Distribution = field(default_factory=_file_dist)
    # Torque constant Km, relative [-]; the back-emf constant Kb gets the same
    # factor (Kb = Km in SI units for a permanent-magnet motor).
    torque_constant: Distribution = field(default_factory=_file_dist)
    # Rotor inertia Jm (so the reflected G^2 Jm in the plant), relative [-].
    rotor_inertia: Distribution = field(default_factory=_file_dist)
    # Viscous friction Bm (so the joint damping G^2 Bm), relative [-].
    viscous_friction: Distribution = field(default_factory=_file_dist)
    # True: an independent factor per joint for each motor parameter; False:
    # one factor per parameter shared by all joints.
    per_joint: bool = True
    # Mass and rotational inertia of each link (independently), relative [-].
    # Only robot.plant "arm" has links.
    link_mass: Distribution = field(default_factory=_dist)
    # Payload at the wrist flange [kg]: uniform in [min, max] (0 <= min <= max),
    # added to deviations.payload.mass. Only robot.plant "arm" has a wrist.
    payload_mass: list[float] = field(default_factory=lambda: [0.0, 0.0])
    # Initial offset of each joint angle from theta_d(0) [rad], absolute,
    # independent per joint, added to simulation.initial_offset. The arm
    # starts at rest at q(0) = theta_d(0) + offset; with the "held" initial
    # condition the currents hold it against gravity there and the
    # controller's state is set so that its voltage at t = 0 is exactly that
    # holding voltage (drake_ff.sim.closed_loop.ClosedLoop.
    # set_initial_conditions): the loop then has to remove the offset.
    initial_offset: Distribution = field(default_factory=_dist)
    # The simulated Coulomb friction (deviations.friction.coulomb_scale, with
    # deviations.friction.coulomb on), one factor for all joints, relative [-].
    coulomb_friction: Distribution = field(default_factory=_dist)

    def validate(self, where: str = "sweep", plant: str = "arm", n=None) -> None:
        """Raises ConfigError naming the field, the value and what is allowed."""
        for name in MOTOR_PARAMETERS:
            getattr(self, name).validate(
                f"{where}.{name}", relative=True, file_spread=True
            )
        self.link_mass.validate(f"{where}.link_mass", relative=True)
        self.coulomb_friction.validate(f"{where}.coulomb_friction", relative=True)
        self.initial_offset.validate(f"{where}.initial_offset", relative=False)
        pm = self.payload_mass
        if len(pm) != 2 or not (0.0 <= pm[0] <= pm[1]):
            raise ConfigError(
                f"{where}.payload_mass = {pm!r}; allowed: [min, max] with "
                "0 <= min <= max [kg]"
            )
        if plant != "arm" and (self.link_mass.spread > 0 or pm[1] > 0):
            raise ConfigError(
                f"{where}.link_mass / {where}.payload_mass vary the arm, but "
                f"robot.plant = {plant!r} has none; allowed: spread 0 and "
                "payload_mass [0, 0], or robot.plant 'arm'"
            )

    def is_default(self) -> bool:
        """True when the section asks for no variation at all (the default)."""
        return self == SweepConfig()
