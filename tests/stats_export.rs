//! Statistics on hand-built boxes with known answers (a single cube, a flat
//! layer, a tilted surface, touching and separated particles), exports read
//! back by an independent reader written here (NPY, NRRD, MetaImage and
//! legacy VTK headers parsed, data compared with the box), an export of a
//! box larger than its memory budget measured by a counting allocator, and
//! the `stats` and `export` commands end to end.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use voxpack::error::{Error, Setting};
use voxpack::export::{self, Data, Format, Request};
use voxpack::stats::{self, BulkChoice, Options, Packing, Region, RegionSpec};
use voxpack::{Dims, Grid, Particle, Setup, Sprite, VoxelMap};

// ---------------------------------------------------------------------------
// A counting allocator: the bytes allocated on the current thread while
// tracking is on, and their peak.

struct Counting;

thread_local! {
    static TRACK: Cell<bool> = const { Cell::new(false) };
    static NOW: Cell<i64> = const { Cell::new(0) };
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

fn note(delta: i64) {
    let _ = TRACK.try_with(|t| {
        if t.get() {
            let now = NOW.with(|n| {
                let v = n.get() + delta;
                n.set(v);
                v
            });
            PEAK.with(|p| p.set(p.get().max(now)));
        }
    });
}

// The counting allocator only forwards to `System` (the crate denies `unsafe`).
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            note(layout.size() as i64);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        note(-(layout.size() as i64));
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            note(layout.size() as i64);
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            note(new_size as i64 - layout.size() as i64);
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its result and the peak of the bytes it held
/// allocated on this thread at once (above what was allocated before).
fn peak_heap<R>(f: impl FnOnce() -> R) -> (R, i64) {
    NOW.with(|n| n.set(0));
    PEAK.with(|p| p.set(0));
    TRACK.with(|t| t.set(true));
    let r = f();
    TRACK.with(|t| t.set(false));
    (r, PEAK.with(|p| p.get()))
}

// ---------------------------------------------------------------------------
// Hand-built boxes.

/// A solid block of `size` voxels as a sprite for `dims`.
fn block(size: [u32; 3], dims: &Dims) -> Sprite {
    let mut m = VoxelMap::empty(size);
    for k in 0..size[2] {
        for j in 0..size[1] {
            for i in 0..size[0] {
                m.set(i, j, k);
            }
        }
    }
    Sprite::new(&m, dims)
}

/// A box holding `placed` (species, anchor) particles of `sprites`, each
/// drawn once; panics if two overlap.
fn build(dims: Dims, sprites: &[Sprite], placed: &[(u16, [i32; 3])]) -> (Grid, Vec<Particle>) {
    let mut grid = Grid::in_memory(dims);
    let mut particles = Vec::new();
    {
        let mut view = grid.view();
        for (id, &(species, pos)) in placed.iter().enumerate() {
            let segs = &sprites[species as usize].full;
            let origin = pos.map(|v| v as i64);
            assert!(!view.hits(segs, origin), "particle {id} overlaps");
            view.draw(segs, origin);
            particles.push(Particle {
                id: id as u32,
                species,
                orient: 0,
                pos,
            });
        }
    }
    (grid, particles)
}

fn packing<'a>(grid: &'a Grid, particles: &'a [Particle], sprites: &'a Vec<Sprite>) -> Packing<'a> {
    Packing {
        grid,
        particles,
        sprites,
        species: sprites.len(),
        fixed: None,
        setup: None,
    }
}

