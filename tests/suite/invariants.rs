//! End-to-end invariants of packing runs: nothing overlaps, nothing is lost,
//! the shell move equals the naive move, runs repeat exactly.

use crate::common::*;
use voxpack::Particle;
use voxpack::bench::{try_naive_move, try_shell_move};
use voxpack::engine::redraw;
use voxpack::rng::{below, stream};

#[test]
fn every_example_scene_keeps_the_redraw_invariant() {
    let dir = repo("runs/examples");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let mut scene = raw_scene(&path);
        // Long enough for every species to enter and pile up, short enough
        // for a test.
        scene.stop.max_steps = 400;
        let mut engine = engine_of(Setup::new(scene).unwrap());
        engine.run(|_| {});
        assert!(engine.particles().len() > 50, "{}", path.display());
        assert_redraw_invariant(&engine);
        assert_inside_walls(&engine);
        seen += 1;
    }
    assert!(seen >= 3, "expected the three example scenes, found {seen}");
}

/// Four shapes, x walled and y periodic.
fn mixed_walls() -> SceneBuilder {
    SceneBuilder::new(11)
        .rebound(0.3)
        .box_size(70, 45, 60)
        .x("wall")
        .y("periodic")
        .insertion("per_event", 3)
        .insertion("every", 2)
        .max_steps(500)
        .species(Species::sphere(9).count(60))
        .species(Species::cuboid([11, 4, 3]).count(60))
        .species(
            Species::shape("ellipsoid")
                .set("size", vec![7.5, 12.0, 5.0])
                .count(40),
        )
        .species(Species::cylinder(6, 9).count(40))
}

#[test]
fn shell_move_equals_naive_move_on_random_states() {
    for text in [mixed_walls().toml(), mixed_walls().x("periodic").toml()] {
        let engine = run_scene(&text);
        let dims = engine.grid().dims();
        let catalog = engine.catalog();
        let mut shell_grid = Grid::in_memory(dims);
        shell_grid
            .words_mut()
            .copy_from_slice(engine.grid().words());
        let mut naive_grid = Grid::in_memory(dims);
        naive_grid
            .words_mut()
            .copy_from_slice(engine.grid().words());
        let mut shell: Vec<Particle> = engine.particles().to_vec();
        let mut naive = shell.clone();
        let mut rng = stream(99, 0, 0);
        let mut accepted = 0;
        for t in 0..20_000 {
            let i = below(&mut rng, shell.len() as u64) as usize;
            let d = loop {
                let d = [0, 1, 2].map(|_| below(&mut rng, 3) as i64 - 1);
                if d != [0, 0, 0] {
                    break d;
                }
            };
            let sprite = catalog.get(shell[i].species, 0);
            let a = try_shell_move(&mut shell_grid.view(), sprite, &mut shell[i], d);
            let b = try_naive_move(&mut naive_grid.view(), sprite, &mut naive[i], d);
            assert_eq!(a, b, "trial {t}: particle {i} move {d:?}");
            assert_eq!(shell[i], naive[i]);
            accepted += a as u32;
            if t % 1000 == 0 {
                assert!(
                    shell_grid.words() == naive_grid.words(),
                    "boxes differ after trial {t}"
                );
            }
        }
        assert!(shell_grid.words() == naive_grid.words());
        assert!(
            accepted > 1000,
            "too few accepted moves to test anything: {accepted}"
        );
        let again = redraw(dims, catalog, &shell);
        assert!(again.words() == shell_grid.words());
    }
}

#[test]
fn same_seed_repeats_and_another_seed_differs() {
    let a = run_scene(&mixed_walls().toml());
    let b = run_scene(&mixed_walls().toml());
    assert!(a.grid().words() == b.grid().words());
    assert_eq!(a.particles(), b.particles());
    assert_eq!(a.moves(), b.moves());
    let c = run_scene(&mixed_walls().set("seed", 12).toml());
    assert!(a.grid().words() != c.grid().words());
}

#[test]
fn walls_and_floor_are_never_entered() {
    let text = mixed_walls().y("wall").rebound(1.0).toml();
    let mut engine = engine(&text);
    let d = engine.grid().dims();
    let mut touched_floor = false;
    engine.run(|e| {
        for p in e.particles() {
            touched_floor |= p.pos[2] == 0;
        }
    });
    assert!(
        touched_floor,
        "no particle reached the floor: the test tests nothing"
    );
    assert_inside_walls(&engine);
    assert_redraw_invariant(&engine);
    // The padding bits beyond nx are never set.
    let pad = d.wpr * 64 - d.nx as usize;
    if pad > 0 {
        let mask = !0u64 << (64 - pad);
        for (i, w) in engine.grid().words().iter().enumerate() {
            if i % d.wpr == d.wpr - 1 {
                assert_eq!(w & mask, 0, "padding set in word {i}");
            }
        }
    }
}

#[test]
fn periodic_wrap_is_exact_at_the_edges_of_a_100_by_37_box() {
    let text = r#"
seed = 5
rebound = 0.5
[box]
nx = 100
ny = 37
nz = 20
[stop]
max_steps = 1
[[species]]
shape = "cuboid"
size = [4, 3, 2]
count = 1
"#;
    let engine = engine(text);
    let sprite = engine.catalog().get(0, 0).clone();
    let dims = engine.grid().dims();
    let mut grid = Grid::in_memory(dims);
    let mut p = Particle {
        id: 0,
        species: 0,
        orient: 0,
        pos: [98, 35, 5],
    };
    grid.view().draw(&sprite.full, p.origin());
    let expect = |grid: &Grid, p: &Particle| {
        for z in 0..dims.nz {
            for y in 0..dims.ny {
                for x in 0..dims.nx {
                    let dx = (x + dims.nx - p.pos[0] as u32) % dims.nx;
                    let dy = (y + dims.ny - p.pos[1] as u32) % dims.ny;
                    let pz = p.pos[2] as u32;
                    let inside = dx < 4 && dy < 3 && z >= pz && z < pz + 2;
                    assert_eq!(
                        grid.get(x, y, z),
                        inside,
                        "voxel ({x},{y},{z}) with origin {:?}",
                        p.pos
                    );
                }
            }
        }
    };
    expect(&grid, &p);
    // Walk across both edges and back in every direction.
    let mut rng = stream(1, 2, 3);
    for _ in 0..400 {
        let d = [
            below(&mut rng, 2) as i64 * 2 - 1,
            below(&mut rng, 2) as i64 * 2 - 1,
            below(&mut rng, 3) as i64 - 1,
        ];
        try_shell_move(&mut grid.view(), &sprite, &mut p, d);
        assert!(p.pos[0] < 100 && p.pos[1] < 37);
    }
    expect(&grid, &p);
    for start in [[99, 36, 5], [0, 0, 5], [97, 34, 5], [1, 36, 9]] {
        let mut g = Grid::in_memory(dims);
        let mut q = Particle { pos: start, ..p };
        g.view().draw(&sprite.full, q.origin());
        for d in [[1, 1, 0], [-1, -1, 1], [-1, 1, -1], [1, -1, 0], [1, 1, 1]] {
            assert!(try_shell_move(&mut g.view(), &sprite, &mut q, d));
            expect(&g, &q);
        }
    }
}

#[test]
fn periodic_runs_with_nx_not_a_multiple_of_64_keep_the_invariant() {
    let text = mixed_walls()
        .x("periodic")
        .set("box.nx", 100)
        .set("box.ny", 37)
        .toml();
    let engine = run_scene(&text);
    assert!(engine.particles().len() > 100);
    assert_redraw_invariant(&engine);
    assert_inside_walls(&engine);
}
