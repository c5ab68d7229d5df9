//! `state.json`: the small file that makes a run folder a checkpoint. It
//! holds the engine's counters and stop-rule memory, the run settings that
//! change the result (seed, step limit, slab cap), and the size and CRC-32
//! of the box, the particle table and the scene copy, so that together they
//! name one consistent set. It is renamed into place last.
//!
//! The file is JSON: `{"format": "voxpack run state", "version": 2,
//! "crc32": N, "state": {...}}`, where `crc32` is the CRC-32 of the compact
//! JSON of `state` as this build writes it: an edited or corrupted file is
//! caught even where it still parses.
//!
//! Versions: 2 added `builds` (which voxpack wrote the checkpoints, see
//! [`crate::provenance`]); a version 1 file is read as one without it, and
//! its CRC is unchanged since an empty list is not written. 3 added
//! `box_step`, written only by a table-only checkpoint (the box file is
//! then not this step's, docs/design.md §5): a state without it is written
//! as version 2, so that earlier builds still read every folder whose box
//! is current, and versions 1 and 2 read as states whose box is.

use crate::engine::saved::EngineState;
use crate::error::{Error, Result};
use crate::fsio::checksum::crc32;
use crate::provenance::Build;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `format` of every state file.
pub const FORMAT: &str = "voxpack run state";
/// The state format this build writes; it reads this one and every
/// earlier one back to [`OLDEST_VERSION`].
pub const VERSION: u32 = 3;
/// The version a state whose box is current (no `box_step`) is written
/// as: such a file is a version 2 file byte for byte.
pub const VERSION_WITH_BOX: u32 = 2;
/// The oldest state format this build reads.
pub const OLDEST_VERSION: u32 = 1;

/// Size and CRC-32 of one file of the run folder.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileSum {
    /// The file's name in the folder (a shape file's absolute path).
    pub file: String,
    pub bytes: u64,
    pub crc32: u32,
}

/// Where the box words lived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BackingKind {
    /// In memory; `box.bits` is written whole at each checkpoint.
    Memory,
    /// Memory-mapped from `box.bits`, flushed at each checkpoint.
    Mmap,
}

impl BackingKind {
    pub fn name(self) -> &'static str {
        match self {
            BackingKind::Memory => "memory",
            BackingKind::Mmap => "mmap",
        }
    }
}

/// Everything a checkpoint records besides the box and the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunState {
    /// The scene's seed (also in `scene.toml`; kept for a cross-check).
    pub seed: u64,
    /// The engine after `engine.step` steps.
    pub engine: EngineState,
    /// The step limit in force: the scene's `stop.max_steps`, or the target
    /// of a `resume --steps/--until` extension.
    pub max_steps: u64,
    /// Whether the settled rule can end the run; an extension turns it off.
    pub settle_rule: bool,
    /// `--slabs`: the cap on slabs per phase (it changes the result).
    pub slab_limit: Option<usize>,
    pub backing: BackingKind,
    /// Wall-clock seconds the run has spent so far, over all sessions.
    pub wall_seconds: f64,
    /// Checkpoints written so far, this one included.
    pub checkpoints: u64,
    /// Particles in the table.
    pub particles: u64,
    /// The box file: with `box_step` absent, this checkpoint's box; with
    /// it, the box of the checkpoint of step `box_step`, the last that
    /// wrote one (a memory-backed box.bits still holds it; a mapped one has
    /// run ahead of it).
    pub box_file: FileSum,
    /// Set by a table-only checkpoint: `box.bits` is not this step's box but
    /// (at most) that of this earlier step, and is re-drawn from the table
    /// when the folder is opened. Absent: `box.bits` is this step's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub box_step: Option<u64>,
    pub table_file: FileSum,
    pub scene_file: FileSum,
    /// The shape files the scene names, as the run first read them (see
    /// the `shapes` module); absent from the state of a run without any,
    /// and from folders of builds before they were recorded.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shape_files: Vec<FileSum>,
    /// The builds of voxpack that wrote the run's checkpoints, oldest
    /// first, each once in a row; empty in a version 1 folder.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub builds: Vec<Build>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Envelope {
    format: String,
    version: u32,
    crc32: u32,
    state: RunState,
}

/// The CRC-32 of the compact JSON of `state`.
fn state_crc(state: &RunState) -> u32 {
    crc32(&serde_json::to_vec(state).expect("a run state always serialises"))
}

/// The text of the state file for `state`.
pub fn encode(state: &RunState) -> Vec<u8> {
    // A state whose box is current is a version 2 file, byte for byte.
    let version = if state.box_step.is_some() {
        VERSION
    } else {
        VERSION_WITH_BOX
    };
    let envelope = Envelope {
        format: FORMAT.into(),
        version,
        crc32: state_crc(state),
        state: state.clone(),
    };
    let mut text = serde_json::to_vec_pretty(&envelope).expect("a run state always serialises");
    text.push(b'\n');
    text
}

