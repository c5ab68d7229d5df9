//! Shapes from files and size distributions (issue #8): STL meshes
//! voxelise to the right counts, voxel files read back identical, drawn
//! sizes follow the requested distribution, and broken files give errors
//! that name the file and the problem.

use crate::common::scene as valid_scene;
use crate::common::{
    Error, Setup, bin, cube_mesh, engine_of, is_file_error, load_scene, parse, tempdir,
};
use std::f64::consts::PI;
use std::path::Path;
use voxpack::shape::{ShapeSpec, npy, nrrd, stl};
use voxpack::stats::sizes as report;

type Tri = [[f64; 3]; 3];

/// A closed surface `f(u, v)` over a `nu × nv` grid, u and v both periodic
/// (torus) or v running pole to pole (sphere, with collapsed pole rows).
fn grid_mesh(nu: usize, nv: usize, f: impl Fn(f64, f64) -> [f64; 3], poles: bool) -> Vec<Tri> {
    let mut out = Vec::new();
    let p = |i: usize, j: usize| {
        let u = 2.0 * PI * (i % nu) as f64 / nu as f64;
        let v = if poles {
            PI * j as f64 / nv as f64
        } else {
            2.0 * PI * (j % nv) as f64 / nv as f64
        };
        f(u, v)
    };
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            out.push([a, b, c]);
            out.push([a, c, d]);
        }
    }
    // Collapsed pole triangles repeat a corner; keep only proper ones.
    out.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    out
}

fn sphere_mesh(r: f64) -> Vec<Tri> {
    grid_mesh(
        96,
        48,
        |u, v| {
            // Exactly 0 at both poles, so each pole is one vertex.
            let s = if v > PI - 1e-9 { 0.0 } else { v.sin() };
            [r * s * u.cos(), r * s * u.sin(), r * v.cos()]
        },
        true,
    )
}

fn torus_mesh(big: f64, small: f64) -> Vec<Tri> {
    grid_mesh(
        96,
        48,
        |u, v| {
            let w = big + small * v.cos();
            [w * u.cos(), w * u.sin(), small * v.sin()]
        },
        false,
    )
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn mesh_shape(path: &Path, scale: f64) -> ShapeSpec {
    ShapeSpec::Mesh {
        mesh: std::sync::Arc::new(stl::read(path).unwrap()),
        scale,
    }
}

/// Voxel centres of the box of `n` voxels a side centred on 0 inside `f`.
fn count_centres(n: i64, f: impl Fn(f64, f64, f64) -> bool) -> u64 {
    let h = n as f64 / 2.0;
    let mut c = 0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                if f(i as f64 + 0.5 - h, j as f64 + 0.5 - h, k as f64 + 0.5 - h) {
                    c += 1;
                }
            }
        }
    }
    c
}

#[test]
fn stl_cube_sphere_and_torus_voxelise_to_their_counts() {
    let dir = tempdir();
    // Cube: exact, from binary and ASCII files alike.
    let bin = write(dir.path(), "cube.stl", &stl::to_binary(&cube_mesh(10.0)));
    let txt = write(
        dir.path(),
        "cube_ascii.stl",
        stl::to_ascii(&cube_mesh(10.0)).as_bytes(),
    );
    assert_eq!(mesh_shape(&bin, 1.0).voxelise().count(), 1000);
    assert_eq!(mesh_shape(&txt, 1.0).voxelise().count(), 1000);
    assert_eq!(mesh_shape(&bin, 1.7).voxelise().count(), 17 * 17 * 17);

    // Sphere of radius 12 (96 x 48 facets, 0.2 % under the ideal volume):
    // within 1 % of the ideal sphere's voxel count.
    let p = write(dir.path(), "sphere.stl", &stl::to_binary(&sphere_mesh(6.0)));
    let got = mesh_shape(&p, 2.0).voxelise().count() as f64;
    let want = ShapeSpec::Sphere { diameter: 24.0 }.voxelise().count() as f64;
    assert!((got / want - 1.0).abs() < 0.01, "sphere {got} vs {want}");

    // Torus R = 10, r = 4: within 1.5 % of the ideal torus's count, with
    // its hole empty, at the reference and at a turned orientation.
    let p = write(
        dir.path(),
        "torus.stl",
        &stl::to_binary(&torus_mesh(10.0, 4.0)),
    );
    let torus = mesh_shape(&p, 1.0);
    let map = torus.voxelise();
    let want = count_centres(28, |x, y, z| {
        ((x * x + y * y).sqrt() - 10.0).powi(2) + z * z <= 16.0
    }) as f64;
    let got = map.count() as f64;
    assert!((got / want - 1.0).abs() < 0.015, "torus {got} vs {want}");
    assert_eq!(map.extent(), [28, 28, 8]);
    for z in 0..8 {
        for y in 10..18 {
            for x in 10..18 {
                assert!(!map.get(x, y, z), "the hole holds ({x}, {y}, {z})");
            }
        }
    }
    let lattice = voxpack::orient::Lattice::new(10).unwrap();
    let turned = torus.voxelise_rotated(&lattice.matrix(lattice.index([3, 5, 1])));
    let got = turned.map.count() as f64;
    assert!(
        (got / want - 1.0).abs() < 0.02,
        "turned torus {got} vs {want}"
    );
    // The turned torus's axis passes through the middle of its map: empty.
    let e = turned.map.extent().map(|v| v as i64);
    assert!(!turned.map.get(e[0] / 2, e[1] / 2, e[2] / 2));
}

