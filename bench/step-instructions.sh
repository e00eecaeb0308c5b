#!/usr/bin/env bash
# Instructions per controller step, counted by callgrind (stable across machines and
# load): (count of a 100001-step run - count of a 1-step run) / 10^5, so start-up cancels.
# Usage: bench/step-instructions.sh   (needs valgrind)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p dtfel-core --example step_count --features step-count
bin="${CARGO_TARGET_DIR:-target}/release/examples/step_count"
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$@" 2>&1 >/dev/null |
    sed -n 's/.*refs: *//p' | tr -d ,
}
printf '%-14s %-10s %3s %s\n' impl law N instructions/step
for impl in single regressor regressor-cap; do
  for law in fel composite; do
    for n in 1 16; do
      a=$(count "$impl" "$law" "$n" 1)
      b=$(count "$impl" "$law" "$n" 100001)
      printf '%-14s %-10s %3s %s\n' "$impl" "$law" "$n" "$(( (b - a) / 100000 ))"
    done
  done
done
