/* The C side of the export test of a model with beams (tests/tests/export_c.rs): the model
 * `boom_craft` (2 plates, 2 beams) through its C interface only. Reads from stdin a count,
 * then per case the formulation and the DIM + 3 numbers of x and f as 64-bit patterns in hex;
 * writes per case one line of hex patterns: with the default parameters rhs, control,
 * closed_loop, lyapunov and closed_loop_jacobian, then with changed beam (and plate)
 * parameters rhs and closed_loop. Then one line with the default parameters, one with the
 * statuses of the refused beam parameters and one per message of those.
 * Built with gcc -std=c99 -Wall -Wextra -Werror. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "boom_craft.h"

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
static void change(boom_craft_params *p) {
    p->beams[0].bending_stiffness[1] = 0.9;
    p->beams[0].tip_axial_inertia = 0.0007;
    p->beams[0].root[0] = 0.55;
    p->beams[1].length = 1.7;
    p->beams[1].mass_per_length = 0.09;
    p->beams[1].damping = 0.01;
    p->plates[1].density = 1.5;
}

/* Builds a model of the changed parameters and prints the status and the message. */
static int refused(const boom_craft_params *p, const char *what) {
    boom_craft_model *model = NULL;
    int status = boom_craft_new(p, &model);
    char message[512];
    int described = boom_craft_describe_params(p, message, sizeof message);
    printf("refused %s %d %d %d %s\n", what, status, model == NULL, described, message);
    boom_craft_free(model);
    return status;
}

int main(void) {
    int cases;
    if (scanf("%d", &cases) != 1) {
        return 2;
    }
    for (int c = 0; c < cases; c++) {
        int formulation;
        double x[BOOM_CRAFT_DIM], f[3];
        if (scanf("%d", &formulation) != 1) {
            return 2;
        }
        for (int i = 0; i < BOOM_CRAFT_DIM + 3; i++) {
            uint64_t u;
            if (scanf("%" SCNx64, &u) != 1) {
                return 2;
            }
            if (i < BOOM_CRAFT_DIM) {
                x[i] = from_bits(u);
            } else {
                f[i - BOOM_CRAFT_DIM] = from_bits(u);
            }
        }
        boom_craft_params params;
        boom_craft_model *model = NULL, *changed = NULL;
        if (boom_craft_params_default(&params) != BOOM_CRAFT_OK) {
            return 3;
        }
        params.formulation = formulation;
        if (boom_craft_new(&params, &model) != BOOM_CRAFT_OK) {
            return 3;
        }
        change(&params);
        if (boom_craft_new(&params, &changed) != BOOM_CRAFT_OK) {
            return 3;
        }
        static double rhs[BOOM_CRAFT_DIM], control[3], cl[BOOM_CRAFT_DIM], v;
        static double jac[BOOM_CRAFT_DIM * BOOM_CRAFT_DIM];
        static double rhs2[BOOM_CRAFT_DIM], cl2[BOOM_CRAFT_DIM];
        int status = boom_craft_rhs(model, x, f, rhs) | boom_craft_control(model, x, control) |
                     boom_craft_closed_loop(model, x, cl) | boom_craft_lyapunov(model, x, &v) |
                     boom_craft_closed_loop_jacobian(model, x, jac) |
                     boom_craft_rhs(changed, x, f, rhs2) | boom_craft_closed_loop(changed, x, cl2);
        if (status != BOOM_CRAFT_OK) {
            return 4;
        }
        printf("case");
        print_bits(rhs, BOOM_CRAFT_DIM);
        print_bits(control, 3);
        print_bits(cl, BOOM_CRAFT_DIM);
        print_bits(&v, 1);
        print_bits(jac, BOOM_CRAFT_DIM * BOOM_CRAFT_DIM);
        print_bits(rhs2, BOOM_CRAFT_DIM);
        print_bits(cl2, BOOM_CRAFT_DIM);
        printf("\n");
        boom_craft_free(model);
        boom_craft_free(changed);
    }
    /* The default parameters, every number in the order of the struct. */
    boom_craft_params p;
    boom_craft_params_default(&p);
    printf("defaults %d", p.formulation);
    print_bits(p.inertia, 3);
    print_bits(&p.k, 1);
    print_bits(p.alpha, 3);
    for (int i = 0; i < BOOM_CRAFT_PLATES; i++) {
        const boom_craft_plate_params *q = &p.plates[i];
        print_bits(q->size, 2);
        print_bits(q->offset, 3);
        print_bits(&q->density, 1);
        print_bits(&q->stiffness, 1);
        print_bits(&q->damping, 1);
    }
    for (int i = 0; i < BOOM_CRAFT_BEAMS; i++) {
        const boom_craft_beam_params *b = &p.beams[i];
        print_bits(b->root, 3);
        print_bits(&b->length, 1);
        print_bits(&b->mass_per_length, 1);
        print_bits(b->bending_stiffness, 2);
        print_bits(&b->tip_mass, 1);
        print_bits(&b->tip_inertia, 1);
        print_bits(&b->tip_axial_inertia, 1);
        print_bits(&b->damping, 1);
    }
    printf("\n");
    /* The refusals: a length fixed by a tip body, a structural zero, a negative stiffness. */
    boom_craft_params_default(&p);
    p.beams[0].length = 2.5;
    refused(&p, "tip-body-length");
    boom_craft_params_default(&p);
    p.beams[1].tip_mass = 0.01;
    refused(&p, "structural-zero");
    boom_craft_params_default(&p);
    p.beams[1].bending_stiffness[0] = -1.0;
    refused(&p, "negative-stiffness");
    return 0;
}
