//! Which rank sweeps which moves of a distributed step (`engine/ranks.rs`):
//! the ranks' blocks of the box ([`Block`]: some layers and some rows, a
//! periodic y wrapping), a job's movers cut into runs that each fit one
//! rank's window in z and y ([`cut_runs`]), the rank that sweeps each
//! ([`holder`]), and the census of how a step's jobs fall to the ranks
//! ([`PhaseCensus`]), which the layout's choice and its reports count.
//! Functions of the particles and the blocks only, so the same on every
//! rank.

use crate::catalog::Catalog;
use crate::particle::Particle;

/// A block of the box: layers `z.0..z.1` and rows `y.0..y.1`. The rows of
/// a window may pass 0 or ny on a periodic y (they wrap there); `(0, ny)`
/// is every row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    pub z: (u32, u32),
    pub y: (i64, i64),
}

/// Rows `[lo, hi)` of a box of `ny` rows, on a periodic y or not
/// (`periodic`).
#[derive(Debug, Clone, Copy)]
pub(super) struct Rows {
    pub(super) ny: i64,
    pub(super) periodic: bool,
}

impl Rows {
    /// Whether rows `[lo, hi)` lie inside `w` (a block's rows).
    pub(super) fn inside(self, (lo, hi): (i64, i64), w: (i64, i64)) -> bool {
        w.1 - w.0 >= self.ny || self.shifts().any(|k| w.0 <= lo + k && hi + k <= w.1)
    }

    /// Whether rows `[lo, hi)` share a row with `w`.
    pub(super) fn meet(self, (lo, hi): (i64, i64), w: (i64, i64)) -> bool {
        w.1 - w.0 >= self.ny || self.shifts().any(|k| lo + k < w.1 && w.0 < hi + k)
    }

    /// Whether row `y` lies in `w`.
    pub(super) fn holds(self, y: i64, w: (i64, i64)) -> bool {
        self.inside((y, y + 1), w)
    }

    /// `[lo, hi)` moved by whole boxes on a periodic y to lie nearest to
    /// `[at_lo, at_hi)`.
    pub(super) fn near(self, (lo, hi): (i64, i64), (at_lo, at_hi): (i64, i64)) -> (i64, i64) {
        let gap = |k: i64| (lo + hi + 2 * k - at_lo - at_hi).abs();
        let k = self.shifts().min_by_key(|&k| gap(k)).expect("a shift");
        (lo + k, hi + k)
    }

    /// The shifts of a row that name the same row (no allocation: this is
    /// asked for every mover of every step).
    pub(super) fn shifts(self) -> impl Iterator<Item = i64> {
        let n = if self.periodic { 3 } else { 1 };
        [0, -self.ny, self.ny].into_iter().take(n)
    }

    /// Row `y` in `0..ny`.
    pub(super) fn wrap(self, y: i64) -> i64 {
        y.rem_euclid(self.ny)
    }
}

/// How one phase's jobs fall to the ranks ([`Engine::rank_census`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PhaseCensus {
    /// Jobs of the phase (1 for the serial remainder).
    pub jobs: usize,
    /// Rounds of runs: the most runs any one job is cut into.
    pub rounds: usize,
    /// Runs (shares of a job) each rank sweeps, by rank.
    pub runs: Vec<usize>,
    /// Trial moves each rank sweeps, by rank.
    pub moves: Vec<usize>,
    /// Trial moves on the critical path: for each round, those of the
    /// rank that sweeps the most in it (the ranks sweep a round at once,
    /// the rounds one after the other).
    pub path: usize,
}

/// The census of one phase's `runs` (job by job) over `ranks` ranks.
pub(super) fn census_of(runs: &[Vec<Run>], ranks: usize) -> PhaseCensus {
    let rounds = runs.iter().map(Vec::len).max().unwrap_or(0);
    let mut c = PhaseCensus {
        jobs: runs.len(),
        rounds,
        runs: vec![0; ranks],
        moves: vec![0; ranks],
        path: 0,
    };
    for run in runs.iter().flatten() {
        c.runs[run.rank] += 1;
        c.moves[run.rank] += run.movers.len();
    }
    let mut round = vec![0; ranks];
    for t in 0..rounds {
        round.fill(0);
        for run in runs.iter().filter_map(|rs| rs.get(t)) {
            round[run.rank] += run.movers.len();
        }
        c.path += round.iter().max().unwrap_or(&0);
    }
    c
}

