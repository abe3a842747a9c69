"""``check_vectors.c``: runs the exported controller on ``test_vectors.csv``.

Shipped in the exported folder so that the same proof can be run on the
target (or its cross compiler's simulator). It reads the CSV on stdin and

1. calls ``drake_ff_init`` with the first row's ``q0_*`` and ``v_hold_*`` and
   compares the state it sets with ``state0_*``, the state the Drake servo
   started from (the init proof);
2. starts from ``state0_*`` and calls ``drake_ff_step`` on every row's
   ``measured_*`` and ``desired_*`` (the step proof: the same start as Drake,
   so the comparison is of the step's arithmetic alone);

and prints the voltages it computed (``%.17g``, one row a line) on stdout,
and on stderr, for both, the number of entries that differ and the largest
absolute and relative difference. Exit status 0 when both largest relative
differences are at most 1e-12, 1 otherwise, 2 on bad input.
"""

DRIVER_C = r"""/*
 * check_vectors.c: runs drake_ff_controller.c on test_vectors.csv.
 *   cc -std=c99 -O2 -ffp-contract=off check_vectors.c drake_ff_controller.c -lm \
 *      -o check_vectors && ./check_vectors < test_vectors.csv > computed.csv
 * Columns: k, t, q0 (n), v_hold (n), state0 (DRAKE_FF_STATE_SIZE), measured
 * (N_MEASURED), desired (N_DESIRED), voltage (n). Prints the computed
 * voltages on stdout, the init and step comparisons on stderr; exit 0 when
 * both are within 1e-12 relative.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drake_ff_controller.h"

#define N DRAKE_FF_N_JOINTS
#define NS DRAKE_FF_STATE_SIZE
#define NCOL (2 + 2 * N + NS + DRAKE_FF_N_MEASURED + DRAKE_FF_N_DESIRED + N)

/* The state struct is NS doubles without padding (memcpy below relies on it). */
typedef char drake_ff_state_is_flat[(sizeof(drake_ff_state) == NS * sizeof(double))
                                        ? 1 : -1];

typedef struct {
    long differ;
    double max_abs, max_rel;
} comparison;

static void compare(comparison *c, double got, double want)
{
    double d = fabs(got - want);
    double scale = fabs(want);
    if (got != want) {
        c->differ++;
    }
    if (d > c->max_abs) {
        c->max_abs = d;
    }
    if (scale > 0.0 && d / scale > c->max_rel) {
        c->max_rel = d / scale;
    } else if (scale == 0.0 && d > 0.0) {
        c->max_rel = INFINITY;
    }
}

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
    drake_ff_state s, from_init;
    double v[NCOL];
    double flat[NS];
    double u[N];
    long rows = 0;
    comparison init = {0, 0.0, 0.0}, step = {0, 0.0, 0.0};
    int i;
    if (!fgets(line, sizeof line, stdin)) {
        fprintf(stderr, "check_vectors: no header line\n");
        return 2;
    }
    while (fgets(line, sizeof line, stdin)) {
        const double *q0 = v + 2, *v_hold = v + 2 + N, *state0 = v + 2 + 2 * N;
        const double *measured = state0 + NS;
        const double *desired = measured + DRAKE_FF_N_MEASURED;
        const double *expected = desired + DRAKE_FF_N_DESIRED;
        if (parse(line, v) != NCOL) {
            fprintf(stderr, "check_vectors: row %ld: expected %d columns\n", rows + 1,
                    NCOL);
            return 2;
        }
        if (rows == 0) {
            drake_ff_init(&from_init, q0, v_hold);
            memcpy(flat, &from_init, sizeof flat);
            for (i = 0; i < NS; i++) {
                compare(&init, flat[i], state0[i]);
            }
            memcpy(&s, state0, sizeof s);
        }
        drake_ff_step(&s, measured, desired, u);
        for (i = 0; i < N; i++) {
            printf(i + 1 < N ? "%.17g," : "%.17g\n", u[i]);
            compare(&step, u[i], expected[i]);
        }
        rows++;
    }
    fprintf(stderr, "init: %d state entries, differing %ld, max abs diff %.3g, "
            "max rel diff %.3g\n", NS, init.differ, init.max_abs, init.max_rel);
    fprintf(stderr, "step: rows %ld, differing entries %ld, max abs diff %.3g V, "
            "max rel diff %.3g\n", rows, step.differ, step.max_abs, step.max_rel);
    return (rows > 0 && init.max_rel <= 1e-12 && step.max_rel <= 1e-12) ? 0 : 1;
}
"""
