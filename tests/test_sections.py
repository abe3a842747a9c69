"""No section of the specification is accepted and ignored, by any command.

For every section, one value is changed, and each of ``simulate``, ``paper``,
``animate``, ``sweep`` and ``compare`` (run in-process, 0.12 s simulated)
either gives a different result than with the defaults or refuses the value
with one line naming the section. 0.1.0 accepted ``robustness:
{resistance_scale: 1.3}`` in simulate, paper and animate, recorded it and
simulated the nominal plant; these tests fail on that behaviour.

Figures, reports and the report's robustness certificates are stubbed out
(they do not change the numbers compared), and paper runs without the 0.1.0
design beside it (--no-compare: its runs are not among the numbers compared),
so the 60 runs take about a minute.
"""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.robots import default_motor_file

#: Simulated time [s]: past AFTER_START (0.1 s), which paper's claims need.
DURATION = 0.12
COMMANDS = ("simulate", "paper", "animate", "sweep", "compare")

#: One change per section; the dotted name is what a refusal must name.
SECTIONS = {
    "robot": "robot: {motor_file: motors_r.yaml}\n",
    "trajectory": (
        "trajectory: !PaperCosine {amplitude: [0.5, 0.4, 0.5, 0.5, 0.5, 0.5]}\n"
    ),
    "controller": "controller: !RobustFeedforward {p: 2}\n",
    "deviations.mismatch": "deviations: {mismatch: {resistance_scale: 1.3}}\n",
    "deviations.payload": "deviations: {payload: {mass: 2.5}}\n",
    "deviations.friction": "deviations: {friction: {coulomb: true}}\n",
    "deviations.saturation": (
        "deviations: {saturation: {enabled: true, limit_scale: 0.02}}\n"
    ),
    "deviations.sampling": "deviations: {sampling: {rate: 1000.0}}\n",
    "deviations.sensing": "deviations: {sensing: {angle_noise_std: 1.0e-5}}\n",
    "simulation": "simulation: {accuracy: 1.0e-4}\n",
    "sweep": "sweep: {resistance: {kind: uniform, spread: 0.1}}\n",
}


@pytest.fixture(autouse=True)
def _no_figures(monkeypatch):
    """Figures, reports and certificates cost seconds and change no number
    compared here."""
    from drake_ff.output import compare_plots
    from drake_ff.studies import paper, sweep

    monkeypatch.setattr(paper, "write_figures", lambda *a, **k: {})
    monkeypatch.setattr(paper, "report_html", lambda *a, **k: "")
    monkeypatch.setattr(paper, "report_markdown", lambda *a, **k: "")
    # The full robustness certificates of report.html (about 5 s each): no
    # number compared here comes from them.
    monkeypatch.setattr(paper, "_certificates", lambda *a, **k: {})
    monkeypatch.setattr(compare_plots, "plot_comparison", lambda *a, **k: None)
    monkeypatch.setattr(sweep, "_histograms", lambda *a, **k: False)


def _argv(command: str, cfg, out) -> list[str]:
    extra = {
        "paper": ["--no-realistic", "--no-animation", "--no-compare"],
        "sweep": ["--samples", "1", "--seed", "3", "--workers", "1"],
        "compare": ["--repeats", "3"],
    }.get(command, [])
    return [command, "--config", str(cfg), "--out", str(out), *extra]


def _fingerprint(command: str, out) -> list:
    """The numbers a command wrote that a changed section must move."""

    def summary(path):
        s = json.loads(path.read_text())
        return s["max_abs_tracking_error"] + s["max_abs_voltage"]

    if command == "simulate":
        return summary(out / "summary.json")
    if command == "paper":
        return summary(out / "no-load" / "summary.json") + summary(
            out / "paper" / "summary.json"
        )
    if command == "animate":
        s = json.loads((out / "animation.json").read_text())["summary"]
        return s["max_abs_tracking_error"] + s["max_abs_voltage"]
    if command == "sweep":
        with open(out / "samples.csv", newline="") as f:
            (row,) = list(csv.DictReader(f))
        return [float(v) for k, v in row.items() if k.startswith("max_")]
    data = json.loads((out / "comparison.json").read_text())
    return [
        v
        for e in data["controllers"]
        for v in e["metrics"]["max_abs_tracking_error"]
        + e["metrics"]["max_abs_voltage"]
    ]


def _run(folder, command: str, text: str):
    """Runs ``command`` on ``text`` (plus the short duration) in ``folder``."""
    from drake_ff.loader import dump_yaml, parse_yaml

    data = parse_yaml(text) or {}
    data.setdefault("simulation", {})["duration"] = DURATION
    cfg = folder / f"{command}.yaml"
    cfg.write_text(dump_yaml(data))
    out = folder / f"{command}_out"
    status = main(_argv(command, cfg, out))
    return (_fingerprint(command, out) if status == 0 else None), status


@pytest.fixture(scope="module")
def motor_file_r(tmp_path_factory):
    """A motor file whose joint-2 resistance is 20 % higher than the shipped one."""
    import yaml

    data = yaml.safe_load(default_motor_file().read_text())
    data["joints"][1]["resistance"] *= 1.2
    folder = tmp_path_factory.mktemp("motors")
    path = folder / "motors_r.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """Each command's numbers with the defaults."""
    folder = tmp_path_factory.mktemp("defaults")
    out = {}
    for command in COMMANDS:
        got, status = _run(folder, command, "")
        assert status == 0, f"{command} with the defaults failed"
        out[command] = got
    return out


@pytest.mark.parametrize("section", list(SECTIONS))
def test_every_command_applies_or_refuses_the_section(
    tmp_path, capsys, motor_file_r, baseline, section
):
    text = SECTIONS[section]
    shutil.copy(motor_file_r, tmp_path / "motors_r.yaml")
    for command in COMMANDS:
        capsys.readouterr()
        got, status = _run(tmp_path, command, text)
        err = capsys.readouterr().err
        if status != 0:
            lines = err.strip().splitlines()
            assert status == 2 and len(lines) == 1, f"{command}: {err}"
            top = section.split(".")[0]
            assert f"{top}" in lines[0], (
                f"{command} refused without naming {top}: {err}"
            )
            assert section == "sweep", f"{command} refused {section}: {err}"
            continue
        assert section != "sweep" or command == "sweep", f"{command} took sweep:"
        base = np.array(baseline[command])
        moved = np.max(np.abs(np.array(got) - base)) if len(got) == len(base) else 1.0
        assert moved > 0, (
            f"{command} accepted {section} ({text.strip()}) and gave exactly the "
            "default result"
        )
