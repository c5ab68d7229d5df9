//! The loop of a distributed run, the same on every rank: the start that
//! rank 0 hands the others, the steps ([`Engine::step_on_ranks`]), the
//! stop and checkpoint decisions taken together, the collective
//! checkpoint, and the results.
//!
//! Rank 0 holds the [`Session`] (the folder, its lock, the schedule, the
//! progress); its engine is rank 0's window, except while a checkpoint or
//! the results are written: then it is a whole-box engine over `box.bits`
//! memory-mapped, after every rank has written its owned layers into the
//! file, and the ordinary checkpoint and results code runs on it.

use super::layout::{self, Layout};
use super::sums::{self, BlockSums};
use super::window;
use super::world::{Net, Traffic};
use crate::checkpoint::table;
use crate::engine::{Block, Engine, EngineState, StopReason};
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::output::{RunInfo, write_results};
use crate::run::layout::{BOX_FILE, SCENE_FILE};
use crate::run::{Interrupt, Outcome, Progress, Session};
use crate::scene::{Scene, Setup};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What rank 0 tells the others once its session is open: enough to
/// build the same engine over their windows.
#[derive(Debug, Serialize, Deserialize)]
struct Start {
    dir: PathBuf,
    /// The scene's `stop.max_steps` as the folder's scene is read.
    scene_max_steps: u64,
    state: EngineState,
    max_steps: u64,
    ignore_settled: bool,
    threads: usize,
    slab_limit: Option<usize>,
    saved_step: Option<u64>,
}

/// The `Start` of a session that could not open: the others end with
/// its exit code.
#[derive(Debug, Serialize, Deserialize)]
enum Message {
    Go(Start),
    Fail(i32),
}

/// A session's rank 0 (holding the session) or another rank.
enum Host<'s> {
    Lead(&'s mut Session, &'s mut dyn Progress),
    Follow(Box<Engine>),
}

impl Host<'_> {
    fn engine(&mut self) -> &mut Engine {
        match self {
            Host::Lead(s, _) => s.engine_mut(),
            Host::Follow(e) => e,
        }
    }
}

/// The ranks' shared state of a run.
struct Ranks {
    net: Net,
    layout: Layout,
    /// The grid shape `VOXPACK_MPI_GRID` forces, if any.
    forced: Option<(usize, usize)>,
    /// This rank's sums of its owned block, for the checkpoints' CRC.
    sums: BlockSums,
    dir: PathBuf,
    saved_step: Option<u64>,
    /// How many times the layout was changed at a checkpoint.
    relaid: u64,
    /// A fault to inject, for the tests of a failing rank.
    fault: Option<(usize, u64, bool)>,
}

/// Set once rank 0 has sent its start: from then on the ranks are in
/// their collective calls, and a failure must end them all at once.
static STARTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Broadcasts rank 0's message (rank 0 passes it; the others get it).
fn share(message: Option<&Message>) -> Result<Message> {
    let none = vec![NO_BLOCK; super::world::rank_and_size().1];
    let mut net = Net::new(none.clone(), none);
    let mut bytes = match message {
        Some(m) => serde_json::to_vec(m).expect("a start encodes"),
        None => Vec::new(),
    };
    crate::engine::Exchange::broadcast(&mut net, 0, &mut bytes);
    STARTED.store(true, std::sync::atomic::Ordering::SeqCst);
    serde_json::from_slice(&bytes)
        .map_err(|e| Error::corrupt("rank 0's start message", e.to_string()))
}

/// Rank 0 failed with exit code `code` (its error printed): before its
/// start the other ranks are told and end with the same code; after it,
/// every rank is ended at once.
pub fn failed(code: i32) {
    if STARTED.load(std::sync::atomic::Ordering::SeqCst) {
        super::world::abort(code);
    }
    let _ = share(Some(&Message::Fail(code)));
}

/// Refuses what a distributed run cannot do yet: a scene with sleeping
/// (its change stamps are not exchanged).
pub fn check(setup: &Setup) -> Result<()> {
    if setup.scene().sleeping.is_some() {
        return Err(Error::value(
            "sleeping",
            "a distributed run (MPI) does not support [sleeping] yet; run it in one process",
        ));
    }
    Ok(())
}

