#!/usr/bin/env bash
# Counts the shape voxelisations of whole `voxpack run` and `voxpack check`
# commands at a given commit: builds that commit in a temporary worktree
# with a probe (a process-wide counter in ShapeSpec::runs_rotated, through
# which every voxelisation goes, printed when the command ends) and runs the
# bundled examples on one thread for 300 steps.
#   usage: runs/architecture/count_voxelisations.sh REV [CARGO_TARGET_DIR]
set -euo pipefail
rev=$1
repo=$(git rev-parse --show-toplevel)
tree=$(mktemp -d)
git -C "$repo" worktree add -q --detach "$tree" "$rev"
trap 'git -C "$repo" worktree remove --force "$tree"' EXIT
cd "$tree"
sed -i 's|^    pub fn runs_rotated(&self, r: &crate::orient::Matrix) -> Vec<Run> {$|&\n        PROBE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);|' src/shape/mod.rs
echo 'pub static PROBE: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);' >> src/shape/mod.rs
sed -i 's|^    if let Err(e) = cli::dispatch(args) {$|    let result = cli::dispatch(args);\n    eprintln!("probe: voxelisations {}", voxpack::shape::PROBE.load(std::sync::atomic::Ordering::Relaxed));\n    if let Err(e) = result {|' src/main.rs
grep -q 'PROBE.fetch_add' src/shape/mod.rs && grep -q 'probe: voxelisations' src/main.rs
CARGO_TARGET_DIR=${2:-$tree/target} cargo build --release --quiet --bin voxpack
bin=${2:-$tree/target}/release/voxpack
out=$(mktemp -d)
for s in runs/examples/spheres.toml runs/examples/mixture.toml runs/examples/stl_mixture/scene.toml runs/rotation/platelets-turning.toml; do
  n=$(echo "$s" | tr / _)
  run=$("$bin" run "$s" --out "$out/$n" -q -j1 --max-steps 300 2>&1 | sed -n 's/^probe: voxelisations //p')
  built=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['sprite_cache']['built'])" "$out/$n/summary.json" 2>/dev/null || echo "?")
  check=$("$bin" check "$s" 2>&1 >/dev/null | sed -n 's/^probe: voxelisations //p')
  echo "$s: run $run (turned sprites built: $built), check $check"
done
rm -rf "$out"
