"""One factory per part of the loop specification: spec in, Drake system out.

:func:`drake_ff.sim.closed_loop.build_closed_loop` builds every run from
these, and so do the studies, the sweep, compare and the benchmark, so a
part of the specification cannot be accepted by one command and left out by
another:

- :func:`nominal_motors`, :func:`design_for`: the motors and the gains the
  controller is designed for (``robot``, ``controller``);
- :func:`plant_motors`, :func:`plant_options`, :func:`add_plant`: the
  simulated plant, with ``deviations.mismatch``, ``.payload`` and
  ``.friction``;
- :func:`make_motors`: the DC motors system (``simulation.systems``);
- :func:`make_trajectory`: the desired trajectory system (``trajectory``);
- :func:`make_controller`: the controller system (``controller``, with
  ``deviations.saturation``, ``.sampling`` and ``.sensing``), which keeps the
  contract of :mod:`drake_ff.systems.controller`.

``simulation.systems`` picks the kind of the card's three systems (motors,
eq. 32 generator, paper compensator): the compiled Diagrams of C++ blocks or
the pure-Python LeafSystems (``*Leaf``); the specification's validation
refuses "leaf" with a part that has no leaf kind.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import (
    PD,
    ComputedTorque,
    CsvFile,
    FeedforwardOnly,
    LoopSpec,
    MinimumJerk,
    PaperCosine,
    Piecewise,
    PoleDesign,
    RobustFeedforward,
    Waypoints,
    controller_name,
)
from drake_ff.errors import ConfigError
from drake_ff.robots.motors import MotorSet

#: Plant kinds of the robot builder, by ``robot.plant``.
PLANT_BUILDER_KIND = {"arm": "actuated", "rotors_only": "rotors_only"}


# --------------------------------------------------------------------------
# Robot and design.


def nominal_motors(cfg: LoopSpec) -> MotorSet:
    """The motor set the configuration names (the shipped file by default).

    Raises:
        ConfigError: the file is missing, unreadable or invalid; the message
            names ``robot.motor_file`` when the file itself is the problem.
    """
    return cfg.robot.load_motors()


def pole_design_of(cfg: LoopSpec) -> PoleDesign:
    """The pole design the controller uses (the default one for computed torque,
    which has none of its own: its loop reports it, nothing more)."""
    c = cfg.controller
    return c if isinstance(c, PoleDesign) else RobustFeedforward()


def design_for(cfg: LoopSpec, motors: MotorSet | None = None) -> design_mod.Design:
    """The verified design of the configuration's pole design: its preset,
    design inertia and the refusal of a design unstable on the arm
    (drake_ff.sim.design_choice)."""
    from drake_ff.sim.design_choice import design_for_config

    motors = nominal_motors(cfg) if motors is None else motors
    return design_for_config(cfg, motors)


# --------------------------------------------------------------------------
# The simulated plant.


def plant_kind(cfg: LoopSpec) -> str:
    """The robot builder's kind of ``robot.plant`` ("actuated", "rotors_only")."""
    return PLANT_BUILDER_KIND[cfg.robot.plant]


def plant_motors(cfg: LoopSpec, nominal: MotorSet) -> MotorSet:
    """The simulated motors: ``nominal`` scaled by ``deviations.mismatch``."""
    m = cfg.deviations.mismatch
    n = len(nominal)
    scales = {
        "resistance": m.per_joint("resistance_scale", n),
        "inductance": m.per_joint("inductance_scale", n),
        "torque_constant": m.per_joint("torque_constant_scale", n),
        # Kb = Km in SI units: the loader refuses motors where they differ.
        "back_emf_constant": m.per_joint("torque_constant_scale", n),
        "rotor_inertia": m.per_joint("rotor_inertia_scale", n),
        "viscous_friction": m.per_joint("viscous_friction_scale", n),
    }
    f = cfg.deviations.friction
    if f.coulomb and f.coulomb_scale != 1.0:
        scales["coulomb_friction_positive"] = np.full(n, f.coulomb_scale)
        scales["coulomb_friction_negative"] = np.full(n, f.coulomb_scale)
    scales = {k: v.tolist() for k, v in scales.items() if np.any(v != 1.0)}
    return nominal.replace(**scales) if scales else nominal


