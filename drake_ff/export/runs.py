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

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from drake_ff.config import Config
from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.export.bindings import discrete_compensator_law
from drake_ff.export.law import DiscreteLaw
from drake_ff.sim.closed_loop import build_closed_loop, make_simulator, simulate
from drake_ff.systems.c_controller import CController, SampleProbe


def sample_period_of(cfg: Config) -> float:
    """The configured sample period h [s]; refuses a continuous-time loop."""
    rate = cfg.deviations.sampling.rate
    if not rate > 0:
        raise ConfigError(
            f"deviations.sampling.rate = {rate!r}: a continuous-time compensator "
            "has no sample period to export; allowed: a rate > 0 [Hz] (e.g. "
            "1000.0), or the realistic servo (--realistic)"
        )
    return 1.0 / rate


@dataclass
class Servo:
    """A sampled Drake servo, its law, and how to build its twin for the SIL.

    Attributes:
        cfg: the configuration the runs use (the servo scenario's integrator
            settings when ``options`` is given).
        kwargs: build_closed_loop arguments, the servo as the controller.
        law: the servo's :class:`~drake_ff.export.law.DiscreteLaw`.
        options: the :class:`~drake_ff.studies.servo.ServoOptions`, or None
            for the configuration's sampled compensator.
        make_sensing: builds a fresh copy of the servo's encoder stage (None
            without an encoder).
        compensator: the DiscreteCompensator inside ``kwargs["controller"]``.
        sensing: its EncoderSensing, or None.
    """

    cfg: Config
    kwargs: dict
    law: DiscreteLaw
    options: object = None
    make_sensing: object = None
    compensator: object = None
    sensing: object = None

    @property
    def design(self) -> Design:
        return self.kwargs["design"]

    def read_state(self, root_context) -> np.ndarray:
        """The law's flat state (``drake_ff_state``) held by the Drake servo.

        Read from the subsystems that hold each state vector of
        :func:`~drake_ff.export.bindings.discrete_compensator_law`: ``w`` the
        integrators, ``r`` the computed voltage's hold, ``a`` the applied
        voltage's (delay 1), ``xo`` the observer.
        """
        where = {
            "w": (self.compensator, "integrators"),
            "r": (self.compensator, "computed_voltage"),
            "a": (self.compensator, "applied_voltage"),
            "xo": (self.sensing, "observer"),
        }
        parts = []
        for v in self.law.states:
            owner, name = where[v.name]
            system = owner.GetSubsystemByName(name)
            ctx = system.GetMyContextFromRoot(root_context)
            parts.append(np.array(ctx.get_discrete_state_vector().value()))
        return np.concatenate(parts)


def controller_and_law(cfg: Config, design: Design | None = None, options=None):
    """The sampled servo to export, as a :class:`Servo`.

    Args:
        cfg: the configuration.
        design: the design (default the configuration's).
        options: a :class:`~drake_ff.studies.servo.ServoOptions` (e.g.
            :data:`~drake_ff.studies.servo.REALISTIC`): the realistic servo of
            issue 12, built by :func:`drake_ff.studies.servo.build_servo_kwargs`
            (encoder and observer, delay, design method, saturation, friction
            feedforward; the warm motor and friction in the plant). None: the
            configuration's sampled compensator (``deviations.sampling.rate``,
            saturation and anti-windup; no delay, the emulated design), on the
            plant the configuration's deviations give.

    Raises:
        ConfigError: a continuous-time configuration, or one with an effect
            the exported law cannot contain.
    """
    if options is not None:
        return _servo_of_options(cfg, design, options)
    from drake_ff.config import RobustFeedforward
    from drake_ff.sim.factories import design_for
    from drake_ff.systems.discrete_compensator import DiscreteCompensator

    h = sample_period_of(cfg)
    dev = cfg.deviations
    if type(cfg.controller) is not RobustFeedforward:
        raise ConfigError(
            f"controller = !{type(cfg.controller).__name__}: only the paper's "
            "compensator is exported; allowed: !RobustFeedforward"
        )
    if dev.sensing.active():
        raise ConfigError(
            "deviations.sensing.angle_noise_std / velocity_noise_std / "
            "acceleration_source: noise and the continuous differentiator act "
            "upstream of the sampled law and are not exported; allowed: 0, 0, "
            "'measured' (the realistic servo, --realistic, has the encoder and "
            "its observer)"
        )
    # The plant side (mismatch, payload, friction) is the specification's,
    # built by build_closed_loop's factories; the controller is the servo.
    design = design_for(cfg) if design is None else design
    kwargs = {"design": design}
    limit = None
    if dev.saturation.enabled:
        # The controller's limit is the nominal motor file's, as in the factory.
        limit = np.array([d.motor.voltage_limit for d in design]) * (
            dev.saturation.limit_scale
        )
    comp = DiscreteCompensator(
        design,
        h,
        voltage_limit=limit,
        anti_windup_time_constant=dev.saturation.anti_windup_time_constant,
    )
    kwargs["controller"] = comp
    law = discrete_compensator_law(comp.discrete_law(), design)
    return Servo(cfg, kwargs, law, compensator=comp)


