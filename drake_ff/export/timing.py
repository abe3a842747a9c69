"""Time per call of the exported ``drake_ff_step`` (a ``drake-ff bench`` figure).

A small C program, compiled with the export's flags, calls the step
``calls`` times on a cycle of 64 small pseudo-random inputs (so that the
saturation, friction and observer branches all run, and the compiler cannot
fold the calls away: every voltage is summed into a volatile) and reports
the processor time per call from ``clock()`` (C99 ``<time.h>``); the median
of ``repeats`` such loops is returned. Only a benchmark: the figure depends
on the machine and is never asserted in a test.
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

from drake_ff.export import build
from drake_ff.export.emit_c import emit

HARNESS_C = r"""
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "drake_ff_controller.h"

#define CYCLE 64

int main(int argc, char **argv)
{
    static double measured[CYCLE][DRAKE_FF_N_MEASURED];
    static double desired[CYCLE][DRAKE_FF_N_DESIRED];
    double q0[DRAKE_FF_N_JOINTS] = {0.0}, v_hold[DRAKE_FF_N_JOINTS] = {0.0};
    double u[DRAKE_FF_N_JOINTS];
    volatile double sink = 0.0;
    unsigned long seed = 12345u;
    long calls = argc > 1 ? atol(argv[1]) : 100000L;
    long k;
    int i, j;
    drake_ff_state s;
    clock_t start, stop;
    for (k = 0; k < CYCLE; k++) {
        for (i = 0; i < DRAKE_FF_N_MEASURED; i++) {
            seed = seed * 1103515245u + 12345u;
            measured[k][i] = 1e-3 * ((double)(seed % 2001u) - 1000.0) / 1000.0;
        }
        for (i = 0; i < DRAKE_FF_N_DESIRED; i++) {
            seed = seed * 1103515245u + 12345u;
            desired[k][i] = 1e-2 * ((double)(seed % 2001u) - 1000.0) / 1000.0;
        }
    }
    drake_ff_init(&s, q0, v_hold);
    start = clock();
    for (k = 0; k < calls; k++) {
        drake_ff_step(&s, measured[k % CYCLE], desired[k % CYCLE], u);
        for (j = 0; j < DRAKE_FF_N_JOINTS; j++) {
            sink += u[j];
        }
    }
    stop = clock();
    printf("%.6g %.17g\n", 1e9 * (double)(stop - start) / CLOCKS_PER_SEC / calls,
           (double)sink);
    return 0;
}
"""


def time_step(law, *, calls: int = 200_000, repeats: int = 5) -> dict:
    """Median processor time of one ``drake_ff_step`` call [ns].

    Returns:
        ``{"ns_per_call", "runs_ns", "calls", "flops_per_step", "compiler",
        "flags"}``, or ``{"skipped": reason}`` without a C compiler.
    """
    if build.find_compiler() is None:
        return {"skipped": "no C compiler (set CC or install cc)"}
    with tempfile.TemporaryDirectory(prefix="drake_ff_timing_") as tmp:
        folder = Path(tmp)
        for name, text in emit(law, "timing build").items():
            (folder / name).write_text(text)
        (folder / "harness.c").write_text(HARNESS_C)
        exe = folder / "harness"
        build.compile_c(
            [folder / "harness.c", folder / "drake_ff_controller.c"],
            exe,
            shared=False,
        )
        runs = []
        for _ in range(repeats):
            out = subprocess.run(
                [str(exe), str(calls)], capture_output=True, text=True, timeout=120
            )
            runs.append(float(out.stdout.split()[0]))
    runs_sorted = sorted(runs)
    return {
        "ns_per_call": runs_sorted[len(runs) // 2],
        "runs_ns": runs,
        "calls": calls,
        "flops_per_step": law.flops(),
        "compiler": build.find_compiler(),
        "flags": build.STRICT_FLAGS + build.EXACT_FLAGS,
    }
