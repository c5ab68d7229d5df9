#!/usr/bin/env bash
# What sleeping does to a packing: the spheres example with and without
# `[sleeping]` over several seeds: bulk packing fraction, trials made,
# particle-steps slept and wall time.
# Usage: runs/effects/sleeping.sh [SEEDS] [AFTER] [CELL]   (from the repo root)
set -euo pipefail
seeds=${1:-5}
after=${2:-30}
cell=${3:-8}
cargo build --release --quiet
bin=target/release/voxpack
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed "s/^\[\[species\]\]/[sleeping]\nafter = $after\ncell = $cell\n\n[[species]]/" \
  runs/examples/spheres.toml > "$work/sleeping.toml"
for seed in $(seq 1 "$seeds"); do
  "$bin" run runs/examples/spheres.toml --out "$work/awake-$seed" --seed "$seed" --threads 1 --quiet >/dev/null
  "$bin" run "$work/sleeping.toml" --out "$work/sleeping-$seed" --seed "$seed" --threads 1 --quiet >/dev/null
done
python3 - "$work" "$seeds" "$after" "$cell" <<'PY'
import json, math, sys
work, seeds, after, cell = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
def load(kind):
    return [json.load(open(f"{work}/{kind}-{s}/summary.json")) for s in range(1, seeds + 1)]
def mean_se(v):
    m = sum(v) / len(v)
    return m, math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))
print(f"spheres example, seeds 1..{seeds}, one thread; sleeping: after = {after}, cell = {cell}\n")
print("| run | bulk packing fraction per seed | mean | SE | steps (median) | slept / (trials + slept) | wall s (median) |")
print("|---|---|---:|---:|---:|---:|---:|")
res = {}
for kind in ["awake", "sleeping"]:
    s = load(kind)
    phi = [x["bed"]["bulk"]["fraction"] for x in s]
    m, se = mean_se(phi)
    res[kind] = (m, se)
    slept = sum(x["moves"]["slept"] for x in s) / sum(x["moves"]["trials"] + x["moves"]["slept"] for x in s)
    steps = sorted(x["steps"] for x in s)[len(s) // 2]
    wall = sorted(x["wall_seconds"] for x in s)[len(s) // 2]
    print(f"| {kind} | {', '.join(f'{v:.4f}' for v in phi)} | {m:.4f} | {se:.4f} | {steps} | {100 * slept:.1f} % | {wall:.2f} |")
(a, sa), (b, sb) = res["awake"], res["sleeping"]
se = math.sqrt(sa ** 2 + sb ** 2)
print(f"\ndifference {b - a:+.4f}, its standard error {se:.4f}: {abs(b - a) / se:.2f} SE")
PY
