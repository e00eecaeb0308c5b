#!/usr/bin/env bash
# `dtfel simulate` of S1 against the same closed loop written by hand
# (issue 16): a Rust loop (rustc -O), a C loop (gcc -O2) and a numba loop, in
# bench/loops/. All three are first checked to reproduce dtfel's trace (x_d, y,
# e, u, theta^ at every step of a STEPS_CHECK-step run, fel and composite) to
# 1e-12; only then are they measured:
#
# 1. instructions a step, counted by callgrind as (count of a 100001-step run -
#    count of a 1-step run) / 10^5, so that start-up and files cancel (the figure
#    that does not move with the load; numba is not counted: its JIT runs under
#    valgrind for minutes);
# 2. wall time a step over STEPS (10^7) steps, ROUNDS interleaved rounds, the
#    minimum of each: dtfel and the compiled loops as processes (a STEPS run minus
#    a 1-step run), numba in-process (best of 3 calls after the one that compiles).
#
# dtfel runs scenarios/s1.toml with `[output] every` larger than the run (one
# trace row; the summary, the plot and the statistics as usual).
# Usage: bench/compare-loops.sh   (STEPS=10000000 ROUNDS=3 STEPS_CHECK=10000,
#                                  VENV=/tmp/dtfel-bench-venv, CARGO_TARGET_DIR honoured;
#                                  needs valgrind, gcc; NO_NUMBA=1 skips numba,
#                                  NO_BUILD=1 takes the binary as it is, built
#                                  first if missing)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
steps=${STEPS:-10000000}
rounds=${ROUNDS:-3}
check_steps=${STEPS_CHECK:-10000}
venv=${VENV:-${TMPDIR:-/tmp}/dtfel-bench-venv}
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$root/target}
bin=$CARGO_TARGET_DIR/release/dtfel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
load() { uptime | sed 's/.*load average: //'; }

echo "== build; load $(load)"
# NO_BUILD=1 takes the binary as it is, if there is one (a clean checkout builds it).
if [ -z "${NO_BUILD:-}" ] || [ ! -x "$bin" ]; then
    cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"
fi
rustc -C opt-level=3 -o "$tmp/s1_rust" "$root/bench/loops/s1_loop.rs"
gcc -O2 -o "$tmp/s1_c" "$root/bench/loops/s1_loop.c" -lm
numba=
if [ -z "${NO_NUMBA:-}" ]; then
    [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
    if "$venv/bin/pip" install --quiet --disable-pip-version-check numba numpy; then
        numba="$venv/bin/python $root/bench/loops/s1_loop_numba.py"
        "$venv/bin/python" -c 'import sys, numba, numpy; print("python", sys.version.split()[0], "| numba", numba.__version__, "| numpy", numpy.__version__)'
    else
        echo "numba could not be installed from PyPI: no numba loop" >&2
    fi
fi
rustc --version; gcc --version | head -1

# scenario LAW STEPS EVERY -> a copy of scenarios/s1.toml
scenario() {
    local f="$tmp/s1-$1-$2-$3.toml"
    sed -e "s/^steps = .*/steps = $2/" -e "s/^law = .*/law = \"$1\"/" "$root/scenarios/s1.toml" >"$f"
    printf '\n[output]\nevery = %s\n' "$3" >>"$f"
    echo "$f"
}

echo "== check: every loop reproduces dtfel's trace to 1e-12 ($check_steps steps)"
for law in fel composite; do
    "$bin" simulate "$(scenario $law "$check_steps" 1)" --out "$tmp/check-$law" --force >/dev/null
    "$tmp/s1_rust" $law "$check_steps" "$tmp/rust-$law.csv" >/dev/null
    "$tmp/s1_c" $law "$check_steps" "$tmp/c-$law.csv" >/dev/null
    files="$tmp/rust-$law.csv $tmp/c-$law.csv"
    if [ -n "$numba" ]; then
        $numba $law "$check_steps" "$tmp/numba-$law.csv" >/dev/null
        files="$files $tmp/numba-$law.csv"
    fi
    python3 - "$tmp/check-$law/trace.csv" $files <<'PY'
import sys
def rows(path, header):
    with open(path) as f:
        if header:
            next(f)
        return [[float(x) for x in line.split(",")[:6]] for line in f]
ours = [[r[0], r[1], r[2], r[3], r[4], r[10]] for r in
        ([float(x) if x else 0.0 for x in line.strip().split(",")] for line in list(open(sys.argv[1]))[1:])]
bad = 0
for path in sys.argv[2:]:
    theirs = rows(path, False)
    worst = 0.0
    if len(theirs) != len(ours):
        print(f"{path}: {len(theirs)} rows, dtfel {len(ours)}"); bad += 1; continue
    for a, b in zip(ours, theirs):
        for x, y in zip(a, b):
            worst = max(worst, abs(x - y) / max(1.0, abs(x)))
    print(f"  {path.rsplit('/', 1)[1]}: largest difference {worst:.2e} over {len(ours)} rows x 5 columns")
    bad += worst > 1e-12
sys.exit(1 if bad else 0)
PY
done

echo "== instructions a step (callgrind, (100001 steps - 1 step) / 10^5)"
count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
        sed -n 's/.*refs: *//p' | tr -d ,
}
for law in fel composite; do
    a=$(count "$bin" simulate "$(scenario $law 1 1000000000)" --out "$tmp/c1" --force)
    b=$(count "$bin" simulate "$(scenario $law 100001 1000000000)" --out "$tmp/c2" --force)
    ra=$(count "$tmp/s1_rust" $law 1); rb=$(count "$tmp/s1_rust" $law 100001)
    ca=$(count "$tmp/s1_c" $law 1); cb=$(count "$tmp/s1_c" $law 100001)
    d=$(( (b - a) / 100000 )); r=$(( (rb - ra) / 100000 )); c=$(( (cb - ca) / 100000 ))
    printf '%-10s dtfel %4d  rust %4d  c %4d  dtfel/rust %s  dtfel/c %s\n' $law $d $r $c \
        "$(awk -v a=$d -v b=$r 'BEGIN {printf "%.2f", a / b}')" "$(awk -v a=$d -v b=$c 'BEGIN {printf "%.2f", a / b}')"
