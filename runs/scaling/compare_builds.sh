#!/usr/bin/env bash
# The scaling scene on an older build and on this checkout, alternated run
# by run so that the machine's drift falls on both alike. Builds OLD_COMMIT
# next to this checkout, then ROUNDS times runs each build at 1 and at 2
# threads (`bench-scaling --repeats 1`, STEPS steps), and prints every run
# and the medians: wall time at 1 and 2 threads and their ratio, serial time
# and phase balance at 2 threads. Also checks that both builds give the
# same box and particle table.
# Usage: runs/scaling/compare_builds.sh [OLD_COMMIT] [ROUNDS] [STEPS]
#        (from the repo root)
set -euo pipefail
old=${1:-d05d708}
rounds=${2:-5}
steps=${3:-2000}
scene=runs/scaling/scene.toml
work=$(mktemp -d)
trap 'git worktree remove --force "$work/old" >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
git worktree add --detach "$work/old" "$old" >/dev/null 2>&1
(cd "$work/old" && CARGO_TARGET_DIR="$work/target-old" cargo build --release --quiet)
cargo build --release --quiet
declare -A bin=([old]="$work/target-old/release/voxpack" [new]=target/release/voxpack)
echo "machine: nproc $(nproc), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo "old: $old; new: $(git rev-parse --short HEAD)$(git diff --quiet || echo ' (with changes)')"
for r in $(seq 1 "$rounds"); do
  for t in 1 2; do
    for k in old new; do
      "${bin[$k]}" bench-scaling "$scene" --threads "$t" --repeats 1 --max-steps "$steps" \
        --out "$work/$k-$t-$r" >/dev/null 2>&1
      echo "round $r $k $t threads: $(sed -n 2p "$work/$k-$t-$r/scaling.csv")"
    done
  done
done
python3 - "$work" "$rounds" <<'PY'
import csv, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
for k in ["old", "new"]:
    rows = {t: [next(csv.DictReader(open(f"{work}/{k}-{t}-{r}/scaling.csv"))) for r in range(1, rounds + 1)] for t in (1, 2)}
    w1 = statistics.median(float(x["wall_seconds"]) for x in rows[1])
    w2 = statistics.median(float(x["wall_seconds"]) for x in rows[2])
    ser = statistics.median(float(x["serial_time_fraction"]) for x in rows[2])
    bal = statistics.median(float(x["phase_balance"]) for x in rows[2])
    print(f"{k}: median wall 1 thread {w1:.3f} s, 2 threads {w2:.3f} s, ratio {w1 / w2:.2f}; "
          f"at 2 threads serial time {100 * ser:.2f} %, phase balance {100 * bal:.0f} %")
PY
for k in old new; do
  "${bin[$k]}" run "$scene" --out "$work/run-$k" --max-steps "$steps" --threads 2 -q >/dev/null
done
cmp "$work/run-old/box.bits" "$work/run-new/box.bits" && cmp "$work/run-old/particles.csv" "$work/run-new/particles.csv" \
  && echo "same box and particle table after $steps steps"
