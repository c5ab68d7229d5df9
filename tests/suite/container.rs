//! The container and the base (issue #7): fixed voxels set before the first
//! particle. A cylinder keeps every particle inside it; a base from a height
//! map or an earlier run's top keeps every particle above it; both survive
//! a resume bit for bit and keep the re-draw invariant; a run folder holds
//! its base itself; bad inputs are one-line errors; and a scene without
//! either section packs exactly as before.

use crate::common::*;
use std::ops::ControlFlow;
use voxpack::checkpoint::crc32_words;
use voxpack::fixed::BASE_FILE;
use voxpack::stats::packing::for_each_row;
use voxpack::stats::{BulkChoice, Options, Packing};

/// 90 spheres of d = 5 in a walled 40 × 40 box: the plain scene.
fn plain_scene() -> SceneBuilder {
    SceneBuilder::new(5)
        .rebound(0.2)
        .box_size(40, 40, 44)
        .walled()
        .insertion("per_event", 2)
        .insertion("every", 3)
        .max_steps(500)
        .species(Species::sphere(5).count(90))
}

/// A base from the height map `file`, beside the scene.
fn map_base(file: &str) -> SceneBuilder {
    plain_scene().base("height_map", file)
}

/// Calls `f(x, y, z)` for every voxel of every particle of `engine`.
fn each_voxel(engine: &Engine, mut f: impl FnMut(u32, u32, u32)) {
    let d = engine.grid().dims();
    for p in engine.particles() {
        let _ = for_each_row(
            d,
            &engine.sprite(p).full,
            p.origin(),
            |y, z, x0, mut bits| {
                while bits != 0 {
                    f(x0 + bits.trailing_zeros(), y, z);
                    bits &= bits - 1;
                }
                ControlFlow::Continue(())
            },
        );
    }
}