/// Rank 0: drives `session` to its end with the other ranks (the
/// distributed [`crate::run::drive`]).
pub fn drive(
    session: &mut Session,
    interrupt: &Interrupt,
    progress: &mut dyn Progress,
) -> Result<Outcome> {
    let e = session.engine();
    check(e.setup())?;
    let dir = session.dir().to_path_buf();
    // box.bits holds the box of the session's checkpoint, which each rank
    // reads its window from.
    e.grid().save(&dir.join(BOX_FILE))?;
    let (max_steps, ignore_settled) = e.limits();
    let start = Start {
        dir,
        scene_max_steps: e.scene().stop.max_steps,
        state: e.state(),
        max_steps,
        ignore_settled,
        threads: session.threads(),
        slab_limit: e.slab_limit(),
        saved_step: session.saved_step(),
    };
    let mut particles = table::encode(e.particles());
    // The whole box goes (it is in the file) before the window is read.
    let dims = e.grid().dims();
    session.engine_mut().set_window(Grid::window(dims, 0, 0)?);
    let Message::Go(start) = share(Some(&Message::Go(start)))? else {
        unreachable!("rank 0 sent a start")
    };
    let (mut ranks, window) = Ranks::open(start, &mut particles)?;
    drop(session.swap_engine(window));
    let mut host = Host::Lead(session, progress);
    let end = ranks.step_loop(&mut host, interrupt);
    ranks.report(host.engine());
    let Host::Lead(session, _) = host else {
        unreachable!("rank 0 leads")
    };
    match end? {
        None => Ok(Outcome::Interrupted {
            step: session.engine().step(),
        }),
        Some(stop) => {
            let wall = session.wall();
            let info = RunInfo {
                wall_seconds: wall,
                stop,
                backing: session.backing_name().to_string(),
                threads: session.threads(),
                builds: session.builds().to_vec(),
            };
            let written = write_results(session.dir(), session.engine(), &info, session.figures())?;
            Ok(Outcome::Finished {
                stop,
                wall,
                fractions: written.fractions,
            })
        }
    }
}

/// Another rank: waits for rank 0's start, then steps with it to the end.
/// Returns the exit code rank 0 ends with (0, 3 for a full box, 130
/// interrupted).
pub fn follow(interrupt: &Interrupt) -> Result<i32> {
    let start = match share(None)? {
        Message::Fail(code) => return Ok(code),
        Message::Go(start) => start,
    };
    let mut particles = Vec::new();
    let (mut ranks, engine) = Ranks::open(start, &mut particles)?;
    let mut host = Host::Follow(Box::new(engine));
    let end = ranks.step_loop(&mut host, interrupt);
    ranks.report(host.engine());
    Ok(match end? {
        None => 130,
        Some(StopReason::BoxFull { .. }) => 3,
        Some(_) => 0,
    })
}

/// The block of a rank before the layout is known.
const NO_BLOCK: Block = Block {
    z: (0, 0),
    y: (0, 0),
};