/// The state in the file text `bytes` read from `path` (named in every
/// error): not JSON, not a state file, another version, contents that do
/// not fit, or a checksum that does not match are each said as such.
pub fn decode(path: &Path, bytes: &[u8]) -> Result<RunState> {
    let value: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
        Error::corrupt(path, format!("not valid JSON (truncated or corrupt?): {e}"))
    })?;
    let format = value.get("format").and_then(|f| f.as_str());
    if format != Some(FORMAT) {
        return Err(Error::corrupt(
            path,
            format!("not a voxpack run state (no \"format\": \"{FORMAT}\")"),
        ));
    }
    match value.get("version").and_then(|v| v.as_u64()) {
        Some(v) if (OLDEST_VERSION as u64..=VERSION as u64).contains(&v) => {}
        Some(v) => {
            return Err(Error::corrupt(
                path,
                format!(
                    "run state format version {v}; this voxpack reads versions {OLDEST_VERSION} to {VERSION}"
                ),
            ));
        }
        None => {
            return Err(Error::corrupt(
                path,
                "no format version (a `version` number)",
            ));
        }
    }
    let envelope: Envelope = serde_json::from_slice(bytes)
        .map_err(|e| Error::corrupt(path, format!("corrupt contents: {e}")))?;
    let actual = state_crc(&envelope.state);
    if actual != envelope.crc32 {
        return Err(Error::corrupt(
            path,
            format!(
                "checksum mismatch: its state has CRC-32 {actual}, the file says {} (the file was edited or is corrupt)",
                envelope.crc32
            ),
        ));
    }
    Ok(envelope.state)
}

/// Reads and decodes the state file `path`.
pub fn read(path: &Path) -> Result<RunState> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    decode(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(last_sample: Option<f64>) -> RunState {
        let sum = |file: &str| FileSum {
            file: file.into(),
            bytes: 1 << 40,
            crc32: 0xdead_beef,
        };
        RunState {
            seed: u64::MAX,
            engine: EngineState {
                step: 12_345,
                trials: 1 << 50,
                accepted: 77,
                serial: 3,
                slept: 5,
                failed_events: 0,
                last_sample,
                stop: None,
            },
            max_steps: 200_000,
            settle_rule: true,
            slab_limit: Some(1),
            backing: BackingKind::Mmap,
            wall_seconds: 0.1 + 0.2,
            checkpoints: 4,
            particles: 20_000,
            box_file: sum("box.bits"),
            box_step: None,
            table_file: sum("particles.bin"),
            scene_file: sum("scene.toml"),
            shape_files: vec![sum("/shapes/grain.stl")],
            builds: vec![Build::this()],
        }
    }

    #[test]
    fn round_trip_keeps_every_float_bit() {
        // The settle rule compares heights exactly: a resumed run needs the
        // very same f64.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..2000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let f = f64::from_bits(x);
            let v = if f.is_finite() { f } else { 1.0 / 3.0 };
            let s = sample(Some(v));
            assert_eq!(decode(Path::new("s"), &encode(&s)).unwrap(), s);
        }
        let s = sample(None);
        assert_eq!(decode(Path::new("s"), &encode(&s)).unwrap(), s);
    }

    fn message(bytes: &[u8]) -> String {
        decode(Path::new("run/state.json"), bytes)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_version_1_file_without_builds_is_read_with_its_checksum() {
        let mut old = sample(Some(2.5));
        old.builds.clear();
        // A version 1 file: the same envelope, no `builds`.
        let text = String::from_utf8(encode(&old))
            .unwrap()
            .replace("\"version\": 2", "\"version\": 1");
        assert!(!text.contains("builds"), "{text}");
        assert_eq!(decode(Path::new("s"), text.as_bytes()).unwrap(), old);
    }

    #[test]
    fn a_table_only_state_is_version_3_and_a_current_one_version_2() {
        let mut s = sample(Some(1.0));
        let text = String::from_utf8(encode(&s)).unwrap();
        assert!(
            text.contains("\"version\": 2") && !text.contains("box_step"),
            "{text}"
        );
        s.box_step = Some(12_000);
        let text = String::from_utf8(encode(&s)).unwrap();
        assert!(
            text.contains("\"version\": 3") && text.contains("\"box_step\": 12000"),
            "{text}"
        );
        assert_eq!(decode(Path::new("s"), text.as_bytes()).unwrap(), s);
    }

    #[test]
    fn bad_state_files_say_what_is_wrong() {
        let good = String::from_utf8(encode(&sample(Some(1.5)))).unwrap();
        let m = message(&good.as_bytes()[..good.len() / 2]);
        assert!(m.starts_with("run/state.json: not valid JSON"), "{m}");
        assert!(message(b"{\"hello\": 1}").contains("not a voxpack run state"));
        let m = message(good.replace("\"version\": 2", "\"version\": 4").as_bytes());
        assert!(
            m.contains("format version 4; this voxpack reads versions 1 to 3"),
            "{m}"
        );
        let m = message(
            good.replace("\"step\": 12345", "\"step\": 12346")
                .as_bytes(),
        );
        assert!(m.contains("checksum mismatch"), "{m}");
        let m = message(good.replace("\"seed\"", "\"sead\"").as_bytes());
        assert!(m.contains("corrupt contents"), "{m}");
        // Whitespace does not matter.
        assert!(decode(Path::new("s"), good.replace("\n", " ").as_bytes()).is_ok());
    }
}