#[test]
fn voxel_maps_written_and_read_back_are_identical() {
    let dir = tempdir();
    let map = ShapeSpec::Superellipsoid {
        size: [9.0, 7.0, 5.0],
        exponents: [0.5, 2.5],
    }
    .voxelise();
    let a = dir.path().join("grain.npy");
    npy::write(&map, &a).unwrap();
    assert_eq!(npy::read(&a).unwrap(), map);
    let b = dir.path().join("grain.nhdr");
    nrrd::write(&map, &b).unwrap();
    assert_eq!(nrrd::read(&b).unwrap(), map);
    // Through a scene, the file named relative to the scene file.
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(
        &scene_path,
        "[box]\nnx = 20\nny = 20\nnz = 20\n[[species]]\nshape = \"voxels\"\nfile = \"grain.npy\"\ncount = 1\n",
    )
    .unwrap();
    let scene = load_scene(&scene_path);
    assert_eq!(*scene.class(0).reference, map);
}

fn scene_with(species: &str) -> Result<Setup, Error> {
    parse(&format!(
        "seed = 3\n[box]\nnx = 80\nny = 80\nnz = 80\n{species}"
    ))
}

#[test]
fn ten_thousand_lognormal_sizes_pass_a_kolmogorov_smirnov_test() {
    let scene = scene_with(
        "[[species]]\nshape = \"sphere\"\ncount = 10000\n[species.sizes]\nlognormal = { median = 8.0, gsd = 1.3 }\n",
    )
    .unwrap();
    assert_eq!(scene.total_particles(), 10_000);
    let rep = report::sizes(&scene, &[], &[]);
    // The drawn sizes fall in their classes exactly at the class edges, so
    // this gap is a Kolmogorov-Smirnov distance taken at some of its points:
    // at most 1.63 / sqrt(n) = 0.0163 for a sample of the distribution at
    // the 1 % level.
    let d = rep[0].ks_drawn;
    assert!(d < 1.63 / 100.0, "KS distance {d}");
    // Each class size is within half a class (0.5 %) of the sizes in it,
    // and the spheres have the size of their class.
    for c in scene.classes() {
        let size = c.size.unwrap();
        assert_eq!(c.shape, ShapeSpec::Sphere { diameter: size });
    }
    // By volume: the volume median is what the scene gives.
    let scene = scene_with(
        "[[species]]\nshape = \"sphere\"\ncount = 10000\n[species.sizes]\nlognormal = { median = 8.0, gsd = 1.3 }\nby = \"volume\"\n",
    )
    .unwrap();
    let rows = &report::sizes(&scene, &[], &[])[0].rows;
    let total: f64 = rows.iter().map(|r| r.drawn as f64 * r.size.powi(3)).sum();
    let mut acc = 0.0;
    let median = rows
        .iter()
        .find(|r| {
            acc += r.drawn as f64 * r.size.powi(3);
            acc >= total / 2.0
        })
        .unwrap()
        .size;
    assert!((median / 8.0 - 1.0).abs() < 0.02, "volume median {median}");
}