/// The layout of `engine`'s table on `ranks` ranks, each axis balanced
/// between its particles and its length: of the grid shapes
/// ([`layout::shapes`]), the one whose ranks would sweep the next step's
/// decomposition fastest ([`Engine::rank_census`]: the fewest trial moves
/// on the critical path, each collective call counted as [`ROUND_MOVES`]
/// moves, one per round and, cut in y, one per particle inserted; a shape
/// with more cuts in y taken only when 5 % faster); for
/// an empty table the shape the bed the scene expects allows
/// ([`layout::shape_for`], `plan.rs`); or `forced`. The same on every
/// rank.
pub fn layout_of(engine: &Engine, ranks: usize, forced: Option<(usize, usize)>) -> Result<Layout> {
    let dims = engine.grid().dims();
    let halos = (engine.halo_rows(), engine.halo_layers());
    let centres = engine.reach_centres();
    if forced.is_some() || engine.particles().is_empty() {
        let plan = crate::plan::Plan::new(engine.setup());
        let depth = plan.bed_depth(engine.setup()).min(dims.nz as f64) as u32;
        let n = plan.particles as usize;
        let room =
            crate::engine::cells::room(engine.catalog(), dims, depth, n, engine.slab_limit());
        return Layout::chosen(dims, ranks, halos, &centres, room, forced);
    }
    let strips = engine.room_now().strips > 1;
    let layouts = layout::shapes(dims, ranks, strips)
        .into_iter()
        .map(|shape| Layout::of_grid(dims, shape, halos, &centres))
        .collect::<Result<Vec<Layout>>>()?;
    let blocks: Vec<(&[Block], &[Block])> = layouts
        .iter()
        .map(|l| (&l.windows[..], &l.owned[..]))
        .collect();
    // A collective call costs about ROUND_MOVES trial moves (20 to 50 µs
    // between nodes against 0.4 µs a move: runs/distributed/README.md); a
    // grid cut in y makes one per inserted particle.
    let scene = engine.setup().scene();
    let inserts = if engine.waiting() > 0 {
        (scene.insertion.per_event as u64 / scene.insertion.every.max(1)) as usize
    } else {
        0
    };
    let paths: Vec<usize> = engine
        .rank_census(&blocks)
        .iter()
        .zip(&layouts)
        .map(|(phases, l)| {
            let path: usize = phases.iter().map(|p| p.path + p.rounds * ROUND_MOVES).sum();
            path + if l.cut_in_y() {
                inserts * ROUND_MOVES
            } else {
                0
            }
        })
        .collect();
    // `shapes` lists the fewest cuts in y first.
    let mut best = 0;
    for (k, &path) in paths.iter().enumerate().skip(1) {
        if path * 20 < paths[best] * 19 {
            best = k;
        }
    }
    match layouts.into_iter().nth(best) {
        Some(l) => Ok(l),
        None => Layout::of_grid(dims, (1, ranks), halos, &centres),
    }
}

/// What a collective call costs in trial moves, for choosing a layout.
const ROUND_MOVES: usize = 100;

/// The grid shape `VOXPACK_MPI_GRID=RYxRZ` asks for (ranks along y and z),
/// for measuring one shape against another.
fn forced_grid() -> Result<Option<(usize, usize)>> {
    let Ok(v) = std::env::var("VOXPACK_MPI_GRID") else {
        return Ok(None);
    };
    let parsed = v
        .split_once('x')
        .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)));
    match parsed {
        Some((ry, rz)) if ry > 0 && rz > 0 => Ok(Some((ry, rz))),
        _ => Err(Error::option(
            "VOXPACK_MPI_GRID",
            format!("{v:?} is not RYxRZ (ranks along y x ranks along z, e.g. 2x1)"),
        )),
    }
}

impl Ranks {
    /// Every rank's engine over its window, from rank 0's `start` and its
    /// encoded table `particles` (rank 0 passes it; the others get it).
    fn open(start: Start, particles: &mut Vec<u8>) -> Result<(Ranks, Engine)> {
        let (rank, size) = super::world::rank_and_size();
        let mut net = Net::new(vec![NO_BLOCK; size], vec![NO_BLOCK; size]);
        crate::engine::Exchange::broadcast(&mut net, 0, particles);
        let dir = start.dir;
        let table_path = dir.join(crate::run::layout::TABLE_FILE);
        let particles = table::decode(&table_path, particles)?;
        let scene_path = dir.join(SCENE_FILE);
        let text = std::fs::read_to_string(&scene_path).map_err(|e| Error::io(&scene_path, e))?;
        let mut scene = Scene::parse_in(&text, &dir)?;
        scene.stop.max_steps = start.scene_max_steps;
        let setup = Setup::new(scene)?;
        let dims = setup.dims();
        // The engine first over no layers: its reach sets the halo.
        let mut engine = Engine::resume(setup, Grid::window(dims, 0, 0)?, particles, start.state)?;
        // The slab cap shapes the decomposition the layout follows.
        engine.set_slab_limit(start.slab_limit);
        let forced = forced_grid()?;
        let layout = layout_of(&engine, size, forced)?;
        engine.set_window(window::read(
            &dir.join(BOX_FILE),
            dims,
            &layout.windows[rank],
        )?);
        engine.set_limits(start.max_steps, start.ignore_settled);
        engine.set_threads(start.threads)?;
        let fault = std::env::var("VOXPACK_TEST_FAULT").ok().and_then(|v| {
            // `panic:RANK:STEP` or `error:RANK:STEP`.
            let mut it = v.split(':');
            let panic = it.next()? == "panic";
            Some((it.next()?.parse().ok()?, it.next()?.parse().ok()?, panic))
        });
        let ranks = Ranks {
            net: Net::new(layout.windows.clone(), layout.owned.clone()),
            sums: BlockSums::new(dims, &layout.owned[rank]),
            layout,
            forced,
            dir,
            saved_step: start.saved_step,
            relaid: 0,
            fault,
        };
        Ok((ranks, engine))
    }

