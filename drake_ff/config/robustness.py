"""Configuration of the robustness studies (the ``robustness:`` section).

Kept apart from drake_ff.config so that the studies' options live next to
each other; drake_ff.config imports this module, never the other way round.
Every default means "no deviation": a configuration without a
``robustness:`` section simulates exactly the nominal paper scenario.
The studies themselves are in :mod:`drake_ff.studies.robustness`.
"""

from __future__ import annotations

from dataclasses import dataclass

from drake_ff.errors import ConfigError

#: Acceleration sources of the state feedback.
ACCELERATION_SOURCES = ("measured", "filtered_derivative")


@dataclass
class RobustnessConfig:
    """Deviations of the simulated system from the design's nominal one."""

    # --- Model mismatch: the design keeps the nominal values, the simulated
    # plant multiplies them (1 = nominal). Each is one factor for all joints.
    # Armature resistance R of the simulated motors [-, factor > 0].
    resistance_scale: float = 1.0
    # Armature inductance L of the simulated motors [-, factor > 0].
    inductance_scale: float = 1.0
    # Torque constant Km and back-emf constant Kb (one constant in SI units) of
    # the simulated motors [-, factor > 0].
    torque_constant_scale: float = 1.0
    # Rotor inertia Jm of the simulated motors [-, factor > 0].
    rotor_inertia_scale: float = 1.0
    # Mass and rotational inertia of every link of the simulated arm [-, > 0].
    mass_scale: float = 1.0
    # Point-like payload at the wrist flange of the simulated arm [kg] (>= 0).
    payload_mass: float = 0.0
    # --- Friction.
    # Coulomb friction in the simulated joints: |G| Tc of the motor file at the
    # joint, Tc+ or Tc- picked by the sign of the motor speed
    # motor_direction * qdot, smoothed by tanh(qdot / coulomb_velocity).
    coulomb_friction: bool = False
    # Smoothing velocity of the Coulomb friction [rad/s, joint side] (> 0).
    coulomb_velocity: float = 0.01
    # --- Actuator limits.
    # Clip every voltage to +-voltage_limit_scale * the motor file's limit,
    # with back-calculation anti-windup of the compensator's integrators.
    voltage_saturation: bool = False
    # Fraction of the motor file's voltage_limit that the amplifier gives [-].
    voltage_limit_scale: float = 1.0
    # Back-calculation time constant of the anti-windup [s] (> 0).
    anti_windup_time_constant: float = 0.005
    # --- Sampled-data control.
    # Compensator sample rate [Hz]; 0 = continuous. The measurements are
    # sampled and the voltage held (zero-order hold) at this rate.
    sample_rate: float = 0.0
    # --- Sensing.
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

    def validate(self, where: str = "robustness") -> None:
        """Raises ConfigError naming the field, the value and what is allowed."""
        positive = (
            "resistance_scale",
            "inductance_scale",
            "torque_constant_scale",
            "rotor_inertia_scale",
            "mass_scale",
            "coulomb_velocity",
            "voltage_limit_scale",
            "anti_windup_time_constant",
            "noise_rate",
            "estimator_bandwidth",
        )
        for name in positive:
            value = getattr(self, name)
            if not value > 0:
                raise ConfigError(f"{where}.{name} = {value!r}; allowed: a number > 0")
        for name in (
            "payload_mass",
            "sample_rate",
            "angle_noise_std",
            "velocity_noise_std",
        ):
            value = getattr(self, name)
            if not value >= 0:
                raise ConfigError(f"{where}.{name} = {value!r}; allowed: a number >= 0")
        if self.acceleration_source not in ACCELERATION_SOURCES:
            raise ConfigError(
                f"{where}.acceleration_source = {self.acceleration_source!r}; "
                f"allowed: {', '.join(ACCELERATION_SOURCES)}"
            )

    def is_nominal(self) -> bool:
        """True when every field keeps its no-deviation default."""
        return self == RobustnessConfig(noise_seed=self.noise_seed)
