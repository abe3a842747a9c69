"""Build the paper's closed loop through the Python API, run it, and plot.

This is what the ``drake-ff simulate`` command does, step by step: load the
configuration (the paper scenario by default), design the gains, build the
Drake diagram, simulate it with Drake's Simulator and plot the tracking
errors of all six joints.

Run it as ``python examples/api_example.py --out results/example``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_ff.config import LoopSpec, replace  # noqa: E402
from drake_ff.output import plots  # noqa: E402
from drake_ff.sim import closed_loop  # noqa: E402


def simulate(*, duration: float = 2.0, scenario: str = "paper"):
    """Designs, builds and runs the loop; returns (design, Results)."""
    cfg = replace(LoopSpec(), scenario=scenario, **{"simulation.duration": duration})
    design = closed_loop.design_for(cfg)
    loop = closed_loop.build_closed_loop(cfg, design=design)
    # The diagram is an ordinary Drake diagram: its systems are named.
    names = [s.get_name() for s in loop.diagram.GetSystems()]
    print("systems in the diagram:", ", ".join(names))
    results = closed_loop.simulate(cfg, loop=loop)
    return design, results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--duration", type=float, default=2.0, help="simulated time [s]"
    )
    parser.add_argument("--scenario", default="paper", choices=["paper", "no-load"])
    parser.add_argument("--out", type=Path, default=Path("results/example"))
    args = parser.parse_args()
    design, results = simulate(duration=args.duration, scenario=args.scenario)
    for d, err in zip(
        design, np.max(np.abs(results.tracking_error), axis=0), strict=True
    ):
        print(
            f"{d.name}: outer poles at {d.outer_poles[0].real:g} 1/s, "
            f"max |theta - theta_d| = {err:.3e} rad"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    plots.plot_all_joints_errors(results, ax=axes[0])
    plots.plot_voltages(results, joints=range(6), ax=axes[1])
    fig.tight_layout()
    fig.savefig(args.out / "api_example.png", dpi=110)
    print(f"figure written to {args.out / 'api_example.png'}")


if __name__ == "__main__":
    main()
