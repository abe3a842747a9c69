"""Tests of drake_ff.config.csv_trajectory: a CSV file of ``t, q1..qn`` samples.

A good file loads and is interpolated through every sample; each kind of bad
file (non-monotone times, wrong column count, NaN, ...) is refused with one
line on stderr naming the problem.
"""

from __future__ import annotations

import shutil

import pytest

from drake_ff.cli import main
from drake_ff.config import (
    load_config,
)
from drake_ff.sim.factories import make_trajectory

GOOD = "t,q1,q2,q3,q4,q5,q6\n0,0,0,0,0,0,0\n0.5,0.1,0.1,0.1,0.1,0.1,0.1\n"


@pytest.mark.parametrize(
    "case, text, needles",
    [
        ("missing", None, ["does not exist"]),
        ("empty", "", ["0 sample rows", "at least 2"]),
        ("one-row", "0,0,0,0,0,0,0\n", ["1 sample rows", "at least 2"]),
        (
            "not-increasing",
            "0,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n0.4,0,0,0,0,0,0\n",
            ["not strictly increasing", "0.5 then 0.4"],
        ),
        ("columns", "0,0,0,0,0,0,0\n0.5,0,0,0,0,0\n", ["line 2", "6 columns", "7"]),
        ("nan", "0,0,0,0,0,0,0\n0.5,0,nan,0,0,0,0\n", ["line 2", "'nan'", "finite"]),
        ("text", "0,0,0,0,0,0,0\n0.5,0,zero,0,0,0,0\n", ["line 2", "'zero'", "number"]),
        ("late-start", "0.1,0,0,0,0,0,0\n0.5,0,0,0,0,0,0\n", ["= 0.1", "allowed: 0"]),
        ("folder", "dir", ["is a folder"]),
    ],
)
def test_bad_csv_file_is_refused_with_one_line(tmp_path, capsys, case, text, needles):
    path = tmp_path / "traj.csv"
    if text == "dir":
        path.mkdir()
    elif text is not None:
        path.write_text(text)
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("trajectory: !CsvFile {path: traj.csv}\n")
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, f"{case}: not one line: {err}"
    assert "traj.csv" in err, err
    for needle in needles:
        assert needle in err, f"{case}: {needle!r} not in {err!r}"
    assert not (tmp_path / "o").exists(), "a refused run must write nothing"


def test_good_csv_loads(tmp_path):
    (tmp_path / "traj.csv").write_text(GOOD)
    (tmp_path / "c.yaml").write_text("trajectory: !CsvFile {path: traj.csv}\n")
    cfg = load_config(tmp_path / "c.yaml")
    assert _traj(cfg).values([0.5])[0][0][0] == pytest.approx(0.1, abs=1e-12)
    shutil.rmtree(tmp_path)


def _traj(cfg):
    return make_trajectory(cfg, 6)