def _servo_of_options(cfg: Config, design, options) -> Servo:
    from drake_ff.studies.servo import build_servo_kwargs, servo_simulation
    from drake_ff.systems.encoder import EncoderSensing

    run_cfg = servo_simulation(cfg, options)
    kwargs = build_servo_kwargs(run_cfg, options, design=design)
    kwargs.pop("sample_period")
    kwargs.pop("num_joints")
    servo = kwargs["controller"]
    sensing = servo.sensing
    law = discrete_compensator_law(
        servo.compensator.discrete_law(), kwargs["design"], sensing=sensing
    )
    make_sensing = None
    if sensing is not None:
        res = np.asarray(sensing.resolution, dtype=float)

        def make_sensing():
            # The same encoder as build_servo_kwargs builds (the SIL test
            # proves it: any difference would show in the trajectory).
            return EncoderSensing(
                res,
                sensing.period,
                bandwidth=sensing.bandwidth,
                noise_std=options.angle_noise_counts * res,
                seed=options.noise_seed,
                duration=run_cfg.simulation.duration,
            )

    return Servo(
        run_cfg, kwargs, law, options, make_sensing, servo.compensator, sensing
    )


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

    def set_initial_state(self, root_context, voltage) -> None:
        """The held start (drake_ff.systems.controller): ``drake_ff_init`` at
        the plant's angles and ``voltage``."""
        ctx = self.GetMyContextFromRoot(root_context)
        n = self._controller.num_joints
        q0 = np.asarray(self.GetInputPort("measured_state").Eval(ctx))[:n]
        self.set_held_start(root_context, q0, voltage)


@dataclass
class Run:
    """One closed-loop run: logged time and angles, and the probe's vectors."""

    t: np.ndarray
    q: np.ndarray
    vectors: dict
    q0: np.ndarray
    v_hold: np.ndarray
    results: object
    # The controller's state before the first sample (the law's flat state).
    state0: np.ndarray | None = None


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


def record_run(servo: Servo) -> Run:
    """Simulates the Drake servo and records its samples."""
    cfg = servo.cfg
    probe, kw = _with_probe(servo.kwargs, servo.law)
    loop = build_closed_loop(cfg, **kw)
    # The held start as the run sets it (simulate sets it again, the same way).
    state0 = servo.read_state(make_simulator(loop, cfg).get_context())
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res, state0)


def sil_run(servo: Servo, controller) -> Run:
    """The same loop with the compiled C law (``controller``) in its place.

    Args:
        servo: a fresh :func:`controller_and_law` (its controller is replaced;
            a Drake system can be in one diagram only).
        controller: a loaded :class:`drake_ff.export.build.CController`.
    """
    cfg = servo.cfg
    c = CController(controller)
    if servo.make_sensing is not None:
        c = CServo(c, servo.make_sensing())
    probe, kw = _with_probe({**servo.kwargs, "controller": c}, controller.law)
    loop = build_closed_loop(cfg, **kw)
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res)
