//! The pictures of a run folder as a user gets them: `--figures` on `run`
//! and `stats` writes PNG, SVG or both; every SVG is well-formed XML of
//! the PNG's size, holding the title and the axis titles in the scene's
//! unit, the image of cells, the walls and the container; no chart
//! without data.

use crate::common::{run_quiet, s, tempdir, voxpack, write_file};
use std::path::Path;

const SCENE: &str = r#"
seed = 4
[box]
nx = 40
ny = 40
nz = 50
x = "wall"
y = "wall"
voxel_size = 2.5
unit = "um"
[container]
shape = "cylinder"
diameter = 34
[stop]
max_steps = 300
[[species]]
name = "plates"
shape = "cuboid"
size = [8, 8, 2]
count = 25
[species.rotation]
step = 10
[[species]]
name = "beads"
shape = "sphere"
diameter = 5
count = 30
"#;

const PICTURES: [&str; 8] = [
    "slice_xz",
    "slice_xz_species",
    "slice_xy",
    "slice_xy_species",
    "heightmap",
    "profile",
    "coordination",
    "orientation",
];

fn files_ending(dir: &Path, ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(ext))
        .collect();
    v.sort();
    v
}

/// The texts of the `<text>` elements of `doc`.
fn texts(doc: &roxmltree::Document) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect()
}

#[test]
fn svg_pictures_are_well_formed_in_the_unit_with_walls_and_container() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "scene.toml", SCENE);
    let out = dir.path().join("out");
    run_quiet(&scene, &out, &["--figures", "svg", "-j1"]);
    let mut expected: Vec<String> = PICTURES.iter().map(|p| format!("{p}.svg")).collect();
    expected.sort();
    assert_eq!(files_ending(&out, ".svg"), expected);
    assert!(files_ending(&out, ".png").is_empty());

    for p in PICTURES {
        let text = std::fs::read_to_string(out.join(format!("{p}.svg"))).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{p}: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "svg", "{p}");
        assert_eq!(
            root.tag_name().namespace(),
            Some("http://www.w3.org/2000/svg")
        );
        let w: u32 = root.attribute("width").unwrap().parse().unwrap();
        let h: u32 = root.attribute("height").unwrap().parse().unwrap();
        assert!(w >= 1200 && h >= 700, "{p}: {w} x {h}");
        let words = texts(&doc);
        // A title, and tick labels on both axes.
        assert!(words.len() > 8, "{p}: {words:?}");
        assert!(words.iter().any(|t| t.contains("0")), "{p}");
    }

    let slice = std::fs::read_to_string(out.join("slice_xz_species.svg")).unwrap();
    let doc = roxmltree::Document::parse(&slice).unwrap();
    let words = texts(&doc);
    // Axis titles in the unit, the slice's place in it and in voxels.
    assert!(words.contains(&"x (um)".to_string()), "{words:?}");
    assert!(words.contains(&"z (um, up)".to_string()), "{words:?}");
    assert!(
        words
            .iter()
            .any(|t| t.starts_with("Vertical slice at y = 51.25 um (voxel 20)")),
        "{words:?}"
    );
    for name in [
        "plates",
        "beads",
        "void",
        "fixed (container, base)",
        "walls, floor",
    ] {
        assert!(words.contains(&name.to_string()), "{name}: {words:?}");
    }
    // The image: one group of cell paths, the container's fixed voxels
    // among them in grey; the walls and the floor as light bars.
    let cells = doc
        .descendants()
        .find(|n| n.has_tag_name("g"))
        .expect("a group of cells");
    assert!(cells.attribute("transform").unwrap().contains("scale("));
    let fills: Vec<&str> = cells
        .children()
        .filter(|n| n.has_tag_name("path"))
        .filter_map(|n| n.attribute("fill"))
        .collect();
    for colour in ["#808080", "#000000"] {
        assert!(fills.contains(&colour), "{colour}: {fills:?}");
    }
    let wall_bars = doc
        .descendants()
        .filter(|n| n.has_tag_name("rect") && n.attribute("fill") == Some("#e1e1e1"))
        .count();
    // Left, right and bottom bars, and the legend's swatch.
    assert_eq!(wall_bars, 4);

    // The profile's axis in the unit, and its lines as paths.
    let profile = std::fs::read_to_string(out.join("profile.svg")).unwrap();
    let doc = roxmltree::Document::parse(&profile).unwrap();
    assert!(
        texts(&doc).iter().any(|t| t.contains("(um")),
        "{:?}",
        texts(&doc)
    );
    assert!(
        doc.descendants()
            .any(|n| n.has_tag_name("path") && n.attribute("stroke").is_some())
    );

    // `stats` writes PNG only when asked, both by default.
    let o = voxpack(&["stats", s(&out), "--figures", "png"]);
    assert!(o.status.success(), "{o:?}");
    let mut pngs: Vec<String> = PICTURES.iter().map(|p| format!("{p}.png")).collect();
    pngs.sort();
    assert_eq!(files_ending(&out, ".png"), pngs);
}

#[test]
fn spheres_alone_get_no_orientation_chart() {
    let dir = tempdir();
    let text = SCENE.split("[[species]]").next().unwrap().to_string()
        + "[[species]]\nname = \"beads\"\nshape = \"sphere\"\ndiameter = 5\ncount = 20\n";
    let scene = write_file(dir.path(), "scene.toml", text);
    let out = dir.path().join("out");
    run_quiet(&scene, &out, &["-j1"]);
    // Both formats by default; the orientation table says why there is no
    // chart.
    assert!(out.join("profile.png").is_file() && out.join("profile.svg").is_file());
    assert!(!out.join("orientation.png").exists() && !out.join("orientation.svg").exists());
    assert!(out.join("orientation.csv").is_file());
}
