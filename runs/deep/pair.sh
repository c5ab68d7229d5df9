#!/usr/bin/env bash
# Two builds of voxpack run at the same time, one thread each, on one scene:
# on this shared machine identical runs one after the other differ by up to
# 1.8 times (a neighbour's load comes and goes), while two runs side by side
# see the same load. Prints, per round, each build's stepping wall time per
# trial move (summary.json), its trials and accepted share, and B / A.
#
#   runs/deep/pair.sh ROUNDS SCENE A B        (A and B: voxpack binaries)
#
# SEED=N runs the scene with --seed N (default: the scene's seed). Swap A
# and B between calls: which core each process lands on is not chosen,
# and `pair.sh 2 SCENE X X` shows the noise left (1.12 and 0.96 here).
set -euo pipefail
[ $# -eq 4 ] || { sed -n 2,12p "$0"; exit 2; }
rounds=$1 scene=$2 a=$3 b=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
seed=()
[ -n "${SEED:-}" ] && seed=(--seed "$SEED")
for r in $(seq "$rounds"); do
    pids=()
    for x in a b; do
        bin=$a
        [ $x = b ] && bin=$b
        "$bin" run "$scene" "${seed[@]}" --out "$work/$x" -j1 --backing memory \
            --checkpoint-seconds 0 -q >/dev/null 2>"$work/$x.err" &
        pids+=($!)
    done
    for pid in "${pids[@]}"; do
        # 3: the box filled before every particle entered, still a packing.
        wait "$pid" || [ $? -eq 3 ] || { cat "$work"/*.err >&2; exit 1; }
    done
    python3 - "$work" "$r" "$a" "$b" <<'P'
import json, os, sys
work, r, a, b = sys.argv[1:]
v = []
for x in "ab":
    s = json.load(open(f"{work}/{x}/summary.json"))
    t = s["moves"]["trials"]
    v.append((s["wall_seconds"] / t * 1e9, t, s["moves"]["accepted"] / t * 100))
(na, ta, pa), (nb, tb, pb) = v
print(f"round {r}: {os.path.basename(a)} {na:.1f} ns/trial ({ta:,} trials, {pa:.1f} % accepted), "
      f"{os.path.basename(b)} {nb:.1f} ({tb:,}, {pb:.1f} %), B / A {nb / na:.3f}")
P
    rm -rf "$work/a" "$work/b"
done