fn options(margin: u32) -> Options {
    Options {
        bulk: BulkChoice::margin(margin),
        memory_bytes: 1 << 20,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * (1.0 + b.abs())
}

// ---------------------------------------------------------------------------
// Statistics with known answers.

#[test]
fn a_single_cube_in_a_box() {
    let dims = Dims::new(20, 10, 8, true, true);
    let sprites = vec![block([3, 3, 3], &dims)];
    // Floating: its downward moves are free.
    let (grid, ps) = build(dims, &sprites, &[(0, [3, 4, 2])]);
    let m = stats::measure(&packing(&grid, &ps, &sprites), &options(0)).unwrap();
    assert_eq!(m.bed.solid_voxels, 27);
    assert_eq!(m.bed.box_fraction, 27.0 / 1600.0);
    assert_eq!(m.bed.box_porosity, 1.0 - 27.0 / 1600.0);
    assert_eq!(m.species[0].particles, 1);
    assert_eq!(m.species[0].solid_voxels, 27);
    assert_eq!(m.species[0].box_fraction, 27.0 / 1600.0);
    for z in 0..8 {
        let want = if (2..5).contains(&z) {
            9.0 / 200.0
        } else {
            0.0
        };
        assert_eq!(m.profile[z], want, "layer {z}");
        assert_eq!(m.species[0].layers[z], if want > 0.0 { 9 } else { 0 });
    }
    for y in 0..10 {
        for x in 0..20 {
            let inside = (3..6).contains(&x) && (4..7).contains(&y);
            assert_eq!(m.heights[20 * y + x], if inside { 5 } else { 0 });
        }
    }
    assert_eq!(m.surface.mean, 45.0 / 200.0);
    assert_eq!((m.surface.min, m.surface.max), (0, 5));
    assert_eq!(m.surface.empty_columns, 191);
    assert_eq!(m.contacts.pairs, 0);
    assert_eq!(m.contacts.distribution, vec![1]);
    assert_eq!(m.contacts.mean, Some(0.0));
    assert_eq!(m.contacts.touching_floor, 0);
    assert_eq!((m.settling.settled, m.settling.still_moving), (0, 1));

    // On the floor: settled, touching the floor.
    let (grid, ps) = build(dims, &sprites, &[(0, [3, 4, 0])]);
    let m = stats::measure(&packing(&grid, &ps, &sprites), &options(0)).unwrap();
    assert_eq!((m.settling.settled, m.settling.still_moving), (1, 0));
    assert_eq!(m.contacts.touching_floor, 1);
    assert_eq!(m.surface.max, 3);
}

#[test]
fn a_flat_layer_of_cubes() {
    // A 4 x 4 tiling of 3-voxel cubes covers the floor of a 12 x 12 box.
    let placed: Vec<(u16, [i32; 3])> = (0..16)
        .map(|i| (0, [3 * (i % 4), 3 * (i / 4), 0]))
        .collect();
    for periodic in [true, false] {
        let dims = Dims::new(12, 12, 20, periodic, periodic);
        let sprites = vec![block([3, 3, 3], &dims)];
        let (grid, ps) = build(dims, &sprites, &placed);
        let m = stats::measure(&packing(&grid, &ps, &sprites), &options(0)).unwrap();
        assert_eq!(m.bed.solid_voxels, 16 * 27);
        assert_eq!(m.bed.box_fraction, 432.0 / 2880.0);
        assert_eq!(m.bed.bed_fraction, 1.0);
        assert!(m.heights.iter().all(|&h| h == 3));
        assert_eq!(
            (m.surface.mean, m.surface.sq, m.surface.sq_plane),
            (3.0, 0.0, 0.0)
        );
        assert_eq!(m.surface.plane.tilt_deg, 0.0);
        let b = m.bed.bulk.as_ref().unwrap();
        assert_eq!((b.x, b.y, b.z), ([0, 12], [0, 12], [0, 3]));
        assert_eq!((b.fraction, b.porosity), (1.0, 0.0));
        assert_eq!(m.species[0].bulk_fraction, Some(1.0));
        assert_eq!(m.settling.settled, 16);
        assert_eq!(m.contacts.touching_floor, 16);
        if periodic {
            // Every cube touches its four neighbours (across the boundary).
            assert_eq!(m.contacts.pairs, 32);
            assert_eq!(m.contacts.distribution, vec![0, 0, 0, 0, 16]);
            assert_eq!(m.contacts.touching_wall, 0);
        } else {
            // Corners 2, edges 3, the middle four 4.
            assert_eq!(m.contacts.pairs, 24);
            assert_eq!(m.contacts.distribution, vec![0, 0, 4, 8, 4]);
            assert_eq!(m.contacts.touching_wall, 12);
        }
        assert_eq!(m.in_bulk.iter().filter(|&&b| b).count(), 16);
        assert_eq!(m.bulk_coordination.particles, 16);
    }
}

/// A box whose column (x, y) is solid up to `h(x, y)`, without particles.
fn with_heights(d: Dims, h: impl Fn(u32, u32) -> u32) -> Grid {
    let mut g = Grid::in_memory(d);
    for y in 0..d.ny {
        for x in 0..d.nx {
            for z in 0..h(x, y) {
                g.put(x, y, z, true);
            }
        }
    }
    g
}

#[test]
fn a_tilted_plane_surface_and_the_plane_fitted_roughness() {
    let d = Dims::new(16, 8, 30, false, false);
    let sprites: Vec<Sprite> = Vec::new();
    // h = 2 + x: a plane at 45 degrees. Sq about the mean is the spread of
    // x; about the fitted plane 0.
    let g = with_heights(d, |x, _| 2 + x);
    let m = stats::measure(&packing(&g, &[], &sprites), &options(1)).unwrap();
    assert!(close(m.surface.sq, ((16.0 * 16.0 - 1.0) / 12.0f64).sqrt()));
    assert!(m.surface.sq_plane < 1e-9, "{:?}", m.surface);
    assert!(close(m.surface.plane.slope_x, 1.0));
    assert!(m.surface.plane.slope_y.abs() < 1e-12);
    assert!(close(m.surface.plane.tilt_deg, 45.0));
    assert_eq!(m.bed.surface_sq_plane, m.surface.sq_plane);
    // The same plane with a checkerboard of bumps of 1 on top: the fit
    // takes out the tilt, not the bumps (they are uncorrelated with x and
    // y), so Sq about the plane is exactly that of ±½: 0.5.
    let g = with_heights(d, |x, y| 2 + x + u32::from((x + y) % 2 == 0));
    let m = stats::measure(&packing(&g, &[], &sprites), &options(1)).unwrap();
    assert!(close(m.surface.sq_plane, 0.5), "{:?}", m.surface);
    assert!(close(m.surface.plane.slope_x, 1.0));
    let var_x = (16.0 * 16.0 - 1.0) / 12.0;
    assert!(
        close(m.surface.sq, (var_x + 0.25f64).sqrt()),
        "{:?}",
        m.surface
    );
    // Tilted along y, 2 voxels per voxel.
    let g = with_heights(d, |_, y| 1 + 2 * y);
    let m = stats::measure(&packing(&g, &[], &sprites), &options(1)).unwrap();
    assert!(close(m.surface.plane.slope_y, 2.0) && m.surface.sq_plane < 1e-9);
    assert!(close(m.surface.plane.tilt_deg, 2f64.atan().to_degrees()));
}

#[test]
fn touching_and_separated_particles() {
    // Periodic x, walls on y; cubes of 2.
    let dims = Dims::new(30, 20, 10, true, false);
    let sprites = vec![block([2, 2, 2], &dims)];
    let placed = [
        (0, [2, 2, 0]),   // 0: A
        (0, [4, 2, 0]),   // 1: B shares a face with A
        (0, [10, 2, 0]),  // 2: C
        (0, [13, 2, 0]),  // 3: D one voxel from C
        (0, [20, 2, 0]),  // 4: E
        (0, [22, 4, 0]),  // 5: F meets E along an edge only
        (0, [28, 10, 0]), // 6: G at the x boundary
        (0, [0, 10, 0]),  // 7: H meets G across the periodic boundary
        (0, [10, 10, 0]), // 8: I
        (0, [10, 10, 2]), // 9: J on top of I
        (0, [16, 18, 5]), // 10: K against the y wall, in the air
    ];
    let (grid, ps) = build(dims, &sprites, &placed);
    let p = packing(&grid, &ps, &sprites);
    let m = stats::measure(&p, &options(0)).unwrap();
    assert_eq!(m.contacts.pair_list, vec![(0, 1), (6, 7), (8, 9)]);
    assert_eq!(m.contacts.pairs, 3);
    assert_eq!(
        m.contacts.coordination,
        vec![1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 0]
    );
    assert_eq!(m.contacts.distribution, vec![5, 6]);
    assert!(close(m.contacts.mean.unwrap(), 6.0 / 11.0));
    assert_eq!(m.contacts.touching_floor, 9);
    assert_eq!(m.contacts.wall, {
        let mut w = vec![false; 11];
        w[10] = true;
        w
    });
    // K floats and can sink; J rests on I; the others are on the floor.
    assert_eq!(m.settling.can_sink, {
        let mut c = vec![false; 11];
        c[10] = true;
        c
    });
    // Label slabs of one layer (the least budget: two layers) find the same
    // contacts, I–J across a slab border included.
    let two_layers = 2 * 30 * 20 * 4;
    let c = stats::contacts::contacts(&p, &stats::ZIndex::new(&p), two_layers).unwrap();
    assert_eq!(c.slab_layers, 1);
    assert_eq!(c.pair_list, m.contacts.pair_list);
    let e = stats::contacts::contacts(&p, &stats::ZIndex::new(&p), two_layers - 1).unwrap_err();
    assert!(
        matches!(&e, Error::Setting { setting: Setting::MemoryBudget, message } if message.contains("two layers")),
        "{e}"
    );
}

#[test]
fn per_species_fractions_add_up_and_the_bulk_region_can_be_given() {
    let dims = Dims::new(24, 24, 30, true, true);
    let sprites = vec![block([4, 4, 4], &dims), block([2, 2, 6], &dims)];
    let mut placed = Vec::new();
    for i in 0..6 {
        for j in 0..6 {
            placed.push(((i + j) as u16 % 2, [4 * i, 4 * j, 0]));
        }
    }
    let (grid, ps) = build(dims, &sprites, &placed);
    let p = packing(&grid, &ps, &sprites);
    let mut opts = options(1);
    opts.bulk.given = RegionSpec::parse("--bulk", "2:22,:,1:3").unwrap();
    let m = stats::measure(&p, &opts).unwrap();
    let b = m.bed.bulk.clone().unwrap();
    assert_eq!((b.x, b.y, b.z), ([2, 22], [0, 24], [1, 3]));
    assert_eq!(b.from, ["given", "periodic", "given"]);
    let (a, c) = (&m.species[0], &m.species[1]);
    assert_eq!((a.particles, c.particles), (18, 18));
    assert_eq!((a.solid_voxels, c.solid_voxels), (18 * 64, 18 * 24));
    assert_eq!(a.solid_voxels + c.solid_voxels, m.bed.solid_voxels);
    assert_eq!(a.bulk_solid_voxels + c.bulk_solid_voxels, b.solid_voxels);
    assert!(close(
        a.bulk_fraction.unwrap() + c.bulk_fraction.unwrap(),
        b.fraction
    ));
    for z in 0..30 {
        let layer = (a.layers[z] + c.layers[z]) as f64 / (24.0 * 24.0);
        assert!(close(layer, m.profile[z]), "layer {z}");
    }
    // A given bound outside the box is refused as a bulk-region error,
    // which the command line names by its option.
    opts.bulk.given = RegionSpec::parse("--bulk", ":,:,0:31").unwrap();
    let e = stats::measure(&p, &opts).unwrap_err();
    assert!(
        matches!(&e, Error::Setting { setting: Setting::BulkRegion, message } if message.contains("z range 0:31 ends past the box")),
        "{e}"
    );
    let e = e.for_option(Setting::BulkRegion, "--bulk").to_string();
    assert!(e.starts_with("option `--bulk`: z range 0:31"), "{e}");
}

// ---------------------------------------------------------------------------
// An independent reader of the exported files.

/// The values of a file of `u8` or `u32` (`bytes` per value), little- or
/// big-endian.
fn values(data: &[u8], bytes: usize, big: bool) -> Vec<u32> {
    data.chunks_exact(bytes)
        .map(|c| match (bytes, big) {
            (1, _) => c[0] as u32,
            (4, false) => u32::from_le_bytes([c[0], c[1], c[2], c[3]]),
            (4, true) => u32::from_be_bytes([c[0], c[1], c[2], c[3]]),
            _ => panic!("{bytes}-byte values"),
        })
        .collect()
}

/// A volume read back: sizes (x, y, z) and values, x fastest.
#[derive(Debug, PartialEq)]
struct Read {
    size: [usize; 3],
    values: Vec<u32>,
}

fn read_npy(path: &Path) -> Read {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..6], b"\x93NUMPY", "magic");
    assert_eq!((b[6], b[7]), (1, 0), "version 1.0");
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    assert_eq!((10 + len) % 64, 0, "data aligned to 64 bytes");
    let header = std::str::from_utf8(&b[10..10 + len]).unwrap();
    assert!(header.ends_with('\n'));
    let dict = header.trim_end();
    assert!(dict.starts_with('{') && dict.ends_with('}'), "{dict}");
    let field = |key: &str| -> String {
        let at = dict
            .find(&format!("'{key}':"))
            .unwrap_or_else(|| panic!("{key} in {dict}"));
        let rest = dict[at + key.len() + 3..].trim_start();
        if let Some(r) = rest.strip_prefix('(') {
            r[..r.find(')').unwrap()].to_string()
        } else if let Some(r) = rest.strip_prefix('\'') {
            r[..r.find('\'').unwrap()].to_string()
        } else {
            rest[..rest.find(',').unwrap()].trim().to_string()
        }
    };
    assert_eq!(field("fortran_order"), "False");
    let shape: Vec<usize> = field("shape")
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| s.trim().parse().unwrap())
        .collect();
    assert_eq!(shape.len(), 3);
    let bytes = match field("descr").as_str() {
        "|u1" => 1,
        "<u4" => 4,
        other => panic!("descr {other}"),
    };
    let data = &b[10 + len..];
    assert_eq!(data.len(), shape.iter().product::<usize>() * bytes);
    // C order (nz, ny, nx): x fastest.
    Read {
        size: [shape[2], shape[1], shape[0]],
        values: values(data, bytes, false),
    }
}