    /// Steps to the stop rule or an interrupt (`None`), with checkpoints
    /// when rank 0's schedule says and a last one at the end.
    fn step_loop(&mut self, host: &mut Host, interrupt: &Interrupt) -> Result<Option<StopReason>> {
        const INTERRUPTED: u8 = 1;
        const CHECKPOINT: u8 = 2;
        let rank = crate::engine::Exchange::rank(&self.net);
        while host.engine().stop_reason().is_none() {
            host.engine().step_on_ranks(&mut self.net);
            let step = host.engine().step();
            if let Some((r, at, panic)) = self.fault
                && r == rank
                && at == step
            {
                if panic {
                    panic!("injected fault at step {step}");
                }
                return Err(Error::option(
                    "VOXPACK_TEST_FAULT",
                    format!("injected error at step {step}"),
                ));
            }
            // Every rank stops and checkpoints at the same step: an
            // interrupt seen by any rank, a checkpoint due by rank 0's
            // clock.
            let mut flags = interrupt.requested() as u8 * INTERRUPTED;
            if let Host::Lead(s, _) = host
                && s.checkpoint_due(step)
            {
                flags |= CHECKPOINT;
            }
            let flags = self.net.any(flags);
            if flags & INTERRUPTED != 0 {
                if let Host::Lead(s, p) = host {
                    p.ended(s);
                }
                self.checkpoint(host, false, false)?;
                return Ok(None);
            }
            if flags & CHECKPOINT != 0 {
                self.checkpoint(host, false, true)?;
            }
            if let Host::Lead(s, p) = host {
                p.stepped(s);
            }
        }
        if let Host::Lead(s, p) = host {
            p.ended(s);
        }
        let stop = host.engine().stop_reason();
        let step = host.engine().step();
        // The last checkpoint, and on rank 0 the whole-box engine kept for
        // the results.
        self.checkpoint(host, self.saved_step == Some(step), false)?;
        Ok(stop)
    }

