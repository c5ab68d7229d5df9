#!/usr/bin/env bash
# Two builds side by side on the wide shallow scene (runs/large/wide/wide.toml,
# its whole run) and on a prefix of the 10^6 scene
# (runs/large/million/scene-1e6.toml, the first STEPS steps): ROUNDS rounds,
# each running `bench-scaling --threads 1,2 --repeats 1` with the before
# build, then the after build. Prints each run's CSV rows and the
# parallelism lines of its table.
# Usage: BEFORE=old/voxpack AFTER=new/voxpack runs/scaling/strips_scaling.sh [ROUNDS] [STEPS]
set -euo pipefail
rounds=${1:-2}
steps=${2:-200}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "machine: nproc $(nproc), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
for r in $(seq 1 "$rounds"); do
  for scene in wide million; do
    case $scene in
      wide) args=(runs/large/wide/wide.toml) ;;
      million) args=(runs/large/million/scene-1e6.toml --max-steps "$steps") ;;
    esac
    for k in BEFORE AFTER; do
      echo "== round $r $scene $k, load $(cut -d' ' -f1 /proc/loadavg)"
      "${!k}" bench-scaling "${args[@]}" --threads 1,2 --repeats 1 --out "$work/$scene-$k-$r" >/dev/null 2>&1
      tail -n +2 "$work/$scene-$k-$r/scaling.csv"
      grep -E "^Parallelism|^\| (2|16|64) \| [0-9.]+ \|$" "$work/$scene-$k-$r/scaling.md" || true
    done
  done
done
