#!/usr/bin/env bash
# Statistical equivalence of two builds' packings of a wide, shallow bed
# (by default runs/scaling/shallow.toml, whose settled steps are cut into
# strips by the newer build): seeds 1..SEEDS with each build, then per
# measure the mean over the seeds, its standard error and the difference
# in standard errors. Measures from each run's summary.json and
# profile.csv: packing fraction of the bed below its mean surface, mean
# coordination number, floor contacts, surface mean height and roughness,
# the solid fraction of the profile in three bands of z, and for turning
# shapes the mean angle of their axes to z and the order parameter P2.
# Usage: BEFORE=old/voxpack AFTER=new/voxpack runs/scaling/strips_equivalence.sh [SCENE] [SEEDS]
set -euo pipefail
scene=${1:-runs/scaling/shallow.toml}
seeds=${2:-10}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for seed in $(seq 1 "$seeds"); do
  for k in BEFORE AFTER; do
    "${!k}" run "$scene" --out "$work/$k-$seed" --seed "$seed" -q >/dev/null
  done
done
python3 - "$work" "$seeds" "$scene" <<'PY'
import csv, json, math, sys
work, seeds, scene = sys.argv[1], int(sys.argv[2]), sys.argv[3]
def measures(d):
    s = json.load(open(f"{d}/summary.json"))
    prof = [float(r["solid_fraction"]) for r in csv.DictReader(open(f"{d}/profile.csv"))]
    band = lambda a, b: sum(prof[a:b]) / (b - a)
    return {
        "bed packing fraction": s["bed"]["bed_fraction"],
        "mean coordination": s["contacts"]["mean"],
        "particles on the floor": s["contacts"]["touching_floor"],
        "surface mean height": s["surface"]["mean"],
        "surface roughness Sq": s["surface"]["sq"],
        "profile z 0-8": band(0, 8),
        "profile z 8-16": band(8, 16),
        "profile z 16-24": band(16, 24),
        "serialised fraction": s["moves"]["serialised_fraction"],
    } | orientation(s)
def orientation(s):
    o = s.get("orientation", {}).get("all", {})
    if not o or not o.get("particles"):
        return {}
    return {"mean angle to z (deg)": o["mean_angle_deg"], "order parameter P2": o["order_parameter_p2"]}
runs = {k: [measures(f"{work}/{k}-{i}") for i in range(1, seeds + 1)] for k in ("BEFORE", "AFTER")}
def stat(vals):
    m = sum(vals) / len(vals)
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))
    return m, sd / math.sqrt(len(vals))
print(f"scene {scene}, seeds 1..{seeds}\n")
print("| measure | before: mean ± SE | after: mean ± SE | difference / its SE |")
print("|---|---:|---:|---:|")
for name in runs["BEFORE"][0]:
    b = stat([r[name] for r in runs["BEFORE"]])
    a = stat([r[name] for r in runs["AFTER"]])
    se = math.hypot(a[1], b[1])
    z = (a[0] - b[0]) / se if se > 0 else float("nan")
    print(f"| {name} | {b[0]:.4f} ± {b[1]:.4f} | {a[0]:.4f} ± {a[1]:.4f} | {z:+.2f} |")
PY
