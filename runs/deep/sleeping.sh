#!/usr/bin/env bash
# Sleeping on a deep bed: one build of voxpack on a scene of this folder
# without [sleeping] and with each given (after, cell), rounds alternating
# between the variants. For each: steps, trial moves, particle-steps slept
# (of all particle-steps: trials + slept), bulk packing fraction, mean
# coordination, median stepping wall time (summary.json) and median CPU
# seconds of the command (user + sys, /usr/bin/time) and its ratio to the
# run without sleeping.
# Usage: [THREADS=N] runs/deep/sleeping.sh VOXPACK [ROUNDS] [SCENE] [AFTER:CELL...]
#   (from the repo root; SCENE is a name of this folder without .toml,
#   default cube-200; default variants 100:16 (the defaults), 20:16, 20:8,
#   5:8; THREADS, default 1)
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
cp "$here/$scene.toml" "$work/none.toml"
for v in "${variants[@]}"; do
  (cat "$here/$scene.toml"; printf '\n[sleeping]\nafter = %s\ncell = %s\n' "${v%:*}" "${v#*:}") \
    > "$work/s$v.toml"
done
names=(none)
for v in "${variants[@]}"; do names+=("s$v"); done
for round in $(seq 1 "$rounds"); do
  for name in "${names[@]}"; do
    out="$work/$name-$round"
    /usr/bin/time -f "%U %S" -o "$work/$name-$round.cpu" \
      "$bin" run "$work/$name.toml" --out "$out" -j"$threads" --backing memory \
      --checkpoint-seconds 0 --quiet >/dev/null || [ $? -eq 3 ]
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
print("| [sleeping] after, cell | steps | trial moves | slept (of particle-steps) | bulk packing fraction | mean coordination | wall s | CPU s | CPU / without |")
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
