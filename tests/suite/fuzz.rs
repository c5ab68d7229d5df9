//! The mutation fuzzer of issue 17 (`tests/common/fuzz/`): its operators
//! and determinism, a short session of fixed seed on every `cargo test`,
//! the replay of every input it ever found failing
//! (`tests/fuzz/regressions/`), and the long session, by hand:
//!
//! ```text
//! VOXPACK_FUZZ_MUTANTS=20000 VOXPACK_FUZZ_SEED=1 VOXPACK_FUZZ_JOBS=2 \
//!     cargo test --test main suite::fuzz::at_length -- --ignored --nocapture
//! ```

use crate::common::fuzz::child::Verdict;
use crate::common::fuzz::mutate::{self, OPS, Op};
use crate::common::fuzz::seeds::{Kind, SEEDS};
use crate::common::fuzz::{self, Command, Config};
use crate::common::repo;
use voxpack::rng::{FUZZ_STREAM, stream};

#[test]
fn the_same_seed_gives_the_same_mutants_and_another_seed_others() {
    let input = std::fs::read(repo("runs/examples/spheres.toml")).unwrap();
    let a: Vec<_> = (0..50)
        .map(|i| mutate::mutant(1, i, &input, false).bytes)
        .collect();
    let b: Vec<_> = (0..50)
        .map(|i| mutate::mutant(1, i, &input, false).bytes)
        .collect();
    let c: Vec<_> = (0..50)
        .map(|i| mutate::mutant(2, i, &input, false).bytes)
        .collect();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().filter(|m| **m != input).count() >= 45);
}

#[test]
fn every_operator_changes_a_scene() {
    let input = std::fs::read(repo("tests/fuzz/seeds/analytic.toml")).unwrap();
    for op in OPS {
        let mut rng = stream(3, FUZZ_STREAM, 0);
        let changed = (0..20).any(|_| {
            let mut b = input.clone();
            mutate::apply(op, &mut rng, &mut b, false);
            b != input
        });
        assert!(changed, "{op:?} never changed the scene");
    }
}

#[test]
fn the_text_operators_act_on_what_they_name() {
    let text = b"seed = 1\n[box]\nnx = 40\nny = 2.5e1\n[stop]\nmax_steps = 10\n".to_vec();
    let numbers: Vec<&[u8]> = mutate::number_spans(&text)
        .into_iter()
        .map(|(s, e)| &text[s..e])
        .collect();
    assert_eq!(numbers, [&b"1"[..], b"40", b"2.5e1", b"10"]);
    let keys: Vec<&[u8]> = mutate::key_spans(&text)
        .into_iter()
        .map(|(s, e)| &text[s..e])
        .collect();
    assert_eq!(keys, [&b"seed"[..], b"nx", b"ny", b"max_steps"]);
    let mut rng = stream(1, FUZZ_STREAM, 0);
    let mut b = text.clone();
    mutate::apply(Op::SwapSections, &mut rng, &mut b, false);
    assert_eq!(
        String::from_utf8(b).unwrap(),
        "seed = 1\n[stop]\nnx = 40\nny = 2.5e1\n[box]\nmax_steps = 10\n"
    );
    let mut b = text.clone();
    mutate::apply(Op::Extreme, &mut rng, &mut b, false);
    let extremes = mutate::extremes();
    let changed = String::from_utf8(b).unwrap();
    assert!(
        extremes
            .iter()
            .any(|x| changed.contains(&format!("= {x}\n"))),
        "{changed}"
    );
}

#[test]
fn every_seed_is_accepted_as_it_stands() {
    // A seed that is refused as it stands would make mutants that test
    // one refusal only. The coating scene names an earlier run's folder,
    // which a fresh clone lacks: its mutants test that refusal.
    let config = Config::new(0, 0, 0);
    let tally = std::sync::Mutex::new(fuzz::Tally::default());
    let work = crate::common::tempdir();
    fuzz::seeds::lay_out_beside(&repo(""), work.path());
    for seed in SEEDS {
        let bytes = std::fs::read(repo(seed.path)).unwrap();
        let ext = seed.path.rsplit('.').next().unwrap();
        let input = fuzz::Input {
            name: seed.path,
            kind: seed.kind,
            ext,
            bytes: &bytes,
        };
        let failed = fuzz::feed(&config, &input, work.path(), &|| false, &tally);
        assert!(failed.is_empty(), "{}: {failed:?}", seed.path);
    }
    let tally = tally.into_inner().unwrap();
    let scenes = SEEDS.iter().filter(|s| s.kind == Kind::Scene).count() as u64;
    let shapes = SEEDS.len() as u64 - scenes;
    assert_eq!(tally.count(Command::Check, "exit 0"), scenes - 1);
    assert_eq!(tally.count(Command::Shape, "exit 0"), shapes);
}

#[test]
fn a_short_session_finds_no_panic_abort_hang_or_memory_past_the_limit() {
    let mut config = Config::new(17, 360, 12);
    config.jobs = 1;
    let tally = fuzz::fuzz(&config);
    let report = tally.report();
    println!("{report}");
    assert!(tally.failures.is_empty(), "{report}");
    // The session reached every command, and both accepted and refused
    // inputs, so it tests what it claims to.
    for command in [Command::Check, Command::Shape] {
        assert!(tally.count(command, "exit 0") > 0, "{report}");
        assert!(tally.count(command, "exit 1") > 0, "{report}");
    }
    // Twelve short runs, most of them packing (a run may still refuse
    // what check let through, e.g. a box past the memory limit).
    let runs: u64 = tally
        .ends
        .iter()
        .filter(|((c, _), _)| *c == Command::Run)
        .map(|(_, n)| n)
        .sum();
    assert_eq!(runs, 12, "{report}");
    assert!(tally.count(Command::Run, "exit 0") >= 6, "{report}");
}

