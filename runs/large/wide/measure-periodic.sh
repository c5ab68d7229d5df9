#!/usr/bin/env bash
# The checkpoints due by the schedule after a step of a settled folder,
# two builds alternately:
#   BEFORE=old/voxpack AFTER=new/voxpack DIR=settled-folder W=/scratch runs/large/wide/measure-periodic.sh
# BEFORE (whose JSON has no per-checkpoint list) is measured as
# measure-checkpoint.sh does: resumed with --steps 50, SIGINT after the
# first step; it prints the checkpoint written after that step (every
# checkpoint of that build writes the box). AFTER is resumed with
# `--steps 3 --checkpoint-steps 1 --json`: its report lists each
# checkpoint's seconds: the one --steps writes at once, those after steps
# 1 and 2 (due by the schedule: table and state only), and the last, after
# step 3, which writes the box.
set -u
cd "$W"
for round in 1 2; do
  rm -rf ck-BEFORE
  cp -r "$DIR" ck-BEFORE
  sync
  "$BEFORE" resume ck-BEFORE --steps 50 -j2 --log-every 1 2>ck-BEFORE.err &
  pid=$!
  first=$(python3 -c "import json;print(json.load(open('ck-BEFORE/state.json'))['state']['engine']['step'])")
  # The progress line of any step past the first (--log-every is in
  # seconds: a line per step is not promised).
  until [ "$(grep -oE 'step [0-9]+/' ck-BEFORE.err 2>/dev/null | tail -1 | tr -dc 0-9)" -gt "$first" ] 2>/dev/null || ! kill -0 $pid 2>/dev/null; do sleep 0.1; done
  kill -INT $pid
  wait $pid
  echo "round $round BEFORE (load $(cut -d' ' -f1 /proc/loadavg)): $(grep -o 'checkpoint written in [0-9.]* s' ck-BEFORE.err)"
  rm -rf ck-BEFORE ck-AFTER
  cp -r "$DIR" ck-AFTER
  sync
  "$AFTER" resume ck-AFTER --steps 3 --checkpoint-steps 1 -j2 --json >ck-AFTER.json 2>ck-AFTER.err
  echo "round $round AFTER (load $(cut -d' ' -f1 /proc/loadavg)): checkpoints $(python3 -c "import json;print(json.load(open('ck-AFTER.json'))['checkpoint_seconds'])")"
  rm -rf ck-AFTER
done
