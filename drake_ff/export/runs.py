"""The closed-loop runs behind the export: test vectors and software in the loop.

:func:`controller_and_law` picks, for a configuration, the sampled Drake
controller it simulates and the :class:`~drake_ff.export.law.DiscreteLaw`
of that same controller. :func:`record_run` simulates the configuration
with the Drake controller and a :class:`~drake_ff.systems.c_controller.SampleProbe`
(the test vectors and the all-Drake trajectory); :func:`sil_run` simulates
it again with the compiled C law in the controller's place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_ff.config import Config
from drake_ff.design import Design
from drake_ff.errors import ConfigError
from drake_ff.export.bindings import discrete_compensator_law
from drake_ff.export.law import DiscreteLaw
from drake_ff.sim.closed_loop import build_closed_loop, simulate
from drake_ff.systems.c_controller import CController, SampleProbe


def _section(cfg: Config) -> dict:
    """The sampled-loop settings of a configuration, by meaning.

    Read through one function so that the export follows the configuration's
    layout in one place: ``rate`` [Hz], ``delay`` [samples], ``method``,
    ``saturate``, ``limit_scale``, ``anti_windup_time_constant`` [s] and
    ``sensing`` (True when noise or an acceleration estimate is configured).
    """
    from drake_ff.studies.robustness import _needs_sensing

    r = cfg.robustness
    return {
        "rate": r.sample_rate,
        "rate_field": "robustness.sample_rate",
        "delay": int(getattr(r, "computation_delay", 0)),
        "method": getattr(r, "discrete_method", "emulated"),
        "saturate": r.voltage_saturation,
        "limit_scale": r.voltage_limit_scale,
        "anti_windup_time_constant": r.anti_windup_time_constant,
        "sensing": _needs_sensing(r),
    }


def sample_period_of(cfg: Config) -> float:
    """The configured sample period h [s]; refuses a continuous-time loop."""
    s = _section(cfg)
    if not s["rate"] > 0:
        raise ConfigError(
            f"{s['rate_field']} = {s['rate']!r}: a continuous-time compensator "
            "has no sample period to export; allowed: a rate > 0 [Hz] (e.g. "
            "1000.0)"
        )
    return 1.0 / s["rate"]


def controller_and_law(cfg: Config, design: Design | None = None):
    """``(build_kwargs, law)``: the Drake loop's arguments and its discrete law.

    The Drake controller is the sampled compensator of
    :class:`drake_ff.systems.discrete_compensator.DiscreteCompensator` at the
    configured period, delay and design method; the plant side (mismatch,
    friction) is the configuration's, as every study builds it.

    Raises:
        ConfigError: a continuous-time configuration, or one whose sensing
            (noise, acceleration estimate) is not part of the exportable law.
    """
    from drake_ff.studies.robustness import build_kwargs
    from drake_ff.systems.discrete_compensator import DiscreteCompensator

    h = sample_period_of(cfg)
    s = _section(cfg)
    if s["sensing"]:
        raise ConfigError(
            "robustness sensing (angle/velocity noise or the filtered "
            "acceleration estimate) is simulated upstream of the sampled law "
            "and is not exported; allowed: angle_noise_std = 0, "
            "velocity_noise_std = 0, acceleration_source = 'measured'"
        )
    kwargs = build_kwargs(cfg, "robust_feedforward", design=design)
    kwargs.pop("notes")
    design = kwargs["design"]
    limit = None
    if s["saturate"]:
        # The controller's limit is the nominal motor file's, as in build_kwargs.
        limit = np.array([d.motor.voltage_limit for d in design]) * s["limit_scale"]
    controller = DiscreteCompensator(
        design,
        h,
        delay=s["delay"],
        method=s["method"],
        voltage_limit=limit,
        anti_windup_time_constant=s["anti_windup_time_constant"],
    )
    kwargs["controller"] = controller
    return kwargs, discrete_compensator_law(controller.discrete_law(), design)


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
    probe = SampleProbe(law.step.inputs[0].size, law.n, law.sample_period)
    outer = kwargs.get("extend")

    def extend(builder, plant, scene_graph):
        if outer is not None:
            outer(builder, plant, scene_graph)
        builder.AddSystem(probe)
        comp = kwargs["controller"]
        measured = builder.GetSubsystemByName("measured_state")
        traj = builder.GetSubsystemByName("trajectory")
        builder.Connect(
            measured.get_output_port(), probe.GetInputPort("measured_state")
        )
        builder.Connect(
            traj.GetOutputPort("desired_state"), probe.GetInputPort("desired_state")
        )
        builder.Connect(
            traj.GetOutputPort("desired_jerk"), probe.GetInputPort("desired_jerk")
        )
        builder.Connect(comp.GetOutputPort("voltage"), probe.GetInputPort("voltage"))

    return probe, {**kwargs, "extend": extend}


def record_run(cfg: Config, kwargs: dict, law: DiscreteLaw) -> Run:
    """Simulates the Drake controller of ``kwargs`` and records its samples."""
    probe, kw = _with_probe(kwargs, law)
    loop = build_closed_loop(cfg, **kw)
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res)


def sil_run(cfg: Config, kwargs: dict, controller) -> Run:
    """The same loop with the compiled C law (``controller``) in its place.

    Args:
        cfg: the configuration.
        kwargs: the Drake run's build_closed_loop arguments (their
            ``controller`` is replaced).
        controller: a loaded :class:`drake_ff.export.build.CController`.
    """
    c = CController(controller)
    kw = {**kwargs, "controller": c}
    probe, kw = _with_probe(kw, controller.law)
    loop = build_closed_loop(cfg, **kw)
    res = simulate(cfg, loop=loop)
    q0, v_hold = _start(loop, cfg)
    return Run(res.t, res.q, probe.vectors(), q0, v_hold, res)
