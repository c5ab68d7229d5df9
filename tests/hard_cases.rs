//! Hard cases that must stay stable: each asserts the re-draw invariant (no
//! overlap, nothing lost) and a property of its own.

mod common;

use common::*;
use voxpack::fsio::lock::DirLock;
use voxpack::rng::entry_stream;
use voxpack::{Engine, Grid, Setup, StopReason};

/// A scene of one or more `[[species]]` blocks in a box.
fn scene(box_: &str, extra: &str, species: &str) -> String {
    format!("seed = 9\nrebound = 0.2\n[box]\n{box_}\n{extra}\n{species}")
}

#[test]
fn one_voxel_particles() {
    let text = scene(
        "nx = 20\nny = 20\nnz = 24",
        "[insertion]\nper_event = 5\n[stop]\nmax_steps = 600",
        "[[species]]\nshape = \"cuboid\"\nsize = [1, 1, 1]\ncount = 800",
    );
    let e = run_scene(&text);
    assert_eq!(e.particles().len(), 800);
    assert_eq!(e.grid().count_solid(), 800);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn particles_almost_as_wide_as_the_box() {
    // 38 of 40 voxels between walls: two x positions to move between.
    let text = scene(
        "nx = 40\nny = 41\nnz = 30\nx = \"wall\"\ny = \"wall\"",
        "[insertion]\nevery = 10\n[stop]\nmax_steps = 500",
        "[[species]]\nshape = \"cuboid\"\nsize = [38, 39, 2]\ncount = 6",
    );
    let e = run_scene(&text);
    assert_eq!(e.particles().len(), 6);
    assert!(
        e.particles().iter().any(|p| p.pos[2] == 0),
        "nothing reached the floor"
    );
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn a_size_ratio_of_1_to_20_in_one_bed() {
    let text = scene(
        "nx = 90\nny = 90\nnz = 120",
        "[insertion]\nper_event = 4\n[stop]\nmax_steps = 900",
        "[[species]]\nshape = \"sphere\"\ndiameter = 2\ncount = 600\n\
         [[species]]\nshape = \"sphere\"\ndiameter = 40\ncount = 6",
    );
    let e = run_scene(&text);
    assert_eq!(e.particles().len(), 606);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn needles_and_platelets_turning_over_a_long_run_keep_their_limits() {
    let text = scene(
        "nx = 60\nny = 60\nnz = 70",
        "[insertion]\nper_event = 2\nevery = 5\n[stop]\nmax_steps = 6000\nsettle_window = 1000000",
        "[[species]]\nshape = \"cuboid\"\nsize = [2, 2, 20]\ncount = 25\n\
         [species.rotation]\nstep = 15\nmax_deviation = [45, 30, 180]\nmax_change = 15\ninitial = \"random\"\n\
         [[species]]\nshape = \"cuboid\"\nsize = [16, 16, 2]\ncount = 25\n\
         [species.rotation]\nstep = 10\nmax_deviation = [20, 20, 180]\nmax_change = 10",
    );
    let mut e = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
    let seed = e.scene().seed;
    e.run(|e| {
        if e.step() % 100 == 0 {
            for p in e.particles() {
                let rule = e.catalog().rule(p.species).unwrap();
                let initial = rule.initial_orientation(&mut entry_stream(seed, p.id));
                assert!(
                    rule.within_limits(p.orient, initial),
                    "particle {} at step {}",
                    p.id,
                    e.step()
                );
            }
        }
    });
    assert_eq!(e.step(), 6000);
    assert!(e.catalog().stats().built > 20);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn prime_sides_and_rows_that_are_not_whole_words() {
    for boundaries in ["", "x = \"wall\"\ny = \"wall\""] {
        let text = scene(
            &format!("nx = 67\nny = 53\nnz = 71\n{boundaries}"),
            "[insertion]\nper_event = 3\n[stop]\nmax_steps = 500",
            "[[species]]\nshape = \"ellipsoid\"\nsize = [9, 7, 5]\ncount = 150",
        );
        let e = run_scene(&text);
        assert_eq!(e.particles().len(), 150);
        assert_redraw_invariant(&e);
        assert_inside_walls(&e);
    }
}

#[test]
fn particles_straddle_both_periodic_edges_at_once() {
    let text = scene(
        "nx = 37\nny = 29\nnz = 40",
        "[insertion]\nper_event = 2\n[stop]\nmax_steps = 400",
        "[[species]]\nshape = \"cuboid\"\nsize = [12, 10, 4]\ncount = 60",
    );
    let e = run_scene(&text);
    let d = e.grid().dims();
    let straddling = e
        .particles()
        .iter()
        .filter(|p| {
            let s = e.sprite(p);
            p.pos[0] as i64 + s.full.hi[0] > d.nx as i64
                && p.pos[1] as i64 + s.full.hi[1] > d.ny as i64
        })
        .count();
    assert!(
        straddling > 0,
        "no particle straddles both edges: the test tests nothing"
    );
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn a_box_that_fills_to_the_top_stops_with_box_full() {
    let text = scene(
        "nx = 24\nny = 24\nnz = 30",
        "[insertion]\nper_event = 4\ngive_up_after = 50",
        "[[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 2000",
    );
    let e = run_scene(&text);
    match e.stop_reason() {
        Some(StopReason::BoxFull { placed, total }) => {
            assert_eq!(total, 2000);
            assert!(placed < 2000 && placed == e.particles().len() as u64);
            let msg = StopReason::BoxFull { placed, total }.to_string();
            assert_eq!(msg, format!("box full after {placed} of 2000 particles"));
        }
        other => panic!("expected a full box, got {other:?}"),
    }
    assert!(e.step() < 20_000, "took {} steps to notice", e.step());
    assert_redraw_invariant(&e);
}

#[test]
fn rebound_0_never_moves_up_and_rebound_1_stays_valid() {
    let text = |rebound: &str| {
        scene(
            "nx = 40\nny = 40\nnz = 50",
            "[insertion]\nper_event = 2\n[stop]\nmax_steps = 600",
            "[[species]]\nshape = \"sphere\"\ndiameter = 7\ncount = 80",
        )
        .replace("rebound = 0.2", &format!("rebound = {rebound}"))
    };
    let mut e = Engine::in_memory(Setup::parse(&text("0.0")).unwrap()).unwrap();
    let mut heights: Vec<i32> = Vec::new();
    e.run(|e| {
        heights.resize(e.particles().len(), i32::MAX);
        for p in e.particles() {
            let h = &mut heights[p.id as usize];
            assert!(
                p.pos[2] <= *h,
                "particle {} rose at step {}",
                p.id,
                e.step()
            );
            *h = p.pos[2];
        }
    });
    assert_redraw_invariant(&e);
    let up = run_scene(&text("1.0"));
    assert_redraw_invariant(&up);
    assert_inside_walls(&up);
}

#[test]
fn a_million_steps_of_a_small_scene_stay_in_the_box() {
    let text = scene(
        "nx = 16\nny = 16\nnz = 16",
        "[stop]\nmax_steps = 1000000\nsettle_window = 1000000",
        "[[species]]\nshape = \"cuboid\"\nsize = [4, 3, 2]\ncount = 4\n\
         [species.rotation]\nstep = 30\nmax_deviation = [60, 30, 90]\nmax_change = 30\ninitial = \"random\"",
    )
    .replace("rebound = 0.2", "rebound = 0.9");
    let mut e = Engine::in_memory(Setup::parse(&text).unwrap()).unwrap();
    let seed = e.scene().seed;
    e.run(|e| {
        if e.step() % 1000 == 0 {
            for p in e.particles() {
                let rule = e.catalog().rule(p.species).unwrap();
                assert!(rule.within_limits(
                    p.orient,
                    rule.initial_orientation(&mut entry_stream(seed, p.id))
                ));
            }
            assert_inside_walls(e);
        }
    });
    assert_eq!(e.step(), 1_000_000);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn a_box_of_more_than_2_to_the_32_voxels_packs_correctly() {
    // 2048 × 2048 × 1060 = 4.4 × 10^9 voxels in a sparse mapped file (556
    // MB of address space; only the pages touched take disk).
    // Rebound 1: no drift, so the spheres stay near the top, where voxel
    // indices pass 2^32 (layer 1024 starts at 1024 · 2048² = 2^32).
    let text = scene(
        "nx = 2048\nny = 2048\nnz = 1060",
        "[insertion]\nper_event = 10\n[stop]\nmax_steps = 300",
        "[[species]]\nshape = \"sphere\"\ndiameter = 9\ncount = 40",
    )
    .replace("rebound = 0.2", "rebound = 1.0");
    let scene = Setup::parse(&text).unwrap();
    let dims = scene.dims();
    assert!(dims.voxels() > 1 << 32);
    let dir = tempfile::tempdir().unwrap();
    let lock = DirLock::exclusive(dir.path()).unwrap();
    let grid = Grid::create_sparse(dims, &dir.path().join("box.bits"), &lock).unwrap();
    let mut e = Engine::new(scene, grid).unwrap();
    e.run(|_| {});
    assert_eq!(e.particles().len(), 40);
    // Every voxel of every particle is set, and nothing else is.
    let mut expected = 0;
    for p in e.particles() {
        let s = e.sprite(p);
        expected += s.voxels;
        for seg in &s.full.segs {
            for b in 0..64 {
                if seg.bits >> b & 1 == 1 {
                    let x = (p.pos[0] as i64 + seg.x as i64 + b).rem_euclid(2048) as u32;
                    let y = (p.pos[1] as i64 + seg.dy as i64).rem_euclid(2048) as u32;
                    let z = (p.pos[2] as i64 + seg.dz as i64) as u32;
                    assert!(
                        e.grid().get(x, y, z),
                        "particle {} voxel ({x},{y},{z})",
                        p.id
                    );
                }
            }
        }
    }
    let beyond = e
        .particles()
        .iter()
        .filter(|p| p.pos[2] as i64 + e.sprite(p).full.hi[2] > 1024)
        .count();
    assert!(
        beyond > 0,
        "no particle has voxels beyond index 2^32: the test tests nothing"
    );
    assert_eq!(e.grid().count_solid(), expected);
}
