#!/usr/bin/env bash
# Times `dtfel sweep` on S1 over 201 x 201 gain points of 1000 steps each
# (issue 5's target: under 5 s on the project's 2-core machine), files
# included (map.csv, map.svg, map.png, summary.json). Two grids:
#
#   wide:   --kp -1.2:1.2:201 --kd -2.4:2.4:201   (most points diverge early)
#   stable: --kp 0:0.9:201    --kd -0.9:0.9:201   (all inside the Schur triangle;
#           the worst case: most points run all 1000 steps)
#
# Prints the load, every run, the median wall time, CPU time and the outcome
# counts. The target is reported, never enforced (exit 0).
#
# Usage: bench/sweep.sh [RUNS]       (default 3; CARGO_TARGET_DIR is honoured)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=${1:-3}
target_dir=${CARGO_TARGET_DIR:-$root/target}
bin=$target_dir/release/dtfel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"
echo "machine: $(nproc) cores; load before: $(uptime | sed 's/.*load average: //')"

TIMEFORMAT='%R %U %S'
for grid in wide stable; do
    case $grid in
        wide) axes=(--kp -1.2:1.2:201 --kd -2.4:2.4:201) ;;
        stable) axes=(--kp 0:0.9:201 --kd -0.9:0.9:201) ;;
    esac
    : >"$tmp/times"
    for i in $(seq 1 "$runs"); do
        rm -rf "$tmp/out"
        { time "$bin" sweep "$root/scenarios/s1.toml" "${axes[@]}" --out "$tmp/out" --json \
            >"$tmp/summary.json" 2>/dev/null; } 2>"$tmp/t"
        read -r real user sys <"$tmp/t"
        echo "$grid run $i: ${real} s wall (user ${user} s, sys ${sys} s)"
        echo "$real $user $sys" >>"$tmp/times"
    done
    median=$(sort -g "$tmp/times" | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}')
    cpu=$(awk '{c += $2 + $3} END {printf "%.3f", c / NR}' "$tmp/times")
    counts=$(tr -d ' \n' <"$tmp/summary.json")
    verdict=$(awk -v m="$median" 'BEGIN {print (m < 5.0) ? "met" : "missed"}')
    printf '%s: median %.3f s wall for 40401 points (mean CPU %s s); target < 5 s: %s\n' \
        "$grid" "$median" "$cpu" "$verdict"
    echo "  $counts"
done
echo "load after: $(uptime | sed 's/.*load average: //')"
