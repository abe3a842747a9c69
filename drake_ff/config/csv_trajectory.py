"""Reading a trajectory CSV file (``trajectory: !CsvFile {path: ...}``).

Format: one row per sample, ``t, q1, ..., qn`` (time [s], then one joint
angle per joint [rad]), comma-separated; an optional first row of column
names (any row whose first cell is not a number counts as one, and only the
first row may be one); blank lines and lines starting with ``#`` are
skipped. Every problem is one line naming the file, the row and what is
allowed.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from drake_ff.config.spec import check_samples
from drake_ff.errors import ConfigError


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def read_trajectory_csv(path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The times (m,) [s] and angles (m, n) [rad] of a trajectory CSV file.

    Raises:
        ConfigError: the file is missing or unreadable, empty, has a
            non-numeric cell, a row without ``1 + n`` columns, fewer than 2
            samples, times that are not strictly increasing or do not start at
            0, or a value that is NaN or infinite.
    """
    path = Path(path)
    where = f"trajectory CSV '{path}'"
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(
            f"{where} does not exist; allowed: an existing CSV file of rows "
            "t, q1..qn (a relative path is relative to the configuration file)"
        ) from None
    except IsADirectoryError:
        raise ConfigError(f"{where} is a folder; allowed: a CSV file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{where} cannot be read: {e}") from None
    rows = []
    lines = [
        (k + 1, ln)
        for k, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    for i, (line_no, cells) in enumerate(
        zip((k for k, _ in lines), csv.reader(ln for _, ln in lines), strict=True)
    ):
        cells = [c.strip() for c in cells]
        values = [_number(c) for c in cells]
        if i == 0 and values and values[0] is None:
            continue  # the header row
        if len(cells) != n + 1:
            raise ConfigError(
                f"{where}, line {line_no}: {len(cells)} columns; allowed: "
                f"{n + 1} (t, then one angle per joint q1..q{n})"
            )
        for c, v in zip(cells, values, strict=True):
            if v is None:
                raise ConfigError(
                    f"{where}, line {line_no}: {c!r} is not a number; allowed: "
                    "numbers (t [s], angles [rad])"
                )
            if not math.isfinite(v):
                raise ConfigError(
                    f"{where}, line {line_no}: {c!r}; allowed: finite numbers "
                    "(no NaN or inf)"
                )
        rows.append(values)
    if len(rows) < 2:
        raise ConfigError(
            f"{where}: {len(rows)} sample rows; allowed: at least 2 (t, q1..q{n})"
        )
    data = np.asarray(rows, dtype=float)
    t, q = data[:, 0], data[:, 1:]
    check_samples(t, q.tolist(), n, f"{where}: times", f"{where}: angles")
    return t, q