def plant_options(cfg: LoopSpec, n: int) -> dict:
    """Keyword arguments of the robot's plant builder for the simulated arm."""
    m, options = cfg.deviations.mismatch, {}
    if cfg.robot.plant != "arm":
        return options
    mass = m.per_joint("mass_scale", n)
    if np.any(mass != 1.0):
        options["mass_scale"] = mass.tolist()
    if cfg.deviations.payload.mass != 0.0:
        options["payload_mass"] = cfg.deviations.payload.mass
    return options


def add_plant(builder, cfg: LoopSpec, motors: MotorSet):
    """Adds the simulated plant (and its Coulomb friction) to ``builder``.

    Returns:
        ``(plant, scene_graph)``, the plant named "plant".
    """
    plant, scene_graph = cfg.robot.resolve().add_plant(
        builder, motors, kind=plant_kind(cfg), **plant_options(cfg, len(motors))
    )
    plant.set_name("plant")
    f = cfg.deviations.friction
    if f.coulomb:
        from drake_ff.systems.friction import (
            add_coulomb_friction,
            coulomb_friction_system,
        )

        if f.shape == "ramp":
            # The ramp's blocks flat in the loop (no wrapper Diagram).
            state, torque = add_coulomb_friction(builder, motors, f.velocity)
        else:
            fr = builder.AddSystem(coulomb_friction_system(motors, f.velocity))
            state, torque = fr.get_input_port(), fr.get_output_port()
        builder.Connect(plant.get_state_output_port(), state)
        builder.Connect(torque, plant.get_applied_generalized_force_input_port())
    return plant, scene_graph


def bare_plant(cfg: LoopSpec, motors: MotorSet):
    """The simulated arm without motors (its inverse dynamics: the load torques).

    None for ``robot.plant: rotors_only`` (no arm).
    """
    if cfg.robot.plant != "arm":
        return None
    return cfg.robot.resolve().make_plant(
        motors, kind="bare", **plant_options(cfg, len(motors))
    )


# --------------------------------------------------------------------------
# The trajectory.


@functools.singledispatch
def trajectory_polynomial(spec, n: int):
    """The PiecewisePolynomial of a spline kind of trajectory spec."""
    raise ConfigError(f"trajectory {type(spec).__name__} has no spline form")


@trajectory_polynomial.register
def _(spec: Waypoints, n: int):
    from drake_ff.systems.trajectory import quintic_spline

    return quintic_spline(spec.times, spec.positions)


@trajectory_polynomial.register
def _(spec: CsvFile, n: int):
    from drake_ff.config.csv_trajectory import read_trajectory_csv
    from drake_ff.systems.trajectory import quintic_spline

    return quintic_spline(*read_trajectory_csv(spec.path, n))


@trajectory_polynomial.register
def _(spec: MinimumJerk, n: int):
    from drake_ff.systems.trajectory import minimum_jerk

    return minimum_jerk(spec.start, spec.goal, spec.move_time, spec.start_time)


@trajectory_polynomial.register
def _(spec: Piecewise, n: int):
    return spec.polynomial


def leaf_systems(cfg: LoopSpec) -> bool:
    """Whether the card's systems are the pure-Python LeafSystems."""
    return cfg.simulation.systems == "leaf"


def make_motors(cfg: LoopSpec, motors: MotorSet):
    """The DC motors system of the simulated ``motors``, of the chosen kind."""
    from drake_ff.systems import DCMotors, DCMotorsLeaf

    return DCMotorsLeaf(motors) if leaf_systems(cfg) else DCMotors(motors)


