//! Resumable runs end to end: a run stopped and resumed (on another thread
//! count, after Ctrl-C, after `kill -9` at pseudo-random moments) equals the
//! run that was never stopped, bit for bit; `verify` finds a flipped bit, a
//! truncated table and a corrupted state; bad files are refused without
//! anything being overwritten; and a box of more than 2^32 voxels addresses
//! the right bits.

use crate::common::{
    SceneBuilder, Species, cube_mesh, ok, s, spawn, tempdir, text, voxpack, write_file,
};
use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};
use voxpack::fsio::lock::DirLock;
use voxpack::grid::Dims;
use voxpack::shape::stl;
use voxpack::{Grid, ShapeSpec, Sprite};

/// 140 particles in a small walled box, the cuboids turning; the settle
/// window is longer than the runs, so every run here ends at its step limit.
fn base_scene() -> SceneBuilder {
    SceneBuilder::new(11)
        .rebound(0.15)
        .box_size(40, 36, 70)
        .x("wall")
        .insertion("per_event", 2)
        .insertion("every", 2)
        .max_steps(360)
        .stop("settle_window", 5000)
        .species(Species::sphere(7).name("ball").count(80))
        .species(
            Species::cuboid([6, 4, 3])
                .count(40)
                .turning(15, [45, 45, 180])
                .rotation("initial", "random"),
        )
        .species(Species::cylinder(5, 7).count(20))
}

/// The same scene, long enough (a few thousand steps) to be stopped while
/// it runs.
fn long_scene() -> String {
    base_scene()
        .max_steps(2500)
        .edit_species(0, |s| s.count(160))
        .toml()
}

/// The files that must agree bit for bit between two runs.
fn result_files(dir: &Path) -> Vec<(&'static str, Vec<u8>)> {
    ["box.bits", "particles.bin", "particles.csv", "profile.csv"]
        .into_iter()
        .map(|f| {
            (
                f,
                std::fs::read(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}")),
            )
        })
        .collect()
}

fn assert_same_results(a: &Path, b: &Path) {
    for ((name, x), (_, y)) in result_files(a).into_iter().zip(result_files(b)) {
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Every file of a folder, by name.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

fn signal(child: &Child, name: &str) {
    let st = Command::new("kill")
        .args([name, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(st.success());
}

#[test]
fn stopped_and_resumed_on_other_thread_counts_equals_the_straight_run() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "s.toml", base_scene().toml());
    let straight = dir.path().join("straight");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&straight),
        "-q",
        "-j",
        "1",
    ]));
    for (backing, first, second) in [("memory", "2", "1"), ("mmap", "1", "2")] {
        let out = dir.path().join(backing);
        let run = [
            "run",
            s(&scene),
            "--out",
            s(&out),
            "-q",
            "-j",
            first,
            "--backing",
            backing,
        ];
        ok(voxpack(&[&run[..], &["--max-steps", "130"]].concat()));
        let o = ok(voxpack(&[
            "resume",
            s(&out),
            "--until",
            "360",
            "-j",
            second,
        ]));
        assert!(text(&o).contains("in 360 steps"), "{}", text(&o));
        assert_same_results(&straight, &out);
        let o = ok(voxpack(&["verify", s(&out)]));
        assert!(text(&o).contains("all 6 checks passed"), "{}", text(&o));
    }
    let summary = std::fs::read_to_string(dir.path().join("mmap/summary.json")).unwrap();
    assert!(summary.contains("\"backing\": \"mmap\""), "{summary}");

    // A mapped box that ran ahead of its checkpoint (as after a kill): the
    // resume draws the box from the table, as always, without reading the
    // file, and goes on to the same result.
    let ahead = dir.path().join("ahead");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&ahead),
        "-q",
        "--backing",
        "mmap",
        "--max-steps",
        "130",
    ]));
    let mut bits = std::fs::read(ahead.join("box.bits")).unwrap();
    for b in bits.iter_mut().skip(3).step_by(97) {
        *b ^= 0x24;
    }
    std::fs::write(ahead.join("box.bits"), &bits).unwrap();
    let o = voxpack(&["verify", s(&ahead)]);
    assert_eq!(o.status.code(), Some(1));
    // A command that changes nothing reads the file, sees that it ran
    // ahead and re-draws the box in memory.
    let o = ok(voxpack(&["stats", s(&ahead), "--no-write"]));
    assert!(
        text(&o).contains("the box ran ahead of the checkpoint"),
        "{}",
        text(&o)
    );
    ok(voxpack(&["resume", s(&ahead), "--until", "360", "-q"]));
    assert_same_results(&straight, &ahead);
    ok(voxpack(&["verify", s(&ahead)]));
}

