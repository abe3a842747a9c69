"""What a person at a terminal sees: progress bars, one line per message.

The commands run in a child process whose stderr is either a pseudo-terminal
(``os.openpty``: what a user's shell gives it) or a pipe (a log file, CI), and
the bytes that arrive are checked: a tqdm bar redraws with a carriage return
and a ``NN%|`` gauge, and must appear on the terminal only.

The ProgressBar itself: silent off a terminal, redraws at a bounded rate.
"""

from __future__ import annotations

import fcntl
import io as stdio
import os
import select
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import numpy as np
import pytest

from drake_ff.sim.progress import ProgressBar

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_SWEEP = ROOT / "examples" / "sweep.yaml"
#: Seconds a child command may take.
TIMEOUT_S = 120.0
#: tqdm's gauge: a percentage followed by the bar's left edge.
GAUGE = "%|"


def run_drake_ff(args, *, tty: bool, cwd: Path) -> tuple[int, str, str]:
    """Runs ``python -m drake_ff ARGS``; stderr a pseudo-terminal or a pipe.

    Returns ``(status, stdout, stderr)`` as text.
    """
    cmd = [sys.executable, "-m", "drake_ff", *args]
    env = {**os.environ, "COLUMNS": "100"}
    if not tty:
        p = subprocess.run(
            cmd, capture_output=True, text=True, timeout=TIMEOUT_S, cwd=cwd, env=env
        )
        return p.returncode, p.stdout, p.stderr
    master, slave = os.openpty()
    # A terminal has a size; a fresh pseudo-terminal is 0 x 0, and tqdm draws
    # a bar no wider than the terminal.
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen(
        cmd,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave,
        cwd=cwd,
        env=env,
    )
    os.close(slave)
    chunks = []
    deadline = time.monotonic() + TIMEOUT_S
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.1)
            if ready:
                try:
                    data = os.read(master, 1 << 16)
                except OSError:  # EIO: the child closed its end
                    break
                if not data:
                    break
                chunks.append(data)
            elif proc.poll() is not None:
                break
        stdout = proc.stdout.read().decode()
        status = proc.wait(timeout=TIMEOUT_S)
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return status, stdout, b"".join(chunks).decode(errors="replace")


@pytest.fixture(scope="module")
def short_config(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "short.yaml"
    path.write_text("simulation:\n  duration: 0.6\n")
    return path


@pytest.fixture(scope="module")
def short_sweep(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "sweep.yaml"
    path.write_text(EXAMPLE_SWEEP.read_text() + "simulation:\n  duration: 0.2\n")
    return path


def test_simulate_shows_a_bar_on_a_terminal(tmp_path, short_config):
    args = ["simulate", "--config", str(short_config), "--out", str(tmp_path / "o")]
    status, _, err = run_drake_ff(args, tty=True, cwd=tmp_path)
    assert status == 0, err
    assert err.count(GAUGE) >= 1 and "\r" in err, f"no progress bar: {err!r}"
    assert "/0.600 s" in err, f"the bar counts simulated seconds: {err!r}"
    assert "puma560 / PaperCosine / robust_feedforward: max |theta - theta_d|" in err, (
        err
    )


def test_sweep_shows_a_bar_on_a_terminal(tmp_path, short_sweep):
    args = ["sweep", "--samples", "2", "--workers", "1", "--no-plots"]
    args += ["--config", str(short_sweep), "--out", str(tmp_path / "s")]
    status, _, err = run_drake_ff(args, tty=True, cwd=tmp_path)
    assert status == 0, err
    assert "sweep:" in err and GAUGE in err, f"no sweep bar: {err!r}"
    assert "2/2" in err, f"the bar counts samples: {err!r}"
    assert "2 samples (2 computed now" in err, err


def test_no_bar_when_stderr_is_not_a_terminal(
    tmp_path, short_config, short_sweep, capfd
):
    """In a pipe or a file (here: pytest's capture), neither command draws one.

    In this process, so that the check costs no interpreter start; stderr is
    the file descriptor pytest captures, which is not a terminal.
    """
    import sys

    from drake_ff.cli import main

    assert not sys.stderr.isatty()
    runs = {
        "simulate": ["simulate", "--config", str(short_config)],
        "sweep": ["sweep", "--samples", "2", "--workers", "1", "--no-plots"]
        + ["--config", str(short_sweep)],
    }
    for name, args in runs.items():
        assert main([*args, "--out", str(tmp_path / name)]) == 0
        err = capfd.readouterr().err
        assert GAUGE not in err and "\r" not in err, f"{name}: a bar in a pipe: {err!r}"
        assert err.strip(), f"{name} printed nothing at all"


def test_animate_says_each_thing_once(tmp_path):
    cfg = tmp_path / "short.yaml"
    cfg.write_text("simulation:\n  duration: 0.1\n")
    status, out, err = run_drake_ff(
        ["animate", "--config", str(cfg), "--out", str(tmp_path / "a")],
        tty=True,
        cwd=tmp_path,
    )
    assert status == 0, err
    text = out + err
    assert text.count("Meshcat listening") == 1, text
    assert text.count("animation.html") == 1, text
    assert "MB; max |theta - theta_d|" in out, out


def test_bench_logs_each_phase_into_a_pipe(monkeypatch, capsys):
    """``drake-ff bench`` into a file: one line per phase, with the time."""
    import drake_ff.output.bench_report as bench_report
    import drake_ff.studies.bench as bench
    from drake_ff.cli import main

    def fake_bench(cfg, *, runs, scaling, arms, progress):
        for phase in ("building", "warm-up", "timed run 1/1"):
            progress(phase)
        return {"fake": True}

    monkeypatch.setattr(bench, "run_bench", fake_bench)
    monkeypatch.setattr(bench_report, "format_report", lambda out: "report")
    assert main(["bench", "--runs", "1"]) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 3, f"one line per phase on stderr: {lines}"
    for line, phase in zip(
        lines, ("building", "warm-up", "timed run 1/1"), strict=True
    ):
        assert line.startswith("bench [") and line.endswith(f" s]: {phase}"), line
    assert captured.out.strip() == "report"


class _Context:
    def __init__(self, t):
        self.t = t

    def get_time(self):
        return self.t


def test_progress_bar_is_silent_off_a_terminal():
    stream = stdio.StringIO()
    bar = ProgressBar(2.0, stream=stream, min_interval=0.0)
    for t in np.linspace(0, 2, 50):
        assert bar(_Context(t)) is None, "the monitor must not stop the run"
    bar.close()
    assert (bar.enabled, bar.updates, stream.getvalue()) == (False, 0, ""), (
        f"drew on a non-terminal: {stream.getvalue()!r}"
    )


def test_progress_bar_redraw_rate_is_bounded():
    stream = stdio.StringIO()
    with ProgressBar(2.0, stream=stream, enabled=True, min_interval=60.0) as bar:
        for t in np.linspace(0, 2, 1000):
            bar(_Context(t))
        assert bar.updates == 1, f"{bar.updates} redraws in well under 60 s"
    with ProgressBar(2.0, stream=stream, enabled=True, min_interval=0.0) as bar:
        for t in (0.5, 1.0, 2.5):
            bar(_Context(t))
        assert bar.updates == 3, f"{bar.updates} redraws for 3 calls"
        assert bar._bar.n == 2.0, f"bar at {bar._bar.n}, beyond the run's end"
    assert "2.000/2.000 s" in stream.getvalue(), stream.getvalue()[-200:]
