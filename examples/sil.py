"""Software in the loop: the exported C controller drives the simulated arm.

Exports the configured sampled compensator (``drake-ff export``), compiles
it with the system's C compiler as a shared library, loads it with ctypes
into a Drake LeafSystem with a periodic update
(:class:`drake_ff.systems.c_controller.CController`) and runs the same
closed loop twice: once with the Drake compensator, once with the C code in
its place. It prints the largest difference of the joint angles over the
whole run (the two runs take the same integrator steps, so it is a
pointwise comparison) and of the voltages at every sample.

Run it as ``python examples/sil.py --out results/sil`` (the exported folder
is written there). The configuration defaults to examples/realistic.yaml,
the realistic servo of issue 12 (``--config examples/export.yaml``: the
sampled compensator without delay and encoder).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from drake_ff.config import load_config
from drake_ff.export.build import build_library, find_compiler
from drake_ff.export.runs import controller_and_law, sil_run
from drake_ff.export.writer import export_folder, load_law

HERE = Path(__file__).resolve().parent


def simulate(*, config=HERE / "realistic.yaml", out=None, duration=None) -> dict:
    """Exports, compiles, and runs the all-Drake and the C-in-the-loop runs.

    Args:
        config: configuration file (a sampled one).
        out: folder for the export (a temporary one when None).
        duration: simulated time [s]; default the configuration's.

    Returns:
        ``{"max_angle_diff_rad", "max_voltage_diff_v", "samples",
        "saturated_samples", "drake", "sil"}`` (the last two are the runs).
    """
    cfg = load_config(config)
    if duration is not None:
        from drake_ff.config import replace

        cfg = replace(cfg, **{"simulation.duration": duration})
    with tempfile.TemporaryDirectory(prefix="drake_ff_sil_") as tmp:
        folder = Path(out) if out is not None else Path(tmp) / "controller"
        # The export records the all-Drake run (its test vectors); the SIL
        # run needs a fresh build: a Drake system belongs to one diagram only.
        drake = export_folder(
            cfg, folder, allow_uncertified=True, check=False, keep_run=True
        )["run"]
        law = load_law(folder)
        controller = build_library(folder, law, build_dir=Path(tmp))
        sil = sil_run(controller_and_law(cfg), controller)
    if drake.q.shape != sil.q.shape or not np.array_equal(drake.t, sil.t):
        # Different step sequences: compare on the Drake run's times.
        q_sil = np.column_stack(
            [np.interp(drake.t, sil.t, sil.q[:, j]) for j in range(sil.q.shape[1])]
        )
    else:
        q_sil = sil.q
    v_drake, v_sil = drake.vectors["voltage"], sil.vectors["voltage"]
    limit = law.const("voltage_limit").array() if _has(law, "voltage_limit") else None
    saturated = (
        int(np.count_nonzero(np.any(np.abs(v_drake) >= limit, axis=1)))
        if limit is not None
        else 0
    )
    return {
        "max_angle_diff_rad": float(np.max(np.abs(q_sil - drake.q))),
        "max_voltage_diff_v": float(np.max(np.abs(v_sil - v_drake))),
        "samples": int(v_drake.shape[0]),
        "saturated_samples": saturated,
        "drake": drake,
        "sil": sil,
    }


def _has(law, name: str) -> bool:
    return any(c.name == name for c in law.consts)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--config",
        type=Path,
        default=HERE / "realistic.yaml",
        help="a sampled configuration (default: the realistic servo)",
    )
    parser.add_argument("--out", type=Path, default=None, help="export folder")
    parser.add_argument("--duration", type=float, default=None, help="[s]")
    args = parser.parse_args()
    if find_compiler() is None:
        print("sil: no C compiler (set CC or install cc)", file=sys.stderr)
        return 2
    r = simulate(
        config=args.config,
        out=args.out,
        duration=args.duration,
    )
    print(f"samples: {r['samples']} ({r['saturated_samples']} with a clipped voltage)")
    print(f"max |q_C - q_Drake| over the run = {r['max_angle_diff_rad']:.3g} rad")
    print(f"max |u_C - u_Drake| at the samples = {r['max_voltage_diff_v']:.3g} V")
    err = np.max(np.abs(r["sil"].q - r["sil"].results.q_desired), axis=0)
    for j, e in enumerate(err):
        print(
            f"joint {j + 1}: max |theta - theta_d| with the C controller = {e:.3g} rad"
        )
    return 0 if r["max_angle_diff_rad"] <= 1e-9 else 1


if __name__ == "__main__":
    sys.exit(main())