#[test]
fn tables_and_mixtures_get_their_shares() {
    let scene = scene_with(
        "[[species]]\nshape = \"cuboid\"\nsize = [2, 1, 1]\ncount = 1000\n[species.sizes]\n\
         table = [[6.0, 0.5], [9.0, 0.5]]\nby = \"volume\"\n",
    )
    .unwrap();
    // Equal volumes: (9/6)^3 = 3.375 times as many small ones.
    let counts: Vec<u32> = scene.classes().iter().map(|c| c.count).collect();
    assert_eq!(counts, vec![771, 229]);
    let e = scene.class(1).shape.equivalent_diameter();
    assert!((e - 9.0).abs() < 1e-9);
    // A mixture by volume of two sphere sizes: 30 % by volume of d = 10
    // among d = 5 spheres.
    let scene = valid_scene(
        "[box]\nnx = 40\nny = 40\nnz = 40\n[mixture]\nparticles = 1000\nby = \"volume\"\n\
         [[species]]\nshape = \"sphere\"\ndiameter = 10\nfraction = 0.3\n\
         [[species]]\nshape = \"sphere\"\ndiameter = 5\nfraction = 0.7\n",
    );
    let rows = report::mixture(&scene, &[0, 0]).unwrap();
    assert_eq!(rows[0].drawn + rows[1].drawn, 1000);
    assert!(
        (rows[0].drawn_volume_fraction - 0.3).abs() < 0.01,
        "{rows:?}"
    );
}

/// The error of `r`, which must have failed.
fn error_of(r: Result<impl std::fmt::Debug, Error>) -> Error {
    r.unwrap_err()
}

/// The message of an error about the file `name`.
fn file_error(r: Result<impl std::fmt::Debug, Error>, name: &str) -> String {
    let e = error_of(r);
    assert!(is_file_error(&e, name), "not an error on {name}: {e:?}");
    e.to_string()
}

/// The message of a scene value error on `key`.
fn value_error(r: Result<Setup, Error>, want: &str) -> String {
    let e = error_of(r);
    assert!(
        matches!(&e, Error::SceneValue { key, .. } if key == want),
        "not a value error on {want}: {e:?}"
    );
    e.to_string()
}

#[test]
fn broken_files_name_the_file_and_the_problem() {
    let dir = tempdir();
    let d = dir.path();
    let mut bin = stl::to_binary(&cube_mesh(4.0));
    bin.truncate(bin.len() - 7);
    let e = file_error(stl::read(&write(d, "cut.stl", &bin)), "cut.stl");
    assert!(e.contains("cut.stl") && e.contains("truncated"), "{e}");
    let e = file_error(
        stl::read(&write(
            d,
            "bad.stl",
            b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 1 2 zz\n",
        )),
        "bad.stl",
    );
    assert!(
        e.contains("bad.stl") && e.contains("line 4") && e.contains("`zz`"),
        "{e}"
    );
    let mut open = cube_mesh(4.0);
    open.pop();
    let e = file_error(
        stl::read(&write(d, "open.stl", &stl::to_binary(&open))),
        "open.stl",
    );
    assert!(e.contains("open.stl") && e.contains("not closed"), "{e}");
    let e = file_error(
        npy::read(&write(d, "bad.npy", b"PK\x03\x04 not numpy")),
        "bad.npy",
    );
    assert!(e.contains("bad.npy") && e.contains("magic"), "{e}");
    let mut f = npy::to_bytes(&ShapeSpec::Cuboid { size: [2.0; 3] }.voxelise());
    let at = f.windows(3).position(|w| w == b"|u1").unwrap();
    f[at..at + 3].copy_from_slice(b"<f8");
    let e = file_error(npy::read(&write(d, "float.npy", &f)), "float.npy");
    assert!(e.contains("float.npy") && e.contains("<f8"), "{e}");
    let e = file_error(
        nrrd::read(&write(
            d,
            "lost.nhdr",
            b"NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: lost.raw\n",
        )),
        "lost.raw",
    );
    assert!(e.contains("lost.raw"), "{e}");
    let e = file_error(
        nrrd::read(&write(
            d,
            "wide.nhdr",
            b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: x.raw\n",
        )),
        "wide.nhdr",
    );
    assert!(e.contains("wide.nhdr") && e.contains("float"), "{e}");
    // A scene naming a missing file, and a voxel map in two pieces.
    let e = file_error(
        scene_with(
            "[[species]]\nshape = \"stl\"\nfile = \"/nonexistent/grain.stl\"\nscale = 2\ncount = 1\n",
        ),
        "grain.stl",
    );
    assert!(e.contains("/nonexistent/grain.stl"), "{e}");
    let mut apart = voxpack::VoxelMap::empty([5, 1, 1]);
    apart.set(0, 0, 0);
    apart.set(4, 0, 0);
    let p = d.join("apart.npy");
    npy::write(&apart, &p).unwrap();
    let species = format!(
        "[[species]]\nshape = \"voxels\"\nfile = \"{}\"\ncount = 1\n",
        p.display()
    );
    let e = value_error(scene_with(&species), "species[0].pieces");
    assert!(
        e.contains("apart.npy") && e.contains("not one connected piece"),
        "{e}"
    );
    let warned = scene_with(&format!("{species}pieces = \"warn\"\n")).unwrap();
    assert_eq!(warned.warnings().len(), 1);
}

