//! The statistics on every core: the same measures, and the same files of
//! `voxpack stats`, byte for byte, on 1, 2 and 3 threads, and with a
//! memory budget too small for the owners' index (the label slabs) as with
//! a large one (the particles' shells).

use crate::common::cli::bin;
use crate::common::{engine, s, tempdir, text};
use std::path::Path;
use std::process::Command;
use voxpack::stats::{self, Measures, Options, Packing};

/// Turning platelets and spheres of two sizes, walls on x, some still
/// falling when measured.
const SCENE: &str = r#"
seed = 21
[box]
nx = 56
ny = 40
nz = 60
x = "wall"
[insertion]
per_event = 10
every = 4
[stop]
max_steps = 260
[output]
bulk_margin = 4
[[species]]
name = "ball"
shape = "sphere"
count = 80
[species.sizes]
table = [[5.0, 0.5], [8.0, 0.5]]
[[species]]
name = "plate"
shape = "cuboid"
size = [10, 8, 2]
count = 50
[species.rotation]
step = 15
initial = "random"
"#;

/// `m` as text, without the two figures that say which way the contacts
/// were counted (label slabs or shells) and in how much memory.
fn figures(m: &Measures) -> String {
    let mut m = m.clone();
    m.contacts.slab_layers = 0;
    m.contacts.slab_bytes = 0;
    format!("{m:?}")
}

#[test]
fn measures_are_the_same_on_any_thread_count_and_budget() {
    let mut engine = engine(SCENE);
    engine.run(|_| {});
    assert!(engine.particles().len() > 100);
    let packing = Packing::of_engine(&engine);
    let opts = Options::for_engine(&engine);
    let on = |threads: usize, memory_bytes: u64| -> Measures {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let opts = Options {
            memory_bytes,
            ..opts
        };
        pool.install(|| stats::measure(&packing, &opts).unwrap())
    };
    let one = on(1, opts.memory_bytes);
    // The shells' way, and the label slabs' in a budget of three rows of
    // two layers of labels.
    assert_eq!(one.contacts.slab_layers, 0);
    let tiny = 2 * 3 * 4 * 56;
    let labels = on(2, tiny);
    assert!(labels.contacts.slab_layers > 0);
    assert!(labels.contacts.slab_bytes <= tiny);
    assert!(one.contacts.pairs > 100, "{} pairs", one.contacts.pairs);
    assert!(one.settling.still_moving > 0 && one.settling.settled > 0);
    let want = figures(&one);
    assert_eq!(figures(&labels), want);
    for threads in [2, 3] {
        let m = on(threads, opts.memory_bytes);
        assert_eq!(format!("{m:?}"), format!("{one:?}"), "{threads} threads");
        assert_eq!(figures(&on(threads, tiny)), want, "{threads} threads");
    }
}

/// Every file of `dir`, by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn stats_writes_the_same_files_on_one_and_two_threads() {
    let dir = tempdir();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let run = dir.path().join("run");
    let o = Command::new(bin())
        .args(["run", s(&scene), "--out", s(&run), "-q", "-j", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let mut seen = Vec::new();
    for threads in ["1", "2"] {
        let copy = dir.path().join(format!("stats-{threads}"));
        std::fs::create_dir(&copy).unwrap();
        for (name, bytes) in files(&run) {
            std::fs::write(copy.join(name), bytes).unwrap();
        }
        let o = Command::new(bin())
            .args(["stats", s(&copy)])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        seen.push((text(&o).replace(s(&copy), "DIR"), files(&copy)));
    }
    let (a, b) = (&seen[0], &seen[1]);
    assert_eq!(a.0, b.0, "the report");
    assert_eq!(a.1.len(), b.1.len());
    for ((name, x), (_, y)) in a.1.iter().zip(&b.1) {
        assert!(x == y, "{name} differs between 1 and 2 threads");
    }
    // And `stats` rewrote what the run wrote, but for the build's
    // provenance: the same tables and pictures.
    for (name, bytes) in files(&run) {
        if name.ends_with(".csv") || name.ends_with(".png") || name.ends_with(".svg") {
            let again = a.1.iter().find(|(n, _)| *n == name).unwrap();
            assert!(again.1 == bytes, "{name} differs from the run's");
        }
    }
}
