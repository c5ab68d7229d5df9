//! Turning particles: rotated maps that neither erode nor grow, turns that
//! never drift or leave their limits, and packings with rotation that keep
//! the re-draw invariant.

use crate::common::*;
use voxpack::ShapeSpec;
use voxpack::orient::Lattice;
use voxpack::sprite::Sprite;

/// Counts and connectivity of a shape at every orientation of a 30° lattice
/// (1,728 orientations), against its reference map.
fn check_every_orientation(spec: ShapeSpec, tolerance: f64, faces_connected: bool) {
    let lat = Lattice::new(30).unwrap();
    let reference = spec.voxelise().count() as f64;
    for index in lat.all() {
        let map = spec.voxelise_rotated(&lat.matrix(index)).map;
        let ratio = map.count() as f64 / reference;
        assert!(
            (ratio - 1.0).abs() <= tolerance,
            "{spec:?} at {:?}: {} voxels against {reference}",
            lat.degrees(index),
            map.count()
        );
        assert!(
            map.is_connected(false),
            "{spec:?} at {:?} falls apart",
            lat.degrees(index)
        );
        if faces_connected {
            assert!(
                map.is_connected(true),
                "{spec:?} at {:?} is not face-connected",
                lat.degrees(index)
            );
        }
    }
}

#[test]
fn a_2x2x60_needle_keeps_its_volume_within_10_percent_and_stays_face_connected() {
    check_every_orientation(
        ShapeSpec::Cuboid {
            size: [2.0, 2.0, 60.0],
        },
        0.10,
        true,
    );
}

#[test]
fn a_60x60x2_platelet_keeps_its_volume_within_1_percent() {
    check_every_orientation(
        ShapeSpec::Cuboid {
            size: [60.0, 60.0, 2.0],
        },
        0.01,
        true,
    );
}

#[test]
fn a_20_to_1_ellipsoid_two_voxels_thick_stays_in_one_piece() {
    // Its reference map is itself 34 % above the ideal volume (112 voxels
    // against 83.8): turned maps lie between 0.88 and 1.34 of the ideal
    // volume, so within 35 % of the reference; face-connectivity is lost at
    // oblique angles, touching-voxel connectivity never.
    let spec = ShapeSpec::Ellipsoid {
        size: [40.0, 2.0, 2.0],
    };
    check_every_orientation(spec.clone(), 0.35, false);
    let ideal = std::f64::consts::PI / 6.0 * 40.0 * 2.0 * 2.0;
    let lat = Lattice::new(30).unwrap();
    for index in lat.all() {
        let n = spec.voxelise_rotated(&lat.matrix(index)).map.count() as f64;
        assert!(
            (0.85..=1.36).contains(&(n / ideal)),
            "{n} voxels at {:?}",
            lat.degrees(index)
        );
    }
}

#[test]
fn a_moderate_ellipsoid_keeps_its_volume_within_3_percent() {
    check_every_orientation(
        ShapeSpec::Ellipsoid {
            size: [16.0, 8.0, 8.0],
        },
        0.03,
        true,
    );
}

#[test]
fn a_one_voxel_thick_shape_may_not_turn_and_the_error_says_why() {
    for shape in [
        Species::cuboid([30, 30, 1]),
        Species::shape("ellipsoid").set("size", vec![20, 1, 1]),
    ] {
        let still = shape.count(1);
        let scene_of = |s: Species| {
            SceneBuilder::new(0)
                .unset("seed")
                .box_size(64, 64, 64)
                .species(s)
                .toml()
        };
        let text = scene_of(still.clone().rotation("step", 15));
        let err = scene_error(&text);
        assert!(
            matches!(&err, Error::SceneValue { key, .. } if key == "species[0].rotation"),
            "{err:?}"
        );
        let err = err.to_string();
        assert!(err.contains("species[0].rotation"), "{err}");
        assert!(err.contains("at least 2"), "{err}");
        // Without rotation it packs as it is.
        scene(&scene_of(still));
    }
}

// Rebound 1: no drift, so the needle wanders and turns freely rather than
// lying on the floor, where most turns would dig into it.
const NEEDLE: &str = r#"
seed = 3
rebound = 1.0
[box]
nx = 40
ny = 40
nz = 40
[stop]
max_steps = 1000000
settle_window = 1000000
[[species]]
shape = "cuboid"
size = [2, 3, 12]
count = 1
[species.rotation]
step = 15
max_deviation = [30, 45, 180]
max_change = 15
initial = "random"
"#;

#[test]
fn a_million_turns_never_drift_nor_leave_the_limits() {
    let scene = scene(NEEDLE);
    let spec = scene.class(0).shape.clone();
    let mut engine = engine_of(scene);
    let rule = *engine.catalog().rule(0).unwrap();
    let mut initial = None;
    let mut turns = 0u64;
    let mut last = 0;
    engine.run(|e| {
        let p = e.particles()[0];
        let start = *initial.get_or_insert(p.orient);
        assert!(
            rule.within_limits(p.orient, start),
            "step {}: {:?}",
            e.step(),
            rule.lattice.difference(start, p.orient)
        );
        turns += (p.orient != last) as u64;
        last = p.orient;
    });
    assert_eq!(engine.step(), 1_000_000);
    assert!(turns > 100_000, "only {turns} turns: the test tests little");
    // The box holds exactly the map of the current index, voxelised afresh
    // from the analytic shape.
    let p = engine.particles()[0];
    let fresh = Sprite::from_runs(
        &spec.runs_rotated(&rule.lattice.matrix(p.orient)),
        &engine.grid().dims(),
    );
    let mut grid = voxpack::Grid::in_memory(engine.grid().dims());
    grid.view().draw(&fresh.full, p.origin());
    assert!(grid.words() == engine.grid().words());
    assert_eq!(
        engine.grid().count_solid(),
        spec.voxelise_rotated(&rule.lattice.matrix(p.orient))
            .map
            .count()
    );
}

