/* S1 (the paper's Fig. 3) as a hand-written C loop, the same closed loop as
 * s1_loop.rs (see there); bench/compare-loops.sh builds it with gcc -O2.
 * Usage: s1_loop_c LAW STEPS [TRACE.csv]   (LAW: fel | composite) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static const double K1 = 0.8, K2 = 1.0, GAMMA = 0.1, ALPHA = -1.0, D = 0.25;

static inline double xd(unsigned long k) {
    unsigned long m = k % 100; /* whole periods taken out first */
    return sin(2.0 * M_PI * (double)m / 100.0);
}

__attribute__((noinline)) static void run(int composite, unsigned long steps, FILE *trace,
                                          double out[3]) {
    double y = 0, u_prev = 0, e_prev = 0, theta = 0, phi_prev = 0, ke_prev = 0;
    double sum_sq = 0, max_abs = 0, xd_next = xd(0);
    unsigned long done = 0;
    for (unsigned long k = 0; k < steps; k++) {
        double xd_k = xd_next;
        xd_next = xd(k + 1);
        double e = y - xd_k;
        if (k > 0) {
            double e1 = composite ? ke_prev + D * (e + ke_prev) : ke_prev;
            theta += GAMMA * phi_prev * e1;
        }
        double ke = K1 * e_prev + K2 * e;
        double phi = sin(u_prev);
        double f0 = -0.5 * y;
        double u_ad = composite ? 0.0 : ALPHA * (GAMMA * phi * phi) * ke;
        double u = xd_next + (-f0 - phi * theta) - ke + u_ad;
        double w = (k >= 400 && k < 450) ? 0.5 : 0.0;
        double y_next = f0 + 0.1 * phi + u + w;
        sum_sq += e * e;
        if (fabs(e) > max_abs) max_abs = fabs(e);
        done++;
        if (trace) fprintf(trace, "%lu,%.17e,%.17e,%.17e,%.17e,%.17e\n", k, xd_k, y, e, u, theta);
        if (!isfinite(u) || !isfinite(y_next) || fabs(y_next) > 1e6) break;
        y = y_next; u_prev = u; e_prev = e; phi_prev = phi; ke_prev = ke;
    }
    double e_new = y - xd(steps);
    double e1 = composite ? ke_prev + D * (e_new + ke_prev) : ke_prev;
    theta += GAMMA * phi_prev * e1;
    out[0] = sqrt(sum_sq / (double)done);
    out[1] = max_abs;
    out[2] = theta;
}

int main(int argc, char **argv) {
    if (argc < 3 || (strcmp(argv[1], "fel") && strcmp(argv[1], "composite"))) {
        fprintf(stderr, "usage: s1_loop_c fel|composite STEPS [TRACE.csv]\n");
        return 2;
    }
    int composite = strcmp(argv[1], "composite") == 0;
    unsigned long steps = strtoul(argv[2], NULL, 10);
    FILE *trace = argc > 3 ? fopen(argv[3], "w") : NULL;
    struct timespec t0, t1;
    double out[3];
    clock_gettime(CLOCK_MONOTONIC, &t0);
    run(composite, steps, trace, out);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (trace) fclose(trace);
    printf("rms %.17e max_abs %.17e theta %.17e seconds %e\n", out[0], out[1], out[2],
           (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
    return 0;
}