fn read_nhdr(path: &Path) -> Read {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("NRRD0004"));
    let mut f = HashMap::new();
    for line in lines {
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let (k, v) = line.split_once(": ").unwrap_or_else(|| panic!("{line}"));
        f.insert(k.to_string(), v.to_string());
    }
    assert_eq!(f["dimension"], "3");
    assert_eq!(f["encoding"], "raw");
    assert_eq!(f["endian"], "little");
    assert_eq!(f["space directions"], "(1,0,0) (0,1,0) (0,0,1)");
    let size: Vec<usize> = f["sizes"].split(' ').map(|s| s.parse().unwrap()).collect();
    let bytes = match f["type"].as_str() {
        "uint8" => 1,
        "uint32" => 4,
        t => panic!("type {t}"),
    };
    let data = std::fs::read(path.parent().unwrap().join(&f["data file"])).unwrap();
    assert_eq!(data.len(), size.iter().product::<usize>() * bytes);
    Read {
        size: [size[0], size[1], size[2]],
        values: values(&data, bytes, false),
    }
}

fn read_mhd(path: &Path) -> Read {
    let text = std::fs::read_to_string(path).unwrap();
    let mut f = HashMap::new();
    let mut keys = Vec::new();
    for line in text.lines() {
        let (k, v) = line.split_once(" = ").unwrap_or_else(|| panic!("{line}"));
        keys.push(k.to_string());
        f.insert(k.to_string(), v.to_string());
    }
    assert_eq!(keys.first().map(String::as_str), Some("ObjectType"));
    assert_eq!(keys.last().map(String::as_str), Some("ElementDataFile"));
    assert_eq!(f["NDims"], "3");
    assert_eq!(f["BinaryDataByteOrderMSB"], "False");
    assert_eq!(f["ElementSpacing"], "1 1 1");
    let size: Vec<usize> = f["DimSize"]
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    let bytes = match f["ElementType"].as_str() {
        "MET_UCHAR" => 1,
        "MET_UINT" => 4,
        t => panic!("type {t}"),
    };
    let data = std::fs::read(path.parent().unwrap().join(&f["ElementDataFile"])).unwrap();
    Read {
        size: [size[0], size[1], size[2]],
        values: values(&data, bytes, false),
    }
}

