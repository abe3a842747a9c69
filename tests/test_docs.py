"""The documentation: a short README, and a manual that builds without warnings.

The manual (docs/: MyST pages, the API reference from the docstrings, the
gallery's examples run at build time) is built here as ``make docs`` builds
it, with warnings as errors, into a temporary folder.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines; allowed: <= 200"


def test_the_manual_builds_without_warnings(tmp_path):
    out = tmp_path / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html"]
        + [str(ROOT / "docs"), str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    for page in ("index", "usage", "servo", "api", "auto_examples/plot_measurements"):
        assert (out / f"{page}.html").is_file(), page
    built = (out / "auto_examples" / "plot_measurements.html").read_text()
    # The measured table is this build's, with its version and machine.
    assert "drake_ff 0.1.0" in built and "cores" in built
    assert "planar2" in built and "iiwa14" in built
    # The pages' measured tables are docs/measure.py's fragments, stamped.
    for page in ("results", "servo", "performance", "usage"):
        html = (out / f"{page}.html").read_text()
        assert "Measured with drake_ff" in html and "docs/measure.py" in html, page
        assert "<table" in html, page
    api = (out / "api.html").read_text()
    assert "verdict_of" in api and "Robot" in api
