"""The closed-loop runs behind the export: test vectors and software in the loop.

:func:`controller_and_law` builds, for a configuration, the sampled servo of
issue 12 that the simulation runs (the
:class:`~drake_ff.systems.discrete_compensator.DiscreteCompensator`, behind
the :class:`~drake_ff.systems.encoder.EncoderSensing` when an encoder is
configured) and the :class:`~drake_ff.export.law.DiscreteLaw` of that same
servo. :func:`record_run` simulates it with a
:class:`~drake_ff.systems.c_controller.SampleProbe` (the test vectors and
the all-Drake trajectory); :func:`sil_run` simulates the same loop with the
compiled C law in the servo's place, behind an identical encoder (same
resolution, noise samples and seed: the sensor is hardware, not the law).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from drake_ff.config import Config
from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.export.bindings import discrete_compensator_law
from drake_ff.export.law import DiscreteLaw
from drake_ff.sim.closed_loop import build_closed_loop, simulate
from drake_ff.systems.c_controller import CController, SampleProbe


@dataclass
class ServoSettings:
    """What the exported servo is: read from a configuration by :func:`settings`.

    Every field has the unit in its comment; ``None`` means "off".
    """

    # Sample rate [Hz]; 0 = continuous (refused).
    rate: float = 0.0
    # Where the rate comes from, for messages.
    rate_field: str = "robustness.sample_rate"
    # Computation delay [samples], 0 or 1.
    delay: int = 0
    # "emulated" or "discrete" (drake_ff.systems.discrete_compensator).
    method: str = "emulated"
    # Clip at limit_scale * the motor file's voltage_limit [-], or None.
    limit_scale: float | None = None
    # Back-calculation time constant [s].
    anti_windup_time_constant: float = 0.005
    # Encoder counts per motor revolution for all joints, 0 = the motor
    # file's, None = no encoder (the law then reads theta, theta', theta'').
    encoder_counts: float | None = None
    # Angle noise before the count [rad] (one std for all joints).
    angle_noise_std: float = 0.0
    # Noise generator seed.
    noise_seed: int = 0
    # Observer bandwidth [rad/s].
    observer_bandwidth: float = 1000.0
    # Coulomb feedforward smoothing velocity [rad/s], or None (off).
    friction_velocity: float | None = None
    # Configured effects the exported law cannot contain (with the reason).
    unsupported: list = field(default_factory=list)


#: The servo of issue 12 with everything the export binds switched on: one
#: sample of computation delay, the motor file's encoder with its observer
#: (angle noise of 2e-5 rad before the count, about one count of joint 1,
#: assumed), and the Coulomb friction feedforward (until the configuration
#: names them).
FULL_SERVO = {
    "delay": 1,
    "encoder_counts": 0,
    "angle_noise_std": 2e-5,
    "friction_velocity": 0.01,
}


def settings(cfg: Config, **overrides) -> ServoSettings:
    """The servo a configuration asks for (``overrides`` replace fields).

    Read in one place, so that the export follows the configuration's layout
    here only. Today's layout has a sample rate, saturation and anti-windup
    (``robustness.*``); the encoder, delay, design method and friction
    feedforward are given as ``overrides`` until the configuration names them.
    """
    r = cfg.robustness
    s = ServoSettings(
        rate=r.sample_rate,
        limit_scale=r.voltage_limit_scale if r.voltage_saturation else None,
        anti_windup_time_constant=r.anti_windup_time_constant,
    )
    if r.velocity_noise_std > 0 or r.acceleration_source != "measured":
        s.unsupported.append(
            "robustness.velocity_noise_std / acceleration_source (a continuous "
            "differentiator upstream of the sampler) are not part of the "
            "sampled servo; allowed: 0 and 'measured'"
        )
    if r.angle_noise_std > 0:
        s.unsupported.append(
            "robustness.angle_noise_std without an encoder; allowed: 0"
        )
    for k, v in overrides.items():
        if not hasattr(s, k):
            raise ConfigError(f"servo setting {k!r}; allowed: {list(vars(s))}")
        setattr(s, k, v)
    return s


def sample_period_of(cfg: Config, **overrides) -> float:
    """The configured sample period h [s]; refuses a continuous-time loop."""
    s = settings(cfg, **overrides)
    if not s.rate > 0:
        raise ConfigError(
            f"{s.rate_field} = {s.rate!r}: a continuous-time compensator "
            "has no sample period to export; allowed: a rate > 0 [Hz] (e.g. "
            "1000.0)"
        )
    return 1.0 / s.rate


@dataclass
class Servo:
    """The Drake servo of a configuration, its law and how to rebuild its sensor."""

    kwargs: dict
    law: DiscreteLaw
    settings: ServoSettings
    make_sensing: object = None

    @property
    def design(self) -> Design:
        return self.kwargs["design"]


def controller_and_law(cfg: Config, design: Design | None = None, **overrides):
    """The configuration's sampled servo: a :class:`Servo`.

    ``kwargs`` are the build_closed_loop arguments (the plant side, mismatch
    and friction, as every study builds it; the controller the servo).

    Raises:
        ConfigError: a continuous-time configuration, or one with an effect
            the exported law cannot contain.
    """
    from drake_ff.studies.robustness import build_kwargs, coulomb_torques
    from drake_ff.systems.discrete_compensator import DiscreteCompensator
    from drake_ff.systems.encoder import EncoderSensing, encoder_resolutions
    from drake_ff.systems.sampled_servo import SampledServo

    h = sample_period_of(cfg, **overrides)
    s = settings(cfg, **overrides)
    if s.unsupported:
        raise ConfigError("; ".join(s.unsupported))
    kwargs = build_kwargs(cfg, "robust_feedforward", design=design)
    kwargs.pop("notes")
    design = kwargs["design"]
    nominal = [d.motor for d in design]
    limit = None
    if s.limit_scale is not None:
        # The controller's limit is the nominal motor file's, as in build_kwargs.
        limit = np.array([m.voltage_limit for m in nominal]) * s.limit_scale
    friction = None
    if s.friction_velocity is not None:
        from drake_ff.robots.motors import MotorSet

        up, down = coulomb_torques(MotorSet(joints=nominal))
        friction = (up, down, s.friction_velocity)
    comp = DiscreteCompensator(
        design,
        h,
        delay=s.delay,
        method=s.method,
        voltage_limit=limit,
        anti_windup_time_constant=s.anti_windup_time_constant,
        friction=friction,
    )
    make_sensing = None
    if s.encoder_counts is not None:
        from drake_ff.robots.motors import MotorSet

        res = encoder_resolutions(MotorSet(joints=nominal), s.encoder_counts or None)

        def make_sensing():
            return EncoderSensing(
                res,
                h,
                bandwidth=s.observer_bandwidth,
                noise_std=s.angle_noise_std,
                seed=s.noise_seed,
                duration=cfg.simulation.duration,
            )

        sensing = make_sensing()
        kwargs["controller"] = SampledServo(comp, sensing)
    else:
        sensing = None
        kwargs["controller"] = comp
    law = discrete_compensator_law(comp.discrete_law(), design, sensing=sensing)
    return Servo(kwargs, law, s, make_sensing)


class CServo(Diagram):
    """The compiled law behind a fresh copy of the servo's encoder.

    Same ports as SampledServo (``measured_state`` takes the plant's true
    ``[q; q'; q'']``; ``sensed_state`` is the encoder stage's output, of
    which the C law reads the counted angle, the first n entries).
    """

    def __init__(self, controller: CController, sensing):
        super().__init__()
        n = controller.num_joints
        b = DiagramBuilder()
        b.AddSystem(sensing)
        b.AddSystem(controller)
        split = b.AddNamedSystem("counted_angle", Demultiplexer([n, 2 * n]))
        b.Connect(sensing.GetOutputPort("measured_state"), split.get_input_port())
        b.Connect(split.get_output_port(0), controller.GetInputPort("measured_state"))
        b.ExportInput(sensing.GetInputPort("true_state"), "measured_state")
        b.ExportInput(controller.GetInputPort("desired_state"), "desired_state")
        b.ExportInput(controller.GetInputPort("desired_jerk"), "desired_jerk")
        b.ExportOutput(controller.GetOutputPort("voltage"), "voltage")
        b.ExportOutput(sensing.GetOutputPort("measured_state"), "sensed_state")
        b.BuildInto(self)
        self.set_name("c_servo")
        self._controller = controller

    def set_held_start(self, diagram_context, q0, v_hold) -> None:
        self._controller.set_held_start(diagram_context, q0, v_hold)


@dataclass
class Run:
    """One closed-loop run: logged time and angles, and the probe's vectors."""

    t: np.ndarray
    q: np.ndarray
    vectors: dict
    q0: np.ndarray
    v_hold: np.ndarray
    results: object


def _start(loop, cfg: Config) -> tuple[np.ndarray, np.ndarray]:
    """The held start's q0 and R i, as set_initial_conditions computes them."""
    plant_ctx = loop.plant.CreateDefaultContext()
    n = loop.plant.num_positions()
    q0 = np.zeros(n)
    loop.plant.SetPositionsAndVelocities(plant_ctx, np.zeros(2 * n))
    current = np.zeros(n)
    if cfg.simulation.initial_condition == "held":
        g = -loop.plant.CalcGravityGeneralizedForces(plant_ctx)
        G = np.array(loop.plant_motors.column("gear_ratio"))
        Km = np.array(loop.plant_motors.column("torque_constant"))
        current = g / (G * Km)
    R = np.array(loop.plant_motors.column("resistance"))
    return q0, R * current


def _with_probe(kwargs: dict, law: DiscreteLaw):
    """build_closed_loop arguments with a SampleProbe on the controller."""
    n, nm = law.n, law.step.inputs[0].size
    probe = SampleProbe(nm, n, law.sample_period)
    outer = kwargs.get("extend")

    def extend(builder, plant, scene_graph):
        if outer is not None:
            outer(builder, plant, scene_graph)
        builder.AddSystem(probe)
        comp = kwargs["controller"]
        if comp.HasOutputPort("sensed_state"):
            # The law reads what the encoder stage gives: its first nm entries.
            split = builder.AddNamedSystem(
                "probe_split", Demultiplexer([nm, 3 * n - nm] if nm < 3 * n else [nm])
            )
            builder.Connect(comp.GetOutputPort("sensed_state"), split.get_input_port())
            measured = split.get_output_port(0)
        else:
            measured = builder.GetSubsystemByName("measured_state").get_output_port()
        traj = builder.GetSubsystemByName("trajectory")
        builder.Connect(measured, probe.GetInputPort("measured_state"))
        builder.Connect(
            traj.GetOutputPort("desired_state"), probe.GetInputPort("desired_state")
        )
        builder.Connect(
            traj.GetOutputPort("desired_jerk"), probe.GetInputPort("desired_jerk")
        )
        builder.Connect(comp.GetOutputPort("voltage"), probe.GetInputPort("voltage"))

    return probe, {**kwargs, "extend": extend}


def record_run(cfg: Config, servo: Servo) -> Run:
    """Simulates the Drake servo and records its samples."""
    probe, kw = _with_probe(servo.kwargs, servo.law)
    loop = build_closed_loop(cfg, **kw)
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res)


def sil_run(cfg: Config, servo: Servo, controller) -> Run:
    """The same loop with the compiled C law (``controller``) in its place.

    Args:
        cfg: the configuration.
        servo: a fresh :func:`controller_and_law` (its controller is replaced;
            a Drake system can be in one diagram only).
        controller: a loaded :class:`drake_ff.export.build.CController`.
    """
    c = CController(controller)
    if servo.make_sensing is not None:
        c = CServo(c, servo.make_sensing())
    probe, kw = _with_probe({**servo.kwargs, "controller": c}, controller.law)
    loop = build_closed_loop(cfg, **kw)
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res)