/// One rank's share of a job: the table positions of its movers in
/// visiting order, the layers `[lo, hi)` they reach and their rows
/// `rows` (unwrapped), the rank that sweeps it.
pub(super) struct Run {
    pub(super) rank: usize,
    pub(super) movers: Vec<usize>,
    pub(super) lo: u32,
    pub(super) hi: u32,
    pub(super) rows: (i64, i64),
}

/// The blocks each rank holds and owns, by rank ([`Exchange::windows`],
/// [`Exchange::owned`]).
pub(super) type RankLayers<'a> = (&'a [Block], &'a [Block]);

/// Cuts a job's movers (table position, layers and rows of their reach,
/// in visiting order) into runs that each fit one rank's window: a run
/// grows while some window holds all its reaches, and goes to the rank
/// that owns the middle of its block if that rank's window holds it, else
/// to the holder whose window is most centred on it ([`holder`]).
pub(super) fn cut_runs(
    movers: impl Iterator<Item = (usize, (u32, u32), (i64, i64))>,
    (windows, owned): RankLayers,
    rows: Rows,
) -> Vec<Run> {
    let holds = |lo: u32, hi: u32, ys: (i64, i64)| {
        windows
            .iter()
            .any(|w| w.z.0 <= lo && hi <= w.z.1 && rows.inside(ys, w.y))
    };
    let mut runs: Vec<Run> = Vec::new();
    let mut cur: Option<Run> = None;
    for (i, (lo, hi), ys) in movers {
        if let Some(run) = &mut cur {
            let ys = rows.near(ys, run.rows);
            let (l, h) = (run.lo.min(lo), run.hi.max(hi));
            let span = (run.rows.0.min(ys.0), run.rows.1.max(ys.1));
            if span.1 - span.0 <= rows.ny && holds(l, h, span) {
                (run.lo, run.hi, run.rows) = (l, h, span);
                run.movers.push(i);
                continue;
            }
            runs.push(cur.take().expect("a run"));
        }
        cur = Some(Run {
            rank: 0,
            movers: vec![i],
            lo,
            hi,
            rows: ys,
        });
    }
    runs.extend(cur);
    for run in &mut runs {
        run.rank = holder(windows, owned, (run.lo, run.hi), run.rows, rows);
    }
    runs
}

/// The rank to sweep layers `[lo, hi)` of rows `ys`: the owner of their
/// middle if its window holds them, else, of the ranks whose window holds
/// them, the one whose window is most centred on them (in z, then in y),
/// the lowest on a tie.
pub(super) fn holder(
    windows: &[Block],
    owned: &[Block],
    (lo, hi): (u32, u32),
    ys: (i64, i64),
    rows: Rows,
) -> usize {
    let middle = (lo + hi.max(lo + 1) - 1) / 2;
    let row = rows.wrap((ys.0 + ys.1.max(ys.0 + 1) - 1).div_euclid(2));
    let holds = |w: &Block| w.z.0 <= lo && hi <= w.z.1 && rows.inside(ys, w.y);
    let owner = owned
        .iter()
        .position(|o| o.z.0 <= middle && middle < o.z.1 && rows.holds(row, o.y));
    if let Some(r) = owner
        && holds(&windows[r])
    {
        return r;
    }
    let mid = lo as i64 + hi as i64;
    let off_y = |w: &Block| {
        if w.y.1 - w.y.0 >= rows.ny {
            return 0;
        }
        let near = rows.near(ys, w.y);
        (w.y.0 + w.y.1 - (near.0 + near.1)).abs()
    };
    (0..windows.len())
        .filter(|&r| holds(&windows[r]))
        .min_by_key(|&r| {
            let w = &windows[r];
            ((w.z.0 as i64 + w.z.1 as i64 - mid).abs(), off_y(w))
        })
        .expect("every reach lies in some rank's window")
}

