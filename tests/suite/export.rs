//! Exports read back by the independent readers of `common::readers` (NPY,
//! NRRD, MetaImage and legacy VTK headers parsed, data compared with the
//! box), an export of a box larger than its memory budget measured by the
//! counting allocator, and the refusals of the export itself.

use crate::common::alloc::peak_heap;
use crate::common::boxes::{block, build, packing};
use crate::common::readers::{Read, read_mhd, read_nhdr, read_npy, read_tiff, read_vti, read_vtk};
use crate::common::{EXPORT_SCENE as SCENE, run_scene, tempdir};
use std::collections::HashMap;
use std::path::PathBuf;
use voxpack::error::{Error, Setting};
use voxpack::export::{self, Data, Format, Request};
use voxpack::stats::{Packing, Region, RegionSpec};
use voxpack::{Dims, Grid, Particle, Setup, Sprite};

/// What the box holds in `region`: occupancy from the box's bits, labels
/// (id + 1) and species (index + 1) from each particle's analytic shape
/// voxelised and placed at its anchor — not through voxpack's label code.
fn expected(grid: &Grid, setup: &Setup, ps: &[Particle], data: Data, r: &Region) -> Read {
    let d = grid.dims();
    let size = r.size().map(|n| n as usize);
    let mut owner = HashMap::new();
    if data.from_table() {
        for p in ps {
            let map = setup.class(p.species as usize).shape.voxelise();
            let e = map.extent();
            for k in 0..e[2] as i64 {
                for j in 0..e[1] as i64 {
                    for i in 0..e[0] as i64 {
                        if !map.get(i, j, k) {
                            continue;
                        }
                        let wrap = |v: i64, n: u32, per: bool| {
                            if per { v.rem_euclid(n as i64) } else { v }
                        };
                        let x = wrap(p.pos[0] as i64 + i, d.nx, d.periodic_x);
                        let y = wrap(p.pos[1] as i64 + j, d.ny, d.periodic_y);
                        let z = p.pos[2] as i64 + k;
                        let v = if data == Data::Labels {
                            p.id + 1
                        } else {
                            // The scene's species, not the size class.
                            setup.class(p.species as usize).owner as u32 + 1
                        };
                        assert!(
                            owner.insert((x, y, z), v).is_none(),
                            "overlap at {x} {y} {z}"
                        );
                    }
                }
            }
        }
    }
    let mut values = Vec::with_capacity(r.voxels() as usize);
    for z in r.z[0]..r.z[1] {
        for y in r.y[0]..r.y[1] {
            for x in r.x[0]..r.x[1] {
                values.push(match data {
                    Data::Occupancy => grid.get(x, y, z) as u32,
                    // No fixed voxels here: a pore is a clear bit.
                    Data::Pores => !grid.get(x, y, z) as u32,
                    _ => {
                        let v = owner
                            .get(&(x as i64, y as i64, z as i64))
                            .copied()
                            .unwrap_or(0);
                        assert_eq!(v != 0, grid.get(x, y, z));
                        v
                    }
                });
            }
        }
    }
    Read { size, values }
}

