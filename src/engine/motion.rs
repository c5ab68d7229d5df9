//! The movement rule (docs/design.md, §1) and the trial moves that apply it.
//!
//! Each step a particle draws −1 or +1 on every axis with probability ½;
//! an upward z part is kept only with the rebound probability, otherwise it
//! becomes 0. A trial that would put any voxel into another particle, a
//! wall, the floor or past the top of the box is rejected.

use super::hints::Hints;
use crate::grid::{Dims, GridView, RawWords, RowWords, Seg, SegList};
use crate::particle::Particle;
use crate::rng::{stream, unit_f64};
use crate::sprite::{Sprite, StepList, StepSeg, direction_index};
use rand_xoshiro::rand_core::Rng;

/// The parameters of the reference rule.
#[derive(Debug, Clone, Copy)]
pub struct MoveRule {
    pub seed: u64,
    pub rebound: f64,
    /// Probability of an upward kick (z part +1 whatever the rebound);
    /// 0 outside shaking, and then no number is drawn for it.
    pub kick: f64,
}

impl MoveRule {
    /// The trial displacement of particle `id` at `step`.
    #[inline]
    pub fn draw(&self, id: u32, step: u64) -> [i64; 3] {
        self.draw_from(&mut stream(self.seed, id as u64, step))
    }

    /// The trial displacement, drawn from the particle's stream `rng` (a
    /// rotation, if any, is drawn from the same stream after it).
    #[inline]
    pub fn draw_from(&self, rng: &mut impl Rng) -> [i64; 3] {
        self.draw_with::<true>(rng)
    }

    /// [`MoveRule::draw_from`] compiled with (`KICK`) or without the test
    /// for kicks; without, `kick` must be 0. Both draw the same numbers.
    #[inline]
    pub fn draw_with<const KICK: bool>(&self, rng: &mut impl Rng) -> [i64; 3] {
        let r = rng.next_u64();
        let sign = |bit: u32| if r >> bit & 1 == 1 { 1 } else { -1 };
        let mut d = [sign(0), sign(1), sign(2)];
        if KICK && self.kick > 0.0 && unit_f64(rng) < self.kick {
            d[2] = 1;
        } else if d[2] == 1 && unit_f64(rng) >= self.rebound {
            d[2] = 0;
        }
        d
    }
}

/// The anchor after moving `origin` by `d`, wrapped on periodic axes, or
/// `None` when the voxels of `segs` (offsets from the anchor) would leave
/// the box through a wall, the floor or the top.
#[inline]
pub fn moved_origin(
    dims: &Dims,
    segs: &SegList,
    origin: [i64; 3],
    d: [i64; 3],
) -> Option<[i64; 3]> {
    let mut out = [0; 3];
    let sizes = [dims.nx as i64, dims.ny as i64, dims.nz as i64];
    let periodic = [dims.periodic_x, dims.periodic_y, false];
    for a in 0..3 {
        let v = origin[a] + d[a];
        out[a] = if periodic[a] {
            v.rem_euclid(sizes[a])
        } else if v + segs.lo[a] < 0 || v + segs.hi[a] > sizes[a] {
            return None;
        } else {
            v
        };
    }
    Some(out)
}

/// Tries to move `p` by `d` testing only the leading shell and updating
/// only the leading and trailing shells. Returns whether it moved.
///
/// `p` must be drawn in the box (as every particle of a run is). Then, once
/// the leading shell is found void, drawing it and erasing the trailing
/// shell is flipping both, which [`Sprite::change`] does in one pass.
#[inline]
pub fn try_shell_move(view: &mut GridView, sprite: &Sprite, p: &mut Particle, d: [i64; 3]) -> bool {
    let origin = p.origin();
    let Some(new) = moved_origin(&view.dims(), &sprite.full, origin, d) else {
        return false;
    };
    let dir = direction_index(d);
    if view.hits(&sprite.lead[dir], origin) {
        return false;
    }
    view.flip(&sprite.change[dir], origin);
    p.pos = new.map(|v| v as i32);
    true
}

