//! Hard cases that must stay stable: each asserts the re-draw invariant (no
//! overlap, nothing lost) and a property of its own.

use crate::common::*;
use voxpack::StopReason;
use voxpack::fsio::lock::DirLock;
use voxpack::rng::entry_stream;

/// A scene in an `nx` × `ny` × `nz` box, without species yet.
fn hard(nx: u32, ny: u32, nz: u32) -> SceneBuilder {
    SceneBuilder::new(9).rebound(0.2).box_size(nx, ny, nz)
}

#[test]
fn one_voxel_particles() {
    let text = hard(20, 20, 24)
        .insertion("per_event", 5)
        .max_steps(600)
        .species(Species::cuboid([1, 1, 1]).count(800))
        .toml();
    let e = run_scene(&text);
    assert_eq!(e.particles().len(), 800);
    assert_eq!(e.grid().count_solid(), 800);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn particles_almost_as_wide_as_the_box() {
    // 38 of 40 voxels between walls: two x positions to move between.
    let text = hard(40, 41, 30)
        .walled()
        .insertion("every", 10)
        .max_steps(500)
        .species(Species::cuboid([38, 39, 2]).count(6))
        .toml();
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
    let text = hard(90, 90, 120)
        .insertion("per_event", 4)
        .max_steps(900)
        .species(Species::sphere(2).count(600))
        .species(Species::sphere(40).count(6))
        .toml();
    let e = run_scene(&text);
    assert_eq!(e.particles().len(), 606);
    assert_redraw_invariant(&e);
    assert_inside_walls(&e);
}

#[test]
fn needles_and_platelets_turning_over_a_long_run_keep_their_limits() {
    let text = hard(60, 60, 70)
        .insertion("per_event", 2)
        .insertion("every", 5)
        .max_steps(6000)
        .stop("settle_window", 1_000_000)
        .species(
            Species::cuboid([2, 2, 20])
                .count(25)
                .turning(15, [45, 30, 180])
                .rotation("max_change", 15)
                .rotation("initial", "random"),
        )
        .species(
            Species::cuboid([16, 16, 2])
                .count(25)
                .turning(10, [20, 20, 180])
                .rotation("max_change", 10),
        )
        .toml();
    let mut e = engine(&text);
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
    let periodic = hard(67, 53, 71);
    for b in [periodic.clone(), periodic.walled()] {
        let text = b
            .insertion("per_event", 3)
            .max_steps(500)
            .species(
                Species::shape("ellipsoid")
                    .set("size", vec![9, 7, 5])
                    .count(150),
            )
            .toml();
        let e = run_scene(&text);
        assert_eq!(e.particles().len(), 150);
        assert_redraw_invariant(&e);
        assert_inside_walls(&e);
    }
}

#[test]
fn particles_straddle_both_periodic_edges_at_once() {
    let text = hard(37, 29, 40)
        .insertion("per_event", 2)
        .max_steps(400)
        .species(Species::cuboid([12, 10, 4]).count(60))
        .toml();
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
    let text = hard(24, 24, 30)
        .insertion("per_event", 4)
        .insertion("give_up_after", 50)
        .species(Species::sphere(6).count(2000))
        .toml();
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
    let text = |rebound: f64| {
        hard(40, 40, 50)
            .rebound(rebound)
            .insertion("per_event", 2)
            .max_steps(600)
            .species(Species::sphere(7).count(80))
            .toml()
    };
    let mut e = engine(&text(0.0));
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
    let up = run_scene(&text(1.0));
    assert_redraw_invariant(&up);
    assert_inside_walls(&up);
}

#[test]
fn a_million_steps_of_a_small_scene_stay_in_the_box() {
    let text = hard(16, 16, 16)
        .rebound(0.9)
        .max_steps(1_000_000)
        .stop("settle_window", 1_000_000)
        .species(
            Species::cuboid([4, 3, 2])
                .count(4)
                .turning(30, [60, 30, 90])
                .rotation("max_change", 30)
                .rotation("initial", "random"),
        )
        .toml();
    let mut e = engine(&text);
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
    let text = hard(2048, 2048, 1060)
        .rebound(1.0)
        .insertion("per_event", 10)
        .max_steps(300)
        .species(Species::sphere(9).count(40))
        .toml();
    let scene = scene(&text);
    let dims = scene.dims();
    assert!(dims.voxels() > 1 << 32);
    let dir = tempdir();
    let lock = DirLock::exclusive(dir.path()).unwrap();
    let grid = Grid::create_sparse(dims, &dir.path().join("box.bits"), &lock).unwrap();
    let mut e = engine_on(scene, grid);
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