def make_trajectory(cfg: LoopSpec, n: int):
    """The trajectory system of ``cfg.trajectory`` for ``n`` joints.

    Eq. (32) keeps its analytic Sine-based system (or its LeafSystem with
    ``simulation.systems: leaf``); every other kind is a spline in a C++
    TrajectorySource. All have ``values(t)``.
    """
    from drake_ff.systems.trajectory import (
        SplineTrajectory,
        TrajectoryGenerator,
        TrajectoryGeneratorLeaf,
    )

    spec = cfg.trajectory
    spec.validate(n)
    if isinstance(spec, PaperCosine):
        kind = TrajectoryGeneratorLeaf if leaf_systems(cfg) else TrajectoryGenerator
        return kind(spec.amplitude, spec.period)
    return SplineTrajectory(
        trajectory_polynomial(spec, n), hold_until=cfg.simulation.duration
    )


# --------------------------------------------------------------------------
# The controller.


def _model_plant(cfg: LoopSpec, nominal: MotorSet):
    """Computed torque's model of the arm: the nominal one, no deviation."""
    return cfg.robot.resolve().make_plant(nominal, kind=plant_kind(cfg))


def control_law(spec, design, nominal: MotorSet, cfg: LoopSpec, *, model_plant=None):
    """The bare control law of a controller spec (no saturation, sampling, sensing).

    Args:
        spec: a RobustFeedforward, FeedforwardOnly, ComputedTorque or PD spec.
        design: the verified nominal design (its gains, and PD's bandwidths).
        nominal: the nominal motors (computed torque's current loop).
        cfg: the whole specification (computed torque's arm model).
        model_plant: computed torque's arm model (default: the nominal one).
    """
    from drake_ff.systems import (
        RobustFeedforwardCompensator,
        RobustFeedforwardCompensatorLeaf,
        baselines,
    )

    if leaf_systems(cfg) and isinstance(spec, RobustFeedforward | FeedforwardOnly):
        return RobustFeedforwardCompensatorLeaf(
            design, feedback=isinstance(spec, RobustFeedforward)
        )
    if isinstance(spec, RobustFeedforward):
        return RobustFeedforwardCompensator(design)
    if isinstance(spec, FeedforwardOnly):
        return baselines.feedforward_only(design)
    if isinstance(spec, ComputedTorque):
        plant = _model_plant(cfg, nominal) if model_plant is None else model_plant
        return baselines.ComputedTorqueController(
            plant,
            nominal,
            bandwidth=spec.bandwidth,
            current_bandwidth=spec.current_bandwidth,
        )
    if isinstance(spec, PD):
        return baselines.PDVoltageController(
            *baselines.pd_gains(design, damping=spec.damping)
        )
    raise ConfigError(f"controller = {spec!r}; allowed: a controller kind")


def voltage_limit(cfg: LoopSpec, nominal: MotorSet):
    """The amplifier's limits [V] per joint, or None without saturation."""
    s = cfg.deviations.saturation
    if not s.enabled:
        return None
    return np.array(nominal.column("voltage_limit")) * s.limit_scale


