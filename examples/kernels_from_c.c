/*
 * The generated C kernel from your own C code: one drum order's matrices M, K, A, B.
 *
 * Build (from the project root) and run:
 *
 *   cc -std=c99 -O2 -Igenerated/brakegen_kernels examples/kernels_from_c.c \
 *      generated/brakegen_kernels/brakegen_kernels.c -lm -o kernels_from_c
 *   ./kernels_from_c S ARC_DEG LAMBDA1 LAMBDA3
 *
 * e.g. ./kernels_from_c 2 132 2.1815 1.6617 (the first symmetric mode of a 132-degree shoe;
 * `brakegen shoe --arc 132` prints the values). Both shoes get the same arc and mode, the
 * leading one starting at 0 degrees, the trailing one at 180 degrees; the brake is the one of
 * SPEC section 8. Prints the 24 inputs and the four 4x4 matrices (radial field, symmetric
 * family), every number with 17 significant digits.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "brakegen_kernels.h"

static const double pi = 3.14159265358979323846;

static int parse(const char *text, double *value)
{
    char *end = NULL;
    *value = strtod(text, &end);
    return end != text && *end == '\0' && isfinite(*value);
}

int main(int argc, char **argv)
{
    double S, arc_deg, lam1, lam3, half, in[BRAKEGEN_KERNELS_N_INPUTS], out[BRAKEGEN_KERNELS_N_OUTPUTS];
    const double wall = 0.024427, length = 0.055;
    static const char *const names[] = {"M", "K", "A", "B"};
    int m, i, j;

    if (argc != 5 || !parse(argv[1], &S) || !parse(argv[2], &arc_deg) || !parse(argv[3], &lam1) ||
        !parse(argv[4], &lam3)) {
        fprintf(stderr, "usage: %s S ARC_DEG LAMBDA1 LAMBDA3\n", argv[0]);
        return 2;
    }
    half = arc_deg * pi / 360.0;

    /* drum ring: neutral radius = braking radius + wall/2, rectangular section */
    in[BRAKEGEN_IN_S] = S;
    in[BRAKEGEN_IN_DRUM_E] = 110e9;
    in[BRAKEGEN_IN_DRUM_RHO] = 7200.0;
    in[BRAKEGEN_IN_DRUM_AREA] = length * wall;
    in[BRAKEGEN_IN_DRUM_INERTIA] = length * wall * wall * wall / 12.0;
    in[BRAKEGEN_IN_DRUM_RADIUS] = 0.100 + wall / 2.0;
    /* trailing shoe (from 180 degrees) and leading shoe (from 0 degrees): steel T-section */
    in[BRAKEGEN_IN_SS_E] = in[BRAKEGEN_IN_SP_E] = 206e9;
    in[BRAKEGEN_IN_SS_RHO] = in[BRAKEGEN_IN_SP_RHO] = 7850.0;
    in[BRAKEGEN_IN_SS_AREA] = in[BRAKEGEN_IN_SP_AREA] = 330e-6;
    in[BRAKEGEN_IN_SS_INERTIA] = in[BRAKEGEN_IN_SP_INERTIA] = 3.5135e-8;
    in[BRAKEGEN_IN_SS_RADIUS] = in[BRAKEGEN_IN_SP_RADIUS] = 0.100 - 0.005 - 0.009727;
    in[BRAKEGEN_IN_SS_HALF_ARC] = in[BRAKEGEN_IN_SP_HALF_ARC] = half;
    in[BRAKEGEN_IN_SS_MID] = pi + half;
    in[BRAKEGEN_IN_SP_MID] = half;
    in[BRAKEGEN_IN_SS_LAM1] = in[BRAKEGEN_IN_SP_LAM1] = lam1;
    in[BRAKEGEN_IN_SS_LAM3] = in[BRAKEGEN_IN_SP_LAM3] = lam3;

    brakegen_matrices_radial_symmetric(in, out);

    for (i = 0; i < BRAKEGEN_KERNELS_N_INPUTS; ++i) {
        printf("in[%d] = %.17g\n", i, in[i]);
    }
    for (m = 0; m < 4; ++m) {
        printf("%s =\n", names[m]);
        for (i = 0; i < 4; ++i) {
            for (j = 0; j < 4; ++j) {
                printf("%s%.17g", j ? " " : "  ", out[16 * m + 4 * i + j]);
            }
            printf("\n");
        }
    }
    return 0;
}
