/* The C side of the export test of a model with an appendage from finite-element modal data
 * (tests/tests/export_c.rs): the model `fe_array` (1 plate, the modal appendage `mast`)
 * through its C interface only. Reads from stdin a count, then per case the formulation and
 * the DIM + 3 numbers of x and f as 64-bit patterns in hex; writes per case one line of hex
 * patterns: with the default parameters rhs, control, closed_loop, lyapunov and
 * closed_loop_jacobian, then with changed modal (and plate) parameters rhs and closed_loop.
 * Then one line with the default parameters and one per refused modal parameter (statuses
 * and message). Built with gcc -std=c99 -Wall -Wextra -Werror. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "fe_array.h"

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

/* The free parameters the Rust side changes the same way (tests/tests/export_c.rs). */
static void change(fe_array_params *p) {
    p->modals[0].attach[2] = 0.7;
    p->modals[0].damping = 2.0;
    p->plates[0].density = 1.2;
}

/* Builds a model of the changed parameters and prints the status and the message. */
static int refused(const fe_array_params *p, const char *what) {
    fe_array_model *model = NULL;
    int status = fe_array_new(p, &model);
    char message[512];
    int described = fe_array_describe_params(p, message, sizeof message);
    printf("refused %s %d %d %d %s\n", what, status, model == NULL, described, message);
    fe_array_free(model);
    return status;
}

int main(void) {
    int cases;
    if (scanf("%d", &cases) != 1) {
        return 2;
    }
    for (int c = 0; c < cases; c++) {
        int formulation;
        double x[FE_ARRAY_DIM], f[3];
        if (scanf("%d", &formulation) != 1) {
            return 2;
        }
        for (int i = 0; i < FE_ARRAY_DIM + 3; i++) {
            uint64_t u;
            if (scanf("%" SCNx64, &u) != 1) {
                return 2;
            }
            if (i < FE_ARRAY_DIM) {
                x[i] = from_bits(u);
            } else {
                f[i - FE_ARRAY_DIM] = from_bits(u);
            }
        }
        fe_array_params params;
        fe_array_model *model = NULL, *changed = NULL;
        if (fe_array_params_default(&params) != FE_ARRAY_OK) {
            return 3;
        }
        params.formulation = formulation;
        if (fe_array_new(&params, &model) != FE_ARRAY_OK) {
            return 3;
        }
        change(&params);
        if (fe_array_new(&params, &changed) != FE_ARRAY_OK) {
            return 3;
        }
        static double rhs[FE_ARRAY_DIM], control[3], cl[FE_ARRAY_DIM], v;
        static double jac[FE_ARRAY_DIM * FE_ARRAY_DIM];
        static double rhs2[FE_ARRAY_DIM], cl2[FE_ARRAY_DIM];
        int status = fe_array_rhs(model, x, f, rhs) | fe_array_control(model, x, control) |
                     fe_array_closed_loop(model, x, cl) | fe_array_lyapunov(model, x, &v) |
                     fe_array_closed_loop_jacobian(model, x, jac) |
                     fe_array_rhs(changed, x, f, rhs2) | fe_array_closed_loop(changed, x, cl2);
        if (status != FE_ARRAY_OK) {
            return 4;
        }
        printf("case");
        print_bits(rhs, FE_ARRAY_DIM);
        print_bits(control, 3);
        print_bits(cl, FE_ARRAY_DIM);
        print_bits(&v, 1);
        print_bits(jac, FE_ARRAY_DIM * FE_ARRAY_DIM);
        print_bits(rhs2, FE_ARRAY_DIM);
        print_bits(cl2, FE_ARRAY_DIM);
        printf("\n");
        fe_array_free(model);
        fe_array_free(changed);
    }
    /* The default parameters, every number in the order of the struct. */
    fe_array_params p;
    fe_array_params_default(&p);
    printf("defaults %d", p.formulation);
    print_bits(p.inertia, 3);
    print_bits(&p.k, 1);
    print_bits(p.alpha, 3);
    for (int i = 0; i < FE_ARRAY_PLATES; i++) {
        const fe_array_plate_params *q = &p.plates[i];
        print_bits(q->size, 2);
        print_bits(q->offset, 3);
        print_bits(&q->density, 1);
        print_bits(&q->stiffness, 1);
        print_bits(&q->damping, 1);
    }
    for (int i = 0; i < FE_ARRAY_MODALS; i++) {
        const fe_array_modal_params *m = &p.modals[i];
        print_bits(m->attach, 3);
        print_bits(&m->damping, 1);
    }
    printf("\n");
    /* The refusals: a structural zero of the interface point, a negative damping. */
    fe_array_params_default(&p);
    p.modals[0].attach[0] = 0.1;
    refused(&p, "structural-zero");
    fe_array_params_default(&p);
    p.modals[0].damping = -1.0;
    refused(&p, "negative-damping");
    return 0;
}