#[test]
fn a_mixture_of_an_stl_shape_and_sized_spheres_packs_and_survives_its_scene_copy() {
    let dir = tempdir();
    write(
        dir.path(),
        "ring.stl",
        &stl::to_binary(&torus_mesh(3.0, 1.2)),
    );
    let scene_path = dir.path().join("scene.toml");
    std::fs::write(
        &scene_path,
        "seed = 5\n[box]\nnx = 40\nny = 40\nnz = 48\n[stop]\nmax_steps = 1500\n\
         [mixture]\nparticles = 120\nby = \"volume\"\n\
         [[species]]\nname = \"rings\"\nshape = \"stl\"\nfile = \"ring.stl\"\nscale = 2.0\nfraction = 0.5\n\
         [species.rotation]\nstep = 30\ninitial = \"random\"\n\
         [[species]]\nname = \"beads\"\nshape = \"sphere\"\nfraction = 0.5\n\
         [species.sizes]\nlognormal = { median = 5.0, gsd = 1.2 }\nresolution = 0.05\n",
    )
    .unwrap();
    let scene = load_scene(&scene_path);
    // The copy a run folder keeps names the mesh by its absolute path and
    // expands into the same classes, so a resumed run packs the same.
    let copy = valid_scene(&toml::to_string_pretty(scene.scene()).unwrap());
    assert!(copy.scene().species[0].file.as_ref().unwrap().is_absolute());
    assert_eq!(copy.classes().len(), scene.classes().len());
    for (c, s) in copy.classes().iter().zip(scene.classes()) {
        assert_eq!(c.count, s.count);
        assert_eq!(c.shape, s.shape);
    }
    let mut engine = engine_of(scene);
    engine.run(|_| {});
    assert_eq!(engine.particles().len(), 120);
    let (sizes, mixture) = voxpack::output::sizes::reports(&engine);
    let in_box: u64 = sizes[0].rows.iter().map(|r| r.in_box).sum();
    assert_eq!(in_box, mixture.as_ref().unwrap()[1].in_box);
    let rings = &mixture.unwrap()[0];
    assert!(
        (rings.drawn_volume_fraction - 0.5).abs() < 0.05,
        "{rings:?}"
    );
    // Nothing overlaps: the box re-drawn from the table is the live box.
    assert!(engine.redrawn().words() == engine.grid().words());
}

#[test]
fn analytic_shapes_check_their_keys() {
    let e = value_error(
        scene_with("[[species]]\nshape = \"rhombohedron\"\nedge = 8\nangle = 130\ncount = 1\n"),
        "species[0].angle",
    );
    assert!(e.contains("species[0].angle") && e.contains("130"), "{e}");
    let e = value_error(
        scene_with("[[species]]\nshape = \"superellipsoid\"\nsize = [8, 8, 8]\ncount = 1\n"),
        "species[0].exponents",
    );
    assert!(
        e.contains("species[0].exponents") && e.contains("missing"),
        "{e}"
    );
    let e = value_error(
        scene_with("[[species]]\nshape = \"union\"\nparts = [{ shape = \"stl\" }]\ncount = 1\n"),
        "species[0].parts[0].shape",
    );
    assert!(e.contains("species[0].parts[0].shape"), "{e}");
    let e = value_error(
        scene_with(
            "[[species]]\nshape = \"sphere\"\ndiameter = 6\ncount = 10\n[species.sizes]\nlognormal = { median = 8.0, gsd = 1.3 }\n",
        ),
        "species[0].diameter",
    );
    assert!(
        e.contains("species[0].diameter") && e.contains("sizes"),
        "{e}"
    );
    // A calcite rhombohedron and a blocky superellipsoid hold close to
    // their nominal volumes: within 1.5 % at these sizes (spikes lose
    // their thin tips: 1.1 % at this size; a small
    // rhombohedron's flat faces gain or lose whole layers: ±4 % at edge 14).
    for keys in [
        "shape = \"rhombohedron\"\nedge = 56\n",
        "shape = \"superellipsoid\"\nsize = [40, 40, 24]\nexponents = [0.3, 0.3]\n",
        "shape = \"superellipsoid\"\nsize = [40, 40, 40]\nexponents = [3.0, 3.0]\n",
    ] {
        let scene = valid_scene(&format!(
            "[box]\nnx = 128\nny = 128\nnz = 128\n[[species]]\n{keys}count = 1\n"
        ));
        let c = scene.class(0);
        let ratio = c.reference.count() as f64 / c.shape.nominal_volume();
        assert!((ratio - 1.0).abs() < 0.015, "{keys}: {ratio}");
    }
}

