#!/usr/bin/env bash
# The figures of runs/distributed/README.md, from the repository root:
#
#   runs/distributed/measure.sh speed   BEFORE PLAIN MPI [ROUNDS] [STEPS]
#   runs/distributed/measure.sh memory  MPI
#   runs/distributed/measure.sh shallow MPI [ROUNDS] [STEPS]
#   runs/distributed/measure.sh cuts    MPI SCENE [ROUNDS] [STEPS]
#
# speed: rounds of the scaling scene (runs/scaling/scene.toml, STEPS steps)
# alternating the plain build before the change (BEFORE), the plain build
# (PLAIN), the MPI build in one process, each at 1 process x 2 threads, and
# the MPI build at 2 ranks x 1 thread; per run its wall time (the JSON's
# wall_seconds: the session, without mpirun's start), its elapsed time and
# peak RSS per process (GNU time), and for the ranks their MPI traffic
# (VOXPACK_MPI_REPORT=1). Every run's box.bits and particles.bin are
# compared with the first's.
# Every run checkpoints every CHECKPOINT steps (default 500), so that the
# ranks' layout follows the forming bed (it is re-laid at checkpoints).
# PLAIN the same file as BEFORE skips the plain build's runs.
# memory: big_box.toml on 1, 2 and 4 ranks, each rank's memory.
# shallow: the wide shallow bed runs/scaling/shallow.toml (STEPS steps,
# default 1500), the MPI build at 1 x 2 and at 2 ranks x 1, alternately,
# with each rank's traffic and sweeping time.
# cuts: SCENE (STEPS steps, default 1000) on the MPI build at 1 process x
# 2 threads, at 2 ranks x 1 cut in y (VOXPACK_MPI_GRID=2x1) and at 2 ranks
# x 1 cut in z (1x2), alternately, with each rank's traffic, sweeping time
# and rows and layers, and the bits compared with the first run's.
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
# Waiting ranks yield the core: on a machine shared with other work a rank
# spinning in MPI keeps the one it waits for from running (3x slower here).
export OMPI_MCA_mpi_yield_when_idle=${OMPI_MCA_mpi_yield_when_idle:-1}
OUT=${OUT:-target/distributed-measure}
CK=(--checkpoint-steps "${CHECKPOINT:-500}")
mkdir -p "$OUT"
wall() { python3 -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["wall_seconds"], 3))' "$1"; }
same() { cmp -s "$OUT/first/box.bits" "$1/box.bits" && cmp -s "$OUT/first/particles.bin" "$1/particles.bin" && echo same || echo DIFFERENT; }

case "$1" in
speed)
    BEFORE=$2 PLAIN=$3 MPI=$4 ROUNDS=${5:-3} STEPS=${6:-2000}
    SCENE=runs/scaling/scene.toml
    rm -rf "$OUT/first"
    "$PLAIN" run $SCENE --out "$OUT/first" --max-steps "$STEPS" --threads 2 --quiet "${CK[@]}"
    echo "round | build | ranks x threads | wall s (session) | elapsed s | peak RSS per process (KiB) | bits | MPI traffic"
    for round in $(seq "$ROUNDS"); do
        for kind in before plain mpi1 mpi2; do
            [ $kind = plain ] && [ "$PLAIN" -ef "$BEFORE" ] && continue
            d=$OUT/$kind
            rm -rf "$d"
            case $kind in
            before | plain | mpi1)
                bin=$BEFORE; [ $kind = plain ] && bin=$PLAIN; [ $kind = mpi1 ] && bin=$MPI
                /usr/bin/time -f "%e %M" -o "$OUT/time" "$bin" run $SCENE --out "$d" \
                    --max-steps "$STEPS" --threads 2 --json "${CK[@]}" >"$OUT/json"
                read -r el rss <"$OUT/time"
                echo "$round | $kind | 1 x 2 | $(wall "$OUT/json") | $el | $rss | $(same "$d") |"
                ;;
            mpi2)
                VOXPACK_MPI_REPORT=1 /usr/bin/time -f "%e" -o "$OUT/time" \
                    mpirun --bind-to none -np 2 /usr/bin/time -f "rank-rss %M" \
                    "$MPI" run $SCENE --out "$d" --max-steps "$STEPS" --threads 1 --json "${CK[@]}" \
                    >"$OUT/json" 2>"$OUT/err"
                rss=$(grep rank-rss "$OUT/err" | awk '{print $2}' | paste -sd/)
                traffic=$(grep '^rank ' "$OUT/err" | sed 's/; VmHWM.*//' | sort | paste -sd' ')
                echo "$round | mpi | 2 x 1 | $(wall "$OUT/json") | $(cat "$OUT/time") | $rss | $(same "$d") | $traffic"
                ;;
            esac
        done
    done
    ;;
