//! The parallel sweep: identical results on any number of threads, the
//! re-draw invariant after parallel runs, slabs that really run in parallel
//! phases, and a wide shallow bed cut into strips as well.

use crate::common::*;

/// A scene deep enough for several slabs: walls in x, mixed shapes.
fn deep() -> SceneBuilder {
    SceneBuilder::new(21)
        .rebound(0.2)
        .box_size(60, 50, 160)
        .x("wall")
        .insertion("per_event", 4)
        .insertion("every", 2)
        .max_steps(900)
        .species(Species::sphere(7).count(300))
        .species(Species::cuboid([9, 5, 3]).count(200))
        .species(Species::cylinder(5, 8).count(100))
}

fn run_with(text: &str, threads: usize, slabs: Option<usize>) -> Engine {
    let mut engine = engine(text);
    engine.set_threads(threads).unwrap();
    engine.set_slab_limit(slabs);
    engine.run(|_| {});
    engine
}

/// Runs `text` on 1 thread and asserts that 2, 3 and 4 threads give the
/// same box, particles, counters and steps; returns the 1-thread run.
fn assert_same_on_any_thread_count(text: &str) -> Engine {
    let reference = run_with(text, 1, None);
    let moves = reference.moves();
    for threads in [2, 3, 4] {
        let e = run_with(text, threads, None);
        assert_eq!(e.threads(), threads);
        assert!(
            e.grid().words() == reference.grid().words(),
            "{threads} threads: boxes differ"
        );
        assert_eq!(
            e.particles(),
            reference.particles(),
            "{threads} threads: particles differ"
        );
        assert_eq!(e.moves(), moves);
        assert_eq!(e.step(), reference.step());
    }
    reference
}

#[test]
fn one_to_four_threads_give_bit_identical_results() {
    for text in [deep().toml(), deep().x("periodic").toml()] {
        let reference = assert_same_on_any_thread_count(&text);
        assert!(reference.particles().len() == 600);
        let moves = reference.moves();
        assert!(
            moves.serial * 20 < moves.trials,
            "too many serial moves: {moves:?}"
        );
    }
}

/// `deep()` with turning platelets and needles.
fn deep_turning() -> String {
    deep()
        .edit_species(1, |s| {
            s.rotation("step", 10)
                .rotation("max_change", 20)
                .rotation("initial", "random")
        })
        .edit_species(2, |s| s.turning(15, [45, 45, 0]))
        .toml()
}

#[test]
fn with_rotation_one_to_four_threads_give_bit_identical_results() {
    let reference = assert_same_on_any_thread_count(&deep_turning());
    assert!(reference.catalog().rule(1).is_some() && reference.catalog().rule(2).is_some());
    assert!(reference.particles().iter().any(|p| p.orient != 0));
    let moves = reference.moves();
    assert!(
        moves.serial * 10 < moves.trials,
        "too many serial moves: {moves:?}"
    );
    assert_redraw_invariant(&reference);
}

#[test]
fn parallel_runs_keep_the_redraw_invariant() {
    for threads in [1, 3] {
        let e = run_with(&deep().toml(), threads, None);
        assert_redraw_invariant(&e);
        assert_inside_walls(&e);
    }
}

#[test]
fn the_serial_reference_sweep_is_valid_and_counts_as_serial() {
    let serial = run_with(&deep().toml(), 2, Some(1));
    assert_redraw_invariant(&serial);
    let m = serial.moves();
    assert_eq!(m.serial, m.trials, "one slab: every move is serial");
    let parallel = run_with(&deep().toml(), 2, None);
    // Another order of moves gives another, equally valid packing.
    assert!(serial.grid().words() != parallel.grid().words());
}

/// A wide shallow bed, the shape of a coating: one slab once settled, so
/// only strips along y make its moves parallel.
fn wide_shallow() -> SceneBuilder {
    SceneBuilder::new(8)
        .rebound(0.1)
        .box_size(240, 240, 36)
        .insertion("per_event", 40)
        .insertion("every", 2)
        .max_steps(400)
        .stop("settle_window", 5000)
        .species(Species::sphere(6).count(500))
        .species(
            Species::cuboid([7, 4, 3])
                .count(100)
                .turning(15, [45, 45, 180]),
        )
}

#[test]
fn a_wide_shallow_bed_is_cut_into_strips_and_identical_on_any_thread_count() {
    for text in [wide_shallow().toml(), wide_shallow().y("wall").toml()] {
        let reference = assert_same_on_any_thread_count(&text);
        assert_eq!(reference.particles().len(), 600);
        let a = reference.available();
        // All but the first steps, with too few particles for two strips.
        assert!(a.strip_steps + 5 > a.steps, "{a:?}");
        assert!(a.jobs_per_phase() > 4.0, "{a:?}");
        // Serial: the first steps, and in a one-slab bed periodic in y the
        // particles across the seam at y = 0 (one whole-row job), about
        // a reach over ny of them.
        let moves = reference.moves();
        assert!(
            moves.serial * 20 < moves.trials,
            "too many serial moves: {moves:?}"
        );
        assert_redraw_invariant(&reference);
        assert_inside_walls(&reference);
    }
}

#[test]
fn a_tall_narrow_box_keeps_its_slabs() {
    // 30 rows hold no two strips of twice the reach (2 x 2 x 9 rows).
    let tall = deep().box_size(30, 30, 300).toml();
    let e = run_with(&tall, 2, None);
    let a = e.available();
    assert!(a.steps > 0 && a.strip_steps == 0, "{a:?}");
    assert!(a.jobs_per_phase() > 2.0, "{a:?}");
    assert_redraw_invariant(&e);
}