#[test]
fn every_input_that_ever_failed_passes_now() {
    let tally = fuzz::replay(&Config::new(0, 0, u64::MAX));
    assert!(tally.failures.is_empty(), "{}", tally.report());
}

#[test]
fn a_child_is_sorted_by_how_it_ended() {
    // A shell stands in for voxpack, to end in each way on purpose.
    let dir = crate::common::tempdir();
    let limits = fuzz::child::Limits {
        seconds: 5,
        address_space: 1 << 30,
    };
    let end = |script: &str, limits| {
        fuzz::child::run("/bin/sh", &["-c", script], dir.path(), limits).verdict
    };
    assert_eq!(end("exit 3", limits), Verdict::Exit(3));
    assert_eq!(end("exit 7", limits), Verdict::Other(7));
    assert_eq!(end("echo 'error: x' >&2; exit 1", limits), Verdict::Exit(1));
    let two = "echo 'error: x' >&2; echo 'note: y' >&2; echo z >&2; exit 1";
    assert_eq!(end(two, limits), Verdict::LongError(2));
    assert_eq!(
        end("echo 'panicked at x.rs' >&2; exit 101", limits),
        Verdict::Panic
    );
    assert_eq!(end("kill -ABRT $$", limits), Verdict::Signal(6));
    let oom = "echo 'memory allocation of 8 bytes failed' >&2; kill -ABRT $$";
    assert_eq!(end(oom, limits), Verdict::Memory);
    let hang = fuzz::child::Limits {
        seconds: 1,
        ..limits
    };
    assert_eq!(end("sleep 30", hang), Verdict::Hang);
    for v in [
        Verdict::Exit(0),
        Verdict::Exit(1),
        Verdict::Exit(2),
        Verdict::Exit(3),
    ] {
        assert!(!v.failed());
    }
    // The peak memory comes back, and the child runs under the limit.
    let o = fuzz::child::run("/bin/sh", &["-c", "exit 0"], dir.path(), limits);
    assert!(o.peak_kib.is_some_and(|k| k > 0), "{o:?}");
    assert_eq!(
        end("test \"$(ulimit -v)\" = 1048576", limits),
        Verdict::Exit(0)
    );
}

/// The long session: `VOXPACK_FUZZ_MUTANTS` (default 20000) mutants of
/// fuzz seed `VOXPACK_FUZZ_SEED` (default 1) on `VOXPACK_FUZZ_JOBS`
/// children at once (default 1), from mutant `VOXPACK_FUZZ_FIRST`
/// (default 0), a short run of every accepted scene;
/// `VOXPACK_FUZZ_BIN` names another `voxpack` binary (a copy, so that a
/// rebuild during the session does not change what it tests).
#[test]
#[ignore]
fn at_length() {
    let env = |k: &str, d: u64| std::env::var(k).map_or(d, |v| v.parse().expect(k));
    let mut config = Config::new(
        env("VOXPACK_FUZZ_SEED", 1),
        env("VOXPACK_FUZZ_MUTANTS", 20_000),
        u64::MAX,
    );
    config.jobs = env("VOXPACK_FUZZ_JOBS", 1) as usize;
    config.first = env("VOXPACK_FUZZ_FIRST", 0);
    if let Ok(bin) = std::env::var("VOXPACK_FUZZ_BIN") {
        config.bin = bin;
    }
    let start = std::time::Instant::now();
    let tally = fuzz::fuzz(&config);
    let report = tally.report();
    println!("{report}wall time: {:.0} s", start.elapsed().as_secs_f64());
    assert!(tally.failures.is_empty(), "{report}");
}

/// Writes one mutant to a file, to look at or to feed to voxpack by hand:
/// mutant `VOXPACK_FUZZ_MUTANT` of fuzz seed `VOXPACK_FUZZ_SEED` (default
/// 1), to `VOXPACK_FUZZ_OUT` (default `mutant.` and the seed's extension,
/// in the current folder).
#[test]
#[ignore]
fn write_mutant() {
    let var = |k: &str| std::env::var(k).ok();
    let seed = var("VOXPACK_FUZZ_SEED").map_or(1, |v| v.parse().expect("a fuzz seed"));
    let index: u64 = var("VOXPACK_FUZZ_MUTANT")
        .expect("VOXPACK_FUZZ_MUTANT: the mutant's index")
        .parse()
        .expect("an index");
    let from = &SEEDS[(index % SEEDS.len() as u64) as usize];
    let input = std::fs::read(repo(from.path)).unwrap();
    let m = mutate::mutant(seed, index, &input, from.binary);
    let ext = from.path.rsplit('.').next().unwrap();
    let out = var("VOXPACK_FUZZ_OUT").unwrap_or(format!("mutant.{ext}"));
    std::fs::write(&out, &m.bytes).unwrap();
    println!("{out}: mutant {index} of {} by {:?}", from.path, m.ops);
}
