#!/usr/bin/env bash
# The same jobs in python-control, timed beside ours in one run (issue 5):
#
# 1. PR check per (Kp, Kd) point: python-control's `ispassive` (an LMI solved
#    by cvxopt; it accepts discrete-time systems and then uses the discrete KYP
#    LMI A'PA - P ...) on POINTS random points of the error model
#    H = c (zI - A)^-1 b + d, d = c (A + I)^-1 b (the paper's), over the grid's
#    box [-1.5, 1.5] x [-2.5, 2.5]; ours: the exact verdict (criterion
#    `spr_verdict/exact/m=2`) and the 10^6-point grid of the binary, files included.
# 2. Simulation of S1 (composite law, 1000 steps): `input_output_response` of
#    the closed loop as a discrete `nlsys` (dt = 1); ours: criterion
#    `simulate_s1/composite/run/1000 steps` (set-up included) and
#    `.../100000 steps` (the per-step rate).
#
# It also checks that both sides computed the same thing (verdicts agree per
# point; S1's RMS error and final theta^ agree) and prints per-point / per-step
# times and the ratios. Nothing is enforced: exit 0 unless a step fails.
#
# Usage: bench/compare-python.sh            (POINTS=200, VENV=/tmp/dtfel-bench-venv,
#                                            CARGO_TARGET_DIR honoured)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
points=${POINTS:-200}
venv=${VENV:-${TMPDIR:-/tmp}/dtfel-bench-venv}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
bin=$CARGO_TARGET_DIR/release/dtfel
crit=$CARGO_TARGET_DIR/criterion
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
load() { uptime | sed 's/.*load average: //'; }

echo "== python environment ($venv)"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
if ! "$venv/bin/pip" install --quiet --disable-pip-version-check control cvxopt numpy scipy; then
    echo "pip install of control cvxopt numpy scipy failed: no comparison" >&2
    exit 1
fi
"$venv/bin/python" -c 'import sys, control, cvxopt, numpy, scipy; print("python", sys.version.split()[0], "| control", control.__version__, "| cvxopt", cvxopt.__version__, "| numpy", numpy.__version__, "| scipy", scipy.__version__)'

echo "== ours (release build, criterion, the binary); load $(load)"
cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"
cargo bench --quiet -p dtfel --manifest-path "$root/Cargo.toml" --bench analysis -- \
    --warm-up-time 1 --measurement-time 3 'spr_verdict/exact/m=2' 2>/dev/null | grep -E 'time:|^spr' | grep -v '%' || true
cargo bench --quiet -p dtfel --manifest-path "$root/Cargo.toml" --bench simulate -- \
    --warm-up-time 1 --measurement-time 3 'simulate_s1/composite/run/' 2>/dev/null | grep -E 'time:|^simulate' | grep -v '%' || true
t0=$(date +%s.%N)
"$bin" gains --kp -1.5:1.5:1000 --kd -2.5:2.5:1000 --out "$tmp/grid" >/dev/null
t1=$(date +%s.%N)
grid_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN {printf "%.4f", b - a}')
echo "binary grid 10^6 points, files included: ${grid_s} s (load $(load))"
"$bin" simulate "$root/scenarios/s1.toml" --json --out "$tmp/s1" >"$tmp/s1.json"

# Our verdict at each random point (the binary, d = paper), for the agreement check.
"$venv/bin/python" - "$points" >"$tmp/points.txt" <<'EOF'
import sys, numpy as np
rng = np.random.default_rng(2007)
n, out = int(sys.argv[1]), []
while len(out) < n:
    kp, kd = rng.uniform(-1.5, 1.5), rng.uniform(-2.5, 2.5)
    if abs(1.0 - kd + kp) > 1e-6:  # d = paper is defined
        out.append((kp, kd))
for kp, kd in out:
    print(f"{kp!r} {kd!r}")
EOF
mkdir "$tmp/verdicts"
i=0
while read -r kp kd; do
    "$bin" gains --gains "$kp $kd" --d paper --json >"$tmp/verdicts/$i.json"
    i=$((i + 1))
done <"$tmp/points.txt"
"$venv/bin/python" - "$tmp/points.txt" "$tmp/verdicts" >"$tmp/ours.txt" <<'EOF'
import json, sys
for i, line in enumerate(open(sys.argv[1])):
    j = json.load(open(f"{sys.argv[2]}/{i}.json"))
    print(line.strip(), int(j["positive_real"]), int(j["schur"]))
EOF

echo "== python-control; load $(load)"
"$venv/bin/python" - "$tmp/ours.txt" "$tmp/s1.json" "$crit" "$grid_s" <<'EOF'
import json, math, sys, time, warnings
import numpy as np
import control as ct

ours_file, s1_file, crit, grid_s = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
warnings.simplefilter("ignore")

def crit_ns(*path):
    with open("/".join((crit,) + path + ("new", "estimates.json"))) as f:
        e = json.load(f)
    return e["median"]["point_estimate"]