done

echo "== wall time a step ($steps steps, $rounds interleaved rounds, minimum); load $(load)"
secs() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null; t1=$(date +%s.%N); awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}'; }
min() { awk 'NR == 1 || $1 < m {m = $1} END {print m}'; }
for law in fel composite; do
    long=$(scenario $law "$steps" 1000000000); short=$(scenario $law 1 1000000000)
    : >"$tmp/d"; : >"$tmp/r"; : >"$tmp/c"; : >"$tmp/n"
    for _ in $(seq "$rounds"); do
        awk -v a="$(secs "$bin" simulate "$long" --out "$tmp/w" --force)" \
            -v b="$(secs "$bin" simulate "$short" --out "$tmp/w" --force)" 'BEGIN {print a - b}' >>"$tmp/d"
        awk -v a="$(secs "$tmp/s1_rust" $law "$steps")" -v b="$(secs "$tmp/s1_rust" $law 1)" 'BEGIN {print a - b}' >>"$tmp/r"
        awk -v a="$(secs "$tmp/s1_c" $law "$steps")" -v b="$(secs "$tmp/s1_c" $law 1)" 'BEGIN {print a - b}' >>"$tmp/c"
        if [ -n "$numba" ]; then
            $numba $law "$steps" | sed 's/.*seconds //' >>"$tmp/n"
        fi
    done
    ns() { awk -v s="$1" -v n="$steps" 'BEGIN {printf "%.1f", s / n * 1e9}'; }
    d=$(ns "$(min <"$tmp/d")"); r=$(ns "$(min <"$tmp/r")"); c=$(ns "$(min <"$tmp/c")")
    line=$(printf '%-10s ns/step: dtfel %s  rust %s  c %s' $law "$d" "$r" "$c")
    ratios=$(printf 'dtfel/rust %s  dtfel/c %s' "$(awk -v a=$d -v b=$r 'BEGIN {printf "%.2f", a / b}')" "$(awk -v a=$d -v b=$c 'BEGIN {printf "%.2f", a / b}')")
    if [ -n "$numba" ]; then
        n=$(ns "$(min <"$tmp/n")")
        line="$line  numba $n"
        ratios="$ratios  dtfel/numba $(awk -v a=$d -v b=$n 'BEGIN {printf "%.2f", a / b}')"
    fi
    echo "$line  |  $ratios"
done
echo "load after: $(load)"
