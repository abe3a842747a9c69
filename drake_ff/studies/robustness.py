"""Robustness studies: where the paper's compensator stops meeting 0.0014 rad.

The knobs are the fields of the specification's ``deviations:`` section
(:class:`drake_ff.config.Deviations`); every run goes through
:func:`drake_ff.sim.closed_loop.build_closed_loop`, whose factories
(:mod:`drake_ff.sim.factories`) apply them: model mismatch, payload and
Coulomb friction to the simulated plant; saturation, sampling and sensing to
the controller (:mod:`drake_ff.systems.compensator_variant`,
:mod:`drake_ff.systems.sensing`).

:func:`run_case` runs one specification with one controller of compare's
harness; :func:`find_breakpoint` and :data:`STUDIES` search, per knob, the
worst value that still meets the paper's bound (:data:`PAPER_BOUND`).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import numpy as np

from drake_ff.config import LoopSpec, controller_of_name, replace
from drake_ff.config.bounds import PAPER_BOUND
from drake_ff.design import Design
from drake_ff.sim.closed_loop import build_closed_loop, design_for, simulate

log = logging.getLogger(__name__)

#: The paper's tracking-error claim [rad] (Figs. 4-6).


def with_controller(cfg: LoopSpec, controller: str) -> LoopSpec:
    """``cfg`` with the controller of that name (compare's harness).

    The configured controller is kept when it is of that kind; another kind
    gets its defaults and the configured pole design
    (:func:`drake_ff.config.controller_of_name`).
    """
    spec = controller_of_name(controller, cfg.controller)
    if spec is cfg.controller:
        return cfg
    return dataclasses.replace(cfg, controller=spec)


# --- Running cases --------------------------------------------------------------


@dataclass
class CaseResult:
    """One run's figures; ``diverged`` runs carry the error at the stop."""

    summary: dict
    max_error: float
    diverged: bool
    notes: list = field(default_factory=list)
    results: object = None

    @property
    def meets_bound(self) -> bool:
        return (not self.diverged) and self.max_error <= PAPER_BOUND


def divergence_monitor(loop):
    """The divergence guard of every run (drake_ff.sim.guard.DivergenceGuard).

    Checked after every integrator step: angle, speed, current and voltage
    against 10x the motor file's limits (an angle-only check would call an
    unstable sampled run whose voltage diverges "not diverged").
    """
    from drake_ff.sim.guard import DivergenceGuard

    return DivergenceGuard(loop)


def run_case(
    cfg: LoopSpec,
    controller: str = "robust_feedforward",
    *,
    design: Design | None = None,
    keep_results: bool = False,
) -> CaseResult:
    """Simulates one configuration with one controller; never raises on divergence.

    Args:
        cfg: the specification (every section applies).
        controller: a name of :data:`drake_ff.config.CONTROLLER_NAMES`.
        design: the nominal design (default ``design_for`` of the
            controller's pole design).
        keep_results: keep the run's Results in the CaseResult.
    """
    cfg = with_controller(cfg, controller)
    notes: list = []
    loop = build_closed_loop(cfg, design=design)
    # The guard stops a run whose voltage, current or speed leaves its
    # envelope (10x the motor file's limits), not only its angle: an unstable
    # sampled run can diverge in voltage while its angles stay small.
    guard = divergence_monitor(loop)
    try:
        res = simulate(cfg, loop=loop, monitors=(guard,))
    except RuntimeError as e:
        # The integrator gives up on a run that blows up between monitor calls.
        log.debug("run failed: %s", e)
        return CaseResult(
            summary={}, max_error=float("inf"), diverged=True, notes=notes
        )
    s = res.summary()
    err = float(np.max(s["max_abs_tracking_error"]))
    diverged = bool(res.partial) or not np.isfinite(err)
    if guard.stop is not None:
        notes = [*notes, guard.stop["message"]]
        s["stopped"] = {k: v for k, v in guard.stop.items() if k != "joint_index"}
    return CaseResult(
        summary=s,
        max_error=float("inf") if diverged else err,
        diverged=diverged,
        notes=notes,
        results=res if keep_results else None,
    )


# --- Break-point searches -------------------------------------------------------


@dataclass(frozen=True)
class Study:
    """A one-parameter search: ``grid`` runs from nominal to ever worse."""

    name: str
    field: str
    grid: tuple
    label: str
    fixed: tuple = ()
    log_scale: bool = False


#: The searches ``drake-ff compare --study`` runs. Each grid starts at the
#: nominal (or mildest) value and gets worse; the search assumes the error
#: grows monotonically along it and bisects between the last passing and the
#: first failing grid point.
STUDIES = {
    s.name: s
    for s in (
        Study(
            "sample_rate",
            "deviations.sampling.rate",
            (20000.0, 10000.0, 5000.0, 2000.0, 1000.0, 500.0, 300.0, 200.0, 100.0),
            "compensator sample rate [Hz]",
            log_scale=True,
        ),
        Study(
            "payload",
            "deviations.payload.mass",
            (0.0, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0),
            "payload at the wrist [kg]",
        ),
        Study(
            "mass_up",
            "deviations.mismatch.mass_scale",
            (1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0),
            "link mass factor [-]",
        ),
        Study(
            "mass_down",
            "deviations.mismatch.mass_scale",
            (1.0, 0.5, 0.25, 0.1),
            "link mass factor [-]",
        ),
        *(
            Study(
                f"{short}_{way}",
                f"deviations.mismatch.{short_field}_scale",
                grid,
                f"{label} factor [-]",
            )
            for short, short_field, label in (
                ("resistance", "resistance", "motor R"),
                ("inductance", "inductance", "motor L"),
                ("torque_constant", "torque_constant", "motor Km = Kb"),
                ("rotor_inertia", "rotor_inertia", "motor Jm"),
            )
            for way, grid in (
                ("up", (1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0)),
                ("down", (1.0, 0.8, 0.6, 0.4, 0.2, 0.1)),  # not per joint
            )
        ),
        Study(
            "voltage_limit",
            "deviations.saturation.limit_scale",
            (1.0, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2),
            "voltage limit / motor file's [-]",
            fixed=(("deviations.saturation.enabled", True),),
        ),
        Study(
            "angle_noise",
            "deviations.sensing.angle_noise_std",
            (0.0, 1e-6, 3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3),
            "angle noise std [rad]",
        ),
        Study(
            "estimator_bandwidth",
            "deviations.sensing.estimator_bandwidth",
            (20000.0, 10000.0, 5000.0, 2000.0, 1000.0, 500.0, 200.0, 100.0),
            "differentiator bandwidth [rad/s]",
            fixed=(("deviations.sensing.acceleration_source", "filtered_derivative"),),
            log_scale=True,
        ),
    )
}


def _with(cfg: LoopSpec, study: Study, value) -> LoopSpec:
    changes = dict(study.fixed)
    changes[study.field] = value
    return replace(cfg, **changes)


def find_breakpoint(
    cfg: LoopSpec,
    study: Study | str,
    *,
    controller: str = "robust_feedforward",
    bound: float = PAPER_BOUND,
    bisections: int = 6,
) -> dict:
    """The worst value of one knob that still meets ``bound``.

    Runs the grid from the mildest value until a run fails the bound (or
    diverges), then bisects (geometrically for log-scale studies) between the
    last passing and the first failing value.

    Returns:
        ``{"study", "field", "label", "log_scale", "last_passing", "first_failing",
        "holds_over_grid", "points": [[value, max_error], ...]}``;
        ``last_passing`` is None when even the mildest value fails.
    """
    study = STUDIES[study] if isinstance(study, str) else study
    design = design_for(cfg)
    points = []

    def err(value):
        r = run_case(_with(cfg, study, value), controller, design=design)
        points.append([float(value), r.max_error])
        return r.max_error

    passing, failing = None, None
    for value in study.grid:
        if err(value) <= bound:
            passing = value
        else:
            failing = value
            break
    if passing is not None and failing is not None:
        lo, hi = passing, failing
        for _ in range(bisections):
            if study.log_scale and lo > 0 and hi > 0:
                mid = float(np.sqrt(lo * hi))
            else:
                mid = 0.5 * (lo + hi)
            if err(mid) <= bound:
                lo = mid
            else:
                hi = mid
        passing, failing = lo, hi
    points.sort(key=lambda p: p[0])
    return {
        "study": study.name,
        "field": study.field,
        "label": study.label,
        "log_scale": study.log_scale,
        "controller": controller,
        "bound_rad": bound,
        "last_passing": passing,
        "first_failing": failing,
        "holds_over_grid": failing is None,
        "points": points,
    }


def standard_cases() -> dict:
    """Named robustness cases (dotted specification fields) for the compare matrix.

    The mismatch percentages are stated here: R +30 %, L +30 %, Km = Kb -10 %,
    Jm +20 %, link masses +20 %, a 2.5 kg payload; "all_mismatch" combines them.
    """
    m = "deviations.mismatch."
    mismatch = {
        f"{m}resistance_scale": 1.3,
        f"{m}inductance_scale": 1.3,
        f"{m}torque_constant_scale": 0.9,
        f"{m}rotor_inertia_scale": 1.2,
        f"{m}mass_scale": 1.2,
        "deviations.payload.mass": 2.5,
    }
    short = {k: k.rsplit(".", 1)[1].removesuffix("_scale") for k in mismatch}
    short["deviations.payload.mass"] = "payload_mass"
    cases = {"nominal": {}}
    cases.update({f"mismatch_{short[k]}": {k: v} for k, v in mismatch.items()})
    cases["all_mismatch"] = dict(mismatch)
    cases["coulomb_friction"] = {"deviations.friction.coulomb": True}
    cases["saturation_50pct"] = {
        "deviations.saturation.enabled": True,
        "deviations.saturation.limit_scale": 0.5,
    }
    cases["sampled_1khz"] = {"deviations.sampling.rate": 1000.0}
    cases["sampled_500hz"] = {"deviations.sampling.rate": 500.0}
    cases["angle_noise_1e-5"] = {"deviations.sensing.angle_noise_std": 1e-5}
    cases["estimated_acceleration"] = {
        "deviations.sensing.acceleration_source": "filtered_derivative"
    }
    return cases