/// A hilly height map of `nx` × `ny` columns, 0 to 12, as CSV.
fn hills(nx: u32, ny: u32) -> String {
    let mut text = String::new();
    for y in 0..ny {
        let row: Vec<String> = (0..nx)
            .map(|x| {
                let h = 6.0 + 3.0 * (x as f64 / 5.0).sin() + 3.0 * (y as f64 / 7.0).cos();
                format!("{h:.2}")
            })
            .collect();
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

#[test]
fn a_cylinder_keeps_every_particle_inside_it() {
    let engine = run_scene(&plain_scene().cylinder(26).toml());
    assert_eq!(engine.particles().len(), 90, "all enter the cylinder");
    let fixed = engine.fixed().unwrap();
    let c = fixed.cylinder().unwrap();
    let mut voxels = 0;
    each_voxel(&engine, |x, y, _| {
        assert!(c.holds(x, y), "a particle voxel at ({x}, {y}) outside");
        voxels += 1;
    });
    assert!(voxels > 90 * 60);
    assert_redraw_invariant(&engine);
    assert_inside_walls(&engine);
    // Every column outside is solid from the floor to the top.
    let g = engine.grid();
    for (x, y) in [(0, 0), (39, 39), (6, 20), (20, 33)] {
        assert!(!c.holds(x, y));
        assert!((0..44).all(|z| g.get(x, y, z)), "({x}, {y})");
    }
}

#[test]
fn a_base_from_a_height_map_lies_below_every_particle() {
    let dir = tempdir();
    std::fs::write(dir.path().join("hills.csv"), hills(40, 40)).unwrap();
    let text = map_base("hills.csv").base("scale", 1.5).toml();
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(&scene_path, &text).unwrap();
    let mut engine = engine_at(&scene_path);
    engine.run(|_| {});
    let fixed = engine.fixed().unwrap();
    assert_eq!(fixed.top(0, 0), (1.5f64 * 9.0).round() as u32);
    assert!(fixed.base_max() >= 15 && fixed.tops().iter().any(|&t| t < 4));
    let mut lowest = u32::MAX;
    each_voxel(&engine, |x, y, z| {
        assert!(z >= fixed.top(x, y), "voxel ({x}, {y}, {z}) below the base");
        lowest = lowest.min(z - fixed.top(x, y));
    });
    assert_eq!(lowest, 0, "the particles rest on the base");
    assert_redraw_invariant(&engine);
    // The bulk keeps the margin above the base in each column.
    let packing = Packing::of_engine(&engine);
    let mut opts = Options::for_engine(&engine);
    opts.bulk = BulkChoice::margin(2);
    let m = voxpack::stats::measure(&packing, &opts).unwrap();
    let b = m.bed.bulk.as_ref().unwrap();
    assert_eq!(b.above_base, Some(2));
    let mut want = 0u64;
    for y in b.y[0]..b.y[1] {
        for x in b.x[0]..b.x[1] {
            want += b.z[1].saturating_sub(b.z[0].max(fixed.top(x, y) + 2)) as u64;
        }
    }
    assert_eq!(b.voxels, want);
    let base = m.bed.fixed.as_ref().unwrap().base.as_ref().unwrap();
    assert_eq!(base.max, fixed.base_max());
    assert!(base.coating_mean_thickness > 0.0);
}

#[test]
fn a_resumed_run_rebuilds_the_same_fixed_voxels() {
    let dir = tempdir();
    std::fs::write(dir.path().join("hills.csv"), hills(40, 40)).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, map_base("hills.csv").cylinder(26).toml()).unwrap();
    let (whole, part) = (dir.path().join("whole"), dir.path().join("part"));
    ok(voxpack(&["run", s(&scene), "--out", s(&whole), "--quiet"]));
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&part),
        "--quiet",
        "--max-steps",
        "210",
    ]));
    // The folder holds its own base; the original map may go.
    std::fs::remove_file(dir.path().join("hills.csv")).unwrap();
    ok(voxpack(&["resume", s(&part), "--until", "500", "--quiet"]));
    for f in ["box.bits", "particles.bin", BASE_FILE] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(part.join(f)).unwrap(),
            "{f} differs after the resume"
        );
    }
    let out = ok(voxpack(&["verify", s(&part)]));
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("fixed voxels"), "{report}");
    // The same with the box memory-mapped.
    let mapped = dir.path().join("mapped");
    let scene_copy = part.join("scene.toml");
    ok(voxpack(&[
        "run",
        s(&scene_copy),
        "--out",
        s(&mapped),
        "--quiet",
        "--backing",
        "mmap",
        "--max-steps",
        "120",
    ]));
    ok(voxpack(&[
        "resume",
        s(&mapped),
        "--until",
        "500",
        "--quiet",
    ]));
    assert!(
        std::fs::read(whole.join("box.bits")).unwrap()
            == std::fs::read(mapped.join("box.bits")).unwrap()
    );
    // A fixed voxel lost from the box is found by verify.
    let mut bits = std::fs::read(part.join("box.bits")).unwrap();
    assert_eq!(bits[0] & 1, 1, "voxel (0, 0, 0) lies outside the cylinder");
    bits[0] &= !1;
    std::fs::write(part.join("box.bits"), &bits).unwrap();
    let o = voxpack(&["verify", s(&part)]);
    assert_eq!(o.status.code(), Some(1));
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("the first at (x, y, z) = (0, 0, 0)"),
        "{report}"
    );
    bits[0] |= 1;
    std::fs::write(part.join("box.bits"), &bits).unwrap();
    // The folder's scene rebuilds exactly the fixed voxels of the original.
    let copy = load_scene(&part.join("scene.toml"));
    let fixed = copy.fixed().unwrap().clone();
    let original = engine_of(copy);
    assert_eq!(original.fixed(), Some(&fixed));
    let bits = std::fs::read(part.join("box.bits")).unwrap();
    let mut g = voxpack::Grid::in_memory(original.grid().dims());
    fixed.draw(&mut g);
    for (i, w) in g.words().iter().enumerate() {
        let file = u64::from_le_bytes(bits[8 * i..8 * i + 8].try_into().unwrap());
        assert_eq!(file & w, *w, "a fixed voxel is missing from box.bits");
    }
}

#[test]
fn a_coating_packs_onto_an_earlier_run() {
    let dir = tempdir();
    let first = dir.path().join("bed");
    let plain = dir.path().join("plain.toml");
    std::fs::write(&plain, plain_scene().toml()).unwrap();
    ok(voxpack(&["run", s(&plain), "--out", s(&first), "--quiet"]));
    let coating = plain_scene()
        .base("from_run", "bed")
        .edit_species(0, |_| Species::sphere(3).count(120))
        .set("box.nz", 50)
        .toml();
    let scene = dir.path().join("coating.toml");
    std::fs::write(&scene, coating).unwrap();
    let out = dir.path().join("coat");
    ok(voxpack(&["run", s(&scene), "--out", s(&out), "--quiet"]));
    // The base is the bed's top surface: per column its highest voxel + 1.
    let dims = load_scene(&first.join("scene.toml")).dims();
    let mut g = voxpack::Grid::in_memory(dims);
    let bits = std::fs::read(first.join("box.bits")).unwrap();
    for (w, c) in g.words_mut().iter_mut().zip(bits.chunks_exact(8)) {
        *w = u64::from_le_bytes(c.try_into().unwrap());
    }
    let top = voxpack::stats::height_map(&g);
    std::fs::remove_dir_all(&first).unwrap();
    let copy = std::fs::read_to_string(out.join("scene.toml")).unwrap();
    assert!(copy.contains("height_map = \"base.csv\""), "{copy}");
    let scene = load_scene(&out.join("scene.toml"));
    let mut engine = engine_of(scene);
    assert_eq!(engine.fixed().unwrap().tops(), &top[..]);
    engine.run(|_| {});
    each_voxel(&engine, |x, y, z| {
        assert!(z >= top[(40 * y + x) as usize]);
    });
    assert_redraw_invariant(&engine);
    ok(voxpack(&["verify", s(&out)]));
}

