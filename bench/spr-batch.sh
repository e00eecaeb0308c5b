#!/usr/bin/env bash
# The cost of analysing many systems: one `dtfel spr --json` process per system
# against one `dtfel spr --batch` process for all of them (issue 16's target:
# batch at least 20x cheaper per system, orders 2 to 8).
#
# The systems are random and reproducible (seeded): denominators with roots
# inside radius 0.95 (real roots and conjugate pairs), numerators of the same
# degree with coefficients in [-1, 1], SYSTEMS_PER_ORDER of each order 2..8,
# interleaved (orders 2, 3, .., 8, 2, 3, ..) so the first SINGLE mix all orders.
# Both sides analyse the same systems; their verdicts are compared line by line
# before any figure is printed (a mismatch is an error, exit 1).
#
# Prints wall time per system for each side (the per-process side on the first
# SINGLE systems only: a process each is slow), the ratio, and the machine load.
#
# Usage: bench/spr-batch.sh [SYSTEMS_PER_ORDER] [SINGLE]   (defaults 500 and 210;
# CARGO_TARGET_DIR is honoured; needs python3 for the generator)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
per_order=${1:-500}
single=${2:-210}
target_dir=${CARGO_TARGET_DIR:-$root/target}
bin=$target_dir/release/dtfel
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

cargo build --release --quiet -p dtfel-cli --manifest-path "$root/Cargo.toml"

python3 - "$per_order" >"$tmp/systems.jsonl" <<'PY'
import json, math, random, sys
rng = random.Random(20261216)
per_order = int(sys.argv[1])
def poly_from_roots(roots):
    # Real coefficients of prod (z - r), highest power first.
    c = [1.0]
    for r in roots:
        c = [a - r * b for a, b in zip(c + [0.0], [0.0] + c)]
    return [x.real for x in c]
for _ in range(per_order):
    for n in range(2, 9):
        roots = []
        while len(roots) < n:
            rad = 0.95 * math.sqrt(rng.random())
            if n - len(roots) >= 2 and rng.random() < 0.5:
                ang = rng.uniform(0.0, math.pi)
                z = complex(rad * math.cos(ang), rad * math.sin(ang))
                roots += [z, z.conjugate()]
            else:
                roots.append(complex(rng.choice([-1, 1]) * rad, 0.0))
        den = poly_from_roots(roots)
        num = [rng.uniform(-1.0, 1.0) for _ in range(n + 1)]
        print(json.dumps({"num": num, "den": den}))
PY
total=$(wc -l <"$tmp/systems.jsonl")
head -n "$single" "$tmp/systems.jsonl" >"$tmp/single.jsonl"

now() { date +%s.%N; }
echo "machine: $(nproc) cores; load before: $(uptime | sed 's/.*load average: //')"

# One process per system (the first SINGLE systems, orders mixed as generated).
t0=$(now)
while IFS= read -r line; do
    num=$(python3 -c 'import json,sys; print(" ".join(repr(x) for x in json.loads(sys.argv[1])["num"]))' "$line")
    den=$(python3 -c 'import json,sys; print(" ".join(repr(x) for x in json.loads(sys.argv[1])["den"]))' "$line")
    printf '%s\t%s\n' "$num" "$den"
done <"$tmp/single.jsonl" >"$tmp/single.args"
t_prep=$(now)
while IFS=$'\t' read -r num den; do
    "$bin" spr --num="$num" --den="$den" --json
done <"$tmp/single.args" >"$tmp/single.out"
t1=$(now)
# Every system in one process.
"$bin" spr --batch "$tmp/systems.jsonl" >"$tmp/batch.out"
t2=$(now)

# The same verdicts on the systems both sides analysed.
python3 - "$tmp/single.jsonl" "$tmp/single.out" "$tmp/systems.jsonl" "$tmp/batch.out" <<'PY'
import json, sys
single_in = [json.loads(l) for l in open(sys.argv[1])]
def stream(text):
    # `spr --json` prints one pretty-printed object per run.
    dec, i, out = json.JSONDecoder(), 0, []
    while True:
        while i < len(text) and text[i].isspace():
            i += 1
        if i == len(text):
            return out
        obj, i = dec.raw_decode(text, i)
        out.append(obj)
single_out = stream(open(sys.argv[2]).read())
all_in = [json.dumps(json.loads(l)) for l in open(sys.argv[3])]
batch_out = [json.loads(l) for l in open(sys.argv[4])]
assert len(batch_out) == len(all_in), "batch: one line out per line in"
index = {s: i for i, s in reversed(list(enumerate(all_in)))}
keys = ("stable", "positive_real", "strictly_positive_real", "certified", "min_re")
for s_in, s_out in zip(single_in, single_out):
    b = batch_out[index[json.dumps(s_in)]]
    for k in keys:
        if k not in s_out or s_out.get(k) != b.get(k):
            sys.exit(f"mismatch on {k}: process {s_out.get(k)} batch {b.get(k)}")
print(f"verdicts: {len(single_in)} systems agree between the two modes ({', '.join(keys)})")
PY

python3 - "$single" "$total" "$t1" "$t_prep" "$t2" "$t1" <<'PY'
import sys
single, total = int(sys.argv[1]), int(sys.argv[2])
per_proc = (float(sys.argv[3]) - float(sys.argv[4])) / single
per_batch = (float(sys.argv[5]) - float(sys.argv[6])) / total
print(f"one process per system: {per_proc * 1e3:.3f} ms a system ({single} systems)")
print(f"--batch:                {per_batch * 1e3:.4f} ms a system ({total} systems, one process)")
print(f"batch is {per_proc / per_batch:.1f}x cheaper per system (target >= 20)")
PY
echo "load after: $(uptime | sed 's/.*load average: //')"
