#!/usr/bin/env bash
# Times the 10^6-point (Kp, Kd) gain grid of the release binary, files included:
#
#   dtfel gains --kp -1.5:1.5:1000 --kd -2.5:2.5:1000 --out DIR
#
# (regions.csv, regions.svg, regions.png, summary.json). Issue 2's target:
# under 3 s on the project's 2-core machine. Prints the machine load, every run
# and the median. Uses hyperfine when installed (`apt-get install -y hyperfine`),
# else (or with NO_HYPERFINE=1) bash's `time` in a loop. The target is reported, never enforced (exit 0).
#
# Usage: bench/grid.sh [RUNS]        (default 5; CARGO_TARGET_DIR is honoured)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=${1:-5}
target_dir=${CARGO_TARGET_DIR:-$root/target}
bin=$target_dir/release/dtfel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out=$tmp/out

cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"

echo "machine: $(nproc) cores; load before: $(uptime | sed 's/.*load average: //')"
cmd=("$bin" gains --kp -1.5:1.5:1000 --kd -2.5:2.5:1000 --out "$out")

if [ -z "${NO_HYPERFINE:-}" ] && command -v hyperfine >/dev/null 2>&1; then
    hyperfine --style basic --warmup 1 --runs "$runs" \
        --prepare "rm -rf '$out'" --export-json "$tmp/h.json" \
        "${cmd[*]} >/dev/null"
    field() { sed -n "s/^ *\"$1\": *\([0-9.eE+-]*\),*\$/\1/p" "$tmp/h.json" | head -1; }
    median=$(field median)
    cpu=$(awk -v u="$(field user)" -v s="$(field system)" 'BEGIN {printf "%.3f", u + s}')
else
    TIMEFORMAT='%R %U %S'
    : >"$tmp/times"
    for i in $(seq 0 "$runs"); do
        rm -rf "$out"
        { time "${cmd[@]}" >/dev/null 2>"$tmp/err"; } 2>"$tmp/t"
        read -r real user sys <"$tmp/t"
        if [ "$i" -eq 0 ]; then
            echo "warm-up: ${real} s"
        else
            echo "run $i: ${real} s (user ${user} s, sys ${sys} s)"
            echo "$real $user $sys" >>"$tmp/times"
        fi
    done
    median=$(sort -g "$tmp/times" | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')
    cpu=$(awk '{c += $2 + $3} END {printf "%.3f", c / NR}' "$tmp/times")
fi

files=$(cd "$out" && ls | tr '\n' ' ')
size=$(du -sh "$out" | cut -f1)
echo "load after: $(uptime | sed 's/.*load average: //')"
echo "wrote: $files($size)"
verdict=$(awk -v m="$median" 'BEGIN {print (m < 3.0) ? "met" : "missed"}')
printf 'median: %.3f s wall for 10^6 points (= %.2f us per point), files included; target < 3 s: %s\n' \
    "$median" "$median" "$verdict"
echo "mean CPU time (user + sys, all threads): $cpu s; with other work on the cores the wall time includes waiting for them"
