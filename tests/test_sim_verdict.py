"""Every run's verdict (drake_ff.sim.verdict): the bound met or missed per
joint, every limit exceeded, the voltage clipped; on stderr, in summary.json,
and as exit status 4 with --strict; and the run named by what ran."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from drake_ff.cli import main
from drake_ff.sim.verdict import MISSED_EXIT

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _write(tmp_path, text: str) -> Path:
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


def test_a_realistic_run_with_more_friction_says_it_missed(tmp_path, capsys):
    """The realistic servo with 1.5x Coulomb friction (issue 22's case): the
    miss of the bound and joint 1's current over its 4 A are on stderr and in
    summary.json, not only in a list inside it."""
    cfg = _write(
        tmp_path,
        "deviations: {friction: {coulomb_scale: 1.5}}\nsimulation: {duration: 0.6}\n",
    )
    out = tmp_path / "r"
    argv = ["simulate", "--scenario", "realistic", "--config", str(cfg)]
    assert main([*argv, "--out", str(out)]) == 0
    err = capsys.readouterr().err
    verdict = json.loads((out / "summary.json").read_text())["verdict"]
    assert verdict["ok"] is False and verdict["bound_met"] is False
    j1 = verdict["joints"][0]
    assert not j1["within"] and j1["max_error_rad"] > 1.2 * verdict["bound_rad"]
    current = [e for e in verdict["limits_exceeded"] if e["quantity"] == "current"]
    assert current and current[0]["joint"] == "joint1" and current[0]["value"] > 5.0
    assert "verdict:" in err and "joint1 missed the bound 0.0014 rad" in err, err
    assert "joint1 exceeded its current limit" in err and "against 4 A" in err, err
    # --strict turns the miss into exit 4 (input errors stay 2), files written.
    out2 = tmp_path / "s"
    within = tmp_path / "within.yaml"
    within.write_text(
        (EXAMPLES / "paper_within_limits.yaml").read_text()
        + "deviations: {friction: {coulomb_scale: 1.5}}\n"
    )
    argv = ["simulate", "--scenario", "realistic", "--config", str(within)]
    assert main([*argv, "--out", str(out2), "--strict"]) == MISSED_EXIT == 4
    assert (out2 / "summary.json").exists()


def test_a_36_volt_supply_reports_the_clipped_voltage(tmp_path, capsys):
    cfg = _write(
        tmp_path,
        "deviations: {saturation: {enabled: true, limit_scale: 0.6}}\n"
        "simulation: {duration: 0.5}\n",
    )
    out = tmp_path / "r"
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    verdict = json.loads((out / "summary.json").read_text())["verdict"]
    clipped = {c["joint"]: c for c in verdict["voltage_clipped"]}
    assert clipped, verdict
    first = next(iter(clipped.values()))
    assert first["limit_v"] == pytest.approx(36.0)
    assert 0.0 < first["fraction_of_run"] < 1.0
    assert "voltage clipped at 36 V" in err, err


def test_a_run_that_meets_everything_says_so_once(tmp_path, caplog):
    import logging

    cfg = _write(tmp_path, "simulation: {duration: 0.3}\nrobot: {plant: rotors_only}\n")
    with caplog.at_level(logging.INFO, logger="drake_ff"):
        assert (
            main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")]) == 0
        )
    lines = [r.getMessage() for r in caplog.records if "verdict:" in r.getMessage()]
    assert len(lines) == 1 and "met the bound 0.0014 rad on every joint" in lines[0]


def test_the_run_is_named_by_what_ran(tmp_path, caplog):
    """A CSV trajectory's run is named by its file, not 'paper scenario'."""
    import logging

    cfg = _write(
        tmp_path,
        f"trajectory: !CsvFile {{path: {EXAMPLES / 'trajectory.csv'}}}\n"
        "simulation: {duration: 0.3}\n",
    )
    out = tmp_path / "o"
    with caplog.at_level(logging.INFO, logger="drake_ff"):
        assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run"] == "puma560 / CSV trajectory.csv / robust_feedforward"
    text = caplog.text
    assert "paper scenario" not in text and "CSV trajectory.csv" in text
