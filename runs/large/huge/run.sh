#!/usr/bin/env bash
# A box beyond the machine's memory, run for real (runs/large/huge/README.md):
#   VOXPACK=path/to/voxpack W=/big/scratch runs/large/huge/run.sh
# Needs about 27 GB free in W (the box file's blocks are reserved: 25.1 GB).
# Phases: check; run, interrupted with SIGINT once past step STOP_AT (default
# 50); resume to the end (it writes the results and statistics); verify
# (streamed, --memory-mib 256); stats; an export of a region; each with its
# wall time and peak RSS (/usr/bin/time -v), the largest RssAnon and RssFile
# seen (sampled every 2 s from /proc) and the disk used after it. The folder
# is removed at the end.
set -u
S=$(cd "$(dirname "$0")" && pwd)/huge.toml
V=${VOXPACK:?path to the voxpack binary}
STOP_AT=${STOP_AT:-50}
cd "$W"
D=$W/huge
rm -rf "$D"
LOG=$W/huge.log
: >"$LOG"
say() { echo "$*" | tee -a "$LOG"; }

# Samples RssAnon / RssFile of pid $1 every 2 s; prints the largest of each.
sample() {
  local pid=$1 anon=0 file=0 a f
  while [ -e /proc/$pid/status ]; do
    a=$(awk '/^RssAnon/ {print $2}' /proc/$pid/status 2>/dev/null)
    f=$(awk '/^RssFile/ {print $2}' /proc/$pid/status 2>/dev/null)
    [ -n "$a" ] && [ "$a" -gt "$anon" ] && anon=$a
    [ -n "$f" ] && [ "$f" -gt "$file" ] && file=$f
    sleep 2
  done
  echo "largest RssAnon $((anon / 1024)) MiB, RssFile $((file / 1024)) MiB"
}

# phase NAME CMD...: runs CMD under GNU time with the sampler beside it.
phase() {
  local name=$1
  shift
  say "== $name: $* (load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%T))"
  /usr/bin/time -v -o "$W/$name.time" "$@" >"$W/$name.out" 2>"$W/$name.err" &
  local tpid=$!
  sleep 0.5
  local pid
  pid=$(pgrep -P "$tpid" | head -1)
  sample "$pid" >"$W/$name.rss" &
  local spid=$!
  if [ "$name" = run ]; then
    # SIGINT once the progress line is past STOP_AT.
    while kill -0 "$pid" 2>/dev/null; do
      step=$(tail -n 1 "$W/$name.err" | grep -o 'step [0-9]*' | head -1 | cut -d' ' -f2)
      if [ -n "$step" ] && [ "$step" -ge "$STOP_AT" ]; then
        say "   SIGINT at step $step ($(date -u +%T))"
        kill -INT "$pid"
        break
      fi
      sleep 1
    done
  fi
  wait "$tpid"
  local rc=$?
  wait "$spid"
  say "   exit $rc; $(grep -E 'Elapsed|Maximum resident' "$W/$name.time" | sed 's/^\s*//' | tr '\n' ';') $(cat "$W/$name.rss")"
  say "   disk: folder $(du -sh --apparent-size "$D" 2>/dev/null | cut -f1) apparent, $(du -sh "$D" 2>/dev/null | cut -f1) allocated; $(df -h --output=avail "$W" | tail -1 | tr -d ' ') free"
  tail -n 4 "$W/$name.out" "$W/$name.err" | sed 's/^/   | /' >>"$LOG"
}

phase check "$V" check "$S"
phase run "$V" run "$S" --out "$D" --backing mmap -j2 --log-every 10
phase resume "$V" resume "$D" -j2 --log-every 30
phase verify "$V" verify "$D" --memory-mib 256
phase stats "$V" stats "$D" --no-write
phase export "$V" export "$D" --region 0:512,0:100000,0:32 --format raw,npy --out "$W/region"
ls -l "$W"/region.* >>"$LOG"
rm -rf "$D" "$W"/region.*
say "== removed; $(df -h --output=avail "$W" | tail -1 | tr -d ' ') free"
