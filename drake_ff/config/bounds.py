"""The paper's published tracking bound, the one place it is defined.

The paper reports the tracking error of its arm's run "within about
0.0014 rad" (Figs. 4-5 of the paper in ../shared/paper); drake_ff uses it
as the default bound of every verdict, sweep and study.
"""

from __future__ import annotations

#: The paper's tracking bound [rad].
PAPER_BOUND = 0.0014
