"""dtfel's exact PR test against python-control's sampled approach.

1. A lightly damped system (poles at radius 0.9995): the real part of
   H(e^{jw}) dips below zero in a band about 5e-4 rad wide. Sampling the
   frequency response on a 2000-point grid (python-control's
   ``frequency_response``) misses the dip and calls H positive real; dtfel's
   exact test finds it and says where.
2. ``control.ispassive`` (an LMI solved by cvxopt) against dtfel on 1000
   random discrete systems: how often each is confidently wrong, taking
   dtfel's exact verdict, checked by its certificate, as the reference.

    pip install ./python control cvxopt
    python python/examples/compare_control.py
"""

import math
import warnings

import numpy as np

import dtfel

try:
    import control
except ImportError:  # pragma: no cover
    raise SystemExit("this example needs python-control: pip install control cvxopt")

# --- 1. A lightly damped system ---------------------------------------------
r, w0 = 0.9995, 1.0
den = [1.0, -2 * r * math.cos(w0), r * r]
num = [0.0, 0.0, 1e-3]
g = dtfel.spr(num, den)  # exact min Re G on the circle
w = np.linspace(0, math.pi, 2000)
G = control.tf(num, den, True)
resp = G.frequency_response(w)
sampled = float(np.min(np.real(resp.complex.ravel())))
print(f"G(z) = 1e-3 / (z^2 - 2 r cos(w0) z + r^2), r = {r}")
print(f"  min Re G: exact {g.min_re:.6g} at w = {g.theta_at_min:.6f}; 2000-point grid {sampled:.6g}")
# A feedthrough between the two minima: the grid sees Re H > 0 everywhere.
d = -(g.min_re + sampled) / 2
h_num = [d, -2 * r * math.cos(w0) * d, r * r * d + 1e-3]
h = dtfel.spr(h_num, den)
H = control.tf(h_num, den, True)
sampled_h = float(np.min(np.real(H.frequency_response(w).complex.ravel())))
print(f"H = G + {d:.6g}:")
print(f"  sampled (python-control, 2000 points): min Re H = {sampled_h:.3g} -> 'positive real'")
print(f"  dtfel exact: positive_real = {h.positive_real}, min Re H = {h.min_re:.3g} at w = {h.theta_at_min:.6f}")
try:
    import cvxopt  # noqa: F401

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        print(f"  control.ispassive (LMI): {control.ispassive(control.tf2ss(H))}")
except ImportError:
    print("  control.ispassive needs cvxopt (pip install cvxopt)")


# --- 2. ispassive on 1000 random systems ---------------------------------------
def random_system(rng):
    n = int(rng.integers(1, 5))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and rng.random() < 0.6:
            rr = rng.uniform(0.3, 1.05)
            th = rng.uniform(0.05, math.pi - 0.05)
            poles += [rr * np.exp(1j * th), rr * np.exp(-1j * th)]
        else:
            poles.append(rng.uniform(-1.05, 1.05))
    den = np.real(np.poly(poles))
    if rng.random() < 0.4:
        # Near H = a: a den plus a perturbation (many PR/SPR, some just not).
        num = rng.uniform(0.2, 2.0) * den + rng.normal(scale=rng.uniform(0.01, 0.5), size=n + 1)
    else:
        num = rng.normal(size=int(rng.integers(1, n + 2)))
    return [round(float(x), 6) for x in num], [round(float(x), 6) for x in den]


try:
    import cvxopt  # noqa: F401
except ImportError:
    raise SystemExit("part 2 needs cvxopt: pip install cvxopt")

warnings.simplefilter("ignore")
rng = np.random.default_rng(20071)  # the systems of python/tests/test_parity.py
counts = dict(systems=0, agree=0, ispassive_says_passive_dtfel_not=0,
              ispassive_says_not_dtfel_pr=0, ispassive_error=0, dtfel_refused=0)
for _ in range(1000):
    num, den = random_system(rng)
    counts["systems"] += 1
    try:
        v = dtfel.spr(num, den)
    except (dtfel.ConfigError, RuntimeError):
        counts["dtfel_refused"] += 1
        continue
    try:
        theirs = bool(control.ispassive(control.tf2ss(control.tf(num, den, True))))
    except Exception:
        counts["ispassive_error"] += 1
        continue
    if theirs == v.positive_real:
        counts["agree"] += 1
    elif theirs:
        counts["ispassive_says_passive_dtfel_not"] += 1
    else:
        counts["ispassive_says_not_dtfel_pr"] += 1
print("ispassive vs dtfel on 1000 random discrete systems:")
for k, n in counts.items():
    print(f"  {k:34s} {n}")