def make_controller(
    cfg: LoopSpec,
    design,
    nominal: MotorSet,
    *,
    spec=None,
    law=None,
    model_plant=None,
):
    """The controller system of a specification, with the controller-side
    deviations (saturation, sampling, sensing) applied.

    The paper's compensator (and its feedforward-only branch) gets them in
    :class:`~drake_ff.systems.compensator_variant.CompensatorVariant`
    (back-calculation anti-windup, integrators discretized exactly); any
    other law behind :class:`~drake_ff.systems.sensing.SensedController`
    (clip, sample-and-hold, sensing).

    Args:
        cfg: the specification.
        design: the verified nominal design.
        nominal: the nominal motors.
        spec: the controller spec (default ``cfg.controller``).
        law: a controller system to use instead of the spec's law (the
            Python API's ``controller=``); it keeps the controller contract.
        model_plant: computed torque's arm model (default the nominal one).
    """
    spec = cfg.controller if spec is None else spec
    dev = cfg.deviations
    limit = voltage_limit(cfg, nominal)
    period = 1.0 / dev.sampling.rate if dev.sampling.rate > 0 else 0.0
    sensing = dev.sensing if dev.sensing.active() else None
    duration = cfg.simulation.duration
    plain = limit is None and period == 0.0 and sensing is None
    name = controller_name(spec)
    paper_law = law is None and isinstance(spec, RobustFeedforward | FeedforwardOnly)
    if period > 0 and (paper_law or dev.sampling.delay or dev.sensing.encoder):
        return _sampled_controller(
            cfg, spec, design, nominal, law=law, model_plant=model_plant
        )
    if law is None and isinstance(spec, RobustFeedforward | FeedforwardOnly):
        if plain:
            return control_law(spec, design, nominal, cfg)
        from drake_ff.systems.compensator_variant import CompensatorVariant

        ctrl = CompensatorVariant(
            design,
            feedback=isinstance(spec, RobustFeedforward),
            voltage_limit=limit,
            anti_windup_time_constant=dev.saturation.anti_windup_time_constant,
            sample_period=period,
            sensing=sensing,
            duration=duration,
        )
        ctrl.set_name(name)
        return ctrl
    if law is None:
        law = control_law(spec, design, nominal, cfg, model_plant=model_plant)
    if plain:
        return law
    from drake_ff.systems.sensing import SensedController

    ctrl = SensedController(
        law,
        len(nominal),
        sensing=sensing,
        voltage_limit=limit,
        duration=duration,
        sample_period=period,
    )
    ctrl.set_name(name)
    return ctrl


def encoder_sensing(cfg: LoopSpec, nominal: MotorSet, design=None, friction=None):
    """The EncoderSensing of ``deviations.sensing`` (None without the encoder).

    The "model" estimator runs on the design's motor models (``design``,
    default :func:`design_for` of the specification) and takes the friction
    feedforward out of the voltage when the controller has one (``friction``;
    default the paper law's, ``deviations.friction.feedforward``).
    """
    sens, rate = cfg.deviations.sensing, cfg.deviations.sampling.rate
    if not sens.encoder:
        return None
    from drake_ff.systems.encoder import EncoderSensing, encoder_resolutions

    counts = 4.0 * sens.encoder_lines if sens.encoder_lines else None
    res = encoder_resolutions(nominal, counts)
    models = None
    if sens.estimator == "model":
        design = design_for(cfg, nominal) if design is None else design
        models = [jd.model for jd in design]
    return EncoderSensing(
        res,
        1.0 / rate,
        bandwidth=sens.observer_bandwidth,
        noise_std=sens.encoder_noise_counts * res,
        seed=sens.noise_seed,
        duration=cfg.simulation.duration,
        estimator=sens.estimator,
        models=models,
        friction_input=bool(
            cfg.deviations.friction.feedforward if friction is None else friction
        ),
    )


def sampled_current_loop_problem(spec, rate: float, delay: int, min_pm: float = 30.0):
    """A message when a computed-torque current loop cannot run sampled, else None.

    The baseline's PI current loop crosses over near its bandwidth ``w_c``
    with the phase of a first-order loop (90 deg); sampled at ``rate`` [Hz]
    with ``delay`` samples of computation delay it loses ``w_c (d + 1/2) h``
    more (the hold's half sample and the delay), so its phase margin is
    about ``90 - w_c (d + 1/2) h`` [deg]. On the realistic servo (1 kHz, one
    sample) that estimate is negative for the default 2000 rad/s, and the
    loop runs into the voltage clip on every joint, exact samples or not; a
    bandwidth with a positive margin (500 rad/s: 47 deg) tracks within the
    paper's bound (the manual's servo page has the measured run).

    Args:
        spec: the controller specification (only ComputedTorque is checked).
        rate: sample rate [Hz] (> 0).
        delay: computation delay [samples].
        min_pm: the phase margin below which a message is returned [deg].
    """
    if not isinstance(spec, ComputedTorque):
        return None
    tau = (delay + 0.5) / rate
    pm = 90.0 - np.degrees(spec.current_bandwidth * tau)
    if pm >= min_pm:
        return None
    most = np.radians(90.0 - min_pm) / tau
    return (
        f"controller.current_bandwidth = {spec.current_bandwidth:g} rad/s: "
        f"sampled at {rate:g} Hz with {delay} sample(s) of delay the current "
        f"loop keeps about 90 - w_c (d + 1/2) h = {pm:.0f} deg of phase margin "
        f"(allowed for {min_pm:g} deg: <= {most:.0f} rad/s); the run goes on"
    )