/// [`try_shell_move`] in one pass, with the same outcome and the same box
/// after it: each segment of the move's [`StepList`] has its leading
/// voxels tested and its changed voxels flipped before the next is looked
/// at; a collision flips the segments passed back. An accepted move so
/// walks the rows it changes once instead of testing the leading shell and
/// then flipping both shells (250 segments instead of 157 + 250 for a
/// diagonal move of a sphere of d = 17), a rejected one walks twice what
/// it tested: the cheaper of the two for a particle that moved last time
/// (falling), the dearer for a settled one. A move that wraps a periodic
/// axis takes [`try_shell_move`].
#[inline]
pub fn try_shell_move_eager(
    view: &mut GridView,
    sprite: &Sprite,
    p: &mut Particle,
    d: [i64; 3],
) -> bool {
    let origin = p.origin();
    let Some(new) = moved_origin(&view.dims(), &sprite.full, origin, d) else {
        return false;
    };
    let dir = direction_index(d);
    let (from, to) = touched(sprite, d);
    let Some((words, base)) = view.unwrapped(from, to, origin) else {
        return try_shell_move(view, sprite, p, d);
    };
    let list = &sprite.step[dir];
    let ok = match words {
        RawWords::Owned(mut w) => step_in_one_pass(&mut w, base, origin[0], list),
        RawWords::Shared(mut w) => step_in_one_pass(&mut w, base, origin[0], list),
    };
    if !ok {
        return false;
    }
    p.pos = new.map(|v| v as i32);
    true
}

/// Tests and flips the segments of `list` at row index `base` and x anchor
/// `ox` one by one (see [`try_shell_move_eager`]); on a collision flips
/// back those passed and returns false.
#[inline]
fn step_in_one_pass(words: &mut impl RowWords, base: i64, ox: i64, list: &StepList) -> bool {
    let (leading, trailing) = list.segs.split_at(list.leading);
    for (k, s) in leading.iter().enumerate() {
        let (i, lo, hi) = place(base, ox, s.row_off, s.x, s.lead);
        if words.load(i) & lo != 0 || (hi != 0 && words.load(i + 1) & hi != 0) {
            for s in &leading[..k] {
                flip_step_seg(words, base, ox, s);
            }
            return false;
        }
        flip_step_seg(words, base, ox, s);
    }
    for s in trailing {
        flip_step_seg(words, base, ox, s);
    }
    true
}

/// [`try_shell_move`] for particle `p` with the segment that blocked its
/// last trial of this move tested first ([`Hints`]), and the segment that
/// blocks this one remembered: the same outcome and the same box after it.
/// A move that wraps a periodic axis takes [`try_shell_move`].
#[inline]
pub fn try_shell_move_hinted(
    view: &mut GridView,
    sprite: &Sprite,
    p: &mut Particle,
    d: [i64; 3],
    hints: &Hints,
) -> bool {
    let origin = p.origin();
    let Some(new) = moved_origin(&view.dims(), &sprite.full, origin, d) else {
        return false;
    };
    let dir = direction_index(d);
    let (from, to) = touched(sprite, d);
    let Some((words, base)) = view.unwrapped(from, to, origin) else {
        return try_shell_move(view, sprite, p, d);
    };
    let at = (base, origin[0]);
    let ok = match words {
        RawWords::Owned(mut w) => hinted_in_place(&mut w, at, sprite, dir, p.id, d, hints),
        RawWords::Shared(mut w) => hinted_in_place(&mut w, at, sprite, dir, p.id, d, hints),
    };
    if !ok {
        return false;
    }
    p.pos = new.map(|v| v as i32);
    true
}

/// [`try_shell_move_hinted`] on the words at row index `base` and x
/// anchor `ox`: the remembered blocker, the leading shell, then the flips
/// of the step list; whether the move was made.
#[inline]
fn hinted_in_place(
    words: &mut impl RowWords,
    (base, ox): (i64, i64),
    sprite: &Sprite,
    dir: usize,
    id: u32,
    d: [i64; 3],
    hints: &Hints,
) -> bool {
    let lead = &sprite.lead[dir].segs;
    if let Some(s) = hints.blocker(id, d).and_then(|k| lead.get(k))
        && seg_hits(words, base, ox, s)
    {
        return false;
    }
    if let Some(k) = lead.iter().position(|s| seg_hits(words, base, ox, s)) {
        hints.set_blocker(id, d, k);
        return false;
    }
    for s in &sprite.step[dir].segs {
        flip_step_seg(words, base, ox, s);
    }
    true
}

