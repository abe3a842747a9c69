"""
The two-link planar arm: design, run, tracking error
====================================================

The smallest shipped arm on its default move (models/planar2): its tuned
design, a run with the arm's gravity load, and the tracking error per joint.
"""

import matplotlib.pyplot as plt
import numpy as np

from drake_ff.config import defaults_for, replace
from drake_ff.sim.closed_loop import design_for, simulate

cfg = replace(defaults_for({"name": "planar2"}), **{"simulation.duration": 3.5})
design = design_for(cfg)
results = simulate(cfg, design=design)
error = results.q - results.q_desired
print(f"design: preset {design.info['preset']!r}")
for j, d in enumerate(design):
    print(
        f"{d.name}: outer poles {np.round(d.outer_poles.real, 1)}, "
        f"max |error| {np.abs(error[:, j]).max():.3g} rad"
    )

fig, ax = plt.subplots(figsize=(7, 3.5))
for j, d in enumerate(design):
    ax.plot(results.t, error[:, j], label=d.name)
ax.set_xlabel("t [s]")
ax.set_ylabel("theta - theta_d [rad]")
ax.legend()
ax.grid(True)
