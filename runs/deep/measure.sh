#!/usr/bin/env bash
# Deep beds and tall boxes: two builds of voxpack side by side on the scenes
# of this folder, rounds alternating between them, two threads. For each
# scene: particles, the steps and trial moves of each build (they differ
# when the builds' packings do) and trials per particle, the median
# stepping wall time of each build and their ratio, the median CPU seconds
# of the whole command (user + sys, /usr/bin/time: waiting threads spin,
# so this counts waits too) and per trial, and whether both builds left
# the same box and table (cmp); then the exponents of trial moves and of
# time fitted over the cubes' side L.
# Usage: [THREADS=N] runs/deep/measure.sh BEFORE AFTER [ROUNDS] [SCENE...]
#   (from the repo root; BEFORE and AFTER are voxpack binaries; scenes are
#   names of this folder without .toml, by default every cube up to L = 400
#   and the tall box; THREADS, default 2, is the --threads of every run)
set -euo pipefail
threads=${THREADS:-2}
before=$1
after=$2
rounds=${3:-3}
shift $(( $# < 3 ? $# : 3 ))
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(cube-100 cube-200 cube-400 tall-100x100x800)
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for scene in "${scenes[@]}"; do
  for round in $(seq 1 "$rounds"); do
    for build in before after; do
      bin=$before
      [ $build = after ] && bin=$after
      out="$work/$scene-$build-$round"
      /usr/bin/time -f "%U %S" -o "$work/$scene-$build-$round.cpu" \
        "$bin" run "$here/$scene.toml" --out "$out" -j"$threads" --backing memory \
        --checkpoint-seconds 0 --quiet >/dev/null || [ $? -eq 3 ]
      # Keep one result folder per build for the comparison, the summary of
      # every round.
      cp "$out/summary.json" "$work/$scene-$build-$round.json"
      if [ "$round" -gt 1 ]; then rm -rf "$out"; fi
    done
  done
  same=no
  if cmp -s "$work/$scene-before-1/box.bits" "$work/$scene-after-1/box.bits" &&
     cmp -s "$work/$scene-before-1/particles.bin" "$work/$scene-after-1/particles.bin"; then
    same=yes
  fi
  echo "$same" > "$work/$scene.same"
  rm -rf "$work/$scene-before-1" "$work/$scene-after-1"
done
python3 - "$work" "$rounds" "$threads" "${scenes[@]}" <<'PY'
import json, math, sys
work, rounds, threads, scenes = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4:]
def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2
rows = {}
print(f"--threads {threads}, {rounds} rounds alternating; wall: stepping seconds (summary.json wall_seconds), medians;")
print("steps and trial moves before / after (the same unless the packings differ); CPU ns per trial = median CPU / trials\n")
print("| scene | particles | steps | trial moves | trials / particle | wall before | wall after | before / after | CPU s before | CPU s after | CPU ns / trial before | after | same bits |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
def both(f):
    return f(runs["before"][0]), f(runs["after"][0])
for s in scenes:
    runs = {b: [json.load(open(f"{work}/{s}-{b}-{r}.json")) for r in range(1, rounds + 1)] for b in ("before", "after")}
    n = runs["after"][0]["particles"]["inserted"]
    steps = both(lambda x: x["steps"])
    trials = both(lambda x: x["moves"]["trials"])
    wb = median([x["wall_seconds"] for x in runs["before"]])
    wa = median([x["wall_seconds"] for x in runs["after"]])
    same = open(f"{work}/{s}.same").read().strip()
    cpu = {b: median([sum(map(float, open(f"{work}/{s}-{b}-{r}.cpu").read().split()[-2:])) for r in range(1, rounds + 1)]) for b in ("before", "after")}
    rows[s] = (n, trials, wb, wa)
    pair = lambda v: f"{v[0]:,}" if v[0] == v[1] else f"{v[0]:,} / {v[1]:,}"
    per = "/".join(f"{t / n:,.0f}" for t in sorted(set(trials), key=trials.index))
    ns = [cpu[b] / t * 1e9 for b, t in zip(("before", "after"), trials)]
    print(f"| {s} | {n:,} | {pair(steps)} | {pair(trials)} | {per} | {wb:.2f} | {wa:.2f} | {wb / wa:.2f} | {cpu['before']:.2f} | {cpu['after']:.2f} | {ns[0]:.0f} | {ns[1]:.0f} | {same} |")
cubes = [(int(s.split('-')[1]), rows[s]) for s in scenes if s.startswith("cube-")]
if len(cubes) >= 2:
    def fit(pairs):
        xs = [math.log(x) for x, _ in pairs]
        ys = [math.log(y) for _, y in pairs]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    Ls = ", ".join(str(L) for L, _ in cubes)
    print(f"\nexponents fitted over L = {Ls} (a quantity growing as L^k; the volume and the particles grow as L^3):\n")
    print("| quantity | before | after |")
    print("|---|---:|---:|")
    print(f"| trial moves | {fit([(L, r[1][0]) for L, r in cubes]):.2f} | {fit([(L, r[1][1]) for L, r in cubes]):.2f} |")
    print(f"| trial moves per particle | {fit([(L, r[1][0] / r[0]) for L, r in cubes]):.2f} | {fit([(L, r[1][1] / r[0]) for L, r in cubes]):.2f} |")
    print(f"| wall | {fit([(L, r[2]) for L, r in cubes]):.2f} | {fit([(L, r[3]) for L, r in cubes]):.2f} |")
    print(f"| wall per particle | {fit([(L, r[2] / r[0]) for L, r in cubes]):.2f} | {fit([(L, r[3] / r[0]) for L, r in cubes]):.2f} |")
PY