#[test]
fn exports_read_back_equal_the_box() {
    let engine = run_scene(SCENE);
    let setup = engine.setup().clone();
    let p = Packing::of_engine(&engine);
    let d = p.dims();
    let dir = tempdir();
    let regions = [
        Region::whole(d),
        RegionSpec::parse("--region", "5:66,3:20,2:31")
            .unwrap()
            .resolve("--region", d, Region::whole(d))
            .unwrap(),
    ];
    for (ri, region) in regions.iter().enumerate() {
        for data in [Data::Occupancy, Data::Pores, Data::Labels, Data::Species] {
            // A small budget: several slabs.
            let stem = dir.path().join(format!("{}_{ri}", data.name()));
            let req = Request {
                stem: stem.clone(),
                formats: vec![
                    Format::Raw,
                    Format::Npy,
                    Format::Vti,
                    Format::Vtk,
                    Format::Tiff,
                ],
                data,
                region: *region,
                memory_bytes: match data.element() {
                    export::Element::U8 | export::Element::Bool => 428 << 10,
                    export::Element::U32 => 488 << 10,
                },
                overwrite: false,
                source: "test".into(),
            };
            let report = export::export(&p, &req).unwrap();
            assert!(report.slabs > 1, "{report:?}");
            assert_eq!(report.files.len(), 7);
            let want = expected(engine.grid(), &setup, engine.particles(), data, region);
            assert!(want.values.iter().any(|&v| v > 1) || !data.from_table());
            if data == Data::Species {
                // Three size classes, two scene species: values 0..=2.
                assert_eq!(setup.classes().len(), 3);
                assert!(want.values.iter().all(|&v| v <= 2));
            }
            let with = |ext: &str| PathBuf::from(format!("{}.{ext}", stem.display()));
            assert_eq!(read_npy(&with("npy")), want, "{} npy", data.name());
            assert_eq!(read_nhdr(&with("nhdr")), want, "{} nhdr", data.name());
            assert_eq!(read_mhd(&with("mhd")), want, "{} mhd", data.name());
            assert_eq!(read_vtk(&with("vtk")), want, "{} vtk", data.name());
            assert_eq!(read_vti(&with("vti")), want, "{} vti", data.name());
            assert_eq!(read_tiff(&with("tif")), want, "{} tif", data.name());
            assert_eq!(
                report.nonzero,
                want.values.iter().filter(|&&v| v != 0).count() as u64
            );
        }
    }
    // The headers place sample (0, 0, 0) at the centre of the region's
    // first voxel.
    let nhdr = std::fs::read_to_string(dir.path().join("labels_1.nhdr")).unwrap();
    assert!(nhdr.contains("space origin: (5.5,3.5,2.5)"), "{nhdr}");
    let mhd = std::fs::read_to_string(dir.path().join("labels_1.mhd")).unwrap();
    assert!(mhd.contains("Offset = 5.5 3.5 2.5"), "{mhd}");
    // No temporary file is left.
    for e in std::fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "{name}");
    }
}