/// The error of loading `scene` (with `files` beside it), whose message is
/// one line.
fn load_error(scene: &str, files: &[(&str, &[u8])]) -> Error {
    let dir = tempdir();
    for (name, bytes) in files {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let e = load(&path).unwrap_err();
    assert!(!e.to_string().contains('\n'), "{e}");
    e
}

#[test]
fn bad_containers_and_bases_are_one_line_errors() {
    let map = map_base("m.csv").toml();
    let err = load_error(&map, &[]);
    assert!(is_file_error(&err, "m.csv"), "{err:?}");
    let e = err.to_string();
    assert!(e.contains("m.csv") && e.contains("No such file"), "{e}");
    let err = load_error(&map, &[("m.csv", hills(30, 40).as_bytes())]);
    assert!(is_file_error(&err, "m.csv"), "{err:?}");
    let e = err.to_string();
    assert!(
        e.contains("m.csv") && e.contains("30 x 40") && e.contains("40 x 40"),
        "{e}"
    );
    let bad = hills(40, 40).replacen("9.00", "nine", 1);
    let err = load_error(&map, &[("m.csv", bad.as_bytes())]);
    assert!(is_file_error(&err, "m.csv"), "{err:?}");
    let e = err.to_string();
    assert!(e.contains("line 1, value 1: `nine` is not a number"), "{e}");
    let bad = hills(40, 40).replacen("9.00", "-2", 1);
    let err = load_error(&map, &[("m.csv", bad.as_bytes())]);
    assert!(is_file_error(&err, "m.csv"), "{err:?}");
    let e = err.to_string();
    assert!(e.contains("-2; heights must be finite and >= 0"), "{e}");
    // A base that leaves no room above it.
    let tall = map_base("m.csv").base("scale", 4).toml();
    let err = load_error(&tall, &[("m.csv", hills(40, 40).as_bytes())]);
    assert!(
        matches!(&err, Error::SceneValue { key, .. } if key == "base"),
        "{err:?}"
    );
    let e = err.to_string();
    assert!(
        e.contains("`base`") && e.contains("box.nz must be at least"),
        "{e}"
    );
    let err = load_error(&plain_scene().base("from_run", "nowhere").toml(), &[]);
    assert!(is_file_error(&err, "scene.toml"), "{err:?}");
    let e = err.to_string();
    assert!(e.contains("nowhere") && e.contains("scene.toml"), "{e}");
    let err = load_error(&plain_scene().cylinder(41).toml(), &[]);
    assert!(
        matches!(&err, Error::SceneValue { key, .. } if key == "container.diameter"),
        "{err:?}"
    );
    let e = err.to_string();
    assert!(
        e.contains("container.diameter") && e.contains("41") && e.contains("at most 40"),
        "{e}"
    );
    let err = load_error(&plain_scene().cylinder(6).toml(), &[]);
    assert!(
        matches!(&err, Error::SceneValue { key, .. } if key == "container.diameter"),
        "{err:?}"
    );
    let e = err.to_string();
    assert!(e.contains("at least 7"), "{e}");
    // The command line says it in one line, with exit code 1.
    let dir = tempdir();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, &map).unwrap();
    let o = voxpack(&["run", s(&path), "--out", s(&dir.path().join("out"))]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!dir.path().join("out").exists(), "nothing written");
}

#[test]
fn without_either_section_the_run_is_exactly_the_reference() {
    // CRC-32 of the box of `plain_scene()`. First recorded with the build before
    // fixed voxels existed (commit 19cd53b: 2998553471); recorded again when
    // the sweep order became (z, y band, id) (commit fef7439: 4017060396),
    // and when each slab came to visit its particles by bricks of layers
    // (1870012491), and when a bed of one slab came to be cut into strips
    // along y as well (`engine/cells.rs`); each changes every result on
    // purpose. A change of the reference rule fails here.
    const PLAIN_BOX_CRC: u32 = 2_724_713_261;
    let plain = run_scene(&plain_scene().toml());
    assert!(plain.fixed().is_none());
    assert_eq!(crc32_words(plain.grid().words()), PLAIN_BOX_CRC);
    // A base of height 0 everywhere fixes nothing and changes nothing.
    let dir = tempdir();
    let zeros = vec!["0"; 40].join(",") + "\n";
    std::fs::write(dir.path().join("flat.csv"), zeros.repeat(40)).unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, map_base("flat.csv").toml()).unwrap();
    let mut flat = engine_at(&path);
    flat.run(|_| {});
    assert_eq!(flat.fixed().unwrap().voxels(), 0);
    assert!(flat.grid().words() == plain.grid().words());
    assert_eq!(flat.particles(), plain.particles());
    assert_eq!(flat.moves(), plain.moves());
}

