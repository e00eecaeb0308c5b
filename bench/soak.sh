#!/usr/bin/env bash
# Soak test of the release binary (issue 6, item 6): S1 (scenarios/s1.toml,
# the paper's Fig. 3, a stable scenario) for 10^8 steps with a trace row every
# 10^5 steps:
#
#   dtfel simulate s1-soak.toml --out DIR --json
#
# where s1-soak.toml is a temporary copy of scenarios/s1.toml with
# `steps = STEPS` and `[output] every = EVERY`. Measures wall time and peak RSS
# (GNU `/usr/bin/time -v` if present, else VmHWM read from /proc while the run
# goes on; that polling can miss the last moments, so it is a lower bound),
# and checks that the summary says "completed" and that trace.csv holds no
# non-finite value. A short run (STEPS / 100 steps, the same number of
# rows) is measured the same way first, so the two peak RSS figures show
# whether memory grows with the number of steps.
#
# Not a CI test: it takes about a minute. Exit status 1 if a check fails.
#
# Usage: bench/soak.sh [STEPS [EVERY]]   (default 100000000 100000; CARGO_TARGET_DIR is honoured;
#        NO_GNU_TIME=1 uses the /proc fallback even where /usr/bin/time exists)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
steps=${1:-100000000}
every=${2:-100000}
target_dir=${CARGO_TARGET_DIR:-$root/target}
bin=$target_dir/release/dtfel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"

src=$root/scenarios/s1.toml
if grep -q '^\[output\]' "$src"; then
    echo "soak: $src already has an [output] section; edit this script" >&2
    exit 1
fi
# A copy with the given steps and output stride.
scenario() { # STEPS EVERY FILE
    sed "s/^steps = .*/steps = $1/" "$src" >"$3"
    printf '\n[output]\nevery = %s\n' "$2" >>"$3"
    grep -q "^steps = $1\$" "$3"
}

# Runs the binary on FILE into DIR; sets wall (s) and rss (kB).
measure() { # FILE DIR
    local start end
    if [ -z "${NO_GNU_TIME:-}" ] && [ -x /usr/bin/time ] && /usr/bin/time -v true >/dev/null 2>&1; then
        start=$(date +%s.%N)
        /usr/bin/time -v -o "$tmp/time.txt" "$bin" simulate "$1" --out "$2" --json >"$2.json"
        end=$(date +%s.%N)
        rss=$(sed -n 's/^[[:space:]]*Maximum resident set size (kbytes): *//p' "$tmp/time.txt")
        rss_how="/usr/bin/time -v"
    else
        start=$(date +%s.%N)
        "$bin" simulate "$1" --out "$2" --json >"$2.json" &
        local pid=$! hwm
        rss=0
        while kill -0 "$pid" 2>/dev/null; do
            hwm=$(sed -n 's/^VmHWM:[[:space:]]*\([0-9]*\) kB/\1/p' "/proc/$pid/status" 2>/dev/null || true)
            if [ -n "$hwm" ] && [ "$hwm" -gt "$rss" ]; then rss=$hwm; fi
            sleep 0.1
        done
        wait "$pid"
        end=$(date +%s.%N)
        rss_how="VmHWM polled every 0.1 s"
    fi
    wall=$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.2f", b - a}')
}

# Checks DIR: summary says completed with STEPS steps, trace.csv all finite; sets rows, rms.
check() { # DIR STEPS
    local s=$1.json
    local outcome n
    outcome=$(sed -n 's/^ *"outcome": *"\([a-z]*\)".*/\1/p' "$s")
    n=$(sed -n 's/^ *"steps": *\([0-9]*\).*/\1/p' "$s")
    rms=$(sed -n 's/^ *"rms_error": *\([^,]*\),*$/\1/p' "$s")
    maxe=$(sed -n 's/^ *"max_abs_error": *\([^,]*\),*$/\1/p' "$s")
    theta=$(tr -d ' \n' <"$s" | sed -n 's/.*"theta_hat_final":\[\([^]]*\)\].*/\1/p')
    if [ "$outcome" != completed ] || [ "$n" != "$2" ]; then
        echo "FAIL: $1: outcome '$outcome', steps '$n' (expected completed, $2)" >&2
        cat "$s" >&2
        return 1
    fi
    rows=$(($(wc -l <"$1/trace.csv") - 1))
    # Every cell is empty (a value the law does not have) or a finite number.
    local bad
    bad=$(awk -F, 'NR > 1 { for (i = 1; i <= NF; i++)
            if ($i != "" && $i !~ /^-?[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?$/) { print NR ": " $i; n++ } }
        END { exit n > 0 }' "$1/trace.csv" | head -5) || {
        echo "FAIL: $1/trace.csv has non-finite or unparsable cells (line: cell): $bad" >&2
        return 1
    }
}

echo "machine: $(nproc) cores; load before: $(uptime | sed 's/.*load average: //')"

short=$((steps / 100))
short_every=$((every / 100 > 0 ? every / 100 : 1))
scenario "$short" "$short_every" "$tmp/s1-short.toml"
measure "$tmp/s1-short.toml" "$tmp/short"
check "$tmp/short" "$short"
short_wall=$wall short_rss=$rss short_rows=$rows

scenario "$steps" "$every" "$tmp/s1-soak.toml"
echo "command: dtfel simulate s1-soak.toml --out DIR --json   (s1.toml with steps = $steps, [output] every = $every)"
measure "$tmp/s1-soak.toml" "$tmp/soak"
check "$tmp/soak" "$steps"

echo "load after: $(uptime | sed 's/.*load average: //')"
awk -v st="$steps" -v w="$wall" -v r="$rss" -v rows="$rows" -v rms="$rms" -v maxe="$maxe" -v th="$theta" -v how="$rss_how" \
    -v sst="$short" -v sw="$short_wall" -v sr="$short_rss" -v srows="$short_rows" 'BEGIN {
    printf "soak:  %d steps in %.2f s wall = %.2f M steps/s; peak RSS %.1f MB (%s)\n", st, w, st / w / 1e6, r / 1024, how
    printf "       outcome completed; RMS error %s, max |e| %s, final theta^ [%s]; trace.csv %d rows, every cell finite\n", rms, maxe, th, rows
    printf "short: %d steps in %.2f s wall; peak RSS %.1f MB; %d rows (memory vs steps: x%.2f for x%d steps)\n", sst, sw, sr / 1024, srows, (sr > 0 ? r / sr : 0), st / sst
}'