fn read_vtk(path: &Path) -> Read {
    let b = std::fs::read(path).unwrap();
    let mut at = 0;
    let mut line = || {
        let end = at + b[at..].iter().position(|&c| c == b'\n').unwrap();
        let l = String::from_utf8(b[at..end].to_vec()).unwrap();
        at = end + 1;
        l
    };
    assert_eq!(line(), "# vtk DataFile Version 3.0");
    let _title = line();
    assert_eq!(line(), "BINARY");
    assert_eq!(line(), "DATASET STRUCTURED_POINTS");
    let dims: Vec<usize> = line()
        .strip_prefix("DIMENSIONS ")
        .unwrap()
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    assert!(line().starts_with("ORIGIN "));
    assert_eq!(line(), "SPACING 1 1 1");
    let n: usize = line().strip_prefix("POINT_DATA ").unwrap().parse().unwrap();
    assert_eq!(n, dims.iter().product::<usize>());
    let scalars = line();
    let bytes = if scalars.ends_with(" unsigned_char 1") {
        1
    } else if scalars.ends_with(" unsigned_int 1") {
        4
    } else {
        panic!("{scalars}")
    };
    assert_eq!(line(), "LOOKUP_TABLE default");
    let data = &b[at..at + n * bytes];
    assert_eq!(&b[at + n * bytes..], b"\n");
    Read {
        size: [dims[0], dims[1], dims[2]],
        values: values(data, bytes, true),
    }
}

