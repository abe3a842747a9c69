"""Configuration of the robustness studies (the ``robustness:`` section).

Kept apart from drake_ff.config so that the studies' options live next to
each other; drake_ff.config imports this module, never the other way round.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class RobustnessConfig:
    """Deviations of the simulated system from the design's nominal one."""
