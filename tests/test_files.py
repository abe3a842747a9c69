"""Nothing lost: an interrupted write never leaves a truncated file that looks complete.

Every file drake_ff writes goes through ``drake_ff.files.atomic_write_bytes``: a
temporary file in the same folder, renamed into place. These tests interrupt
it in three ways: an exception in the middle of the write (in-process), a
SIGKILL of a process stopped inside the write (deterministic), and SIGKILLs
of real ``drake-ff simulate`` runs at random moments.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile

import numpy as np
import pytest

from drake_ff import files as dio

ARRAYS = ("t", "q", "qd", "qdd", "q_desired", "voltage", "current", "load_torque")


def test_exception_mid_write_leaves_no_file(tmp_path, monkeypatch):
    target = tmp_path / "results.npz"

    def failing_fsync(fd):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(OSError, match="simulated"):
        dio.atomic_write_npz(target, {"t": np.arange(1000.0)})
    assert not target.exists(), "a failed write left a file under the final name"
    leftovers = list(tmp_path.iterdir())
    assert leftovers == [], f"a failed write left temporary files: {leftovers}"


def test_exception_mid_write_keeps_the_previous_file(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    dio.atomic_write_json(target, {"run": 1})
    real_replace = os.replace

    def interrupted_replace(src, dst):
        raise KeyboardInterrupt  # Ctrl-C just before the rename

    monkeypatch.setattr(os, "replace", interrupted_replace)
    with pytest.raises(KeyboardInterrupt):
        dio.atomic_write_json(target, {"run": 2, "data": list(range(10000))})
    monkeypatch.setattr(os, "replace", real_replace)
    assert json.loads(target.read_text()) == {"run": 1}, "previous file was damaged"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"], "temp file left"


def test_sigkill_inside_the_write_never_exposes_the_final_name(tmp_path):
    """A process killed after writing the data but before the rename."""
    target = tmp_path / "results.npz"
    script = textwrap.dedent(
        f"""
        import os, sys, time
        import numpy as np
        from drake_ff import files as dio

        def slow_fsync(fd):
            print("inside", flush=True)
            time.sleep(60)

        os.fsync = slow_fsync
        dio.atomic_write_npz({str(target)!r}, {{"t": np.arange(200000.0)}})
        """
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True
    )
    try:
        line = proc.stdout.readline()
        assert line.strip() == "inside", f"child did not reach the write: {line!r}"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL, f"child exit {proc.returncode}"
    assert not target.exists(), "the final name exists after a kill mid-write"
    temps = [p.name for p in tmp_path.iterdir()]
    assert all(n.startswith(".results.npz.") and n.endswith(".tmp") for n in temps), (
        f"an interrupted write left a file that does not look temporary: {temps}"
    )


def _check_folder(out, what):
    """Any results file present is complete; summary.json parses."""
    npz = out / "results.npz"
    if npz.exists():
        try:
            with np.load(npz) as data:
                arrays = {k: data[k] for k in ARRAYS}
        except (zipfile.BadZipFile, OSError, KeyError, ValueError) as e:
            pytest.fail(f"{what}: results.npz is truncated or incomplete: {e}")
        n = arrays["t"].shape[0]
        assert n > 10, f"{what}: results.npz holds only {n} samples"
        for k in ARRAYS[1:]:
            assert arrays[k].shape == (n, 6), f"{what}: {k} has shape {arrays[k].shape}"
        assert arrays["t"][-1] == pytest.approx(2.0), (
            f"{what}: ends at {arrays['t'][-1]}"
        )
    summary = out / "summary.json"
    if summary.exists():
        try:
            data = json.loads(summary.read_text())
        except json.JSONDecodeError as e:
            pytest.fail(f"{what}: summary.json is truncated: {e}")
        assert data["partial"] is False, f"{what}: complete run marked partial"
        assert npz.exists(), f"{what}: summary.json without its results.npz"


def test_sigkill_of_a_real_run_at_random_moments(tmp_path):
    """drake-ff simulate killed at random times: never a truncated results file."""
    rng = np.random.default_rng(7)
    # One complete run gives the duration to spread the kills over; the
    # modules are imported once before it, so that a cold start (imports from
    # disk) does not inflate it and leave every later run finished before its
    # kill.
    ref = tmp_path / "ref"
    command = [sys.executable, "-m", "drake_ff", "-q", "simulate", "--out", str(ref)]
    warm = "import drake_ff.cli, drake_ff.sim.closed_loop, drake_ff.sim.runs"
    subprocess.run([sys.executable, "-c", warm], check=True, timeout=120)
    start = time.perf_counter()
    subprocess.run(command, check=True, timeout=120)
    duration = time.perf_counter() - start
    _check_folder(ref, "uninterrupted run")
    assert (ref / "results.npz").exists(), "the uninterrupted run wrote no results"
    kills = 0
    for k, delay in enumerate(rng.uniform(0.6, 1.0, size=6) * duration):
        out = tmp_path / f"run{k}"
        proc = subprocess.Popen(
            [sys.executable, "-m", "drake_ff", "-q", "simulate", "--out", str(out)],
            stderr=subprocess.DEVNULL,
        )
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait(timeout=60)
        _check_folder(out, f"kill after {delay:.2f} s")
    assert kills >= 1, "no run was still going when killed; the test tested nothing"