#[test]
fn statistics_count_the_free_volume_and_pictures_show_the_fixed_voxels() {
    let dir = tempdir();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        plain_scene()
            .cylinder(26)
            .set("output.bulk_margin", 4)
            .toml(),
    )
    .unwrap();
    let out = dir.path().join("out");
    ok(voxpack(&["run", s(&scene), "--out", s(&out), "--quiet"]));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let bed = &v["bed"];
    let fixed = &bed["fixed"];
    let bits = std::fs::read(out.join("box.bits")).unwrap();
    let ones: u64 = bits.iter().map(|b| b.count_ones() as u64).sum();
    let (solid, fx, free) = (
        bed["solid_voxels"].as_u64().unwrap(),
        fixed["voxels"].as_u64().unwrap(),
        fixed["free_voxels"].as_u64().unwrap(),
    );
    assert_eq!(
        solid + fx,
        ones,
        "particle voxels are the box's less the fixed"
    );
    assert_eq!(free + fx, 40 * 40 * 44);
    assert_eq!(
        bed["box_fraction"].as_f64().unwrap(),
        solid as f64 / free as f64
    );
    assert_eq!(fixed["container"]["diameter"], 26.0);
    let columns = fixed["container"]["columns"].as_u64().unwrap();
    // The surface leaves out the ring along the wall (half a particle).
    let surface = v["surface"]["columns"].as_u64().unwrap();
    assert!(
        surface < columns && surface > columns / 2,
        "{surface} of {columns}"
    );
    assert!(fixed["particles_touching"].as_u64().unwrap() > 0);
    // The bulk region keeps the margin off the wall: a disc of radius 13 - 4.
    let bulk = &bed["bulk"];
    assert_eq!(bulk["radius"], 9.0);
    let f = bulk["fraction"].as_f64().unwrap();
    assert!((0.3..0.8).contains(&f), "{f}");
    assert!(bulk["voxels"].as_u64().unwrap() < 19 * 19 * 44);
    // The profiles count the free voxels of each layer: with one species,
    // its profile is the whole one; layers are mostly filled near the floor.
    let column = |file: &str| -> Vec<f64> {
        std::fs::read_to_string(out.join(file))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    };
    let (all, species) = (column("profile.csv"), column("profile_species.csv"));
    assert_eq!(all.len(), 44);
    for (a, b) in all.iter().zip(&species) {
        assert!((a - b).abs() < 1e-12, "{a} {b}");
    }
    assert!(
        all[2] > 0.4 && all.iter().all(|&f| (0.0..=1.0).contains(&f)),
        "{all:?}"
    );
    for png in ["slice_xz.png", "slice_xy_species.png", "heightmap.png"] {
        assert!(out.join(png).is_file(), "{png}");
    }
    // `voxpack check` describes the container.
    let o = ok(voxpack(&["check", s(&scene)]));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("container  a cylinder of diameter 26"),
        "{text}"
    );
    assert!(text.contains("fixed      "), "{text}");
    // Exports mark the fixed voxels: 255 in occupancy (1 = particle).
    let vol = dir.path().join("vol");
    ok(voxpack(&[
        "export",
        s(&out),
        "--out",
        s(&vol),
        "--format",
        "raw",
    ]));
    let raw = std::fs::read(dir.path().join("vol.raw")).unwrap();
    assert_eq!(raw.len(), 40 * 40 * 44);
    assert_eq!(raw.iter().filter(|&&b| b == 255).count() as u64, fx);
    assert_eq!(raw.iter().filter(|&&b| b == 1).count() as u64, solid);
    // Pore space: 1 where occupancy is 0; fixed voxels are solid, 0.
    let pores = dir.path().join("pores");
    ok(voxpack(&[
        "export",
        s(&out),
        "--data",
        "pores",
        "--out",
        s(&pores),
        "--format",
        "raw",
    ]));
    let pore = std::fs::read(dir.path().join("pores.raw")).unwrap();
    assert!(raw.iter().zip(&pore).all(|(&o, &p)| p == (o == 0) as u8));
    // A plain run says nothing of fixed voxels.
    let plain = dir.path().join("plain.toml");
    std::fs::write(&plain, plain_scene().toml()).unwrap();
    let out = dir.path().join("plain");
    ok(voxpack(&["run", s(&plain), "--out", s(&out), "--quiet"]));
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(
        !text.contains("fixed") && !text.contains("radius"),
        "{text}"
    );
}
