//! Statistics on hand-built boxes with known answers: a single cube, a flat
//! layer, a tilted surface, touching and separated particles, per-species
//! fractions and a given bulk region.

use crate::common::boxes::{block, build, close, options, packing};
use voxpack::error::{Error, Setting};
use voxpack::stats::{self, RegionSpec};
use voxpack::{Dims, Grid, Sprite};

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
    // Label slabs of one layer (two layers' budget) find the same contacts,
    // I–J across a slab border included; and so do bands of rows of one
    // layer, down to the least budget: three rows of two layers.
    let two_layers = 2 * 30 * 20 * 4;
    let c = stats::contacts::contacts(&p, &stats::ZIndex::new(&p), two_layers).unwrap();
    assert_eq!(c.slab_layers, 1);
    assert_eq!(c.pair_list, m.contacts.pair_list);
    let row = 30 * 4;
    for budget in [two_layers - 1, 2 * 7 * row, 2 * 4 * row, 2 * 3 * row] {
        let c = stats::contacts::contacts(&p, &stats::ZIndex::new(&p), budget).unwrap();
        assert!(c.slab_bytes <= budget, "{budget}: {}", c.slab_bytes);
        assert_eq!(c.pair_list, m.contacts.pair_list, "budget {budget}");
        assert_eq!(c.coordination, m.contacts.coordination, "budget {budget}");
        assert_eq!(c.floor, m.contacts.floor, "budget {budget}");
        assert_eq!(c.wall, m.contacts.wall, "budget {budget}");
    }
    let e = stats::contacts::contacts(&p, &stats::ZIndex::new(&p), 2 * 3 * row - 1).unwrap_err();
    assert!(
        matches!(&e, Error::Setting { setting: Setting::MemoryBudget, message } if message.contains("three rows of two")),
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
