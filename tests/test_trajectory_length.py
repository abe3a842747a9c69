"""A run lasts its trajectory's own length unless the file sets a duration,
and a trajectory whose speeds are implausible for the robot is warned of."""

from __future__ import annotations

import logging

import pytest

from drake_ff.commands._common import scenario_base
from drake_ff.config import TRAJECTORY_HOLD, load_config
from drake_ff.robots import load_motors
from drake_ff.sim.limits import check_before_run

ROWS = (
    "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n"
    "{a},0.2,0.1,0.1,0.1,0.1,0.1\n{b},0.3,0.2,0.2,0.2,0.2,0.2\n"
)


def _csv(tmp_path, a, b, duration=None):
    (tmp_path / "t.csv").write_text(ROWS.format(a=a, b=b))
    extra = f"simulation: {{duration: {duration}}}\n" if duration else ""
    (tmp_path / "c.yaml").write_text(f"trajectory: !CsvFile {{path: t.csv}}\n{extra}")
    return tmp_path / "c.yaml"


@pytest.mark.parametrize("scenario", [None, "realistic"])
def test_a_csv_without_duration_runs_its_own_length(tmp_path, scenario):
    cfg = load_config(_csv(tmp_path, 1.5, 3.0), scenario=scenario_base(scenario))
    assert cfg.simulation.duration == 3.0 + TRAJECTORY_HOLD
    cfg = load_config(_csv(tmp_path, 1.5, 3.0, duration=2.0))
    assert cfg.simulation.duration == 2.0, "a file's duration is kept"


def test_the_paper_run_keeps_its_two_seconds(tmp_path):
    (tmp_path / "m.yaml").write_text(
        "trajectory: !MinimumJerk {start: [0,0,0,0,0,0], goal: [0.1,0,0,0,0,0],"
        " move_time: 0.8, start_time: 0.2}\n"
    )
    assert load_config(tmp_path / "m.yaml").simulation.duration == 1.0 + 0.5
    assert load_config(None).simulation.duration == 2.0
    (tmp_path / "p.yaml").write_text(
        "trajectory: !PaperCosine {period: [1.5, 1, 1, 1, 1, 1]}\n"
    )
    assert load_config(tmp_path / "p.yaml").simulation.duration == 3.0


def test_times_in_milliseconds_are_warned_of(tmp_path, caplog):
    cfg = load_config(_csv(tmp_path, 1500, 3000, duration=3.0))
    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        check_before_run(cfg, load_motors(), estimate=False)
    text = caplog.text
    assert (
        "joint" in text and "below its speed limit" in text and "milliseconds" in text
    )
    caplog.clear()
    cfg = load_config(_csv(tmp_path, 1.5, 3.0))
    with caplog.at_level(logging.WARNING, logger="drake_ff"):
        check_before_run(cfg, load_motors(), estimate=False)
    assert "milliseconds" not in caplog.text, "a plausible move is not warned of"