/// Four shapes turning in their own ways (a sphere among them), x walled.
fn mixed_turning() -> SceneBuilder {
    SceneBuilder::new(8)
        .rebound(0.2)
        .box_size(70, 60, 110)
        .x("wall")
        .insertion("per_event", 2)
        .insertion("every", 3)
        .max_steps(800)
        .species(
            Species::cuboid([12, 12, 2])
                .count(80)
                .turning(10, [40, 40, 180])
                .rotation("max_change", 10)
                .rotation("initial", "random"),
        )
        .species(
            Species::shape("ellipsoid")
                .set("size", vec![14, 5, 5])
                .count(60)
                .rotation("step", 5)
                .rotation("max_change", 10),
        )
        .species(
            Species::cylinder(4, 10)
                .count(60)
                .rotation("step", 15)
                .rotation("initial", vec![90, 0, 0]),
        )
        .species(Species::sphere(6).count(60))
}

#[test]
fn packings_with_rotation_keep_the_redraw_invariant() {
    for text in [mixed_turning().toml(), mixed_turning().x("periodic").toml()] {
        let engine = run_scene(&text);
        assert_eq!(engine.particles().len(), 260);
        assert!(
            engine
                .particles()
                .iter()
                .any(|p| p.species == 0 && p.orient != 0)
        );
        assert_redraw_invariant(&engine);
        assert_inside_walls(&engine);
        assert!(engine.catalog().stats().sprites > 10);
    }
}

#[test]
fn a_sphere_with_a_rotation_block_packs_exactly_as_without() {
    let sphere = Species::sphere(7).count(40);
    let scene = |s: Species| {
        SceneBuilder::new(2)
            .box_size(40, 40, 60)
            .max_steps(400)
            .species(s)
            .toml()
    };
    let plain = scene(sphere.clone());
    let turning = scene(sphere.rotation("step", 5).rotation("initial", "random"));
    let a = run_scene(&plain);
    let b = run_scene(&turning);
    assert!(
        b.catalog().rule(0).is_none(),
        "a sphere needs no rotation work"
    );
    assert!(a.grid().words() == b.grid().words());
    assert_eq!(a.particles(), b.particles());
}

#[test]
fn an_axisymmetric_cylinder_never_turns_about_its_axis() {
    let engine = run_scene(&mixed_turning().max_steps(300).toml());
    let rule = *engine.catalog().rule(2).unwrap();
    assert_eq!(rule.active, [true, true, false]);
    for p in engine.particles().iter().filter(|p| p.species == 2) {
        assert_eq!(rule.lattice.steps(p.orient)[2], 0);
    }
}

#[test]
fn both_ways_of_trying_a_turn_give_the_same_outcome_and_box() {
    use voxpack::bench::{try_naive_move, try_turn_move, try_turn_move_redrawing};
    use voxpack::rng::{below, stream};
    // A settled bed and a falling cloud: trials that collide early, late
    // and not at all, with walls and with wrapping.
    for (text, steps) in [
        (mixed_turning().toml(), 800),
        (mixed_turning().x("periodic").toml(), 200),
    ] {
        let mut engine = engine(&text);
        engine.set_threads(1).unwrap();
        for _ in 0..steps {
            engine.step_once();
        }
        let dims = engine.grid().dims();
        let (mut accepted, mut rejected) = (0, 0);
        let mut rng = stream(5, 0, 0);
        for (k, p) in engine.particles().iter().enumerate() {
            let Some(rule) = engine.catalog().rule(p.species) else {
                continue;
            };
            let old = engine.catalog().get(p.species, p.orient);
            for _ in 0..6 {
                let d = [0, 1, 2].map(|_| below(&mut rng, 3) as i64 - 1);
                let o = rule.draw(p.orient, p.orient, &mut rng).unwrap_or(p.orient);
                let new = engine.catalog().get(p.species, o);
                let mut boxes = [
                    engine.grid().words().to_vec(),
                    engine.grid().words().to_vec(),
                ];
                let mut ps = [*p, *p];
                let [a, b] = &mut boxes;
                let mut va = voxpack::GridView::new(dims, 0, a);
                let mut vb = voxpack::GridView::new(dims, 0, b);
                let (ra, rb) = if o == p.orient {
                    (
                        try_turn_move(&mut va, old, old, &mut ps[0], d, o),
                        try_naive_move(&mut vb, old, &mut ps[1], d),
                    )
                } else {
                    (
                        try_turn_move(&mut va, old, new, &mut ps[0], d, o),
                        try_turn_move_redrawing(&mut vb, old, new, &mut ps[1], d, o),
                    )
                };
                assert_eq!(ra, rb, "particle {k}, move {d:?}, to {o}");
                assert_eq!(ps[0], ps[1]);
                assert!(boxes[0] == boxes[1], "particle {k}: boxes differ");
                if ra { accepted += 1 } else { rejected += 1 }
            }
        }
        assert!(
            accepted > 20 && rejected > 20,
            "{accepted} accepted, {rejected} rejected"
        );
    }
}
