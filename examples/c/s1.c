/*
 * The paper's S1 loop in C, on the dtfel C library (include/dtfel.h).
 *
 * Plant (simulated inline; on a target it is the sensor and the actuator):
 *     y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k)          (relative degree 1)
 * Controller: known part f0 = -0.5 y(k), one basis function phi = sin(u(k-1)),
 * gains K = [0.8, 1.0] (K1 on the oldest error), Gamma = 0.1,
 * reference x_d(k) = sin(2 pi k / 100).
 *
 * Usage: s1 LAW [STEPS [guarded]]
 *   LAW: fel | composite | composite-aux | oracle | normalized-gradient |
 *        inverse-model | fixed | augmented-fel
 *   guarded: normalisation, leakage 0.01, projection [-1, 1], dead zone 1e-3,
 *            saturation [-2, 2].
 * Prints u(k) for every step as the 16 hex digits of its IEEE-754 bits, then
 * "theta <bits>" for the final estimate (so a test can compare bit for bit).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dtfel.h"

static double reference(long k) { return sin(2.0 * M_PI * (double)k / 100.0); }

static uint64_t bits(double x) {
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

static int check(DtfelStatus s, const char *what) {
    if (s != DtfelOk) {
        fprintf(stderr, "%s: %s\n", what, dtfel_status_message(s));
        return 1;
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: s1 LAW [STEPS [guarded]]\n");
        return 2;
    }
    const char *law = argv[1];
    long steps = argc > 2 ? atol(argv[2]) : 10000;
    int guarded = argc > 3 && strcmp(argv[3], "guarded") == 0;

    /* The controller lives in memory we own: no allocator is needed on a target
     * (a static buffer of dtfel_controller_size() bytes works as well). */
    void *memory = aligned_alloc(dtfel_controller_align(),
                                 (dtfel_controller_size() + dtfel_controller_align() - 1) /
                                     dtfel_controller_align() * dtfel_controller_align());
    if (memory == NULL) return 1;

    uint32_t taps[1] = {2};
    double gains[2] = {0.8, 1.0};
    double gamma[1] = {0.1};
    double d[1] = {0.25}; /* feedthrough d = c (A + I)^-1 b of these gains (eq. 20) */
    double theta_true[1] = {0.1};
    double theta0[1] = {0.0};
    DtfelConfig cfg = {0};
    cfg.structure = DtfelNormalForm;
    cfg.channels = 1;
    cfg.basis = 1;
    cfg.taps = taps;
    cfg.gains = gains;
    cfg.gamma_kind = DtfelGammaScalar;
    cfg.gamma = gamma;
    cfg.alpha = -1.0;
    cfg.mu = 0.5;
    cfg.d = d;
    cfg.theta0 = theta0;
    int inverse = 0;
    if (strcmp(law, "fel") == 0) {
        cfg.law = DtfelFel;
    } else if (strcmp(law, "composite") == 0) {
        cfg.law = DtfelComposite;
    } else if (strcmp(law, "composite-aux") == 0) {
        cfg.law = DtfelComposite;
        cfg.aux = 1;
    } else if (strcmp(law, "oracle") == 0) {
        cfg.law = DtfelOracle;
        cfg.theta = theta_true;
    } else if (strcmp(law, "normalized-gradient") == 0) {
        cfg.law = DtfelNormalizedGradient;
    } else if (strcmp(law, "inverse-model") == 0) {
        cfg.law = DtfelInverseModel;
        inverse = 1;
    } else if (strcmp(law, "fixed") == 0) {
        cfg.law = DtfelFixed;
        theta0[0] = 0.05;
    } else if (strcmp(law, "augmented-fel") == 0) {
        cfg.law = DtfelAugmentedFel;
        cfg.mu = 1.0;
    } else {
        fprintf(stderr, "unknown law %s\n", law);
        return 2;
    }
    DtfelController *ctl = NULL;
    if (check(dtfel_init(memory, dtfel_controller_size(), &cfg, &ctl), "dtfel_init")) return 1;
    if (guarded) {
        double lo[1] = {-1.0}, hi[1] = {1.0};
        if (check(dtfel_set_normalization(ctl, 1), "normalization") ||
            check(dtfel_set_leakage(ctl, 0.01), "leakage") ||
            check(dtfel_set_projection(ctl, lo, hi), "projection") ||
            check(dtfel_set_dead_zone(ctl, 1e-3), "dead zone") ||
            check(dtfel_set_saturation(ctl, -2.0, 2.0), "saturation"))
            return 1;
    }

    double y = 0.0, u_prev = 0.0;
    for (long k = 0; k < steps; k++) {
        /* At time k: measure y(k), evaluate the known part and the basis
         * (inverse-model: on the desired trajectory, past inputs stay actual). */
        double xd = reference(k), xd_next = reference(k + 1);
        double f0 = -0.5 * (inverse ? xd : y);
        double phi = sin(u_prev);
        double known = -f0, w = -phi; /* regressor form: kappa = x_d(k+1) - f0, W = -phi */
        DtfelInput in = {&y, &xd, &xd_next, &known, &w};
        double u;
        if (check(dtfel_step(ctl, &in, &u), "dtfel_step")) return 1;
        printf("%016llx\n", (unsigned long long)bits(u));
        /* Apply u: the plant moves to y(k+1). */
        y = -0.5 * y + 0.1 * sin(u_prev) + u;
        u_prev = u;
    }
    double theta[1];
    if (check(dtfel_theta_hat(ctl, theta), "dtfel_theta_hat")) return 1;
    printf("theta %016llx\n", (unsigned long long)bits(theta[0]));
    free(memory);
    return 0;
}
