/* Times paper_closed_loop through the C interface: the per-call cost of the exported library,
 * to compare with `cargo xtask bench --modes 1x1 --form straight --generated-only` (the same
 * state as the benchmark is not needed: the model has no data-dependent branches).
 * Prints the median of 9 batches, in ns per call. Built with gcc -std=c99 -O2. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "paper.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int compare(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void) {
    paper_params params;
    paper_model *model = NULL;
    paper_params_default(&params);
    if (paper_new(&params, &model) != PAPER_OK) {
        return 1;
    }
    double x[PAPER_DIM], dx[PAPER_DIM];
    for (int i = 0; i < PAPER_DIM; i++) {
        x[i] = 0.01 * (double)(i + 1) - 0.05;
    }
    enum { CALLS = 2000000, BATCHES = 9 };
    double per_call[BATCHES];
    volatile double sink = 0.0;
    for (int b = 0; b < BATCHES; b++) {
        double start = now();
        for (int i = 0; i < CALLS; i++) {
            /* An external function: the compiler cannot drop or hoist the calls. */
            paper_closed_loop(model, x, dx);
        }
        per_call[b] = (now() - start) / CALLS * 1e9;
        sink += dx[3];
    }
    qsort(per_call, BATCHES, sizeof per_call[0], compare);
    printf("paper_closed_loop through the C interface: %.2f ns per call (median of %d batches of %d)\n",
           per_call[BATCHES / 2], BATCHES, CALLS);
    paper_free(model);
    return sink == 12345.0;
}