#[test]
fn a_wide_shallow_bed_in_strips_resumes_to_the_straight_run() {
    // One slab once settled: its steps are cut into strips along y.
    let dir = tempdir();
    let wide = SceneBuilder::new(4)
        .rebound(0.1)
        .box_size(200, 200, 30)
        .insertion("per_event", 50)
        .insertion("every", 2)
        .max_steps(240)
        .stop("settle_window", 5000)
        .species(Species::sphere(6).count(300))
        .toml();
    let scene = write_file(dir.path(), "s.toml", wide);
    let straight = dir.path().join("straight");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&straight),
        "-q",
        "-j",
        "1",
    ]));
    let out = dir.path().join("stopped");
    let run = ["run", s(&scene), "--out", s(&out), "-q", "-j", "2"];
    ok(voxpack(&[&run[..], &["--max-steps", "90"]].concat()));
    ok(voxpack(&["resume", s(&out), "--until", "240", "-j", "3"]));
    assert_same_results(&straight, &out);
}

#[test]
fn ctrl_c_and_sigterm_checkpoint_and_say_how_to_resume() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "long.toml", long_scene());
    let straight = dir.path().join("straight");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&straight),
        "-q",
        "-j",
        "1",
    ]));
    for (sig, backing) in [("-INT", "mmap"), ("-TERM", "memory")] {
        let out = dir.path().join(format!("run{sig}"));
        // No checkpoints but the first, the one on the signal and the last.
        let args = [
            "run",
            s(&scene),
            "--out",
            s(&out),
            "-q",
            "-j",
            "2",
            "--backing",
            backing,
        ];
        let child = spawn(
            &[
                &args[..],
                &["--checkpoint-steps", "0", "--checkpoint-seconds", "0"],
            ]
            .concat(),
        );
        wait_for(&out.join("state.json"));
        std::thread::sleep(Duration::from_millis(40));
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        let msg = text(&o);
        assert_eq!(o.status.code(), Some(130), "{sig}: {msg}");
        assert!(
            msg.contains(&format!("voxpack resume {}", out.display())),
            "{msg}"
        );
        assert!(
            !out.join("summary.json").exists(),
            "{sig}: the run had finished before the signal"
        );
        // The folder is a complete checkpoint: verify passes as it stands.
        ok(voxpack(&["verify", s(&out)]));
        ok(voxpack(&["resume", s(&out), "-q", "-j", "1"]));
        assert_same_results(&straight, &out);
    }
}

/// A small generator with a fixed seed, for the kill moments.
struct Lcg(u64);
impl Lcg {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) % n
    }
}

#[test]
fn killed_with_sigkill_at_random_moments_it_always_resumes_to_the_same_result() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "long.toml", long_scene());
    let straight = dir.path().join("straight");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&straight),
        "-q",
        "-j",
        "1",
    ]));
    let mut rng = Lcg(20_260_513);
    for backing in ["mmap", "memory"] {
        let out = dir.path().join(backing);
        let (mut kills, mut redraws) = (0, 0);
        let mut child = spawn(&[
            "run",
            s(&scene),
            "--out",
            s(&out),
            "-q",
            "--backing",
            backing,
            "--checkpoint-steps",
            "5",
        ]);
        wait_for(&out.join("state.json"));
        for round in 0..4 {
            std::thread::sleep(Duration::from_millis(5 + rng.below(120)));
            child.kill().unwrap(); // SIGKILL
            let status = child.wait().unwrap();
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            redraws += err.matches("re-drawn from particles.bin").count();
            if status.success() {
                break; // it finished first
            }
            kills += 1;
            let threads = ["1", "2"][round % 2];
            child = spawn(&["resume", s(&out), "-q", "-j", threads]);
        }
        // The last resume runs to the end.
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "{backing}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        redraws += String::from_utf8_lossy(&o.stderr)
            .matches("re-drawn from particles.bin")
            .count();
        eprintln!("{backing}: {kills} kills, {redraws} boxes re-drawn on resume");
        assert!(
            kills >= 2,
            "{backing}: only {kills} kills landed before the run finished"
        );
        assert_same_results(&straight, &out);
        ok(voxpack(&["verify", s(&out)]));
    }
}

