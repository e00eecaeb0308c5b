"""S1 (the paper's Fig. 3) as a numba loop, the same closed loop as s1_loop.rs
(see there); bench/compare-loops.sh runs it.

Usage: python s1_loop_numba.py LAW STEPS [TRACE.csv]   (LAW: fel | composite).
Prints the summary and the best of 3 timed runs (after one that compiles)."""
import math
import sys
import time

import numba
import numpy as np

K1, K2, GAMMA, ALPHA, D = 0.8, 1.0, 0.1, -1.0, 0.25


@numba.njit(cache=False)
def xd(k):
    m = k % 100  # whole periods taken out first
    return math.sin(2.0 * math.pi * m / 100.0)


@numba.njit(cache=False)
def run(composite, steps, trace):
    y = u_prev = e_prev = theta = phi_prev = ke_prev = 0.0
    sum_sq = max_abs = 0.0
    xd_next = xd(0)
    done = 0
    keep = trace.shape[0] > 0
    for k in range(steps):
        xd_k = xd_next
        xd_next = xd(k + 1)
        e = y - xd_k
        if k > 0:
            e1 = ke_prev + D * (e + ke_prev) if composite else ke_prev
            theta += GAMMA * phi_prev * e1
        ke = K1 * e_prev + K2 * e
        phi = math.sin(u_prev)
        f0 = -0.5 * y
        u_ad = 0.0 if composite else ALPHA * (GAMMA * phi * phi) * ke
        u = xd_next + (-f0 - phi * theta) - ke + u_ad
        w = 0.5 if 400 <= k < 450 else 0.0
        y_next = f0 + 0.1 * phi + u + w
        sum_sq += e * e
        max_abs = max(max_abs, abs(e))
        if keep:
            trace[k, 0] = xd_k
            trace[k, 1] = y
            trace[k, 2] = e
            trace[k, 3] = u
            trace[k, 4] = theta
        done += 1
        if not (math.isfinite(u) and math.isfinite(y_next)) or abs(y_next) > 1e6:
            break
        y, u_prev, e_prev, phi_prev, ke_prev = y_next, u, e, phi, ke
    e_new = y - xd(steps)
    e1 = ke_prev + D * (e_new + ke_prev) if composite else ke_prev
    theta += GAMMA * phi_prev * e1
    return math.sqrt(sum_sq / done), max_abs, theta


def main():
    law, steps = sys.argv[1], int(sys.argv[2])
    composite = {"fel": False, "composite": True}[law]
    empty = np.zeros((0, 5))
    run(composite, 10, empty)  # compiles
    if len(sys.argv) > 3:
        tr = np.zeros((steps, 5))
        out = run(composite, steps, tr)
        with open(sys.argv[3], "w") as f:
            for k in range(steps):
                f.write("%d,%s\n" % (k, ",".join(repr(float(v)) for v in tr[k])))
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        out = run(composite, steps, empty)
        best = min(best, time.perf_counter() - t0)
    print("rms %r max_abs %r theta %r seconds %e" % (out[0], out[1], out[2], best))


if __name__ == "__main__":
    main()
