//! `[box] voxel_size` and `unit`: the packing is the same bit for bit with
//! or without them, and every file written for other tools carries them
//! (summary.json, a first line in each CSV, the exports' spacings, origins
//! and units); bad values are refused naming the key. The exports of the
//! run, volumes and particles, are then opened by the readers users use
//! (`tests/python/`).

use crate::common::readers::{npy_parts, read_mhd, read_nhdr, read_tiff, read_vti, read_vtk};
use crate::common::{ok, python, s, tempdir, voxpack, write_file};
use std::path::{Path, PathBuf};

const SCENE: &str = r#"
seed = 5
[box]
nx = 32
ny = 24
nz = 36
x = "wall"
UNITS
[stop]
max_steps = 300
[[species]]
name = "ball"
shape = "sphere"
diameter = 6
count = 40
[[species]]
name = "brick"
shape = "cuboid"
size = [7, 4, 3]
count = 20
[species.rotation]
step = 30
initial = "random"
"#;

/// Runs the scene with `units` (TOML lines of `[box]`) into `dir/name`.
fn run(dir: &Path, name: &str, units: &str) -> PathBuf {
    let scene = write_file(dir, &format!("{name}.toml"), SCENE.replace("UNITS", units));
    let out = dir.join(name);
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&out),
        "--quiet",
        "-j",
        "1",
    ]));
    out
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The files of `dir` whose name ends with `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with(ext))
        .collect();
    v.sort();
    v
}

#[test]
fn units_change_no_result_and_reach_every_file_written_for_other_tools() {
    let dir = tempdir();
    let plain = run(dir.path(), "plain", "");
    let um = run(dir.path(), "um", "voxel_size = 2.5\nunit = \"um\"");
    // The same packing: box, table.
    for f in ["box.bits", "particles.bin"] {
        assert!(
            std::fs::read(plain.join(f)).unwrap() == std::fs::read(um.join(f)).unwrap(),
            "{f} differs"
        );
    }
    // The folder's scene keeps the keys it was given, and only those.
    assert!(read(&um.join("scene.toml")).contains("voxel_size = 2.5"));
    assert!(!read(&plain.join("scene.toml")).contains("voxel_size"));
    // summary.json: the units and the box in them.
    let summary: serde_json::Value = serde_json::from_str(&read(&um.join("summary.json"))).unwrap();
    assert_eq!(summary["units"]["voxel_size"], 2.5);
    assert_eq!(summary["units"]["unit"], "um");
    assert_eq!(
        summary["box"]["size"],
        serde_json::json!([80.0, 60.0, 90.0])
    );
    let summary: serde_json::Value =
        serde_json::from_str(&read(&plain.join("summary.json"))).unwrap();
    assert_eq!(summary["units"]["unit"], "voxel");
    // Each CSV: one line saying what a voxel is, then the plain table.
    let tables = files(&um, ".csv");
    assert!(tables.len() >= 6, "{tables:?}");
    for t in &tables {
        let text = read(t);
        let (first, rest) = text.split_once('\n').unwrap();
        assert_eq!(
            first,
            "# 1 voxel = 2.5 um; lengths in this table are in voxels (voxpack [box] voxel_size, unit)",
            "{}",
            t.display()
        );
        let name = t.file_name().unwrap();
        assert_eq!(rest, read(&plain.join(name)), "{}", t.display());
        assert!(!rest.contains('#'));
    }
    // The exports: spacing 2.5, positions in um, the unit named.
    let export = |data: &str, formats: &str, name: &str| {
        let stem = um.join(name);
        ok(voxpack(&[
            "export",
            s(&um),
            "--data",
            data,
            "--format",
            formats,
            "--out",
            s(&stem),
        ]));
        stem
    };
    let stem = export("pores", "raw,npy,vti,vtk,tiff", "pores");
    let xyz = export("pores", "npy-xyz", "pores_xyz");
    let occ = export("occupancy", "raw", "occ");
    let with = |stem: &Path, ext: &str| PathBuf::from(format!("{}.{ext}", stem.display()));
    let nhdr = read(&with(&stem, "nhdr"));
    for line in [
        "space directions: (2.5,0,0) (0,2.5,0) (0,0,2.5)",
        "space units: \"um\" \"um\" \"um\"",
        "space origin: (1.25,1.25,1.25)",
        "# 1 voxel = 2.5 um; positions and spacings in um",
        "type: uint8",
    ] {
        assert!(nhdr.contains(&format!("{line}\n")), "{line} in\n{nhdr}");
    }
    let mhd = read(&with(&stem, "mhd"));
    for line in [
        "ElementSpacing = 2.5 2.5 2.5",
        "Offset = 1.25 1.25 1.25",
        "Comment = 1 voxel = 2.5 um; positions and spacings in um",
    ] {
        assert!(mhd.contains(&format!("{line}\n")), "{line} in\n{mhd}");
    }
    let vtk = std::fs::read(with(&stem, "vtk")).unwrap();
    let vtk = String::from_utf8_lossy(&vtk[..600]);
    assert!(vtk.contains("\nSPACING 2.5 2.5 2.5\nPOINT_DATA "), "{vtk}");
    assert!(vtk.contains("\nORIGIN 1.25 1.25 1.25\n"), "{vtk}");
    let vti = std::fs::read(with(&stem, "vti")).unwrap();
    let vti = String::from_utf8_lossy(&vti[..1200]);
    assert!(
        vti.contains("Origin=\"0 0 0\" Spacing=\"2.5 2.5 2.5\""),
        "{vti}"
    );
    assert!(vti.contains("<CellData Scalars=\"pores\">"), "{vti}");
    // Pores are the complement of occupancy (no fixed voxels here); every
    // format holds the same values.
    let occupancy = std::fs::read(with(&occ, "raw")).unwrap();
    let pores = std::fs::read(with(&stem, "raw")).unwrap();
    assert_eq!(occupancy.len(), 32 * 24 * 36);
    assert!(pores.iter().zip(&occupancy).all(|(p, o)| p ^ o == 1));
    let read_back = read_nhdr(&with(&stem, "nhdr"));
    assert_eq!(read_back.size, [32, 24, 36]);
    assert_eq!(read_mhd(&with(&stem, "mhd")), read_back);
    assert_eq!(read_vtk(&with(&stem, "vtk")), read_back);
    assert_eq!(read_vti(&with(&stem, "vti")), read_back);
    assert_eq!(read_tiff(&with(&stem, "tif")), read_back);
    // npy: bool; x-first is the same bytes in Fortran order.
    let (zyx, data) = npy_parts(&with(&stem, "npy"));
    let (fortran, same) = npy_parts(&with(&xyz, "npy"));
    assert_eq!(zyx["descr"], "|b1");
    assert_eq!(
        (zyx["fortran_order"].as_str(), zyx["shape"].as_str()),
        ("False", "(36, 24, 32)")
    );
    assert_eq!(
        (fortran["fortran_order"].as_str(), fortran["shape"].as_str()),
        ("True", "(32, 24, 36)")
    );
    assert!(data == pores && same == pores);
    // The particles in the unit: extended XYZ and a LAMMPS dump.
    ok(voxpack(&["export", s(&um), "--format", "xyz,lammps"]));
    let particles = um.join("particles");
    let xyz_text = read(&with(&particles, "xyz"));
    let mut lines = xyz_text.lines();
    assert_eq!(lines.next(), Some("60"));
    let comment = lines.next().unwrap();
    assert!(
        comment.starts_with("Lattice=\"80 0 0 0 60 0 0 0 90\" "),
        "{comment}"
    );
    assert!(
        comment.contains(" pbc=\"F T F\" ") && comment.contains(" unit=um "),
        "{comment}"
    );
    assert_eq!(lines.count(), 60);
    let dump = read(&with(&particles, "lammpstrj"));
    assert!(
        dump.starts_with(
            "ITEM: TIMESTEP\n300\nITEM: NUMBER OF ATOMS\n60\nITEM: BOX BOUNDS ff pp ff\n0 80\n0 60\n0 90\n\
             ITEM: ATOMS id type x y z quatw quati quatj quatk voxels\n"
        ),
        "{dump}"
    );
    // The readers users open them with.
    if python::has(&["numpy", "nrrd"], "NumPy and pynrrd on the exports") {
        let out = python::run("check_exports.py", &[s(&um), s(&stem), s(&xyz), s(&occ)]);
        assert!(
            out.contains("numpy ok") && out.contains("pynrrd ok"),
            "{out}"
        );
    }
    if python::has(&["tifffile", "numpy"], "tifffile on the TIFF stack") {
        let out = python::run(
            "check_tiff.py",
            &[s(&um), s(&with(&stem, "tif")), s(&with(&stem, "npy"))],
        );
        assert!(out.contains("tifffile ok"), "{out}");
    }
    if python::has(&["ase", "numpy"], "ASE on the particle files") {
        let out = python::run("check_particles.py", &[s(&um), s(&particles)]);
        assert!(
            out.contains("ase extxyz ok") && out.contains("ase lammps-dump ok"),
            "{out}"
        );
    }
    if python::has(&["vtk"], "VTK's own .vti reader") {
        let out = python::run(
            "check_vti.py",
            &[s(&with(&stem, "vti")), s(&with(&stem, "npy"))],
        );
        assert!(out.contains("vtk ok"), "{out}");
    }
}

#[test]
fn bad_units_are_refused_naming_the_key() {
    let dir = tempdir();
    for (units, key, says) in [
        ("voxel_size = 0", "box.voxel_size", "a finite length > 0"),
        ("voxel_size = -2", "box.voxel_size", "-2"),
        ("voxel_size = nan", "box.voxel_size", "NaN"),
        ("voxel_size = 1e40", "box.voxel_size", "1e30"),
        ("unit = \"micro metre\"", "box.unit", "micro metre"),
        ("unit = \"\"", "box.unit", "1 to 16"),
    ] {
        let scene = write_file(dir.path(), "bad.toml", SCENE.replace("UNITS", units));
        let o = voxpack(&["check", s(&scene)]);
        assert_eq!(o.status.code(), Some(1), "{units}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(key) && err.contains(says), "{units}: {err}");
    }
}
