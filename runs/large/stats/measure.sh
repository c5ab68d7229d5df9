#!/usr/bin/env bash
# `voxpack stats` of one run folder by two builds, side by side: each build
# measures its own copy of the folder (so that the files they write can be
# compared with cmp afterwards), at 1 and 2 threads (RAYON_NUM_THREADS),
# ROUNDS rounds, the builds alternating within each round. One line per
# run: build, threads, round, wall s, user s, peak RSS KiB, load average.
#
#   runs/large/stats/measure.sh BEFORE_BIN AFTER_BIN FOLDER WORKDIR [ROUNDS] [extra stats options]
#
# WORKDIR gets the copies WORKDIR/before and WORKDIR/after (removed first).
set -euo pipefail
before=$1 after=$2 folder=$3 work=$4 rounds=${5:-3}
shift $(( $# < 5 ? $# : 5 ))
mkdir -p "$work"
for b in before after; do
    rm -rf "$work/$b"
    cp -r "$folder" "$work/$b"
done
echo "# $(date -u +%FT%TZ) $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p')"
echo "# build threads round wall_s user_s max_rss_kib load_1min"
for round in $(seq 1 "$rounds"); do
    for threads in 1 2; do
        for b in before after; do
            bin=$before
            [ "$b" = after ] && bin=$after
            log=$(mktemp)
            RAYON_NUM_THREADS=$threads nice -n 10 /usr/bin/time -v "$bin" stats "$work/$b" "$@" \
                > /dev/null 2> "$log"
            wall=$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' "$log" \
                | awk -F: '{ if (NF == 3) print $1 * 3600 + $2 * 60 + $3; else print $1 * 60 + $2 }')
            user=$(sed -n 's/.*User time (seconds): //p' "$log")
            rss=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$log")
            load=$(cut -d' ' -f1 /proc/loadavg)
            echo "$b $threads $round $wall $user $rss $load"
            rm -f "$log"
        done
    done
done
# The files the two builds wrote: summary.json differs in provenance and
# in the contact count's method (slab_layers, slab_bytes) only.
for f in "$work/before"/*; do
    n=$(basename "$f")
    cmp -s "$f" "$work/after/$n" || echo "# differs: $n"
done
