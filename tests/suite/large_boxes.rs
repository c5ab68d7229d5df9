//! Very large boxes in small memory (issue 22): `verify` streams the box
//! block by block within `--memory-mib` and says the same as with the
//! whole box in memory, down to the voxel of a flipped bit.

use crate::common::{SceneBuilder, Species, ok, s, tempdir, text, voxpack, write_file};
use std::path::{Path, PathBuf};
use voxpack::run::state;

/// A periodic box with turning cuboids and spheres (rows wrap on x and
/// y) inside a cylindrical container (fixed voxels), run to its limit.
fn run_folder(dir: &Path, name: &str) -> PathBuf {
    let scene = SceneBuilder::new(5)
        .rebound(0.15)
        .box_size(70, 44, 48)
        .cylinder(40)
        .insertion("per_event", 4)
        .insertion("every", 2)
        .max_steps(200)
        .stop("settle_window", 5000)
        .species(Species::sphere(7).count(40))
        .species(
            Species::cuboid([9, 3, 4])
                .count(30)
                .turning(15, [45, 45, 180])
                .rotation("initial", "random"),
        );
    let path = write_file(dir, &format!("{name}.toml"), scene.toml());
    let out = dir.join(name);
    ok(voxpack(&["run", s(&path), "--out", s(&out), "-q"]));
    out
}

/// `verify`'s lines with the whole box in one block and with one row per
/// block (`--memory-mib 0`), on one thread and on three.
fn both_ways(dir: &Path) -> (String, String) {
    let whole = voxpack(&["verify", s(dir), "--memory-mib", "4096"]);
    let rows = std::process::Command::new(env!("CARGO_BIN_EXE_voxpack"))
        .args(["verify", s(dir), "--memory-mib", "0"])
        .env("RAYON_NUM_THREADS", "3")
        .output()
        .unwrap();
    assert_eq!(whole.status.code(), rows.status.code());
    (text(&whole), text(&rows))
}

#[test]
fn verify_in_a_tiny_budget_says_what_it_says_with_the_whole_box() {
    let dir = tempdir();
    let good = run_folder(dir.path(), "good");
    let (whole, rows) = both_ways(&good);
    assert_eq!(whole, rows);
    for part in [
        "CRC-32 matches state.json",
        "nor a particle a fixed voxel",
        "bit for bit",
        "all 6 checks passed",
    ] {
        assert!(whole.contains(part), "{whole}");
    }

    // Two bits flipped, in two different rows of layers 30 and 41: the
    // streamed pass counts both and names the lower one's voxel.
    let d = voxpack::grid::Dims::new(70, 44, 48, true, true);
    let mut bits = std::fs::read(good.join("box.bits")).unwrap();
    for (x, y, z) in [(66, 43, 41), (3, 17, 30)] {
        let (w, b) = d.locate(x, y, z);
        bits[w * 8 + b as usize / 8] ^= 1 << (b % 8);
    }
    std::fs::write(good.join("box.bits"), &bits).unwrap();
    let (whole, rows) = both_ways(&good);
    assert_eq!(whole, rows);
    assert!(
        whole.contains(
            "differs from the box re-drawn from particles.bin in 2 voxel(s); the first at (x, y, z) = (3, 17, 30)"
        ),
        "{whole}"
    );
    assert!(whole.contains("box.bits: CRC-32"), "{whole}");
    assert!(whole.contains("2 of 6 checks failed"), "{whole}");

    // A table that puts one sphere onto another, re-sealed in the
    // state so that only the re-draw can tell: an overlap, and a box that
    // differs from the re-drawn one, said alike.
    let moved = run_folder(dir.path(), "moved");
    let mut table = std::fs::read(moved.join("particles.bin")).unwrap();
    let record = |i: usize| 32 + 24 * i;
    let species = |t: &[u8], i: usize| u16::from_le_bytes([t[record(i) + 4], t[record(i) + 5]]);
    let spheres: Vec<usize> = (0..70).filter(|&i| species(&table, i) == 0).collect();
    let (a, b) = (spheres[0], spheres[1]);
    let at_b = table[record(b) + 12..record(b) + 24].to_vec();
    table[record(a) + 12..record(a) + 24].copy_from_slice(&at_b);
    // The table's own CRC-32 of everything after its header.
    let crc = voxpack::checkpoint::crc32(&table[32..]);
    table[24..28].copy_from_slice(&crc.to_le_bytes());
    std::fs::write(moved.join("particles.bin"), &table).unwrap();
    let path = moved.join("state.json");
    let mut state = state::read(&path).unwrap();
    state.table_file.crc32 = voxpack::checkpoint::crc32(&table);
    std::fs::write(&path, state::encode(&state)).unwrap();
    let (whole, rows) = both_ways(&moved);
    assert_eq!(whole, rows);
    for part in [
        "ok    particles.bin: 70 particles, CRC-32 matches state.json",
        "FAIL  particles overlap: re-drawn they and the",
        "voxels claimed twice or more",
        "differs from the box re-drawn from particles.bin in",
    ] {
        assert!(whole.contains(part), "{whole}");
    }
}