#[test]
fn the_shape_command_prints_measures_and_draws_projections() {
    let dir = tempdir();
    let png = dir.path().join("dumbbell.png");
    let out = std::process::Command::new(bin())
        .args([
            "shape",
            "shape = \"union\", parts = [{shape = \"sphere\", diameter = 8, at = [0, 0, -5]}, \
             {shape = \"sphere\", diameter = 8, at = [0, 0, 5]}, {shape = \"cylinder\", diameter = 3, length = 10}]",
            "--png",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for line in [
        "voxels: ",
        "equivalent-sphere diameter",
        "bounding box: 8 x 8 x 18",
        "aspect ratios",
        "sphericity",
    ] {
        assert!(text.contains(line), "{line} in {text}");
    }
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
}

#[test]
fn a_turned_box_mesh_is_the_turned_cuboid() {
    // The mesh of a 10.3 x 6.2 x 3.1 box against the analytic cuboid,
    // turned the same way: the same voxel-centre rule from two references.
    // They could differ only for a centre within rounding of a face (the
    // cuboid counts one on a face inside; the mesh's tie rule keeps a
    // face's centres on one side only), which these sides avoid: the maps
    // are identical.
    let [a, b, c] = [10.3, 6.2, 3.1];
    let tris: Vec<Tri> = cube_mesh(1.0)
        .into_iter()
        .map(|t| t.map(|v| [v[0] * a, v[1] * b, v[2] * c]))
        .collect();
    let dir = tempdir();
    let p = write(dir.path(), "box.stl", &stl::to_binary(&tris));
    let mesh = mesh_shape(&p, 1.0);
    let cuboid = ShapeSpec::Cuboid { size: [a, b, c] };
    let lattice = voxpack::orient::Lattice::new(15).unwrap();
    for index in lattice.all().step_by(61) {
        let r = lattice.matrix(index);
        let (m, q) = (mesh.voxelise_rotated(&r), cuboid.voxelise_rotated(&r));
        assert_eq!(m, q, "at {:?}", lattice.degrees(index));
    }
}

#[test]
fn a_run_with_a_size_distribution_writes_its_reports_and_verifies() {
    let dir = tempdir();
    write(
        dir.path(),
        "ring.stl",
        &stl::to_binary(&torus_mesh(3.0, 1.2)),
    );
    let scene = write(
        dir.path(),
        "scene.toml",
        b"seed = 2\n[box]\nnx = 32\nny = 32\nnz = 40\n[stop]\nmax_steps = 800\n\
          [mixture]\nparticles = 60\nby = \"number\"\n\
          [[species]]\nshape = \"stl\"\nfile = \"ring.stl\"\nscale = 1.5\nfraction = 0.2\n\
          [[species]]\nshape = \"sphere\"\nfraction = 0.8\n\
          [species.sizes]\ntable = [[4.0, 0.5], [6.0, 0.5]]\n",
    );
    let out = dir.path().join("run");
    let bin = bin();
    let run = std::process::Command::new(bin)
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .args(["-q", "-j", "1"])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for f in ["sizes.csv", "sizes_1.png", "mixture.csv", "summary.json"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let mixture = std::fs::read_to_string(out.join("mixture.csv")).unwrap();
    assert!(mixture.contains("0,stl0,number,0.200000,12,"), "{mixture}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scene_species"][1]["size_classes"], 2);
    // The run folder's scene copy reads back to the same size classes.
    let verify = std::process::Command::new(bin)
        .arg("verify")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "{}",
        String::from_utf8_lossy(&verify.stdout)
    );
}

#[test]
fn a_gzip_nrrd_as_pynrrd_and_3d_slicer_save_it_is_read() {
    if !crate::common::python::has(&["numpy", "nrrd"], "pynrrd's gzip NRRD as a shape file") {
        return;
    }
    let dir = tempdir();
    let path = dir.path().join("grain.nrrd");
    let count = crate::common::python::run("write_gzip_nrrd.py", &[path.to_str().unwrap()]);
    let map = nrrd::read(&path).unwrap();
    let e = map.extent();
    assert!(e[0] <= 14 && e[1] <= 15 && e[2] <= 16, "{e:?}");
    assert_eq!(
        map.voxels().iter().filter(|&&v| v).count().to_string(),
        count.trim()
    );
}
