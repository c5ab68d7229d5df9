#!/usr/bin/env bash
# Statistical equivalence of the serial reference sweep (one slab) and the
# slab-parallel sweep: bulk packing fraction over several seeds each.
# Usage: runs/scaling/equivalence.sh [SCENE] [SEEDS]   (from the repo root)
set -euo pipefail
scene=${1:-runs/examples/spheres.toml}
seeds=${2:-8}
cargo build --release --quiet
bin=target/release/voxpack
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for seed in $(seq 1 "$seeds"); do
  "$bin" run "$scene" --out "$work/serial-$seed" --seed "$seed" --slabs 1 --quiet >/dev/null
  "$bin" run "$scene" --out "$work/parallel-$seed" --seed "$seed" --quiet >/dev/null
done
python3 - "$work" "$seeds" "$scene" <<'PY'
import json, math, sys
work, seeds, scene = sys.argv[1], int(sys.argv[2]), sys.argv[3]
def stats(kind):
    vals = [json.load(open(f"{work}/{kind}-{s}/summary.json"))["bed"]["bulk"]["fraction"] for s in range(1, seeds + 1)]
    m = sum(vals) / len(vals)
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
    return vals, m, sd / math.sqrt(len(vals))
s_vals, s_m, s_se = stats("serial")
p_vals, p_m, p_se = stats("parallel")
diff = p_m - s_m
se = math.sqrt(s_se ** 2 + p_se ** 2)
print(f"scene: {scene}, seeds 1..{seeds}\n")
print("| sweep | bulk packing fraction per seed | mean | standard error |")
print("|---|---|---:|---:|")
print(f"| serial (--slabs 1) | {', '.join(f'{v:.4f}' for v in s_vals)} | {s_m:.4f} | {s_se:.4f} |")
print(f"| slab-parallel | {', '.join(f'{v:.4f}' for v in p_vals)} | {p_m:.4f} | {p_se:.4f} |")
verdict = "agree" if abs(diff) <= 2 * se else "DIFFER"
print(f"\ndifference {diff:+.4f}, its standard error {se:.4f}: |diff| = {abs(diff) / se:.2f} SE, the two {verdict} within two standard errors")
PY