#[test]
fn an_export_larger_than_its_budget_stays_within_it() {
    // 256 x 256 x 64 voxels with 8192 cubes: 4 MiB as u8, 16 MiB as u32
    // labels; the budget is 1 MiB.
    let dims = Dims::new(256, 256, 64, true, true);
    let sprites = vec![block([4, 4, 4], &dims)];
    let mut placed = Vec::new();
    for z in 0..8 {
        for y in 0..32 {
            for x in 0..32 {
                placed.push((0u16, [8 * x + (z % 3), 8 * y + 1, 8 * z + 2]));
            }
        }
    }
    let (grid, ps) = build(dims, &sprites, &placed);
    let p = packing(&grid, &ps, &sprites);
    let budget: u64 = 1 << 20;
    let dir = tempdir();
    for data in [Data::Occupancy, Data::Labels] {
        let req = Request {
            stem: dir.path().join(data.name()),
            formats: vec![Format::Raw, Format::Npy, Format::Vti, Format::Tiff],
            data,
            region: Region::whole(dims),
            memory_bytes: budget,
            overwrite: false,
            source: String::new(),
        };
        let bytes = dims.voxels() * data.element().bytes();
        assert!(bytes >= 4 * budget);
        let (report, peak) = peak_heap(|| export::export(&p, &req).unwrap());
        eprintln!(
            "{}: {bytes} bytes exported in {} slabs of {} layers; heap peak {peak} bytes (planned {}), budget {budget}",
            data.name(),
            report.slabs,
            report.slab_layers,
            report.planned_bytes
        );
        assert!(
            peak > 0 && peak as u64 <= budget,
            "{}: peak {peak} bytes over the budget {budget}",
            data.name()
        );
        assert!(report.planned_bytes <= budget);
        assert!(report.slabs >= 4, "{report:?}");
        // And it is the box.
        let back = read_npy(&dir.path().join(format!("{}.npy", data.name())));
        assert_eq!(back.size, [256, 256, 64]);
        let stem = dir.path().join(data.name());
        for ext in ["vti", "tif"] {
            let other = stem.with_extension(ext);
            let read = if ext == "vti" {
                read_vti(&other)
            } else {
                read_tiff(&other)
            };
            assert!(read == back, "{ext} differs from npy");
        }
        let mut i = 0;
        let mut solid = 0;
        for z in 0..64 {
            for y in 0..256 {
                for x in 0..256 {
                    let v = back.values[i];
                    assert_eq!(v != 0, grid.get(x, y, z));
                    solid += (v != 0) as u64;
                    i += 1;
                }
            }
        }
        assert_eq!(solid, 8192 * 64);
        if data == Data::Labels {
            // Each cube's voxels carry its id + 1.
            for (id, (_, pos)) in placed.iter().enumerate() {
                let [x, y, z] = pos.map(|v| v as usize);
                assert_eq!(back.values[(z * 256 + y) * 256 + x], id as u32 + 1);
            }
        }
    }
    // A budget that does not hold one layer is refused, saying what it
    // needs; nothing is written.
    let req = Request {
        stem: dir.path().join("small"),
        formats: vec![Format::Npy],
        data: Data::Labels,
        region: Region::whole(dims),
        memory_bytes: 200 << 10,
        overwrite: false,
        source: String::new(),
    };
    let e = export::export(&p, &req).unwrap_err();
    assert!(
        matches!(&e, Error::Setting { setting: Setting::MemoryBudget, message } if message.contains("one layer of the region")),
        "{e}"
    );
    assert!(!dir.path().join("small.npy").exists());
}

#[test]
fn vtk_is_refused_for_large_boxes_and_files_are_not_replaced() {
    // 4096 x 4096 x 5 voxels (10 MiB of bits) is more than 2^26.
    let dims = Dims::new(4096, 4096, 5, true, true);
    let grid = Grid::in_memory(dims);
    let sprites: Vec<Sprite> = Vec::new();
    let p = packing(&grid, &[], &sprites);
    let dir = tempdir();
    let mut req = Request {
        stem: dir.path().join("big"),
        formats: vec![Format::Vtk],
        data: Data::Occupancy,
        region: Region::whole(dims),
        memory_bytes: 64 << 20,
        overwrite: false,
        source: String::new(),
    };
    let e = export::export(&p, &req).unwrap_err().to_string();
    assert!(
        e.contains("vtk") && e.contains("83886080 voxels") && e.contains("2^26"),
        "{e}"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // A region within the limit is fine.
    req.region = RegionSpec::parse("--region", "0:64,0:64,:")
        .unwrap()
        .resolve("--region", dims, Region::whole(dims))
        .unwrap();
    export::export(&p, &req).unwrap();
    // A second export to the same files is refused and changes nothing.
    let before = std::fs::read(dir.path().join("big.vtk")).unwrap();
    let e = export::export(&p, &req).unwrap_err().to_string();
    assert!(e.contains("big.vtk") && e.contains("exists already"), "{e}");
    req.overwrite = true;
    req.region.z = [0, 2];
    export::export(&p, &req).unwrap();
    assert_ne!(std::fs::read(dir.path().join("big.vtk")).unwrap(), before);
    // Refused before anything is read: a region outside the box, no format.
    req.formats.clear();
    let e = export::export(&p, &req).unwrap_err();
    assert!(
        matches!(&e, Error::Setting { setting: Setting::ExportFormat, message } if message.contains("none given")),
        "{e}"
    );
    let e = e.for_option(Setting::ExportFormat, "--format").to_string();
    assert!(e.starts_with("option `--format`: none given"), "{e}");
}
