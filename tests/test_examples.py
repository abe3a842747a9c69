"""The shipped examples: the scripts run, shortened, and print what they
should; every example YAML loads, paper.yaml is the default configuration,
and the scenario examples run (shortened) within the paper's bound.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.config import LoopSpec, load_config
from drake_ff.loader import dump_yaml, parse_yaml

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

ROOT = Path(__file__).resolve().parent.parent


def test_api_example_runs_and_tracks(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "api_example.py"),
            "--duration",
            "0.3",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, f"example failed: {out.stderr[-2000:]}"
    errors = [
        float(line.rsplit("=", 1)[1].split()[0])
        for line in out.stdout.splitlines()
        if "max |theta - theta_d|" in line
    ]
    assert len(errors) == 6, f"expected one line per joint, got {out.stdout}"
    assert np.max(errors) <= 0.0014, (
        f"example's tracking error {errors} above 0.0014 rad"
    )
    assert (tmp_path / "api_example.png").stat().st_size > 10_000, "figure not written"


def _have_simulate() -> bool:
    try:
        import drake_ff.commands.simulate  # noqa: F401
    except ImportError:
        return False
    return True


#: The examples of the simulate command's scenarios, run shortened here.
SCENARIO_EXAMPLES = {"paper.yaml": "paper", "no_load.yaml": "no-load"}


#: Simulated time [s] of the shortened example runs.
SHORT = 0.3


#: The paper's tracking-error bound [rad] (it reports about 0.0014 rad).
PAPER_BOUND = 1.4e-3


@pytest.mark.parametrize("name", sorted(p.name for p in EXAMPLES.glob("*.yaml")))
def test_example_file_is_valid(name):
    cfg = load_config(EXAMPLES / name)
    assert cfg.simulation.duration > 0, f"{name}: duration {cfg.simulation.duration}"


def test_paper_example_is_the_default_run():
    assert load_config(EXAMPLES / "paper.yaml") == LoopSpec(), "paper.yaml drifted"


@pytest.mark.parametrize("name, scenario", sorted(SCENARIO_EXAMPLES.items()))
def test_scenario_example_runs(tmp_path, name, scenario):
    data = parse_yaml((EXAMPLES / name).read_text())
    data.setdefault("simulation", {})["duration"] = SHORT
    f = tmp_path / name
    f.write_text(dump_yaml(data))
    cfg = load_config(f)
    assert cfg.scenario == scenario, f"{name} has scenario {cfg.scenario}"
    if _have_simulate():
        out = tmp_path / "out"
        assert main(["simulate", "--config", str(f), "--out", str(out)]) == 0
        summary = json.loads((out / "summary.json").read_text())
        err = max(summary["max_abs_tracking_error"])
    else:
        from drake_ff.sim.closed_loop import simulate

        err = max(simulate(cfg).summary()["max_abs_tracking_error"])
    assert 0 < err < PAPER_BOUND, f"{name}: max tracking error {err} rad"