def _sampled_controller(cfg, spec, design, nominal, *, law=None, model_plant=None):
    """The sampled controller of the real servo (``deviations.sampling.rate > 0``).

    The paper's compensator (and its feedforward-only branch) as the sampled
    law (:class:`~drake_ff.systems.discrete_compensator.DiscreteCompensator`:
    ``sampling.method``, ``.delay``, the saturation with anti-windup on every
    integrator state, the friction feedforward) behind the encoder sensing;
    any other law sampled at the same rate and delay
    (:class:`~drake_ff.systems.sampled_servo.SampledController`) behind the
    same sensing and clip (without the friction feedforward, which is a term
    of the paper's law). The noise model of ``deviations.sensing`` without
    the encoder (Gaussian noise, filtered differentiator) sits in front.
    """
    from drake_ff.systems.discrete_compensator import DiscreteCompensator
    from drake_ff.systems.discrete_law import with_sampled_poles
    from drake_ff.systems.friction import coulomb_torques
    from drake_ff.systems.sampled_servo import SampledController, SampledServo
    from drake_ff.systems.sensing import SensedController

    dev = cfg.deviations
    period = 1.0 / dev.sampling.rate
    limit = voltage_limit(cfg, nominal)
    name = controller_name(spec)
    if law is None and isinstance(spec, RobustFeedforward | FeedforwardOnly):
        feedback = isinstance(spec, RobustFeedforward)
        friction = None
        if dev.friction.feedforward:
            up, down = coulomb_torques(nominal)
            friction = (up, down, dev.friction.velocity)
        method = dev.sampling.method if feedback else "emulated"
        comp = DiscreteCompensator(
            with_sampled_poles(design, dev.sampling.outer_poles)
            if method == "discrete"
            else design,
            period,
            delay=dev.sampling.delay,
            method=method,
            feedback=feedback,
            voltage_limit=limit,
            anti_windup_time_constant=dev.saturation.anti_windup_time_constant,
            friction=friction,
        )
        # The friction feedforward's values from the run's own trajectory
        # (one TrajectorySource instead of the ramp's blocks; same numbers).
        ctrl = SampledServo(
            comp,
            encoder_sensing(cfg, nominal, design, friction=friction is not None),
            trajectory=make_trajectory(cfg, len(nominal)) if friction else None,
            duration=cfg.simulation.duration,
        )
    else:
        # friction.feedforward is a term of the paper's sampled law; the
        # baselines (compare runs them on the same specification) have none.
        problem = sampled_current_loop_problem(
            spec, dev.sampling.rate, dev.sampling.delay
        )
        if problem:
            logging.getLogger("drake_ff").warning("%s", problem)
        if law is None:
            law = control_law(spec, design, nominal, cfg, model_plant=model_plant)
        encoder = encoder_sensing(cfg, nominal, design, friction=False)
        ctrl = SampledController(
            law, period, delay=dev.sampling.delay, sensing=encoder, voltage_limit=limit
        )
    if dev.sensing.active() and not dev.sensing.encoder:
        ctrl.set_name(f"{name}_sampled")
        ctrl = SensedController(
            ctrl,
            len(nominal),
            sensing=dev.sensing,
            duration=cfg.simulation.duration,
        )
    ctrl.set_name(name)
    return ctrl