/// The rows `[lo, hi)` a particle can touch this step, as
/// `engine/cells.rs` counts them: clipped to the box at walls; on a
/// periodic y they may pass 0 or ny.
pub(super) fn reach_rows(p: &Particle, catalog: &Catalog, rows: Rows) -> (i64, i64) {
    let (lo, hi) = catalog.reach_y(p.species);
    let y = p.pos[1] as i64;
    if rows.periodic {
        (y + lo, y + hi)
    } else {
        ((y + lo).max(0), (y + hi).min(rows.ny))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z_blocks(ranges: &[(u32, u32)]) -> Vec<Block> {
        ranges.iter().map(|&z| Block { z, y: (0, 100) }).collect()
    }

    const ROWS: Rows = Rows {
        ny: 100,
        periodic: true,
    };

    #[test]
    fn runs_fit_a_window_and_keep_the_order() {
        let windows = z_blocks(&[(0, 30), (10, 50), (30, 60)]);
        let owned = z_blocks(&[(0, 20), (20, 40), (40, 60)]);
        let all = (0, 100);
        let movers = [
            (0, (2, 8), all),
            (1, (5, 25), all),
            (2, (20, 40), all),
            (3, (35, 45), all),
            (4, (44, 58), all),
        ];
        let runs = cut_runs(movers.into_iter(), (&windows, &owned), ROWS);
        let order: Vec<usize> = runs.iter().flat_map(|r| r.movers.clone()).collect();
        assert_eq!(order, vec![0, 1, 2, 3, 4]);
        for r in &runs {
            let w = windows[r.rank].z;
            assert!(w.0 <= r.lo && r.hi <= w.1, "{:?}", (r.lo, r.hi, w));
        }
        assert_eq!(runs.len(), 3);
        let h = |w: &[Block], o: &[Block], lo, hi| holder(w, o, (lo, hi), all, ROWS);
        assert_eq!(h(&windows, &owned, 0, 8), 0);
        // The owner of the middle sweeps what its window holds, however
        // off-centre its window is.
        assert_eq!(h(&windows, &owned, 22, 28), 1);
        let (w2, o2) = (
            z_blocks(&[(0, 10), (0, 100)]),
            z_blocks(&[(0, 5), (5, 100)]),
        );
        assert_eq!(h(&w2, &o2, 4, 9), 1);
        // Else the most centred holder.
        assert_eq!(h(&windows, &owned, 12, 30), 1);
        assert_eq!(h(&windows, &owned, 35, 58), 2);
    }

    #[test]
    fn runs_cut_in_y_wrap_a_periodic_seam() {
        // Two ranks of rows 0..50 and 50..100 with 10 rows of halo.
        let z = (0, 40);
        let owned = [Block { z, y: (0, 50) }, Block { z, y: (50, 100) }];
        let windows = [Block { z, y: (-10, 60) }, Block { z, y: (40, 110) }];
        // A particle across the seam (rows -4..6, or 96..106) lies in both
        // windows; the owner of its middle row (1, in rank 0) sweeps it.
        assert_eq!(holder(&windows, &owned, (0, 10), (-4, 6), ROWS), 0);
        assert_eq!(holder(&windows, &owned, (0, 10), (96, 106), ROWS), 0);
        assert_eq!(holder(&windows, &owned, (0, 10), (92, 102), ROWS), 1);
        let movers = [
            (0, (0, 10), (96, 106)),
            (1, (0, 10), (2, 12)),
            (2, (0, 10), (30, 40)),
            (3, (0, 10), (52, 62)),
            (4, (0, 10), (70, 80)),
            (5, (0, 10), (5, 15)),
        ];
        let runs = cut_runs(movers.into_iter(), (&windows, &owned), ROWS);
        let cut: Vec<(usize, Vec<usize>)> =
            runs.iter().map(|r| (r.rank, r.movers.clone())).collect();
        assert_eq!(cut, vec![(0, vec![0, 1, 2]), (1, vec![3, 4]), (0, vec![5])]);
        // On walls rows never wrap.
        let walls = Rows {
            ny: 100,
            periodic: false,
        };
        assert!(!walls.inside((95, 100), (-10, 60)));
        assert!(walls.inside((45, 55), (40, 110)));
        assert!(ROWS.meet((95, 105), (0, 10)) && !walls.meet((95, 100), (0, 10)));
    }
}
