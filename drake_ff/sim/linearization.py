"""Drake's linearization of the whole closed loop along a run.

The certificate's last check (:mod:`drake_ff.sim.certificate`) and the
linearize study (:mod:`drake_ff.studies.analysis`) share it: at points of the
nominal simulation the diagram is linearized (FirstOrderTaylorApproximation,
the states are not equilibria) and its eigenvalues matched to the designed
poles.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import FirstOrderTaylorApproximation
from scipy.optimize import linear_sum_assignment

from drake_ff.config import LoopSpec, replace
from drake_ff.design import Design
from drake_ff.sim.closed_loop import build_closed_loop, design_for, make_simulator

#: Points of the run (0 to simulation.duration, evenly) at which the full
#: arm is linearized.
TRAJECTORY_POINTS = 9


def _pairs(z) -> list:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.asarray(z, complex)]


def match_poles(found, wanted) -> tuple[float, np.ndarray]:
    """Max relative distance of ``wanted`` poles to their matched ``found`` ones.

    The matching is the assignment that minimizes the total relative distance
    (Hungarian algorithm), so each found eigenvalue is used once.

    Returns:
        ``(max relative mismatch, found values in the order of wanted)``.
    """
    found = np.asarray(found, complex)
    wanted = np.asarray(wanted, complex)
    cost = np.abs(found[None, :] - wanted[:, None]) / np.maximum(
        np.abs(wanted[:, None]), 1e-300
    )
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max()), found[cols]


def linearization_A(loop, context) -> np.ndarray:
    lin = FirstOrderTaylorApproximation(
        loop.diagram,
        context,
        input_port_index=InputPortSelection.kNoInput,
        output_port_index=OutputPortSelection.kNoOutput,
    )
    return np.asarray(lin.A())


def eigenvalues_along_trajectory(
    cfg: LoopSpec, design: Design | None = None, times=None
) -> dict:
    """Eigenvalues of the full-arm closed loop linearized along the run.

    ``times`` [s] default: :data:`TRAJECTORY_POINTS` evenly from 0 to
    ``simulation.duration``.

    At each time the state of the nominal simulation is taken and the diagram
    linearized there (FirstOrderTaylorApproximation: the states are not
    equilibria). The eigenvalues are matched to all joints' designed poles.

    Returns:
        ``{"designed_poles", "rows": [{"t", "q", "eigenvalues",
        "max_relative_shift", "max_real_part"}]}``.
    """
    cfg = replace(cfg, scenario="paper")
    if times is None:
        times = np.linspace(0.0, cfg.simulation.duration, TRAJECTORY_POINTS)
    design = design_for(cfg) if design is None else design
    loop = build_closed_loop(cfg, design=design, with_load_torque=False)
    simulator = make_simulator(loop, cfg)
    simulator.Initialize()
    designed = np.concatenate([d.outer_poles for d in design])
    rows = []
    for t in times:
        t = float(t)
        if t > simulator.get_context().get_time():
            simulator.AdvanceTo(t)
        ctx = simulator.get_context()
        A = linearization_A(loop, ctx)
        eig = np.linalg.eigvals(A)
        shift, _ = match_poles(eig, designed)
        q = loop.plant.GetPositions(loop.plant.GetMyContextFromRoot(ctx))
        rows.append(
            {
                "t": float(ctx.get_time()),
                "q": q.tolist(),
                "eigenvalues": _pairs(eig),
                "max_relative_shift": shift,
                "max_real_part": float(np.max(eig.real)),
            }
        )
    return {"designed_poles": _pairs(designed), "rows": rows}
