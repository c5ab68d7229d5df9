#!/usr/bin/env bash
# The checkpoint after a step of a settled folder, two builds alternately:
#   BEFORE=old/voxpack AFTER=new/voxpack DIR=settled-folder W=/scratch runs/large/wide/measure-checkpoint.sh
# Each round copies DIR, resumes it with --steps 50 and sends SIGINT once
# the first step is done: the run finishes its step and prints
# "stopped at step N: checkpoint written in X s" (the layers changed since
# the checkpoint that --steps writes at once, before any step).
set -u
cd "$W"
for round in 1 2; do
  for v in BEFORE AFTER; do
    rm -rf ck-$v
    cp -r "$DIR" ck-$v
    sync
    "${!v}" resume ck-$v --steps 50 -j2 --log-every 1 2>ck-$v.err &
    pid=$!
    first=$(python3 -c "import json;print(json.load(open('ck-$v/state.json'))['state']['engine']['step'])")
    until grep -q "step $((first + 1))/" ck-$v.err 2>/dev/null || ! kill -0 $pid 2>/dev/null; do sleep 0.2; done
    kill -INT $pid
    wait $pid
    echo "round $round $v (load $(cut -d' ' -f1 /proc/loadavg)): $(grep -o 'stopped at step [0-9]*: checkpoint written in [0-9.]* s' ck-$v.err)"
  done
done
rm -rf ck-BEFORE ck-AFTER
