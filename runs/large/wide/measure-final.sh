#!/usr/bin/env bash
# Issue 22 item 5: two builds side by side, in the folder that holds them:
#   cd SCRATCH && cp BEFORE voxpack-before && cp AFTER voxpack-after && measure-final.sh
# Needs the settled wide folder wide500 (voxpack-after run wide.toml --out wide500
# --backing mmap -j2 --max-steps 500 --checkpoint-steps 500) and the 10^6 folder m1e6.
set -u
W=/work/wt-large/runs/large/wide/wide.toml
t() { /usr/bin/time -f "wall %e s, user %U s, sys %S s, peak RSS %M KiB" "$@" 2>&1 | grep -E "^wall|checkpoint\(s\)|^packed" | sed 's/(bed.*//' | cut -c1-160; }
fig() { [ "$1" = after ] && echo --figures png; }
load() { cut -d' ' -f1 /proc/loadavg; }
echo "### wide run --max-steps 1"
for v in before after; do
  rm -rf w-$v; echo "== $v, load $(load)"
  t ./voxpack-$v run $W --out w-$v --backing mmap -j2 --max-steps 1 $(fig $v)
done; cmp w-before/box.bits w-after/box.bits && cmp w-before/particles.bin w-after/particles.bin && echo "box.bits, particles.bin identical"
rm -rf w-before w-after
echo "### wide folder at step 500: stats --no-write"
for v in before after; do echo "== $v, load $(load)"; t ./voxpack-$v stats wide500 --no-write; done
echo "### 10^6 folder (m1e6, step 1138): stats written (2 threads), then cmp"
for v in before after; do rm -rf ms-$v; cp -r m1e6 ms-$v; echo "== $v, load $(load)"; t ./voxpack-$v stats ms-$v $(fig $v); done
for f in ms-before/*; do n=$(basename $f); case $n in summary.json|box.bits|particles.bin|state.json|scene.toml) ;; *) cmp -s $f ms-after/$n && echo "same $n" || echo "DIFFERS $n";; esac; done
python3 -c "
import json
a,b=[json.load(open(p+'/summary.json')) for p in ('ms-before','ms-after')]
for d in (a,b): d.pop('provenance',None)
print('summary.json', 'same less provenance' if a==b else 'DIFFERS')"
rm -rf ms-before ms-after
echo "### 10^6: a checkpoint after one step"
for v in before after; do
  rm -rf mr-$v; cp -r m1e6 mr-$v; echo "== $v, load $(load)"
  t ./voxpack-$v resume mr-$v -j2 --steps 1 --checkpoint-steps 1 $(fig $v)
done
cmp mr-before/box.bits mr-after/box.bits && echo "box.bits identical"
rm -rf mr-before mr-after
echo done
