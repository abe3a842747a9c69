"""The export's last metre (drake_ff.export.target): the trajectory table is
the run's desired input bit for bit, encoder counts wrap around correctly, and
the main-loop example compiles with the strict flags and runs."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from drake_ff.cli import main
from drake_ff.export import build, target

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
needs_cc = pytest.mark.skipif(
    build.find_compiler() is None, reason="no C compiler (CC or cc)"
)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "c"
    code = main(
        ["export", "--config", str(EXAMPLES / "planar2_servo.yaml"), "--out", str(out)]
    )
    assert code == 0
    return out


WRAP_TEST = r"""
#include <stdio.h>
#include "drake_ff_target.h"
#define N DRAKE_FF_TARGET_JOINTS
int main(void) {
    drake_ff_encoder e;
    unsigned long raw[N];
    long zero[N], counts[N], truth[N];
    long k;
    int i;
    for (i = 0; i < N; ++i) { zero[i] = 0; truth[i] = 0; raw[i] = 65530UL; }
    if (drake_ff_encoder_init(&e, 16, raw, zero) != 0) return 3;
    if (drake_ff_encoder_init(&e, 0, raw, zero) != -1) return 4;
    drake_ff_encoder_init(&e, 16, raw, zero);
    /* joint i turns at (i + 1) * 7 counts per sample forward, then back,
     * through the counter's wrap at 65535 -> 0 several times. */
    for (k = 0; k < 40000; ++k) {
        for (i = 0; i < N; ++i) {
            long step = (k < 20000 ? 1 : -1) * (long)(i + 1) * 7;
            truth[i] += step;
            raw[i] = (unsigned long)((65530L + truth[i]) & 65535L);
        }
        drake_ff_encoder_update(&e, raw, counts);
        for (i = 0; i < N; ++i) {
            if (counts[i] != truth[i]) {
                printf("joint %d sample %ld: %ld != %ld\n", i, k, counts[i], truth[i]);
                return 1;
            }
        }
    }
    for (i = 0; i < N; ++i) printf("%ld ", counts[i]);
    printf("\n");
    return 0;
}
"""


@needs_cc
def test_encoder_counts_unwrap_through_the_counters_wrap(exported, tmp_path):
    src = tmp_path / "wrap.c"
    src.write_text(WRAP_TEST)
    exe = tmp_path / "wrap"
    build.compile_c(
        [src, exported / target.TARGET_SOURCE],
        exe,
        shared=False,
        extra=[f"-I{exported}"],
    )
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stdout
    # Forward 20000 samples and back 20000: every count back at 0, after
    # (i + 1) * 7 * 20000 / 65536 = 2.1 (joint 1) to 4.3 (joint 2) wraps.
    assert [int(x) for x in proc.stdout.split()] == [0, 0], proc.stdout


@needs_cc
def test_the_trajectory_table_is_the_runs_desired_input(exported, tmp_path):
    probe = tmp_path / "probe.c"
    probe.write_text(
        '#include <stdio.h>\n#include "drake_ff_target.h"\n'
        "int main(void) { double d[4 * DRAKE_FF_TARGET_JOINTS]; long k; int i;\n"
        "  for (k = 0; k < DRAKE_FF_TRAJECTORY_SAMPLES + 2; ++k) {\n"
        "    drake_ff_desired(k, d);\n"
        "    for (i = 0; i < 4 * DRAKE_FF_TARGET_JOINTS; ++i)\n"
        '      printf("%.17g%c", d[i], i + 1 < 4 * DRAKE_FF_TARGET_JOINTS ? 44 : 10);\n'
        "  } return 0; }\n"
    )
    exe = tmp_path / "probe"
    build.compile_c(
        [probe, exported / target.TARGET_SOURCE],
        exe,
        shared=False,
        extra=[f"-I{exported}"],
    )
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    table = np.loadtxt(out.stdout.splitlines(), delimiter=",", ndmin=2)
    header = (exported / "test_vectors.csv").read_text().splitlines()[0].split(",")
    vectors = np.loadtxt(exported / "test_vectors.csv", delimiter=",", skiprows=1)
    cols = [k for k, name in enumerate(header) if name.startswith("theta_d")]
    desired = vectors[:, cols]
    assert table.shape == (desired.shape[0] + 2, desired.shape[1])
    np.testing.assert_array_equal(table[:-2], desired, "the table, bit for bit")
    n = desired.shape[1] // 4
    # Beyond the table: the last angles held at rest.
    np.testing.assert_array_equal(table[-1, :n], desired[-1, :n])
    assert np.all(table[-1, n:] == 0.0)


@needs_cc
def test_the_main_loop_example_compiles_strictly_and_runs(exported):
    text = (exported / target.MAIN_LOOP).read_text()
    for word in ("clock_nanosleep", "overrun", "watchdog_kick", "stop_amplifiers"):
        assert word in text, word
    report = json.loads((exported / "controller.json").read_text())
    loop = report["test_vectors"]["open_loop_check"]["main_loop_example"]
    assert loop["status"] == 0, loop
    import re

    m = re.match(r"steps (\d+), overruns (\d+)", loop["output"])
    assert m and int(m[1]) == 5 and 0 <= int(m[2]) <= 5, loop


def test_no_compiler_is_not_needed_to_write_the_files(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda *a, **k: None)
    monkeypatch.setenv("CC", "")
    out = tmp_path / "c"
    code = main(
        [
            "export",
            "--config",
            str(EXAMPLES / "planar2_servo.yaml"),
            "--out",
            str(out),
            "--no-check",
        ]
    )
    assert code == 0
    for name in (target.TARGET_HEADER, target.TARGET_SOURCE, target.MAIN_LOOP):
        assert (out / name).stat().st_size > 100, name
