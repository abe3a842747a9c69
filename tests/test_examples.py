"""The example scripts run, shortened, and print what they should."""

import subprocess
import sys
from pathlib import Path

import numpy as np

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
