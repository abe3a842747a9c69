"""The paper's own gains (Tables 1-2) under the shipped motor parameters.

The default robot folder's ``paper_gains.yaml``: which poles the paper's K
and mu imply, whether they are stable, and a run of the paper scenario with
them (``drake-ff paper-gains``).
"""

from __future__ import annotations

import numpy as np

from drake_ff import design as design_mod
from drake_ff.config import LoopSpec
from drake_ff.errors import ConfigError, DesignError
from drake_ff.loader import read_yaml
from drake_ff.robots import model_file
from drake_ff.sim.closed_loop import simulate


def paper_tables(literal_joint5: bool = False) -> dict:
    """K and mu of Tables 1-2; joint 5's mu4 corrected unless ``literal_joint5``."""
    data = read_yaml(model_file("paper_gains.yaml"))
    K = np.array(data["K"], dtype=float)
    mu = np.array(data["mu"], dtype=float)
    if mu[4, 3] != data["joint5_mu4_printed"]:
        raise ConfigError(
            f"paper_gains.yaml: mu[4][3] = {mu[4, 3]!r} but joint5_mu4_printed = "
            f"{data['joint5_mu4_printed']!r}; allowed: the printed table value"
        )
    if not literal_joint5:
        mu[4, 3] = data["joint5_mu4_corrected"]
    return {"K": K, "mu": mu, "joint5_mu4": float(mu[4, 3])}


def paper_gains_analysis(motors, *, literal_joint5: bool = False) -> dict:
    """Poles the paper's gains imply under ``motors``, and their stability."""
    tables = paper_tables(literal_joint5)
    joints = []
    for j, m in enumerate(motors):
        d = design_mod.gains_from_table(m, tables["K"][j], tables["mu"][j], p=1)
        joints.append(
            {
                "name": m.name,
                "K": tables["K"][j].tolist(),
                "k0": d.k0,
                "mu": tables["mu"][j].tolist(),
                "inner_poles": [[z.real, z.imag] for z in d.inner_poles],
                "outer_poles": [[z.real, z.imag] for z in d.outer_poles],
                "inner_stable": design_mod.is_stable(d.inner_poles),
                "outer_stable": design_mod.is_stable(d.outer_poles),
                "design": d,
            }
        )
    return {
        "joint5_mu4_used": tables["joint5_mu4"],
        "joint5_mu4_note": "Table 2 prints 10.5 for joint 5's mu4; read as a "
        "misprint for 0.0105" + (" (here: the literal 10.5)" if literal_joint5 else ""),
        "joints": joints,
        "all_stable": all(j["outer_stable"] for j in joints),
    }


def simulate_paper_gains(cfg: LoopSpec, analysis: dict):
    """Simulates the paper scenario with the paper's gains (stable ones only)."""
    if not analysis["all_stable"]:
        bad = [j["name"] for j in analysis["joints"] if not j["outer_stable"]]
        raise DesignError(
            "the paper's gains give an unstable outer loop on "
            f"{', '.join(bad)} under the shipped motor parameters; refusing to "
            "simulate them"
        )
    design = design_mod.Design(
        joints=[j["design"] for j in analysis["joints"]],
        source="the paper's Tables 1-2 (the default robot folder's paper_gains.yaml)",
    )
    return simulate(cfg, design=design)
