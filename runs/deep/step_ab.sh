#!/usr/bin/env bash
# Alternating rounds of benches/step_parts.rs built from different trees:
# the phases' nanoseconds per trial and the CPU seconds of each run, then
# the medians per build.
#
#   runs/deep/step_ab.sh ROUNDS STEPS THREADS SCENE_OR_RUN_DIR NAME=BINARY...
#
# WARMUP=N in the environment steps N times before measuring (a run
# folder's first steps after opening are not its run's: see the bench).
# Each BINARY is a copy of target/release/deps/step_parts-* of one tree
# (`cargo bench --bench step_parts --no-run` prints its path). A run folder
# is opened unchanged and stepped in memory; a scene is packed from step 0.
# A build older than the warm-up argument (before 2c5ded8) needs the bench
# file of this tree copied into its tree before it is built.
set -euo pipefail
[ $# -ge 5 ] || { sed -n 2,14p "$0"; exit 2; }
rounds=$1 steps=$2 threads=$3 target=$4
shift 4
out=$(mktemp)
for _ in $(seq "$rounds"); do
    for pair in "$@"; do
        name=${pair%%=*} bin=${pair#*=}
        o=$("$bin" "$target" "$threads" "$steps" "${WARMUP:-0}" 2>&1) || {
            echo "$name ($bin) failed:" >&2
            echo "$o" >&2
            exit 1
        }
        ns=$(echo "$o" | awk '$1 == "phases" {print $6}')
        cpu=$(echo "$o" | awk '$1 == "cpu" {print $2}')
        echo "$name $ns $cpu" | tee -a "$out"
    done
done
python3 - "$out" <<'P'
import collections, statistics, sys
runs = collections.defaultdict(list)
for line in open(sys.argv[1]):
    name, ns, cpu = line.split()
    runs[name].append((float(ns), float(cpu)))
for name, v in runs.items():
    print(f"{name}: median {statistics.median(n for n, _ in v):.1f} ns/trial in the phases, "
          f"median CPU {statistics.median(c for _, c in v):.3f} s ({len(v)} runs)")
P
rm -f "$out"
