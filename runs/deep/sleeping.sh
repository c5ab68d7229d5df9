#!/usr/bin/env bash
# Sleeping on a deep bed: one build of voxpack on a scene of this folder
# without [sleeping] and with each given (after, cell[, rattle]), rounds
# alternating between the variants. For each: steps, trial moves,
# particle-steps slept (of all particle-steps: trials + slept), bulk
# packing fraction, mean coordination, median stepping wall time
# (summary.json) and median CPU seconds of the command (user + sys,
# /usr/bin/time) and its ratio to the run without sleeping.
# Usage: [THREADS=N] [STEPS=N] [SEED=S] runs/deep/sleeping.sh VOXPACK [ROUNDS] [SCENE] [AFTER:CELL[:RATTLE]...]
#   (from the repo root; SCENE is a name of this folder without .toml,
#   default cube-200; default variants 100:16 (the defaults), 20:16, 20:8,
#   5:8; no RATTLE: no rattle key (0, and a build without it reads it); THREADS, default 1; STEPS: run exactly N steps,
#   the settled rule off (a [stop] settle_window of 10^9 appended: the scene
#   must have no [stop] section); SEED: --seed S)
# Seeds: SEEDS="1 2 ..." runs/deep/sleeping.sh VOXPACK - [SCENE] [VARIANT...]
#   runs each variant once per seed (no timing) and prints per variant the
#   mean ± standard error over the seeds of steps, slept, bulk packing
#   fraction, mean coordination, and for turning species the orientation's
#   mean angle and P2 order parameter; then each variant's difference
#   from the first (without sleeping) in standard errors of the difference.
set -euo pipefail
threads=${THREADS:-1}
bin=$1
rounds=${2:-3}
scene=${3:-cube-200}
shift $(( $# < 3 ? $# : 3 ))
variants=("$@")
[ ${#variants[@]} -gt 0 ] || variants=(100:16 20:16 20:8 5:8)
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
extra=()
stop=""
if [ -n "${STEPS:-}" ]; then
  extra+=(--max-steps "$STEPS")
  stop=$(printf '\n[stop]\nsettle_window = 1000000000\n')
fi
[ -z "${SEED:-}" ] || extra+=(--seed "$SEED")
(cat "$here/$scene.toml"; echo "$stop") > "$work/none.toml"
for v in "${variants[@]}"; do
  IFS=: read -r after cell rattle <<< "$v"
  (cat "$work/none.toml"; printf '\n[sleeping]\nafter = %s\ncell = %s\n' "$after" "$cell"
    [ -z "${rattle:-}" ] || printf 'rattle = %s\n' "$rattle") > "$work/s$v.toml"
done
names=(none)
for v in "${variants[@]}"; do names+=("s$v"); done
run() { # NAME OUT [ARGS...]
  local name=$1 out=$2
  shift 2
  "$bin" run "$work/$name.toml" --out "$out" -j"$threads" --backing memory \
    --checkpoint-seconds 0 --quiet "$@" >/dev/null || [ $? -eq 3 ]
}
if [ "$rounds" = "-" ]; then
  for s in ${SEEDS:?SEEDS=\"1 2 ...\" with ROUNDS -}; do
    for name in "${names[@]}"; do
      run "$name" "$work/$name-$s" "${extra[@]}" --seed "$s"
      cp "$work/$name-$s/summary.json" "$work/$name-$s.json"
      rm -rf "$work/$name-$s"
    done
  done
  python3 - "$work" "$scene" "$SEEDS" "${names[@]}" <<'PY'
import json, math, sys
work, scene, seeds, names = sys.argv[1], sys.argv[2], sys.argv[3].split(), sys.argv[4:]
def mse(v):
    n = len(v)
    m = sum(v) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / (n - 1)) if n > 1 else 0.0
    return m, sd / math.sqrt(n)
def figures(a):
    m = a["moves"]
    f = {
        "steps": a["steps"],
        "trials": m["trials"],
        "slept %": 100 * m["slept"] / (m["trials"] + m["slept"]),
        "bulk packing fraction": a["bed"]["bulk"]["fraction"],
        "mean coordination": a["contacts"]["mean"],
    }
    o = a.get("orientation", {}).get("all", {})
    if o.get("particles"):
        f["mean angle deg"] = o["mean_angle_deg"]
        f["P2"] = o["order_parameter_p2"]
    return f
runs = {n: [figures(json.load(open(f"{work}/{n}-{s}.json"))) for s in seeds] for n in names}
keys = list(runs[names[0]][0].keys())
print(f"{scene}, seeds {' '.join(seeds)} (one run each), mean ± standard error\n")
print("| [sleeping] after, cell, rattle | " + " | ".join(keys) + " |")
print("|---|" + "---:|" * len(keys))
stats = {}
for n in names:
    label = "none" if n == "none" else n[1:].replace(":", ", ")
    stats[n] = {k: mse([r[k] for r in runs[n]]) for k in keys}
    cells = []
    for k in keys:
        m, se = stats[n][k]
        digits = 0 if k in ("steps", "trials") else 1 if k in ("slept %", "mean angle deg") else 4
        cells.append(f"{m:,.{digits}f} ± {se:,.{digits}f}")
    print(f"| {label} | " + " | ".join(cells) + " |")
print("\nDifference from none, in standard errors of the difference:\n")
print("| [sleeping] | " + " | ".join(keys[3:]) + " |")
print("|---|" + "---:|" * len(keys[3:]))
for n in names[1:]:
    cells = []
    for k in keys[3:]:
        (m0, s0), (m1, s1) = stats[names[0]][k], stats[n][k]
        se = math.hypot(s0, s1)
        cells.append(f"{m1 - m0:+.4f} ({(m1 - m0) / se:+.1f})" if se > 0 else f"{m1 - m0:+.4f}")
    print(f"| {n[1:].replace(':', ', ')} | " + " | ".join(cells) + " |")
PY
  exit 0
fi
for round in $(seq 1 "$rounds"); do
  for name in "${names[@]}"; do
    out="$work/$name-$round"
    /usr/bin/time -f "%U %S" -o "$work/$name-$round.cpu" \
      "$bin" run "$work/$name.toml" --out "$out" -j"$threads" --backing memory \
      --checkpoint-seconds 0 --quiet "${extra[@]}" >/dev/null || [ $? -eq 3 ]
    cp "$out/summary.json" "$work/$name-$round.json"
    rm -rf "$out"
  done
done
python3 - "$work" "$rounds" "$threads" "$scene" "${names[@]}" <<'PY'
import json, sys
work, rounds, threads, scene, names = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5:]
def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2
print(f"{scene}, --threads {threads}, {rounds} rounds alternating, medians\n")
print("| [sleeping] after, cell, rattle | steps | trial moves | slept (of particle-steps) | bulk packing fraction | mean coordination | wall s | CPU s | CPU / without |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
cpu0 = None
for name in names:
    runs = [json.load(open(f"{work}/{name}-{r}.json")) for r in range(1, rounds + 1)]
    a = runs[0]
    trials, slept = a["moves"]["trials"], a["moves"]["slept"]
    cpu = median([sum(map(float, open(f"{work}/{name}-{r}.cpu").read().split()[-2:])) for r in range(1, rounds + 1)])
    cpu0 = cpu if cpu0 is None else cpu0
    wall = median([x["wall_seconds"] for x in runs])
    label = "none" if name == "none" else name[1:].replace(":", ", ")
    print(f"| {label} | {a['steps']:,} | {trials:,} | {100 * slept / (trials + slept):.1f} % | {a['bed']['bulk']['fraction']:.4f} | {a['contacts']['mean']:.2f} | {wall:.2f} | {cpu:.2f} | {cpu / cpu0:.2f} |")
PY