/// What the box holds in `region`: occupancy from the box's bits, labels
/// (id + 1) and species (index + 1) from each particle's analytic shape
/// voxelised and placed at its anchor — not through voxpack's label code.
fn expected(grid: &Grid, setup: &Setup, ps: &[Particle], data: Data, r: &Region) -> Read {
    let d = grid.dims();
    let size = r.size().map(|n| n as usize);
    let mut owner = HashMap::new();
    if data != Data::Occupancy {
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

const SCENE: &str = r#"
seed = 11
[box]
nx = 70
ny = 26
nz = 40
x = "wall"
[stop]
max_steps = 250
[output]
bulk_margin = 3
[[species]]
name = "ball"
shape = "sphere"
count = 60
[species.sizes]
table = [[5.0, 0.5], [7.0, 0.5]]
[[species]]
name = "brick"
shape = "cuboid"
size = [9, 4, 3]
count = 60
"#;

#[test]
fn exports_read_back_equal_the_box() {
    let engine = common::run_scene(SCENE);
    let setup = engine.setup().clone();
    let p = Packing::of_engine(&engine);
    let d = p.dims();
    let dir = tempfile::tempdir().unwrap();
    let regions = [
        Region::whole(d),
        RegionSpec::parse("--region", "5:66,3:20,2:31")
            .unwrap()
            .resolve("--region", d, Region::whole(d))
            .unwrap(),
    ];
    for (ri, region) in regions.iter().enumerate() {
        for data in [Data::Occupancy, Data::Labels, Data::Species] {
            // A small budget: several slabs.
            let stem = dir.path().join(format!("{}_{ri}", data.name()));
            let req = Request {
                stem: stem.clone(),
                formats: vec![Format::Raw, Format::Npy, Format::Vtk],
                data,
                region: *region,
                memory_bytes: match data.element() {
                    export::Element::U8 => 300 << 10,
                    export::Element::U32 => 360 << 10,
                },
                overwrite: false,
                source: "test".into(),
            };
            let report = export::export(&p, &req).unwrap();
            assert!(report.slabs > 1, "{report:?}");
            assert_eq!(report.files.len(), 5);
            let want = expected(engine.grid(), &setup, engine.particles(), data, region);
            assert!(want.values.iter().any(|&v| v > 1) || data == Data::Occupancy);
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
    let dir = tempfile::tempdir().unwrap();
    for data in [Data::Occupancy, Data::Labels] {
        let req = Request {
            stem: dir.path().join(data.name()),
            formats: vec![Format::Raw, Format::Npy],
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
    let dir = tempfile::tempdir().unwrap();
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
    assert!(
        export::export(&p, &req)
            .unwrap_err()
            .to_string()
            .contains("export format")
    );
}

// ---------------------------------------------------------------------------
// The commands.

fn voxpack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_voxpack"))
        .args(args)
        .output()
        .expect("run voxpack")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn stats_and_export_commands_on_a_finished_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.path().join("out");
    let o = voxpack(&["run", s(&scene), "--out", s(&out), "--quiet", "-j", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let summary = std::fs::read(out.join("summary.json")).unwrap();

    // stats recomputes the same summary the run wrote.
    let o = voxpack(&["stats", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    for want in [
        "packing fraction (solid voxels / voxels): box ",
        "bulk region x 3:67, y 0:26, z 3:",
        "species ball: ",
        "species brick: ",
        "roughness Sq ",
        "coordination number mean ",
        " in the box, ",
    ] {
        assert!(t.contains(want), "{want}: {t}");
    }
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);

    // A given bulk region, printed; --no-write leaves the folder alone.
    let o = voxpack(&["stats", s(&out), "--bulk", "10:60,:,5:15", "--no-write"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("bulk region x 10:60, y 0:26, z 5:15 (x given, y periodic, z given"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    let o = voxpack(&["stats", s(&out), "--bulk-margin", "2"]);
    assert!(o.status.success());
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["bed"]["bulk_margin"], 2);
    assert_eq!(v["bed"]["bulk"]["x"], serde_json::json!([2, 68]));

    // Bad options: one line naming the option and the value; exit code 1.
    for (args, want) in [
        (
            vec!["--bulk", "0:80,:,:"],
            "x range 0:80 ends past the box (nx = 70",
        ),
        (vec!["--bulk", "1:2"], "`1:2`: 1 part(s)"),
        (
            vec!["--memory-mib", "0"],
            "`--memory-mib`: 0.0 MiB is too small",
        ),
    ] {
        let mut a = vec!["stats", s(&out)];
        a.extend(args);
        let o = voxpack(&a);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(want), "{want}: {}", text(&o));
    }
    let o = voxpack(&["stats", s(&dir.path().join("nothing"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("is not a folder"), "{}", text(&o));

    // export: labels of a region as npy and raw; read back.
    let o = voxpack(&[
        "export",
        s(&out),
        "--format",
        "npy,raw",
        "--data",
        "labels",
        "--region",
        "0:20,:,0:10",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let npy = out.join("labels_x0-20_y0-26_z0-10.npy");
    assert!(text(&o).contains(s(&npy)), "{}", text(&o));
    let a = read_npy(&npy);
    assert_eq!(a.size, [20, 26, 10]);
    assert_eq!(read_nhdr(&out.join("labels_x0-20_y0-26_z0-10.nhdr")), a);
    // The whole box as occupancy, to a stem of one's own.
    let stem = dir.path().join("vol");
    let o = voxpack(&[
        "export",
        s(&out),
        "--format",
        "raw,npy,vtk",
        "--out",
        s(&stem),
        "--memory-mib",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let occ = read_npy(&dir.path().join("vol.npy"));
    assert_eq!(occ.size, [70, 26, 40]);
    assert_eq!(read_vtk(&dir.path().join("vol.vtk")), occ);
    let bits = std::fs::read(out.join("box.bits")).unwrap();
    let ones: u64 = bits.iter().map(|b| b.count_ones() as u64).sum();
    assert_eq!(occ.values.iter().map(|&v| v as u64).sum::<u64>(), ones);
    // Again: refused, nothing replaced.
    let o = voxpack(&["export", s(&out), "--out", s(&stem), "--format", "npy"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("vol.npy: exists already"), "{}", text(&o));
    let o = voxpack(&["export", s(&out), "--region", "0:20,0:30,:"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("y range 0:30 ends past the box (ny = 26"),
        "{}",
        text(&o)
    );
}

#[test]
fn stats_of_a_run_stopped_at_a_checkpoint() {
    use voxpack::checkpoint::{self, FileSum, RunMeta};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("scene.toml"), SCENE).unwrap();
    let mut engine = voxpack::Engine::in_memory(Setup::parse(SCENE).unwrap()).unwrap();
    for _ in 0..30 {
        engine.step_once();
    }
    assert!(engine.stop_reason().is_none() && engine.waiting() > 0);
    let meta = RunMeta {
        settle_rule: true,
        slab_limit: None,
        scene_file: FileSum {
            file: "scene.toml".into(),
            bytes: SCENE.len() as u64,
            crc32: checkpoint::crc32(SCENE.as_bytes()),
        },
        shape_files: Vec::new(),
        wall_seconds: 0.25,
        checkpoints: 0,
    };
    checkpoint::save(&out, &engine, &meta).unwrap();
    let o = voxpack(&["stats", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("step 30 (not finished"), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["stop"]["kind"], "running");
    assert_eq!(v["steps"], 30);
    assert_eq!(v["wall_seconds"], 0.25);
    assert!(v["threads"].is_null());
    let n = engine.particles().len() as u64;
    assert_eq!(v["particles"]["inserted"].as_u64().unwrap(), n);
    assert_eq!(v["particles"]["waiting"].as_u64().unwrap(), 120 - n);
    assert_eq!(
        v["particles"]["settled"].as_u64().unwrap()
            + v["particles"]["still_moving"].as_u64().unwrap(),
        n
    );
    // The run goes on from the same checkpoint afterwards.
    let o = voxpack(&["resume", s(&out), "-q", "-j", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_ne!(v["stop"]["kind"], "running");
}