/// A finished run's folder.
fn finished_run(dir: &Path, name: &str, backing: &str) -> PathBuf {
    let scene = write_file(dir, "s.toml", base_scene().toml());
    let out = dir.join(name);
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&out),
        "-q",
        "--backing",
        backing,
    ]));
    out
}

/// Damages a copy of `good`, then checks that verify and resume fail with
/// `expected` and leave every file as it was.
fn assert_refused(good: &Path, name: &str, damage: impl Fn(&Path), expected: &[&str]) {
    let bad = good.with_file_name(name);
    std::fs::create_dir(&bad).unwrap();
    for (f, bytes) in snapshot(good) {
        std::fs::write(bad.join(f), bytes).unwrap();
    }
    damage(&bad);
    let before = snapshot(&bad);
    let o = voxpack(&["verify", s(&bad)]);
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "{name}: verify passed:\n{msg}");
    for part in expected {
        assert!(
            msg.contains(part),
            "{name}: verify does not say {part:?}:\n{msg}"
        );
    }
    assert!(msg.contains("checks failed"), "{msg}");
    let o = voxpack(&["resume", s(&bad), "--steps", "10"]);
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "{name}: resume went on:\n{msg}");
    assert!(
        msg.contains(expected[0]),
        "{name}: resume does not say {:?}:\n{msg}",
        expected[0]
    );
    assert!(snapshot(&bad) == before, "{name}: a file was changed");
}

#[test]
fn verify_passes_good_runs_and_names_what_is_wrong_in_bad_ones() {
    let dir = tempdir();
    let good = finished_run(dir.path(), "good", "memory");
    let o = ok(voxpack(&["verify", s(&good)]));
    let msg = text(&o);
    for part in [
        "ok    state.json: step 360 (finished: max_steps), 140 particles",
        "bit for bit",
        "no two particles overlap",
    ] {
        assert!(msg.contains(part), "{msg}");
    }

    // A flipped bit in the box: verify names it and its voxel. (Resume
    // would re-draw the box, so only verify is asked here.)
    let flipped = dir.path().join("flipped");
    std::fs::create_dir(&flipped).unwrap();
    for (f, bytes) in snapshot(&good) {
        std::fs::write(flipped.join(f), bytes).unwrap();
    }
    let mut bits = std::fs::read(flipped.join("box.bits")).unwrap();
    let (word, bit) = (3 * 36 + 5, 17); // voxel (17, 5, 3): layer 3, row 5
    bits[word * 8 + bit / 8] ^= 1 << (bit % 8);
    std::fs::write(flipped.join("box.bits"), &bits).unwrap();
    let o = voxpack(&["verify", s(&flipped)]);
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert!(msg.contains("box.bits: CRC-32"), "{msg}");
    assert!(msg.contains("differs from the box re-drawn from particles.bin in 1 voxel(s); the first at (x, y, z) = (17, 5, 3)"), "{msg}");
    assert!(msg.contains("2 of 6 checks failed"), "{msg}");

    let truncate = |dir: &Path| {
        let t = std::fs::read(dir.join("particles.bin")).unwrap();
        std::fs::write(dir.join("particles.bin"), &t[..t.len() - 30]).unwrap();
    };
    assert_refused(
        &good,
        "truncated",
        truncate,
        &[
            "particles.bin: truncated: 3362 bytes, but its header promises 140 particles (3392 bytes)",
        ],
    );

    let corrupt_state = |dir: &Path| {
        let t = std::fs::read_to_string(dir.join("state.json")).unwrap();
        std::fs::write(
            dir.join("state.json"),
            t.replace("\"max_steps\": 360", "\"max_steps\": 999"),
        )
        .unwrap();
    };
    assert_refused(
        &good,
        "corrupt-state",
        corrupt_state,
        &["state.json: checksum mismatch"],
    );

    let cut_state = |dir: &Path| {
        let t = std::fs::read(dir.join("state.json")).unwrap();
        std::fs::write(dir.join("state.json"), &t[..t.len() / 2]).unwrap();
    };
    assert_refused(
        &good,
        "cut-state",
        cut_state,
        &["state.json: not valid JSON"],
    );

    let foreign = |dir: &Path| {
        std::fs::write(dir.join("state.json"), "{\"name\": \"something else\"}").unwrap()
    };
    assert_refused(
        &good,
        "foreign",
        foreign,
        &["state.json: not a voxpack run state"],
    );

    let new_version = |dir: &Path| {
        let mut t = std::fs::read(dir.join("particles.bin")).unwrap();
        t[8] = 4;
        std::fs::write(dir.join("particles.bin"), &t).unwrap();
    };
    assert_refused(
        &good,
        "version",
        new_version,
        &["particles.bin: particle table format version 4; this voxpack reads versions 1 to 3"],
    );

    let edited_scene = |dir: &Path| {
        let t = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
        std::fs::write(
            dir.join("scene.toml"),
            t.replace("rebound = 0.15", "rebound = 0.2"),
        )
        .unwrap();
    };
    assert_refused(
        &good,
        "edited-scene",
        edited_scene,
        &["scene.toml: changed since the run wrote it"],
    );

    let short_box = |dir: &Path| {
        let t = std::fs::read(dir.join("box.bits")).unwrap();
        std::fs::write(dir.join("box.bits"), &t[..t.len() - 8]).unwrap();
    };
    assert_refused(
        &good,
        "short-box",
        short_box,
        &["box.bits: 20152 bytes, but the box of the scene (40 x 36 x 70) needs 20160 bytes"],
    );

    let missing = |dir: &Path| std::fs::remove_file(dir.join("state.json")).unwrap();
    assert_refused(
        &good,
        "no-state",
        missing,
        &["state.json: missing: the folder holds no checkpoint"],
    );
}

