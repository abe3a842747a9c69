"""Configuration of Monte Carlo sweeps (the ``sweep:`` section).

Kept apart from drake_ff.config; drake_ff.config imports this module, never
the other way round.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class SweepConfig:
    """Parameter distributions of a Monte Carlo sweep."""
