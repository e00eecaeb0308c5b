#!/usr/bin/env bash
# The two-link arm (scenarios/two-link-arm.toml: continuous plant, 200 Hz,
# inverse-model FEL with a discrete PD) simulated by the binary and by a
# scipy `solve_ivp` loop of the same closed loop (one call per sample, the
# torque held: the same zero-order hold), timed in one run.
#
# Ours: STEPS samples with RK4 x 10 substeps (the scenario's integrator) and
# with Dormand-Prince 5(4) at rtol 1e-9 / atol 1e-12, the trace thinned to
# every 1000th row so that the time is the simulation's. scipy: RK45 (also
# Dormand-Prince 5(4)) at the same tolerances on PY_STEPS samples. Both
# report samples per second and the RMS tracking error over the last 2 s of
# a 10 s run, which must agree (the same closed loop). Nothing is enforced.
#
# Usage: bench/compare-python-arm.sh   (STEPS=200000, PY_STEPS=2000,
#                                       VENV=/tmp/dtfel-bench-venv, CARGO_TARGET_DIR honoured,
#                                       NO_BUILD=1 takes the binary as it is, DTFEL_BIN=PATH
#                                       another binary; COUNT=1 also counts instructions a
#                                       sample with callgrind: (2001 - 1 samples) / 2000)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
steps=${STEPS:-200000}
py_steps=${PY_STEPS:-2000}
venv=${VENV:-${TMPDIR:-/tmp}/dtfel-bench-venv}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
bin=${DTFEL_BIN:-$CARGO_TARGET_DIR/release/dtfel}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
load() { uptime | sed 's/.*load average: //'; }

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check numpy scipy
"$venv/bin/python" -c 'import sys, numpy, scipy; print("python", sys.version.split()[0], "| numpy", numpy.__version__, "| scipy", scipy.__version__)'
[ -n "${NO_BUILD:-}" ] || cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"

arm=$root/scenarios/two-link-arm.toml
sed -e "s/^steps = .*/steps = $steps/" "$arm" >"$tmp/rk4.toml"
printf '\n[output]\nevery = 1000\n' >>"$tmp/rk4.toml"
sed -e 's/^integrator = .*/integrator = { method = "dopri5", rtol = 1e-9, atol = 1e-12 }/' "$tmp/rk4.toml" >"$tmp/dp.toml"
if [ -n "${COUNT:-}" ]; then
    count() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null | sed -n 's/.*refs: *//p' | tr -d ,; }
    for n in 1 2001; do
        sed -e "s/^steps = .*/steps = $n/" "$arm" >"$tmp/count-$n.toml"
        printf '\n[output]\nevery = 1000000000\n' >>"$tmp/count-$n.toml"
    done
    a=$(count "$bin" simulate "$tmp/count-1.toml" --out "$tmp/c1" --force)
    b=$(count "$bin" simulate "$tmp/count-2001.toml" --out "$tmp/c2" --force)
    echo "ours rk4 instructions a sample (callgrind): $(( (b - a) / 2000 ))"
fi
for m in rk4 dp; do
    t0=$(date +%s.%N)
    "$bin" simulate "$tmp/$m.toml" --json --out "$tmp/out-$m" >/dev/null
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" -v n="$steps" -v m="$m" -v l="$(load)" \
        'BEGIN {printf "ours %-4s %d samples in %.3f s: %.3g samples/s (load %s)\n", m, n, b - a, n / (b - a), l}'
done
"$bin" simulate "$arm" --out "$tmp/ten" >/dev/null
"$venv/bin/python" - "$tmp/ten/trace.csv" <<'PY'
import csv, math, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if int(r["k"]) >= 1600]
print("ours rk4 RMS |e| over the last 2 s of 10 s: %.6g" % math.sqrt(sum(float(r["e_1"])**2 + float(r["e_2"])**2 for r in rows) / len(rows)))
PY

"$venv/bin/python" - "$py_steps" <<'PY'
import math, sys, time
import numpy as np
from scipy.integrate import solve_ivp

a1, a2, a3, a4 = 3.34, 0.97, 1.04, 0.6
dt, kp, kd, gamma = 0.005, 400.0, 40.0, 3e-6
K = np.array([-kd / dt, kp + kd / dt])

def ref(k):
    t = k * dt
    c = 1 - math.cos(2 * math.pi * t)
    return np.array([math.pi / 6 * c, math.pi / 4 * c]) if k >= 0 else np.zeros(2)

def regressor(k):
    r0, r1, r2 = ref(k), ref(k + 1), ref(k + 2)
    q2 = r1[1]
    v = (r2 - r0) / (2 * dt)
    acc = (r2 - 2 * r1 + r0) / dt**2
    c, s = math.cos(q2), math.sin(q2)
    cor = v[0] * v[1] + (v[0] + v[1]) * v[1]
    return np.array([
        [acc[0], acc[1], c * (2 * acc[0] + acc[1]) - s * cor, s * (2 * acc[0] + acc[1]) + c * cor],
        [0.0, acc[0] + acc[1], c * acc[0] + s * v[0]**2, s * acc[0] - c * v[0]**2]])

def rhs(t, x, tau):
    q2, w1, w2 = x[1], x[2], x[3]
    c2, s2 = math.cos(q2), math.sin(q2)
    h = a3 * s2 - a4 * c2
    m11 = a1 + 2 * a3 * c2 + 2 * a4 * s2
    m12 = a2 + a3 * c2 + a4 * s2
    f1 = tau[0] + h * w2 * w1 + h * (w1 + w2) * w2
    f2 = tau[1] - h * w1 * w1
    det = m11 * a2 - m12 * m12
    return [w1, w2, (a2 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det]

def run(steps):
    x = np.zeros(4)
    theta = np.zeros(4)
    e_prev = np.zeros(2)
    sq = []
    for k in range(steps):
        e = x[:2] - ref(k)
        if k >= 1600:
            sq.append(e @ e)
        u_fb = K[0] * e_prev + K[1] * e
        W = regressor(k)
        tau = W @ theta - u_fb
        theta = theta - gamma * W.T @ u_fb
        e_prev = e
        sol = solve_ivp(rhs, (k * dt, (k + 1) * dt), x, method="RK45", rtol=1e-9, atol=1e-12, args=(tau,))
        x = sol.y[:, -1]
    return sq

steps = int(sys.argv[1])
t0 = time.perf_counter()
sq = run(steps)
t1 = time.perf_counter()
print("scipy solve_ivp RK45 %d samples in %.3f s: %.3g samples/s" % (steps, t1 - t0, steps / (t1 - t0)))
if steps >= 2000:
    print("scipy RMS |e| over the last 2 s of 10 s: %.6g" % math.sqrt(sum(sq[:400]) / 400))
PY
