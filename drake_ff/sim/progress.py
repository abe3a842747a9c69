"""A progress bar for long simulations, driven by the Drake simulator's monitor.

The simulator calls its monitor after every integrator step (thousands per
run), so the bar looks at the wall clock and redraws at most
``1 / MIN_INTERVAL_S`` times a second: the monitor then costs a clock read per
step. The bar is drawn on stderr only when stderr is a terminal, so logs and
pipes stay clean.

Use::

    with ProgressBar(cfg.simulation.duration, desc="simulate") as bar:
        res = simulate(cfg, monitors=[bar])
"""

from __future__ import annotations

import sys
import time

from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

#: Least wall time [s] between two redraws of the bar.
MIN_INTERVAL_S = 0.1
#: Simulated time as "done/total s", then tqdm's wall-clock estimate.
BAR_FORMAT = "{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]"


class ProgressBar:
    """A tqdm bar of simulated time, usable as a simulator monitor.

    Args:
        duration: the run's end time [s] (the bar's total).
        desc: the label in front of the bar.
        enabled: draw the bar; default: only when stderr is a terminal.
        stream: where to draw (default ``sys.stderr``).
        min_interval: least wall time [s] between redraws.

    Calling the object with a simulator context updates the bar to the
    context's time and returns None ("did nothing"), so it composes with
    other monitors in :func:`drake_ff.sim.closed_loop.combine_monitors`.
    """

    def __init__(
        self,
        duration: float,
        *,
        desc: str = "simulating",
        enabled: bool | None = None,
        stream=None,
        min_interval: float = MIN_INTERVAL_S,
    ):
        self.stream = sys.stderr if stream is None else stream
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.duration = float(duration)
        self.min_interval = float(min_interval)
        self.updates = 0
        self._last_draw = -float("inf")
        self._redirect = None
        self._bar = (
            tqdm(
                total=self.duration,
                desc=desc,
                unit="s sim",
                file=self.stream,
                bar_format=BAR_FORMAT,
                leave=False,
            )
            if enabled
            else None
        )

    def __call__(self, context) -> None:
        if self._bar is None:
            return None
        now = time.monotonic()
        if now - self._last_draw < self.min_interval:
            return None
        self._last_draw = now
        self._set(context.get_time())
        return None

    def _set(self, t: float) -> None:
        self._bar.n = min(t, self.duration)
        self._bar.refresh()
        self.updates += 1

    def close(self) -> None:
        """Removes the bar from the terminal (idempotent)."""
        if self._redirect is not None:
            self._redirect.__exit__(None, None, None)
            self._redirect = None
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self):
        if self._bar is not None:
            # Log records written while the bar is up would land on the bar's
            # line; tqdm's redirect prints them above it instead.
            self._redirect = logging_redirect_tqdm()
            self._redirect.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self.close()