shallow)
    MPI=$2 ROUNDS=${3:-3} STEPS=${4:-1500}
    SCENE=runs/scaling/shallow.toml
    rm -rf "$OUT/first"
    "$MPI" run $SCENE --out "$OUT/first" --max-steps "$STEPS" --threads 2 --quiet "${CK[@]}"
    echo "round | ranks x threads | wall s (session) | peak RSS per process (KiB) | bits | MPI traffic"
    for round in $(seq "$ROUNDS"); do
        d=$OUT/shallow1
        rm -rf "$d"
        /usr/bin/time -f "%M" -o "$OUT/time" "$MPI" run $SCENE --out "$d" \
            --max-steps "$STEPS" --threads 2 --json "${CK[@]}" >"$OUT/json"
        echo "$round | 1 x 2 | $(wall "$OUT/json") | $(cat "$OUT/time") | $(same "$d") |"
        d=$OUT/shallow2
        rm -rf "$d"
        VOXPACK_MPI_REPORT=1 mpirun --bind-to none -np 2 /usr/bin/time -f "rank-rss %M" \
            "$MPI" run $SCENE --out "$d" --max-steps "$STEPS" --threads 1 --json "${CK[@]}" \
            >"$OUT/json" 2>"$OUT/err"
        rss=$(grep rank-rss "$OUT/err" | awk '{print $2}' | paste -sd/)
        traffic=$(grep '^rank ' "$OUT/err" | sed 's/; VmHWM.*//' | sort | paste -sd' ')
        echo "$round | 2 x 1 | $(wall "$OUT/json") | $rss | $(same "$d") | $traffic"
    done
    ;;
cuts)
    MPI=$2 SCENE=$3 ROUNDS=${4:-3} STEPS=${5:-1000}
    rm -rf "$OUT/first"
    "$MPI" run "$SCENE" --out "$OUT/first" --max-steps "$STEPS" --threads 2 --quiet "${CK[@]}"
    echo "round | ranks x threads | grid (y x z) | wall s (session) | peak RSS per process (KiB) | bits | per rank: rows, layers, traffic, time"
    for round in $(seq "$ROUNDS"); do
        d=$OUT/cuts1
        rm -rf "$d"
        /usr/bin/time -f "%M" -o "$OUT/time" "$MPI" run "$SCENE" --out "$d" \
            --max-steps "$STEPS" --threads 2 --json "${CK[@]}" >"$OUT/json"
        echo "$round | 1 x 2 | - | $(wall "$OUT/json") | $(cat "$OUT/time") | $(same "$d") |"
        for grid in 2x1 1x2; do
            d=$OUT/cuts$grid
            rm -rf "$d"
            VOXPACK_MPI_GRID=$grid VOXPACK_MPI_REPORT=1 mpirun --bind-to none -np 2 \
                /usr/bin/time -f "rank-rss %M" "$MPI" run "$SCENE" --out "$d" \
                --max-steps "$STEPS" --threads 1 --json "${CK[@]}" >"$OUT/json" 2>"$OUT/err"
            rss=$(grep rank-rss "$OUT/err" | awk '{print $2}' | paste -sd/)
            traffic=$(grep '^rank ' "$OUT/err" | sed 's/; VmHWM.*//' | sort | paste -sd' ')
            echo "$round | 2 x 1 | $grid | $(wall "$OUT/json") | $rss | $(same "$d") | $traffic"
        done
    done
    ;;
memory)
    MPI=$2
    for ranks in 1 2 4; do
        rm -rf "$OUT/big$ranks"
        VOXPACK_MPI_REPORT=1 mpirun --oversubscribe --bind-to none -np "$ranks" \
            /usr/bin/time -f "rank-rss %M" "$MPI" run runs/distributed/big_box.toml \
            --out "$OUT/big$ranks" --threads 1 --quiet 2>"$OUT/err" || { cat "$OUT/err"; exit 1; }
        echo "== $ranks rank(s)"
        grep -E '^rank |rank-rss' "$OUT/err" | sort
    done
    cmp "$OUT/big1/box.bits" "$OUT/big2/box.bits" && cmp "$OUT/big1/box.bits" "$OUT/big4/box.bits" && echo "box.bits the same on 1, 2, 4 ranks"
    ;;
esac
