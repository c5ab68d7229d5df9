#!/usr/bin/env bash
# Accuracy and its cost in time (issue #7): builds voxpack, packs every scene
# of the study with the CLI on one thread, and regenerates every table (in
# README.md beside this file, between the <!-- table:NAME --> markers), CSV
# file and plot. See README.md for what is measured.
#
# Usage, from the repository root (or anywhere):
#   runs/accuracy/study.sh              the full study (about 10 minutes on one core)
#   runs/accuracy/study.sh --quick      a small setting (few particles, one seed) that
#                                       writes only into out/accuracy-quick/, to try it out
#   runs/accuracy/study.sh --analyse    tables and plots again from results/, no runs
# Needs python3 with numpy and matplotlib (`pip install matplotlib`).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
cd "$root"
if [[ "${1:-}" != "--analyse" ]]; then
    cargo build --release --quiet
fi
exec python3 "$here/study.py" "$@"
