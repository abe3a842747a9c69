"""The README's two set-up commands: what `make paper` and `make test` install.

`make -n` prints the commands a target would run without running them; into
an empty venv folder both targets start from scratch, so the printed install
lines are exactly what a fresh machine runs.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def planned(target: str, venv: Path) -> list[str]:
    if shutil.which("make") is None:
        pytest.skip("no make on PATH")
    out = subprocess.run(
        ["make", "-n", "--no-print-directory", "-C", str(ROOT), target, f"VENV={venv}"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return out.splitlines()


def installs(lines: list[str]) -> list[str]:
    return [line for line in lines if "pip install" in line and "--upgrade" not in line]


def test_make_paper_installs_only_the_runtime_dependencies(tmp_path):
    lines = planned("paper", tmp_path / "venv")
    pips = installs(lines)
    assert pips and all("[test]" not in p for p in pips), (
        f"make paper must not install the test extra: {pips}"
    )
    assert any(p.rstrip().endswith("pip install -e .") for p in pips), pips
    assert any("venv" in line and "-m venv" in line for line in lines), (
        "make paper must create the venv on a fresh machine"
    )
    assert lines[-1].endswith("drake-ff paper --out results/paper"), lines[-1]


def test_make_test_adds_the_test_extra_and_runs_pytest(tmp_path):
    lines = planned("test", tmp_path / "venv")
    pips = installs(lines)
    assert any("'.[test]'" in p for p in pips), f"make test must add [test]: {pips}"
    assert lines[-1].endswith("-m pytest -q"), lines[-1]


def test_ci_runs_make_test():
    text = (ROOT / ".ci" / "run").read_text()
    assert "exec make test" in text, ".ci/run must run the README's test command"
