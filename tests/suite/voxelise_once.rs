//! A run voxelises each shape once per orientation it needs: once at the
//! reference orientation when the scene is set up (checks, plan and the
//! fixed sprites all use that map), and once more per turned orientation the
//! sprite cache builds. Counted on this thread, with a one-thread engine.

use voxpack::output::chart::Formats;
use voxpack::output::{RunInfo, write_results};
use voxpack::plan::Plan;
use voxpack::shape::{VoxelMap, npy, voxelisations};
use voxpack::{Engine, Setup};

#[test]
fn each_shape_is_voxelised_once_per_orientation_a_run_needs() {
    let dir = tempfile::tempdir().unwrap();
    // A file shape: a 4 x 3 x 2 block of voxels.
    let mut block = VoxelMap::empty([4, 3, 2]);
    for (x, y, z) in (0..4).flat_map(|x| (0..3).flat_map(move |y| (0..2).map(move |z| (x, y, z)))) {
        block.set(x, y, z);
    }
    npy::write(&block, &dir.path().join("block.npy")).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "seed = 4\n[box]\nnx = 40\nny = 40\nnz = 60\n[stop]\nmax_steps = 400\n\
         [[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 30\n\
         [[species]]\nshape = \"voxels\"\nfile = \"block.npy\"\ncount = 20\n\
         [[species]]\nshape = \"cuboid\"\nsize = [8, 4, 3]\ncount = 20\n\
         [species.rotation]\nstep = 30\ninitial = \"random\"\n",
    )
    .unwrap();
    let before = voxelisations();
    let setup = Setup::load(&scene).unwrap();
    assert_eq!(voxelisations() - before, 3, "one reference map per class");
    let _plan = Plan::new(&setup);
    let mut engine = Engine::in_memory(setup).unwrap();
    let stop = engine.run(|_| {});
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let info = RunInfo {
        wall_seconds: 0.0,
        stop,
        backing: "memory".into(),
        threads: 1,
        builds: Vec::new(),
    };
    write_results(&out, &engine, &info, Formats::Png).unwrap();
    let turned = engine.catalog().stats().built;
    assert!(turned > 10, "the cuboids visited {turned} orientations");
    assert_eq!(
        voxelisations() - before,
        3 + turned,
        "3 reference maps and one map per turned orientation built"
    );
}