    /// A checkpoint of every rank's layers: each writes its owned layers
    /// into `box.bits` and sums them; then rank 0 writes the checkpoint of a
    /// whole-box engine over the file, mapped, with the ranks' sums
    /// combined for its CRC. With `last`, rank 0 keeps that engine in its
    /// session for the results; with `written` too, the folder already
    /// holds this step's checkpoint and only the engine is made. With
    /// `relay` (a checkpoint the run goes on from), the ranks then take
    /// the layout of the table as it is now, each reading its new window
    /// from the file just written.
    fn checkpoint(&mut self, host: &mut Host, written: bool, relay: bool) -> Result<()> {
        let rank = crate::engine::Exchange::rank(&self.net);
        let path = self.dir.join(BOX_FILE);
        let step = host.engine().step();
        let last = host.engine().stop_reason().is_some() || written;
        let mut crc = None;
        if written {
            self.net.barrier();
        } else {
            let e = host.engine();
            window::write_owned(&path, e.grid(), &self.layout.owned[rank])?;
            let mut mine = Vec::new();
            for (at, sum, len) in self.sums.parts(e.grid(), e.particles(), e.catalog()) {
                mine.extend(at.to_le_bytes());
                mine.extend(sum.to_le_bytes());
                mine.extend(len.to_le_bytes());
            }
            // Every rank's block is in the file once this returns.
            let all = crate::engine::Exchange::gather_all(&mut self.net, &mine);
            let u64_at = |b: &[u8]| u64::from_le_bytes(b.try_into().expect("8 bytes"));
            let parts: Vec<sums::Part> = all
                .iter()
                .flat_map(|m| m.chunks_exact(20))
                .map(|b| {
                    let crc = u32::from_le_bytes(b[8..12].try_into().expect("4 bytes"));
                    (u64_at(&b[..8]), crc, u64_at(&b[12..20]))
                })
                .collect();
            crc = Some(sums::combine_parts(parts));
        }
        self.saved_step = Some(step);
        if let Host::Lead(s, _) = host {
            let dims = s.engine().grid().dims();
            if last {
                // The window's layers are in the file and no longer needed:
                // let them go before the whole box is mapped.
                s.engine_mut().set_window(Grid::window(dims, 0, 0)?);
            }
            let grid = Grid::open_mapped(dims, &path, s.folder().lock())?;
            let mut whole = s.engine().with_grid(grid)?;
            if let Some(crc) = crc {
                whole.know_box_crc(crc);
            }
            let window = s.swap_engine(whole);
            let saved = if written { Ok(()) } else { s.checkpoint() };
            if last {
                // The window goes; the results are measured on the whole box.
                drop(window);
            } else {
                drop(s.swap_engine(window));
            }
            saved?;
        }
        if relay && !last {
            self.relayout(host.engine())?;
        }
        Ok(())
    }

    /// Takes the layout of the table as it is now, if it differs: each
    /// rank reads its new window from `box.bits`, which holds this step's
    /// box (a checkpoint was just written).
    fn relayout(&mut self, engine: &mut Engine) -> Result<()> {
        let rank = crate::engine::Exchange::rank(&self.net);
        let layout = layout_of(engine, self.layout.owned.len(), self.forced)?;
        if layout == self.layout {
            return Ok(());
        }
        let dims = engine.grid().dims();
        // The old window goes before the new one is read.
        engine.set_window(Grid::window(dims, 0, 0)?);
        let path = self.dir.join(BOX_FILE);
        engine.set_window(window::read(&path, dims, &layout.windows[rank])?);
        self.net
            .set_layers(layout.windows.clone(), layout.owned.clone());
        self.sums = BlockSums::new(dims, &layout.owned[rank]);
        self.layout = layout;
        self.relaid += 1;
        Ok(())
    }

    /// With `VOXPACK_MPI_REPORT=1`, one line per rank on stderr: its
    /// layers, its traffic and its memory.
    fn report(&self, engine: &Engine) {
        if std::env::var_os("VOXPACK_MPI_REPORT").is_none() {
            return;
        }
        let rank = crate::engine::Exchange::rank(&self.net);
        let (held, owned) = (self.layout.windows[rank], self.layout.owned[rank]);
        let (lo, hi) = held.z;
        let Traffic {
            calls,
            sent,
            received,
            seconds,
        } = self.net.traffic;
        // Resident memory from the kernel: the peak, and now its anonymous
        // part (the window, the table) and its file-backed part (rank 0's
        // map of box.bits).
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let field = |name: &str| {
            status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .map_or("?".to_string(), |v| v.trim().to_string())
        };
        let timing = engine.timing();
        let line = format!(
            "rank {rank}: layers {lo}..{hi} held, {:?} owned (layout changed {} times); rows {}..{} held, {}..{} owned, grid {} x {} (y x z); {calls} MPI calls, {sent} bytes sent, {received} received, {seconds:.3} s in MPI; {:.3} s stepping, {:.3} s of it sweeping its runs; VmHWM {}, RssAnon {}, RssFile {}\n",
            owned.z,
            self.relaid,
            held.y.0,
            held.y.1,
            owned.y.0,
            owned.y.1,
            self.layout.grid.0,
            self.layout.grid.1,
            timing.total,
            timing.jobs,
            field("VmHWM:"),
            field("RssAnon:"),
            field("RssFile:")
        );
        // One write, so that the ranks' lines, which the launcher
        // forwards onto one stream, do not cut into each other.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), line.as_bytes());
    }
}