#[test]
fn extensions_finished_runs_and_interrupted_checkpoints() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "s.toml", base_scene().toml());
    let straight = dir.path().join("straight");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&straight),
        "-q",
        "--max-steps",
        "300",
    ]));

    // A finished run: resume has nothing to do; with --steps it goes on.
    let out = dir.path().join("out");
    ok(voxpack(&[
        "run",
        s(&scene),
        "--out",
        s(&out),
        "-q",
        "--max-steps",
        "200",
    ]));
    let o = ok(voxpack(&["resume", s(&out)]));
    assert!(
        text(&o).contains("finished at step 200 (max steps reached); nothing to do"),
        "{}",
        text(&o)
    );
    let before_ext = snapshot(&out);

    // A checkpoint interrupted between its last two renames: the state is
    // the new one, particles.bin still the old one, the new table beside it.
    ok(voxpack(&["resume", s(&out), "--steps", "50", "-q"]));
    std::fs::rename(out.join("particles.bin"), out.join("particles.bin.next")).unwrap();
    std::fs::write(out.join("particles.bin"), &before_ext["particles.bin"]).unwrap();
    let o = ok(voxpack(&["verify", s(&out)]));
    assert!(
        text(&o).contains("still particles.bin.next"),
        "{}",
        text(&o)
    );
    let o = ok(voxpack(&["resume", s(&out), "--until", "300", "-q"]));
    assert!(
        text(&o).contains("completed the checkpoint of step 250"),
        "{}",
        text(&o)
    );
    assert!(!out.join("particles.bin.next").exists());
    assert_same_results(&straight, &out);
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"steps\": 300"), "{summary}");

    // Stopped after its last checkpoint but before its results: resume
    // writes them.
    for f in ["summary.json", "particles.csv", "profile.csv"] {
        std::fs::remove_file(out.join(f)).unwrap();
    }
    ok(voxpack(&["resume", s(&out), "-q"]));
    assert_same_results(&straight, &out);

    // Bad extensions.
    let o = voxpack(&["resume", s(&out), "--until", "100"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("--until 100: the run is already at step 300"),
        "{}",
        text(&o)
    );
    let o = voxpack(&["resume", s(&dir.path().join("nowhere"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("is not a folder"), "{}", text(&o));
    // A run folder is not reused by `run`.
    let o = voxpack(&["run", s(&scene), "--out", s(&out)]);
    assert!(text(&o).contains("already holds a run"), "{}", text(&o));
}

#[test]
fn a_mapped_run_reserves_the_blocks_of_its_box() {
    use std::os::unix::fs::MetadataExt;
    let dir = tempdir();
    let out = finished_run(dir.path(), "mapped", "mmap");
    let meta = std::fs::metadata(out.join("box.bits")).unwrap();
    assert_eq!(meta.len(), 36 * 70 * 8);
    assert!(
        meta.blocks() * 512 >= meta.len(),
        "{} blocks for {} bytes",
        meta.blocks(),
        meta.len()
    );
}

/// Reads the bit of voxel (x, y, z) straight from the box file, with the
/// layout computed here in u64.
fn file_bit(path: &Path, nx: u64, ny: u64, [x, y, z]: [u64; 3]) -> bool {
    let wpr = nx.div_ceil(64);
    let byte = ((z * ny + y) * wpr + x / 64) * 8 + (x % 64) / 8;
    let mut f = std::fs::File::open(path).unwrap();
    f.seek(SeekFrom::Start(byte)).unwrap();
    let mut b = [0u8];
    f.read_exact(&mut b).unwrap();
    b[0] >> (x % 8) & 1 == 1
}

#[test]
fn a_box_of_more_than_2_pow_32_voxels_reads_and_writes_the_right_bits() {
    use std::os::unix::fs::MetadataExt;
    let (nx, ny, nz) = (2048u32, 2048u32, 1025u32);
    let dims = Dims::new(nx, ny, nz, true, true);
    assert!(dims.voxels() > 1 << 32);
    let dir = tempdir();
    let path = dir.path().join("box.bits");
    let lock = DirLock::exclusive(dir.path()).unwrap();
    let mut grid = Grid::create_sparse(dims, &path, &lock).unwrap();
    let corners = [
        [0, 0, 0],
        [nx - 1, ny - 1, nz - 1],
        [1234, 2000, nz - 1],
        [5, 7, 600],
        [63, 0, 1024],
        [64, 1, 1024],
    ];
    for &[x, y, z] in &corners {
        grid.put(x, y, z, true);
    }
    // A sphere wrapping across the periodic y face in the top layers.
    let sprite = Sprite::new(&ShapeSpec::Sphere { diameter: 9.0 }.voxelise(), &dims);
    let origin = [1000, 2044, nz as i64 - 9];
    let mut view = grid.view();
    assert!(!view.hits(&sprite.full, origin));
    view.draw(&sprite.full, origin);
    assert!(view.hits(&sprite.full, origin));
    let centre = [1004u32, 0, nz - 5]; // y = 2048 wraps to 0
    assert!(grid.get(centre[0], centre[1], centre[2]));
    assert!(!grid.get(1004, 2040, nz - 5));
    grid.save(&path).unwrap();
    drop(grid);

    let meta = std::fs::metadata(&path).unwrap();
    assert_eq!(meta.len(), dims.bytes());
    assert!(
        meta.blocks() * 512 < 16 << 20,
        "the sparse box takes {} bytes on disk",
        meta.blocks() * 512
    );
    let (nx64, ny64) = (nx as u64, ny as u64);
    for &[x, y, z] in &corners {
        assert!(
            file_bit(&path, nx64, ny64, [x as u64, y as u64, z as u64]),
            "({x}, {y}, {z})"
        );
    }
    assert!(file_bit(
        &path,
        nx64,
        ny64,
        [centre[0] as u64, 0, centre[2] as u64]
    ));
    assert!(!file_bit(&path, nx64, ny64, [1, 0, 0]));
    assert!(!file_bit(
        &path,
        nx64,
        ny64,
        [nx64 - 2, ny64 - 1, nz as u64 - 1]
    ));

    // Mapped again, the same bits; erasing the sphere leaves the others.
    let mut grid = Grid::open_mapped(dims, &path, &lock).unwrap();
    for &[x, y, z] in &corners {
        assert!(grid.get(x, y, z));
    }
    grid.view().erase(&sprite.full, origin);
    assert!(!grid.get(centre[0], centre[1], centre[2]));
    assert!(grid.get(nx - 1, ny - 1, nz - 1));
    let (word, bit) = dims.locate(nx - 1, ny - 1, nz - 1);
    assert_eq!(
        word as u64 * 64 + bit as u64,
        ((nz as u64 - 1) * ny64 + ny64 - 1) * 2048 + 2047
    );
    assert!(word as u64 * 64 > 1 << 32);
}

#[test]
fn checkpoint_settings_are_checked_naming_the_key_or_flag() {
    let dir = tempdir();
    let bad = write_file(
        dir.path(),
        "bad.toml",
        base_scene().checkpoint("every_seconds", -1).toml(),
    );
    let o = voxpack(&["check", s(&bad)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("checkpoint.every_seconds"),
        "{}",
        text(&o)
    );
    let typo = write_file(
        dir.path(),
        "typo.toml",
        base_scene().checkpoint("every_step", 5).toml(),
    );
    let o = voxpack(&["check", s(&typo)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("every_step"), "{}", text(&o));
    let good = write_file(dir.path(), "good.toml", base_scene().toml());
    let out = dir.path().join("out");
    let o = voxpack(&["run", s(&good), "--out", s(&out), "--checkpoint-seconds=-5"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("--checkpoint-seconds"), "{}", text(&o));
    assert!(!out.exists(), "a refused run created its folder");
    // Flags given to `run` are written to the scene copy.
    ok(voxpack(&[
        "run",
        s(&good),
        "--out",
        s(&out),
        "-q",
        "--checkpoint-steps",
        "40",
    ]));
    let copy = std::fs::read_to_string(out.join("scene.toml")).unwrap();
    assert!(copy.contains("every_steps = 40"), "{copy}");
    let state = std::fs::read_to_string(out.join("state.json")).unwrap();
    // Step 0, steps 40, 80, ..., 360: ten checkpoints.
    assert!(state.contains("\"checkpoints\": 10"), "{state}");
}

#[test]
fn resume_and_verify_have_help() {
    for cmd in ["resume", "verify"] {
        let o = ok(voxpack(&[cmd, "--help"]));
        let help = String::from_utf8_lossy(&o.stdout);
        assert!(help.contains("Usage") && help.contains("<DIR>"), "{help}");
    }
}

#[test]
fn a_changed_shape_file_stops_resume_and_verify_and_names_the_file() {
    let dir = tempdir();
    let mesh = dir.path().join("grain.stl");
    std::fs::write(&mesh, stl::to_ascii(&cube_mesh(5.0))).unwrap();
    let scene = write_file(
        dir.path(),
        "s.toml",
        "seed = 3\n[box]\nnx = 30\nny = 30\nnz = 40\n[stop]\nmax_steps = 120\n\
         [[species]]\nshape = \"stl\"\nfile = \"grain.stl\"\nscale = 1.0\ncount = 30\n",
    );
    let out = dir.path().join("run");
    ok(voxpack(&["run", s(&scene), "--out", s(&out), "-q"]));
    let state = std::fs::read_to_string(out.join("state.json")).unwrap();
    assert!(state.contains("grain.stl"), "{state}");
    // Unchanged: verify passes and the run extends.
    let o = ok(voxpack(&["verify", s(&out)]));
    assert!(text(&o).contains("1 shape file(s)"), "{}", text(&o));
    ok(voxpack(&["resume", s(&out), "--steps", "5", "-q"]));
    // A cube of another size under the same name.
    std::fs::write(&mesh, stl::to_ascii(&cube_mesh(6.0))).unwrap();
    let before = snapshot(&out);
    let o = voxpack(&["resume", s(&out), "--steps", "5", "-q"]);
    let msg = text(&o);
    assert_eq!(o.status.code(), Some(1), "resume went on:\n{msg}");
    assert!(
        msg.contains("grain.stl") && msg.contains("changed since the run started"),
        "{msg}"
    );
    let o = voxpack(&["verify", s(&out)]);
    assert_eq!(o.status.code(), Some(1), "verify passed:\n{}", text(&o));
    assert!(
        text(&o).contains("changed since the run started"),
        "{}",
        text(&o)
    );
    assert!(snapshot(&out) == before, "a file of the run was changed");
}

#[test]
fn a_box_in_memory_is_patched_in_place_and_resumes_to_the_straight_run() {
    use std::os::unix::fs::MetadataExt;
    // 1024 x 1024 layers of 128 KiB: the box's sums are kept per 8 layers,
    // so a checkpoint reads and writes only the layers the particles
    // changed.
    let scene = SceneBuilder::new(5)
        .rebound(0.1)
        .box_size(1024, 1024, 64)
        .insertion("per_event", 20)
        .insertion("every", 2)
        .max_steps(240)
        .stop("settle_window", 5000)
        .species(Species::sphere(7).count(60))
        .toml();
    let dir = tempdir();
    let scene = write_file(dir.path(), "s.toml", scene);
    let straight = dir.path().join("straight");
    ok(voxpack(&["run", s(&scene), "--out", s(&straight), "-q"]));
    let out = dir.path().join("patched");
    // Every checkpoint writes the box: the session's first whole, the
    // others in place.
    let every = ["--checkpoint-steps", "10", "--box-every", "1", "-q"];
    let child = spawn(
        &[
            &[
                "run",
                s(&scene),
                "--out",
                s(&out),
                "--max-steps",
                "120",
                "-j",
                "1",
            ][..],
            &every,
        ]
        .concat(),
    );
    wait_for(&out.join("state.json"));
    let inode = std::fs::metadata(out.join("box.bits")).unwrap().ino();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Written in place (a whole write renames a new file over it).
    assert_eq!(
        std::fs::metadata(out.join("box.bits")).unwrap().ino(),
        inode
    );
    ok(voxpack(
        &[
            &["resume", s(&out), "--until", "240", "-j", "2"][..],
            &every,
        ]
        .concat(),
    ));
    assert_same_results(&straight, &out);
    let o = ok(voxpack(&["verify", s(&out)]));
    assert!(text(&o).contains("all 6 checks passed"), "{}", text(&o));
}

/// Runs `scene` into `out` with a checkpoint every 20 steps and kills it
/// (SIGKILL) once its state is of a table-only checkpoint; returns the
/// step of that checkpoint and the step whose box box.bits holds.
fn killed_after_a_table_only_checkpoint(scene: &Path, out: &Path, backing: &str) -> (u64, u64) {
    let mut child = spawn(&[
        "run",
        s(scene),
        "--out",
        s(out),
        "-q",
        "--backing",
        backing,
        "--checkpoint-steps",
        "20",
    ]);
    let start = Instant::now();
    loop {
        let text = std::fs::read_to_string(out.join("state.json")).unwrap_or_default();
        if text.contains("\"box_step\"") {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no table-only checkpoint"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    assert!(!child.wait().unwrap().success(), "the run finished first");
    let state = voxpack::checkpoint::state::read(&out.join("state.json")).unwrap();
    let m = state.box_step.expect("a table-only checkpoint");
    assert!(m < state.engine.step, "{m} {}", state.engine.step);
    (state.engine.step, m)
}

#[test]
fn a_table_only_checkpoint_is_verified_measured_and_resumed_to_the_straight_run() {
    let dir = tempdir();
    let scene = write_file(dir.path(), "long.toml", long_scene());
    let straight = dir.path().join("straight");
    ok(voxpack(&["run", s(&scene), "--out", s(&straight), "-q"]));
    for backing in ["memory", "mmap"] {
        let out = dir.path().join(backing);
        let (n, m) = killed_after_a_table_only_checkpoint(&scene, &out, backing);

        // verify checks the table's packing and says what box.bits is.
        let o = ok(voxpack(&["verify", s(&out)]));
        let msg = text(&o);
        for part in [
            format!("box.bits: 20160 bytes, from the checkpoint of step {m}, not this one"),
            format!(
                "the checkpoint of step {n} holds the table only, and `voxpack resume` re-draws the box"
            ),
            "not a failure".to_string(),
            "no two particles overlap".to_string(),
        ] {
            assert!(msg.contains(&part), "{backing}: {part:?} not in\n{msg}");
        }
        assert!(!msg.contains("bit for bit"), "{msg}");

        // stats and export re-draw the box of step n, and say so: the
        // same bytes as the run stopped there by its step limit.
        let at_n = dir.path().join(format!("{backing}-at-{n}"));
        ok(voxpack(&[
            "run",
            s(&scene),
            "--out",
            s(&at_n),
            "-q",
            "--max-steps",
            &n.to_string(),
        ]));
        let o = ok(voxpack(&["stats", s(&out), "--no-write"]));
        assert!(
            text(&o).contains(&format!(
                "the checkpoint of step {n} holds the table only (box.bits is from step {m}); the box was \
                 re-drawn from particles.bin in memory for this command"
            )),
            "{}",
            text(&o)
        );
        for folder in [&out, &at_n] {
            let o = ok(voxpack(&[
                "export",
                s(folder),
                "--format",
                "raw",
                "--out",
                s(&folder.join("occ")),
            ]));
            assert!(
                folder != &out || text(&o).contains("holds the table only"),
                "{}",
                text(&o)
            );
        }
        assert!(
            std::fs::read(out.join("occ.raw")).unwrap()
                == std::fs::read(at_n.join("occ.raw")).unwrap(),
            "{backing}: the export of the table-only folder is not that of step {n}"
        );

        // A flipped bit of the table is caught by verify and by resume.
        let flipped = dir.path().join(format!("{backing}-flipped"));
        std::fs::create_dir(&flipped).unwrap();
        for (f, bytes) in snapshot(&out) {
            std::fs::write(flipped.join(f), bytes).unwrap();
        }
        let mut table = std::fs::read(flipped.join("particles.bin")).unwrap();
        let at = table.len() - 7;
        table[at] ^= 0x10;
        std::fs::write(flipped.join("particles.bin"), &table).unwrap();
        let o = voxpack(&["verify", s(&flipped)]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let caught = "particles.bin: corrupt: the records' CRC-32";
        assert!(text(&o).contains(caught), "{}", text(&o));
        let o = voxpack(&["resume", s(&flipped), "-q"]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(caught), "{}", text(&o));

        // A folder whose box is not current is no base for another run.
        let base = write_file(
            dir.path(),
            &format!("{backing}-on.toml"),
            base_scene()
                .base("from_run", out.display().to_string())
                .toml(),
        );
        let o = voxpack(&["run", s(&base), "--out", s(&dir.path().join("on")), "-q"]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(
            text(&o).contains(&format!(
                "from step {m}, but the run's last checkpoint (step {n}) holds the table only"
            )),
            "{}",
            text(&o)
        );

        // The kill lost nothing: resumed, the run ends as the straight one,
        // its last checkpoint with the box.
        let o = ok(voxpack(&["resume", s(&out), "-q"]));
        assert!(text(&o).contains("holds the table only"), "{}", text(&o));
        assert_same_results(&straight, &out);
        let o = ok(voxpack(&["verify", s(&out)]));
        assert!(text(&o).contains("bit for bit"), "{}", text(&o));
    }
}

#[test]
fn resume_names_the_particles_of_a_table_that_overlaps() {
    use voxpack::checkpoint::{crc32, state, table};
    let dir = tempdir();
    // Mapped: the box is drawn from the table when the folder is opened.
    let good = finished_run(dir.path(), "good", "mmap");
    let path = good.join("particles.bin");
    let mut particles = table::decode(&path, &std::fs::read(&path).unwrap()).unwrap();
    particles.sort_by_key(|p| p.id);
    // Two balls (species 0) at one place.
    let balls: Vec<usize> = (0..particles.len())
        .filter(|&i| particles[i].species == 0)
        .take(2)
        .collect();
    particles[balls[1]].pos = particles[balls[0]].pos;
    let bytes = table::encode(&particles);
    std::fs::write(&path, &bytes).unwrap();
    let mut st = state::read(&good.join("state.json")).unwrap();
    st.table_file.bytes = bytes.len() as u64;
    st.table_file.crc32 = crc32(&bytes);
    std::fs::write(good.join("state.json"), state::encode(&st)).unwrap();
    let (a, b) = (particles[balls[0]].id, particles[balls[1]].id);
    let o = voxpack(&["resume", s(&good), "--steps", "5"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains(&format!(
            "the table does not draw a packing: particle {b} overlaps particle(s) {a}"
        )),
        "{}",
        text(&o)
    );
    let o = voxpack(&["verify", s(&good)]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("particles overlap"), "{}", text(&o));
}
