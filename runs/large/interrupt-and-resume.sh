#!/usr/bin/env bash
# The recorded runs/large sequence (see README.md beside this file): a
# packing in a box of 1.07e9 voxels with the memory-mapped backing, stopped
# with Ctrl-C (SIGINT) after 20 s, resumed, killed with SIGKILL after 15 s,
# resumed to the end, verified, and compared bit for bit with the same scene
# packed at once (memory backing). Each voxpack runs under /usr/bin/time -v;
# its output goes to LOG/NAME.out and LOG/NAME.err.
#
# Usage, from the repository root after `cargo build --release`:
#   runs/large/interrupt-and-resume.sh [OUT]        (OUT defaults to out/large)
set -euo pipefail
V=${V:-target/release/voxpack}
SCENE=runs/large/scene.toml
OUT=${1:-out/large}
LOG=$OUT-log
rm -rf "$OUT" "$OUT-straight" "$LOG"
mkdir -p "$LOG"
{ nproc; grep -m1 "model name" /proc/cpuinfo; uptime; } > "$LOG/machine.txt"

timed() { # NAME ARGS...: voxpack ARGS under /usr/bin/time -v, in the background
    local name=$1; shift
    /usr/bin/time -v "$V" "$@" > "$LOG/$name.out" 2> "$LOG/$name.err" &
    TIMED=$!
}
# GNU time ignores SIGINT itself: signal its child, the voxpack process.
stop_after() { sleep "$1"; pkill "$2" -P "$TIMED" || true; wait "$TIMED" || true; }

timed 1-run run "$SCENE" --out "$OUT" --backing mmap -q
stop_after 20 -INT
timed 2-resume resume "$OUT" -q
stop_after 15 -KILL
"$V" verify "$OUT" > "$LOG/3-verify-after-kill.out" 2>&1 || true
timed 4-resume resume "$OUT" -q
wait "$TIMED"
timed 5-verify verify "$OUT"
wait "$TIMED"
timed 6-straight run "$SCENE" --out "$OUT-straight" -q
wait "$TIMED"
for f in box.bits particles.bin particles.csv profile.csv; do
    cmp "$OUT/$f" "$OUT-straight/$f" && echo "$f identical"
done > "$LOG/7-cmp.out"
uptime >> "$LOG/machine.txt"
cat "$LOG/7-cmp.out"