/// The voxels a move by `d` of `sprite` touches, from its anchor: the
/// footprint at both places.
#[inline]
fn touched(sprite: &Sprite, d: [i64; 3]) -> ([i64; 3], [i64; 3]) {
    let (lo, hi) = (sprite.full.lo, sprite.full.hi);
    (
        std::array::from_fn(|a| lo[a] + d[a].min(0)),
        std::array::from_fn(|a| hi[a] + d[a].max(0)),
    )
}

/// The word index of `bits` of a segment at x offset `x` and row offset
/// `row_off`, placed at row index `base` and x anchor `ox`, and the two
/// words' parts of it (the second 0 when nothing spills).
#[inline(always)]
fn place(base: i64, ox: i64, row_off: i64, x: i32, bits: u64) -> (usize, u64, u64) {
    let x = ox + x as i64;
    let sh = (x & 63) as u32;
    (
        (base + row_off + (x >> 6)) as usize,
        bits << sh,
        (bits >> 1) >> (63 - sh),
    )
}

/// Whether a voxel of segment `s` is solid (unwrapped placement).
#[inline(always)]
fn seg_hits(words: &impl RowWords, base: i64, ox: i64, s: &Seg) -> bool {
    let (i, lo, hi) = place(base, ox, s.row_off, s.x, s.bits);
    words.load(i) & lo != 0 || (hi != 0 && words.load(i + 1) & hi != 0)
}

/// Flips the changed voxels of `s` (unwrapped placement).
#[inline(always)]
fn flip_step_seg(words: &mut impl RowWords, base: i64, ox: i64, s: &StepSeg) {
    let (i, lo, hi) = place(base, ox, s.row_off, s.x, s.change);
    words.xor(i, lo);
    if hi != 0 {
        words.xor(i + 1, hi);
    }
}

/// The reference the shell move must equal: remove the particle, test its
/// whole footprint at the new place, re-draw it where it ends up.
#[inline]
pub fn try_naive_move(view: &mut GridView, sprite: &Sprite, p: &mut Particle, d: [i64; 3]) -> bool {
    try_turn_move_redrawing(view, sprite, sprite, p, d, p.orient)
}

/// Tries to move `p` by `d` and turn it from the sprite `old` to the sprite
/// `new` of orientation `orient`. A turn changes the whole footprint, so no
/// precomputed shell serves; instead only the voxels of the new footprint
/// that the old one does not cover are tested, found row by row by a merge
/// of the two lists while testing (so a collision stops it early), and a
/// rejected turn touches the box only to read. Any overlap rejects the whole
/// trial.
pub fn try_turn_move(
    view: &mut GridView,
    old: &Sprite,
    new: &Sprite,
    p: &mut Particle,
    d: [i64; 3],
    orient: u32,
) -> bool {
    let origin = p.origin();
    let Some(to) = moved_origin(&view.dims(), &new.full, origin, d) else {
        return false;
    };
    let mut uncovered = new.full.uncovered(&old.full, d);
    if view.hits_mapped(&new.full, to, |s| uncovered.bits(s)) {
        return false;
    }
    turn_to(view, (old, new), p, to, orient);
    true
}

/// Moves `p` from its anchor and sprite `old` to anchor `to` and sprite
/// `new` of orientation `orient`, once the trial is accepted.
#[inline]
fn turn_to(
    view: &mut GridView,
    (old, new): (&Sprite, &Sprite),
    p: &mut Particle,
    to: [i64; 3],
    orient: u32,
) {
    view.erase(&old.full, p.origin());
    view.draw(&new.full, to);
    p.pos = to.map(|v| v as i32);
    p.orient = orient;
}

