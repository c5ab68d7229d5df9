#!/usr/bin/env bash
# Checkpoint and statistics cost on the wide scene, two builds side by side:
#   BEFORE=path/to/voxpack AFTER=path/to/voxpack W=/big/scratch runs/large/wide/measure.sh
# Needs about 8 GB of disk in W. Each build runs in turn, twice.
set -u
S=$(cd "$(dirname "$0")" && pwd)/wide.toml
cd "$W"
t() { /usr/bin/time -f "wall %e s, user %U s, sys %S s, peak RSS %M KiB" "$@" 2>&1 | grep -v '^\s*$' | tail -3; }
for backing in mmap memory; do
  # The same folder at step 500 (the bed settled) for both builds.
  rm -rf base-$backing
  "$AFTER" run "$S" --out base-$backing --backing $backing -j2 --max-steps 500 --checkpoint-steps 500 -q
  for round in 1 2; do
    for v in BEFORE AFTER; do
      rm -rf res-$v; cp -r base-$backing res-$v
      echo "== $backing round $round $v, load $(cut -d' ' -f1 /proc/loadavg)"
      t "${!v}" resume res-$v -j2 --steps 200 --checkpoint-steps 20
    done
    cmp res-BEFORE/box.bits res-AFTER/box.bits && cmp res-BEFORE/particles.bin res-AFTER/particles.bin && echo "box.bits, particles.bin identical"
  done
done
for round in 1 2; do
  for v in BEFORE AFTER; do
    echo "== stats round $round $v, load $(cut -d' ' -f1 /proc/loadavg)"
    t "${!v}" stats base-memory --no-write
  done
done