# --- 1. ispassive per point ------------------------------------------------
rows = [l.split() for l in open(ours_file)]
times, agree, disagree, errors = [], 0, [], 0
probe = None
for kp, kd, pr, schur in rows:
    kp, kd, pr = float(kp), float(kd), bool(int(pr))
    A = np.array([[0.0, 1.0], [-kp, -kd]])
    b = np.array([[0.0], [1.0]])
    c = np.array([[kp, kd]])
    d = (c @ np.linalg.solve(A + np.eye(2), b)).item()
    sys_ = ct.ss(A, b, c, [[d]], dt=1)
    if probe is None:
        probe = (sys_.dt, sys_.isdtime(), sys_.isctime())
    t = time.perf_counter()
    try:
        theirs = ct.ispassive(sys_)
    except Exception as ex:  # ill-conditioned LMI
        theirs = None
        errors += 1
    times.append(time.perf_counter() - t)
    if theirs is None:
        continue
    if theirs == pr:
        agree += 1
    else:
        disagree.append((kp, kd, pr, theirs, bool(int(schur))))
times = np.array(times)
print(f"ispassive on a discrete system: dt={probe[0]} isdtime={probe[1]} isctime={probe[2]} "
      "(control.passivity uses the discrete KYP LMI A'PA - P when not isctime)")
print(f"ispassive: {len(rows)} points, mean {times.mean()*1e3:.3f} ms, median {np.median(times)*1e3:.3f} ms per point")
print(f"  agrees with our exact PR verdict at {agree}/{len(rows) - errors} points"
      f" ({errors} raised an error); disagreements: {len(disagree)}")
for kp, kd, pr, theirs, schur in disagree[:10]:
    print(f"    Kp={kp:+.4f} Kd={kd:+.4f}: ours PR={pr}, ispassive={theirs}, Schur={schur}")

# --- 2. S1 as a discrete nlsys ----------------------------------------------
K1, K2, GAMMA, D = 0.8, 1.0, 0.1, 0.25
def upd(t, x, u, params):
    y, u_prev, e_prev, theta, phi_prev, ke_prev = x
    k = int(round(t))
    xd_k = math.sin(2 * math.pi * k / 100)
    xd_next = math.sin(2 * math.pi * (k + 1) / 100)
    e = y - xd_k
    if k > 0:  # composite: e1(k-1) = K E(k-1) + d v(k-1), v(k-1) = e(k) + K E(k-1)
        theta = theta + GAMMA * phi_prev * (ke_prev + D * (e + ke_prev))
    ke = K1 * e_prev + K2 * e
    phi = math.sin(u_prev)
    uk = xd_next - (-0.5 * y) - phi * theta - ke
    y_next = -0.5 * y + 0.1 * math.sin(u_prev) + uk + u[0]
    return [y_next, uk, e, theta, phi, ke]
def out(t, x, u, params):
    return [x[0], x[3], x[4], x[5]]
s1 = ct.nlsys(upd, out, dt=1, states=6, inputs=["w"], outputs=["y", "theta", "phi", "ke"], name="S1")
steps = 1000
T = np.arange(steps + 1)
W = np.where((T >= 400) & (T < 450), 0.5, 0.0)
runs = []
for _ in range(5):
    t = time.perf_counter()
    resp = ct.input_output_response(s1, T, W, X0=np.zeros(6))
    runs.append(time.perf_counter() - t)
y, theta, phi, ke = resp.outputs
e = y - np.sin(2 * np.pi * T / 100)
rms = float(np.sqrt(np.mean(e[:steps] ** 2)))
theta_final = theta[steps] + GAMMA * phi[steps - 1] * (ke[steps - 1] + D * (e[steps] + ke[steps - 1]))
ours_s1 = json.load(open(s1_file))
print(f"input_output_response S1 composite, {steps} steps: median {np.median(runs)*1e3:.1f} ms"
      f" = {np.median(runs)/steps*1e6:.2f} us per step (5 runs)")
print(f"  same run as ours: rms {rms:.12f} vs {ours_s1['rms_error']:.12f},"
      f" theta^ {theta_final:.12f} vs {ours_s1['theta_hat_final'][0]:.12f}")

# --- ratios -------------------------------------------------------------------
verdict_ns = crit_ns("spr_verdict", "exact", "m=2")
run_ns = crit_ns("simulate_s1_composite", "run", "1000 steps")
run_long_ns = crit_ns("simulate_s1_composite", "run", "100000 steps")
isp = float(np.median(times))
step_py = float(np.median(runs)) / steps
print()
print(f"{'job':46} {'python-control':>15} {'dtfel':>12} {'ratio':>9}")
print(f"{'PR check per point (ispassive vs exact verdict)':46} {isp*1e3:12.3f} ms {verdict_ns/1e3:9.2f} us {isp/(verdict_ns*1e-9):8.0f}x")
print(f"{'  vs the binary grid per point, files incl.':46} {isp*1e3:12.3f} ms {grid_s:9.2f} us {isp/(grid_s*1e-6):8.0f}x")
print(f"{'S1 step (input_output_response vs run, 1000)':46} {step_py*1e6:12.2f} us {run_ns/steps:9.1f} ns {step_py/(run_ns*1e-9/steps):8.0f}x")
print(f"{'  per step (run of 10^5 steps)':46} {step_py*1e6:12.2f} us {run_long_ns/1e5:9.1f} ns {step_py/(run_long_ns*1e-9/1e5):8.0f}x")
EOF
echo "load at the end: $(load)"