/// [`try_turn_move`] with the voxel that blocked the last trial of this
/// move tested first ([`Hints::turn_blocker`]), and the voxel that blocks
/// this one remembered: the same outcome and the same box after it. The
/// remembered voxel decides only when the turned footprint covers it, the
/// old one does not, and it is solid: then it is another particle's, and
/// the trial collides. In a settled bed that one word replaces a merge
/// that reads about 16 rows of the box before it finds the collision.
pub fn try_turn_move_hinted(
    view: &mut GridView,
    (old, new): (&Sprite, &Sprite),
    p: &mut Particle,
    d: [i64; 3],
    orient: u32,
    hints: &Hints,
) -> bool {
    let origin = p.origin();
    let Some(to) = moved_origin(&view.dims(), &new.full, origin, d) else {
        return false;
    };
    let at = |v: [i64; 3]| std::array::from_fn(|a| origin[a] + v[a]);
    if let Some(v) = hints.turn_blocker(p.id, d, old.full.lo)
        && new.covers(std::array::from_fn(|a| v[a] - d[a]))
        && !old.covers(v)
        && view.solid_at(at(v)) == Some(true)
    {
        return false;
    }
    let mut uncovered = new.full.uncovered(&old.full, d);
    if let Some(u) = view.first_hit_mapped(&new.full, to, |s| uncovered.bits(s)) {
        let v = std::array::from_fn(|a| u[a] + d[a]);
        hints.set_turn_blocker(p.id, d, v, old.full.lo);
        return false;
    }
    turn_to(view, (old, new), p, to, orient);
    true
}

