"""The closed-loop runs behind the export: test vectors and software in the loop.

:func:`controller_and_law` takes, for a configuration, the realistic sampled
servo that the simulation runs (the factories' SampledServo: the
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
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer

from drake_ff.config import LoopSpec
from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.export.bindings import discrete_compensator_law
from drake_ff.export.law import DiscreteLaw
from drake_ff.sim.closed_loop import build_closed_loop, make_simulator, simulate
from drake_ff.systems.c_controller import CController, SampleProbe


def sample_period_of(cfg: LoopSpec) -> float:
    """The configured sample period h [s]; refuses a continuous-time loop."""
    rate = cfg.deviations.sampling.rate
    if not rate > 0:
        raise ConfigError(
            f"deviations.sampling.rate = {rate!r}: a continuous-time compensator "
            "has no sample period to export; allowed: a rate > 0 [Hz] (e.g. "
            "1000.0, or --scenario realistic)"
        )
    return 1.0 / rate


@dataclass
class Servo:
    """A sampled Drake servo, its law, and how to build its twin for the SIL.

    Attributes:
        cfg: the configuration the runs use.
        kwargs: build_closed_loop arguments (the design, the servo).
        law: the servo's :class:`~drake_ff.export.law.DiscreteLaw`.
        make_sensing: builds a fresh copy of the servo's encoder stage (None
            without an encoder).
        compensator: the DiscreteCompensator inside ``kwargs["controller"]``.
        sensing: its EncoderSensing, or None.
    """

    cfg: LoopSpec
    kwargs: dict
    law: DiscreteLaw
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
        voltage's (delay 1), ``xo`` the observer, ``fh`` the friction
        feedforward's hold (or, in a servo that holds the feedforward's
        values, what that source outputs now).
        """
        where = {
            "w": (self.compensator, "integrators"),
            "r": (self.compensator, "computed_voltage"),
            "a": (self.compensator, "applied_voltage"),
            "xo": (self.sensing, "observer"),
            "fh": (self.compensator, "friction_held"),
        }
        parts = []
        for v in self.law.states:
            owner, name = where[v.name]
            system = owner.GetSubsystemByName(name)
            ctx = system.GetMyContextFromRoot(root_context)
            if ctx.num_discrete_state_groups():
                parts.append(np.array(ctx.get_discrete_state_vector().value()))
            else:  # a friction hold from its values (friction_schedule)
                parts.append(np.array(system.get_output_port().Eval(ctx)))
        return np.concatenate(parts)


def controller_and_law(cfg: LoopSpec, design: Design | None = None) -> Servo:
    """The configuration's sampled servo and its law, as a :class:`Servo`.

    The servo is the controller the loop's factories build for the
    specification (:func:`drake_ff.sim.factories.make_controller`: with
    ``deviations.sampling.rate > 0`` the paper's compensator is the
    :class:`~drake_ff.systems.sampled_servo.SampledServo`, a
    DiscreteCompensator with the configured delay, design method,
    saturation and friction feedforward, behind the encoder and its
    observer when ``deviations.sensing.encoder``); ``--scenario realistic``
    and examples/realistic.yaml give the realistic one. The plant side
    (mismatch, payload, friction) is the specification's too.

    Raises:
        ConfigError: a continuous-time configuration, another controller than
            the paper's, or sensing the exported law cannot contain.
    """
    from drake_ff.config import RobustFeedforward
    from drake_ff.robots.motors import MotorSet
    from drake_ff.sim import factories
    from drake_ff.systems.sampled_servo import SampledServo

    sample_period_of(cfg)
    dev = cfg.deviations
    if type(cfg.controller) is not RobustFeedforward:
        raise ConfigError(
            f"controller = !{type(cfg.controller).__name__}: only the paper's "
            "compensator is exported; allowed: !RobustFeedforward"
        )
    if dev.sensing.active() and not dev.sensing.encoder:
        raise ConfigError(
            "deviations.sensing: Gaussian angle/velocity noise and the "
            "continuous differentiator act upstream of the sampled law and are "
            "not exported; allowed: sensing.encoder: true (the encoder and its "
            "observer, exported) or no sensing deviation"
        )
    nominal = factories.nominal_motors(cfg)
    design = factories.design_for(cfg, nominal) if design is None else design
    # The design's motors are the nominal ones (a saved design carries its own).
    nominal = MotorSet(joints=[d.motor for d in design], robot=cfg.robot.resolve())
    servo = factories.make_controller(cfg, design, nominal)
    if not isinstance(servo, SampledServo):
        raise ConfigError(
            f"the configuration's controller is {type(servo).__name__}, not the "
            "sampled servo; allowed: deviations.sampling.rate > 0 with the "
            "paper's compensator"
        )
    sensing = servo.sensing
    trajectory = factories.make_trajectory(cfg, len(design))
    law = discrete_compensator_law(
        servo.compensator.discrete_law(),
        design,
        sensing=sensing,
        desired_start=np.asarray(trajectory.values([0.0])[0][0], dtype=float),
    )
    make_sensing = None
    if sensing is not None:

        def make_sensing():
            return factories.encoder_sensing(cfg, nominal, design)  # paper law's

    return Servo(
        cfg,
        {"design": design, "controller": servo},
        law,
        make_sensing,
        servo.compensator,
        sensing,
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
        # The C law runs its own observer; this copy's (unused) gets 0 V.
        for port in ("applied_voltage", "friction_voltage"):
            if sensing.HasInputPort(port):
                zero = b.AddNamedSystem(
                    f"unused_{port}", ConstantVectorSource(np.zeros(n))
                )
                b.Connect(zero.get_output_port(), sensing.GetInputPort(port))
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


def _start(loop, cfg: LoopSpec) -> tuple[np.ndarray, np.ndarray]:
    """The held start's q0 and R i, as set_initial_conditions computes them
    (q0 = theta_d(0) plus the configured offset, not necessarily 0)."""
    plant_ctx = loop.plant.CreateDefaultContext()
    n = loop.plant.num_positions()
    q0 = loop.initial_positions()
    loop.plant.SetPositionsAndVelocities(plant_ctx, np.concatenate([q0, np.zeros(n)]))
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
