/* Times one CasADi-generated function `CL_NAME` (a closed loop X -> dX) the way
 * `cargo xtask bench` times the generated Rust: calibrate a batch size so one batch lasts
 * at least MIN_BATCH_NS, one warm-up batch, then BATCHES timed batches; prints JSON with the
 * nanoseconds per call of each batch and the output at the state read from stdin.
 *
 * Build (closed_loop.py does this):
 *   gcc -O3 -march=native -DCL_NAME=closed_loop_3x3 -include closed_loop_3x3.h \
 *       harness.c closed_loop_3x3.c -lm -o bench_3x3
 */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define CL_WORK CAT(CL_NAME, _work)
#define CL_SPARSITY_IN CAT(CL_NAME, _sparsity_in)

#define BATCHES 31
#define MIN_BATCH_NS 20e6

static double now_ns(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static const casadi_real *arg[8];
static casadi_real *res[8];
static casadi_int *iw;
static casadi_real *w;
static casadi_real *x, *dx;

/* One batch of `size` calls; the empty asm tells the compiler that x and dx may be read
 * and changed between calls, so nothing is hoisted or dropped. */
static double batch(long size) {
  double start = now_ns();
  for (long i = 0; i < size; i++) {
    CL_NAME(arg, res, iw, w, 0);
    __asm__ __volatile__("" : : "r"(x), "r"(dx) : "memory");
  }
  return now_ns() - start;
}

static int compare(const void *a, const void *b) {
  double d = *(const double *)a - *(const double *)b;
  return (d > 0) - (d < 0);
}

int main(void) {
  const casadi_int *sp = CL_SPARSITY_IN(0);
  long dim = (long)sp[0];
  casadi_int sz_arg, sz_res, sz_iw, sz_w;
  CL_WORK(&sz_arg, &sz_res, &sz_iw, &sz_w);
  if (sz_arg > 8 || sz_res > 8) return 3;
  iw = calloc(sz_iw + 1, sizeof *iw);
  w = calloc(sz_w + 1, sizeof *w);
  x = calloc(dim, sizeof *x);
  dx = calloc(dim, sizeof *dx);
  for (long i = 0; i < dim; i++) {
    if (scanf("%lf", &x[i]) != 1) {
      fprintf(stderr, "expected %ld numbers on stdin\n", dim);
      return 2;
    }
  }
  arg[0] = x;
  res[0] = dx;

  long size = 1;
  for (;;) {
    double elapsed = batch(size);
    if (elapsed >= MIN_BATCH_NS) break;
    /* 20 % past the target from the measured rate, between 2x and 100x per step. */
    double aim = elapsed > 0 ? size * 1.2 * MIN_BATCH_NS / elapsed : 0;
    long next = (long)aim;
    if (next < 2 * size) next = 2 * size;
    if (next > 100 * size) next = 100 * size;
    size = next;
  }
  batch(size);
  double per_call[BATCHES], sorted[BATCHES];
  for (int b = 0; b < BATCHES; b++) per_call[b] = sorted[b] = batch(size) / size;
  qsort(sorted, BATCHES, sizeof sorted[0], compare);

  CL_NAME(arg, res, iw, w, 0);
  printf("{\"ns_per_call\":%.6g,\"calls_per_batch\":%ld,\"sz_w\":%lld,\"per_call_ns\":[",
         sorted[BATCHES / 2], size, (long long)sz_w);
  for (int b = 0; b < BATCHES; b++) printf("%s%.6g", b ? "," : "", per_call[b]);
  printf("],\"output\":[");
  for (long i = 0; i < dim; i++) printf("%s%.17g", i ? "," : "", dx[i]);
  printf("]}\n");
  return 0;
}
