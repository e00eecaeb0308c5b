#!/usr/bin/env bash
# Times `dtfel sweep` on S1 over 201 x 201 gain points of 1000 steps each
# (issue 5's target: under 5 s on the project's 2-core machine), files
# included (map.csv, map.svg, map.png, summary.json). Two grids:
#
#   wide:   --kp -1.2:1.2:201 --kd -2.4:2.4:201   (most points diverge early)
#   stable: --kp 0:0.9:201    --kd -0.9:0.9:201   (all inside the Schur triangle;
#           the worst case: most points run all 1000 steps)
#
# Each grid runs with `--threads 1` and `--threads 2`, alternated run by run
# (so a change of load hits both alike), and reports the parallel efficiency
# T1 / (2 T2) of the median wall times (issue 16's target: >= 0.9 on an idle
# machine) beside the CPU time (user + sys) of each: on a shared machine the
# wall times move with the load, the CPU time much less.
#
# Prints the load, every run, the median wall time, CPU time and the outcome
# counts. The targets are reported, never enforced (exit 0).
#
# Usage: bench/sweep.sh [RUNS]       (default 3; CARGO_TARGET_DIR is honoured;
#                                     DTFEL_BIN=path times another binary)
#        bench/sweep.sh instructions (needs valgrind)
#        bench/sweep.sh serial       (needs valgrind)
#
# `instructions` counts instead of timing (the stable figure on a loaded
# machine): callgrind's instructions of `dtfel sweep --threads 1` on the two
# grids at 21 x 21 and 61 x 61 points, files included; (count(61^2) -
# count(21^2)) / (61^2 - 21^2) is the cost of one more point (its simulation,
# its exact region cell, its share of the files), start-up cancelled. The
# same for `dtfel gains` over the grid alone (the region map).
#
# `serial` counts the one-thread tail of a sweep: callgrind of `dtfel sweep
# --threads 1` on the wide 201 x 201 grid with 2 steps a point (so the
# simulations are nearly free), whole process beside the instructions of
# the simulations and the region map (`sweep_target`) and of the files
# (`write_outputs`: map.csv, map.svg, map.png, summary.json), with the
# figure's two branches (SVG, PNG) beside it. Instruction counts do not move
# with the load; what of the files runs side by side is in BENCHMARKS.md.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=${1:-3}
target_dir=${CARGO_TARGET_DIR:-$root/target}
bin=${DTFEL_BIN:-$target_dir/release/dtfel}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [ -z "${DTFEL_BIN:-}" ]; then
    cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"
fi
if [ "$runs" = serial ]; then
    sed 's/^steps = .*/steps = 2/' "$root/scenarios/s1.toml" >"$tmp/s1-2.toml"
    valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.out" "$bin" sweep "$tmp/s1-2.toml" \
        --kp -1.2:1.2:201 --kd -2.4:2.4:201 --threads 1 --out "$tmp/out" >/dev/null 2>&1
    callgrind_annotate --inclusive=yes "$tmp/cg.out" 2>/dev/null |
        grep -E 'PROGRAM TOTALS|sweep::sweep_target |sweep::write_outputs |write_map_csv |figures::region_figure |RegionDraw as|PngEncoder<W>::encode_inner |classify_values ' |
        sed 's/ *\[.*//'
    exit 0
fi
if [ "$runs" = instructions ]; then
    count() {
        valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$@" 2>&1 >/dev/null |
            sed -n 's/.*refs: *//p' | tr -d ,
    }
    for grid in wide stable; do
        case $grid in
            wide) kp=-1.2:1.2 kd=-2.4:2.4 ;;
            stable) kp=0:0.9 kd=-0.9:0.9 ;;
        esac
        for what in sweep gains; do
            declare -A ir=()
            for n in 21 61; do
                rm -rf "$tmp/out"
                if [ "$what" = sweep ]; then
                    ir[$n]=$(count sweep "$root/scenarios/s1.toml" --kp "$kp:$n" --kd "$kd:$n" \
                        --threads 1 --out "$tmp/out")
                else
                    ir[$n]=$(RAYON_NUM_THREADS=1 count gains --kp "$kp:$n" --kd "$kd:$n" --out "$tmp/out")
                fi
            done
            printf '%s %s: %s instructions per point (callgrind; %s at 21^2, %s at 61^2)\n' \
                "$grid" "$what" "$(((ir[61] - ir[21]) / (61 * 61 - 21 * 21)))" "${ir[21]}" "${ir[61]}"
        done
    done
    exit 0
fi
echo "machine: $(nproc) cores; load before: $(uptime | sed 's/.*load average: //')"

TIMEFORMAT='%R %U %S'
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
for grid in wide stable; do
    case $grid in
        wide) axes=(--kp -1.2:1.2:201 --kd -2.4:2.4:201) ;;
        stable) axes=(--kp 0:0.9:201 --kd -0.9:0.9:201) ;;
    esac
    : >"$tmp/times1"
    : >"$tmp/times2"
    for i in $(seq 1 "$runs"); do
        for threads in 1 2; do
            rm -rf "$tmp/out"
            { time "$bin" sweep "$root/scenarios/s1.toml" "${axes[@]}" --threads "$threads" \
                --out "$tmp/out" --json >"$tmp/summary.json" 2>/dev/null; } 2>"$tmp/t"
            read -r real user sys <"$tmp/t"
            echo "$grid run $i, $threads thread(s): ${real} s wall (user ${user} s, sys ${sys} s)"
            echo "$real $user $sys" >>"$tmp/times$threads"
        done
    done
    for threads in 1 2; do
        m=$(median <"$tmp/times$threads")
        cpu=$(awk '{c += $2 + $3} END {printf "%.3f", c / NR}' "$tmp/times$threads")
        printf '%s, %s thread(s): median %.3f s wall for 40401 points (mean CPU user+sys %s s)\n' \
            "$grid" "$threads" "$m" "$cpu"
        eval "median$threads=$m"
    done
    verdict=$(awk -v m="$median2" 'BEGIN {print (m < 5.0) ? "met" : "missed"}')
    eff=$(awk -v a="$median1" -v b="$median2" 'BEGIN {printf "%.3f", a / (2 * b)}')
    echo "$grid: 2 threads < 5 s: $verdict; parallel efficiency T1 / (2 T2) = $eff (target >= 0.9 idle)"
    echo "  $(tr -d ' \n' <"$tmp/summary.json")"
done
echo "load after: $(uptime | sed 's/.*load average: //')"