/// [`try_turn_move`] by another way, with the same outcome and the same box
/// after it: remove the particle, test its whole new footprint, draw it
/// back where it ends up (testing and drawing the new footprint in one pass,
/// [`GridView::draw_if_clear`]). It writes the old footprint even when the
/// trial is rejected, but tests each new voxel with one word operation
/// instead of a merge against the old footprint, so it is the cheaper of
/// the two when
/// the trial is likely to be accepted (a falling particle) and the dearer
/// when it is likely to collide early (a settled one).
pub fn try_turn_move_redrawing(
    view: &mut GridView,
    old: &Sprite,
    new: &Sprite,
    p: &mut Particle,
    d: [i64; 3],
    orient: u32,
) -> bool {
    let origin = p.origin();
    let Some(to) = moved_origin(&view.dims(), &new.full, origin, d) else {
        return false;
    };
    view.erase(&old.full, origin);
    if !view.draw_if_clear(&new.full, to) {
        view.draw(&old.full, origin);
        return false;
    }
    p.pos = to.map(|v| v as i32);
    p.orient = orient;
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_draws_every_axis_and_respects_rebound() {
        let never = MoveRule {
            seed: 3,
            rebound: 0.0,
            kick: 0.0,
        };
        let always = MoveRule {
            seed: 3,
            rebound: 1.0,
            kick: 0.0,
        };
        let half = MoveRule {
            seed: 3,
            rebound: 0.5,
            kick: 0.0,
        };
        let (mut up_half, mut down, n) = (0, 0, 20_000);
        for step in 0..n {
            let d = never.draw(5, step);
            assert!(d[0].abs() == 1 && d[1].abs() == 1);
            assert!(d[2] <= 0);
            assert_ne!(always.draw(5, step)[2], 0);
            match half.draw(5, step)[2] {
                1 => up_half += 1,
                -1 => down += 1,
                _ => {}
            }
        }
        // Down with probability 1/2, up with 1/4: loose 5-sigma bounds.
        let (n, up_half, down) = (n as f64, up_half as f64, down as f64);
        assert!((down / n - 0.5).abs() < 0.02, "{down}");
        assert!((up_half / n - 0.25).abs() < 0.02, "{up_half}");
    }

    #[test]
    fn kicks_send_moves_up_with_their_probability() {
        let kicked = MoveRule {
            seed: 3,
            rebound: 0.0,
            kick: 0.3,
        };
        let n = 20_000;
        let up = (0..n).filter(|&step| kicked.draw(5, step)[2] == 1).count() as f64;
        // Only kicks go up when rebound is 0.
        assert!((up / n as f64 - 0.3).abs() < 0.02, "{up}");
    }

    #[test]
    fn walls_floor_and_top_stop_a_move_and_periodic_axes_wrap() {
        let walls = Dims::new(20, 20, 20, false, false);
        let cube = Sprite::new(
            &crate::shape::ShapeSpec::Cuboid { size: [4.0; 3] }.voxelise(),
            &walls,
        );
        let c = &cube.full;
        assert_eq!(moved_origin(&walls, c, [0, 5, 5], [-1, 1, 1]), None);
        assert_eq!(moved_origin(&walls, c, [16, 5, 5], [1, 1, 1]), None);
        assert_eq!(moved_origin(&walls, c, [5, 5, 0], [1, 1, -1]), None);
        assert_eq!(moved_origin(&walls, c, [5, 5, 16], [1, 1, 1]), None);
        assert_eq!(
            moved_origin(&walls, c, [15, 5, 15], [1, 1, 1]),
            Some([16, 6, 16])
        );
        // Offsets below the anchor count too.
        let shifted = SegList {
            lo: [-2, 0, 0],
            hi: [2, 4, 4],
            ..c.clone()
        };
        assert_eq!(moved_origin(&walls, &shifted, [2, 5, 5], [-1, 1, 1]), None);
        assert_eq!(
            moved_origin(&walls, &shifted, [3, 5, 5], [-1, 1, 1]),
            Some([2, 6, 6])
        );
        let periodic = Dims::new(100, 37, 20, true, true);
        assert_eq!(
            moved_origin(&periodic, c, [0, 36, 5], [-1, 1, 0]),
            Some([99, 0, 5])
        );
    }

    /// A box of `dims` with random solid voxels at density `fill`, and a
    /// particle of `sprite` drawn at a random place that fits.
    fn cluttered(dims: Dims, sprite: &Sprite, fill: f64, seed: u64) -> (Vec<u64>, Particle) {
        use crate::rng::{below, unit_f64};
        let mut rng = stream(seed, 0, 0);
        let mut words = vec![0u64; dims.total_words()];
        for z in 0..dims.nz {
            for y in 0..dims.ny {
                for x in 0..dims.nx {
                    if unit_f64(&mut rng) < fill {
                        let (w, b) = dims.locate(x, y, z);
                        words[w] |= 1 << b;
                    }
                }
            }
        }
        let e = sprite.extent;
        let mut at = |n: u32, e: u32| below(&mut rng, (n - e + 1) as u64) as i32;
        let pos = [at(dims.nx, e[0]), at(dims.ny, e[1]), at(dims.nz, e[2])];
        let p = Particle {
            id: 3,
            species: 0,
            orient: 0,
            pos,
        };
        let mut view = GridView::new(dims, 0, &mut words);
        view.erase(&sprite.full, p.origin());
        view.draw(&sprite.full, p.origin());
        (words, p)
    }

    #[test]
    fn one_pass_and_hinted_moves_equal_the_shell_move() {
        let spec = crate::shape::ShapeSpec::Sphere { diameter: 9.0 };
        let mut hints = Hints::default();
        hints.grow(4);
        let (mut accepted, mut rejected) = (0, 0);
        for (k, periodic) in [false, true].into_iter().enumerate() {
            // Wide enough that rows span two words; periodic boxes wrap.
            let dims = Dims::new(70, 14, 16, periodic, periodic);
            let sprite = Sprite::new(&spec.voxelise(), &dims);
            for trial in 0..400u64 {
                let fill = [0.0, 0.002, 0.01, 0.05][trial as usize % 4];
                let (words, p) = cluttered(dims, &sprite, fill, 100 * k as u64 + trial);
                let d = MoveRule {
                    seed: trial,
                    rebound: 0.5,
                    kick: 0.0,
                }
                .draw(3, trial);
                let mut reference = (words.clone(), p);
                let ok = try_shell_move(
                    &mut GridView::new(dims, 0, &mut reference.0),
                    &sprite,
                    &mut reference.1,
                    d,
                );
                let mut eager = (words.clone(), p);
                let ok_eager = try_shell_move_eager(
                    &mut GridView::new(dims, 0, &mut eager.0),
                    &sprite,
                    &mut eager.1,
                    d,
                );
                // Twice: with whatever the hints hold, then with what the
                // first trial left in them.
                for _ in 0..2 {
                    let mut hinted = (words.clone(), p);
                    let ok_hinted = try_shell_move_hinted(
                        &mut GridView::new(dims, 0, &mut hinted.0),
                        &sprite,
                        &mut hinted.1,
                        d,
                        &hints,
                    );
                    assert_eq!((ok_hinted, &hinted), (ok, &reference), "{trial} {d:?}");
                }
                assert_eq!((ok_eager, &eager), (ok, &reference), "{trial} {d:?}");
                // The same on the box shared as atomic words (a strip's
                // view, here of all rows and layers).
                let (mut eager, mut hinted) = ((words.clone(), p), (words.clone(), p));
                fn shared(dims: Dims, w: &mut [u64]) -> GridView<'_> {
                    let w = crate::raw::atomic_words(w);
                    GridView::shared(dims, (0, dims.nz), (0, dims.ny), w)
                }
                let ok_eager =
                    try_shell_move_eager(&mut shared(dims, &mut eager.0), &sprite, &mut eager.1, d);
                let ok_hinted = try_shell_move_hinted(
                    &mut shared(dims, &mut hinted.0),
                    &sprite,
                    &mut hinted.1,
                    d,
                    &hints,
                );
                assert_eq!((ok_eager, &eager), (ok, &reference), "shared {trial} {d:?}");
                assert_eq!(
                    (ok_hinted, &hinted),
                    (ok, &reference),
                    "shared {trial} {d:?}"
                );
                if ok {
                    accepted += 1;
                } else {
                    rejected += 1;
                }
            }
        }
        assert!(accepted > 100 && rejected > 100, "{accepted} {rejected}");
    }

    #[test]
    fn hinted_turn_equals_the_turn_move() {
        use crate::shape::ShapeSpec;
        let mut hints = Hints::default();
        hints.grow(4);
        let (mut accepted, mut rejected, mut decided) = (0, 0, 0);
        for (k, periodic) in [false, true].into_iter().enumerate() {
            let dims = Dims::new(70, 18, 20, periodic, periodic);
            // Two footprints of one particle: its sprite now, and turned.
            let old = Sprite::new(
                &ShapeSpec::Ellipsoid {
                    size: [9.0, 7.0, 5.0],
                }
                .voxelise(),
                &dims,
            );
            let new = Sprite::new(
                &ShapeSpec::Ellipsoid {
                    size: [7.0, 9.0, 6.0],
                }
                .voxelise(),
                &dims,
            );
            for trial in 0..600u64 {
                let fill = [0.0, 0.01, 0.05, 0.2][trial as usize % 4];
                // A few boxes, each tried many times: the hints of one
                // box's trials meet the next trials there.
                let (words, p) = cluttered(dims, &old, fill, 100 * k as u64 + trial / 8);
                let rule = MoveRule {
                    seed: trial,
                    rebound: 0.5,
                    kick: 0.0,
                };
                let d = rule.draw(3, trial);
                let turned = if trial % 5 == 0 { &old } else { &new };
                let mut reference = (words.clone(), p);
                let ok = try_turn_move(
                    &mut GridView::new(dims, 0, &mut reference.0),
                    &old,
                    turned,
                    &mut reference.1,
                    d,
                    9,
                );
                let remembered = hints.turn_blocker(3, d, old.full.lo);
                let mut hinted = (words.clone(), p);
                let ok_hinted = try_turn_move_hinted(
                    &mut GridView::new(dims, 0, &mut hinted.0),
                    (&old, turned),
                    &mut hinted.1,
                    d,
                    9,
                    &hints,
                );
                assert_eq!((ok_hinted, &hinted), (ok, &reference), "{trial} {d:?}");
                // The same on shared words, with what that trial left.
                let mut shared = (words.clone(), p);
                let w = crate::raw::atomic_words(&mut shared.0);
                let ok_shared = try_turn_move_hinted(
                    &mut GridView::shared(dims, (0, dims.nz), (0, dims.ny), w),
                    (&old, turned),
                    &mut shared.1,
                    d,
                    9,
                    &hints,
                );
                assert_eq!(
                    (ok_shared, &shared),
                    (ok, &reference),
                    "shared {trial} {d:?}"
                );
                if ok {
                    accepted += 1;
                } else if moved_origin(&dims, &turned.full, p.origin(), d).is_some() {
                    rejected += 1;
                    // A collision leaves a voxel that blocks this move.
                    let v = hints.turn_blocker(3, d, old.full.lo).expect("remembered");
                    let o = p.origin();
                    let at: [i64; 3] = std::array::from_fn(|a| o[a] + v[a]);
                    let view = GridView::new(dims, 0, &mut shared.0);
                    assert_eq!(view.solid_at(at), Some(true), "{trial} {v:?}");
                    decided += (remembered == Some(v)) as u32;
                }
            }
        }
        assert!(accepted > 100 && rejected > 100, "{accepted} {rejected}");
        assert!(decided > 50, "{decided}");
    }
}
