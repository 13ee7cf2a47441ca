/* The C side of the export test (tests/tests/export_c.rs): the model `paper` through its C
 * interface only. Reads from stdin a count, then per case the formulation and the DIM + 3
 * numbers of x and f as 64-bit patterns in hex; writes per case one line of hex patterns:
 * rhs, control, closed_loop, lyapunov, and the three Jacobians. Then one line with the
 * statuses of the error paths, and one with the message of rejected parameters.
 * Built with gcc -std=c99 -Wall -Wextra -Werror. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "paper.h"

static double from_bits(uint64_t u) {
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

static void print_bits(const double *v, size_t n) {
    for (size_t i = 0; i < n; i++) {
        uint64_t u;
        memcpy(&u, &v[i], sizeof u);
        printf(" %016" PRIx64, u);
    }
}

int main(void) {
    int cases;
    if (scanf("%d", &cases) != 1) {
        return 2;
    }
    for (int c = 0; c < cases; c++) {
        int formulation;
        double x[PAPER_DIM], f[3];
        if (scanf("%d", &formulation) != 1) {
            return 2;
        }
        for (int i = 0; i < PAPER_DIM + 3; i++) {
            uint64_t u;
            if (scanf("%" SCNx64, &u) != 1) {
                return 2;
            }
            if (i < PAPER_DIM) {
                x[i] = from_bits(u);
            } else {
                f[i - PAPER_DIM] = from_bits(u);
            }
        }
        paper_params params;
        paper_model *model = NULL;
        if (paper_params_default(&params) != PAPER_OK) {
            return 3;
        }
        params.formulation = formulation;
        if (paper_new(&params, &model) != PAPER_OK) {
            return 3;
        }
        static double rhs[PAPER_DIM], control[3], cl[PAPER_DIM], v;
        static double jac[PAPER_DIM * PAPER_DIM], jac_x[PAPER_DIM * PAPER_DIM], jac_f[PAPER_DIM * 3];
        int status = paper_rhs(model, x, f, rhs) | paper_control(model, x, control) |
                     paper_closed_loop(model, x, cl) | paper_lyapunov(model, x, &v) |
                     paper_closed_loop_jacobian(model, x, jac) |
                     paper_rhs_jacobian_state(model, x, f, jac_x) |
                     paper_rhs_jacobian_torque(model, x, f, jac_f);
        if (status != PAPER_OK) {
            return 4;
        }
        printf("case");
        print_bits(rhs, PAPER_DIM);
        print_bits(control, 3);
        print_bits(cl, PAPER_DIM);
        print_bits(&v, 1);
        print_bits(jac, PAPER_DIM * PAPER_DIM);
        print_bits(jac_x, PAPER_DIM * PAPER_DIM);
        print_bits(jac_f, PAPER_DIM * 3);
        printf("\n");
        paper_free(model);
    }
    /* The error paths: a negative gain, an unknown formulation, NULL arguments. */
    paper_params bad;
    paper_model *model = NULL;
    paper_params_default(&bad);
    bad.k = -1.0;
    int negative = paper_new(&bad, &model);
    int still_null = model == NULL;
    char message[256];
    int described = paper_describe_params(&bad, message, sizeof message);
    paper_params_default(&bad);
    bad.formulation = 7;
    int unknown = paper_new(&bad, &model);
    double x[PAPER_DIM] = {0};
    int null_model = paper_closed_loop(NULL, x, x);
    printf("statuses %d %d %d %d %d\n", negative, still_null, described, unknown, null_model);
    printf("message %s\n", message);
    printf("status-text %s\n", paper_error_message(negative));
    return 0;
}
