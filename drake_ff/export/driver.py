"""``check_vectors.c``: runs the exported controller on ``test_vectors.csv``.

Shipped in the exported folder so that the same proof can be run on the
target (or its cross compiler's simulator): it reads the CSV on stdin,
calls ``drake_ff_init`` with the first row's ``q0_*`` and ``v_hold_*``, then
``drake_ff_step`` on every row's ``measured_*`` and ``desired_*``, prints
the voltages it computed (``%.17g``, one row a line) on stdout and, on
stderr, the number of entries that differ from the recorded ``voltage_*``
and the largest absolute and relative difference. Exit status 0 when the
largest relative difference is at most 1e-12, 1 otherwise, 2 on bad input.
"""

DRIVER_C = r"""/*
 * check_vectors.c: runs drake_ff_controller.c on test_vectors.csv.
 *   cc -std=c99 -O2 -ffp-contract=off check_vectors.c drake_ff_controller.c -lm \
 *      -o check_vectors && ./check_vectors < test_vectors.csv > computed.csv
 * Columns: k, t, q0 (n), v_hold (n), measured (N_MEASURED), desired
 * (N_DESIRED), voltage (n). Prints the computed voltages on stdout and a
 * summary on stderr; exit 0 when every voltage is within 1e-12 relative.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "drake_ff_controller.h"

#define N DRAKE_FF_N_JOINTS
#define NCOL (2 + 2 * N + DRAKE_FF_N_MEASURED + DRAKE_FF_N_DESIRED + N)

static int parse(char *text, double *values)
{
    int count = 0;
    char *p = text;
    while (count < NCOL) {
        char *end;
        values[count] = strtod(p, &end);
        if (end == p) {
            return -1;
        }
        count++;
        p = end;
        if (*p == ',') {
            p++;
        } else {
            break;
        }
    }
    return count;
}

int main(void)
{
    static char line[1 << 16];
    drake_ff_state s;
    double v[NCOL];
    double u[N];
    long rows = 0, differ = 0;
    double max_abs = 0.0, max_rel = 0.0;
    int i;
    if (!fgets(line, sizeof line, stdin)) {
        fprintf(stderr, "check_vectors: no header line\n");
        return 2;
    }
    while (fgets(line, sizeof line, stdin)) {
        const double *q0 = v + 2, *v_hold = v + 2 + N;
        const double *measured = v + 2 + 2 * N;
        const double *desired = measured + DRAKE_FF_N_MEASURED;
        const double *expected = desired + DRAKE_FF_N_DESIRED;
        if (parse(line, v) != NCOL) {
            fprintf(stderr, "check_vectors: row %ld: expected %d columns\n", rows + 1,
                    NCOL);
            return 2;
        }
        if (rows == 0) {
            drake_ff_init(&s, q0, v_hold);
        }
        drake_ff_step(&s, measured, desired, u);
        for (i = 0; i < N; i++) {
            double d = fabs(u[i] - expected[i]);
            double scale = fabs(expected[i]);
            printf(i + 1 < N ? "%.17g," : "%.17g\n", u[i]);
            if (u[i] != expected[i]) {
                differ++;
            }
            if (d > max_abs) {
                max_abs = d;
            }
            if (scale > 0.0 && d / scale > max_rel) {
                max_rel = d / scale;
            } else if (scale == 0.0 && d > 0.0) {
                max_rel = INFINITY;
            }
        }
        rows++;
    }
    fprintf(stderr, "rows %ld, differing entries %ld, max abs diff %.3g V, "
            "max rel diff %.3g\n", rows, differ, max_abs, max_rel);
    return (rows > 0 && max_rel <= 1e-12) ? 0 : 1;
}
"""
