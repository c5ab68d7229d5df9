//! Provenance: every checkpoint and summary names the build of voxpack
//! that wrote it; a folder of a build that did not record it (state format
//! version 1) is still resumed, to the same bits, with a warning; a folder
//! last written by another version is resumed with a warning naming both.

use crate::common::{SceneBuilder, Species, ok, run_quiet, s, stderr, tempdir, voxpack};
use std::path::Path;
use voxpack::provenance::Build;
use voxpack::run::state;

fn scene(dir: &Path) -> std::path::PathBuf {
    SceneBuilder::new(5)
        .box_size(30, 30, 50)
        .max_steps(120)
        .stop("settle_window", 5000)
        .species(Species::sphere(6).count(40))
        .write(dir, "s.toml")
}

/// Rewrites the folder's state through `edit`, as version `version`.
fn rewrite_state(dir: &Path, version: u32, edit: impl FnOnce(&mut state::RunState)) {
    let path = dir.join("state.json");
    let mut st = state::read(&path).unwrap();
    edit(&mut st);
    let text = String::from_utf8(state::encode(&st)).unwrap().replace(
        &format!("\"version\": {}", state::VERSION_WITH_BOX),
        &format!("\"version\": {version}"),
    );
    std::fs::write(&path, text).unwrap();
}

#[test]
fn state_and_summary_name_this_build() {
    let dir = tempdir();
    let out = dir.path().join("run");
    run_quiet(&scene(dir.path()), &out, &[]);
    let st = state::read(&out.join("state.json")).unwrap();
    assert_eq!(st.builds, vec![Build::this()]);
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let p = &v["provenance"];
    assert_eq!(p["written_by"]["version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(p["run_by"].as_array().unwrap().len(), 1);
    assert_eq!(p["written_by"], p["run_by"][0]);
    // The same build resumes without a word about versions.
    let o = ok(voxpack(&["resume", s(&out), "--steps", "5"]));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let st = state::read(&out.join("state.json")).unwrap();
    assert_eq!(st.builds.len(), 1, "one build, listed once");
}

#[test]
fn an_old_folder_resumes_to_the_same_bits_with_a_warning() {
    let dir = tempdir();
    let sc = scene(dir.path());
    let whole = dir.path().join("whole");
    run_quiet(&sc, &whole, &[]);
    let old = dir.path().join("old");
    run_quiet(&sc, &old, &["--max-steps", "60"]);
    rewrite_state(&old, 1, |st| st.builds.clear());
    let o = ok(voxpack(&["resume", s(&old), "--until", "120"]));
    let err = stderr(&o);
    assert!(
        err.contains("warning:") && err.contains("did not record its version"),
        "{err}"
    );
    for f in ["box.bits", "particles.bin"] {
        assert!(
            std::fs::read(whole.join(f)).unwrap() == std::fs::read(old.join(f)).unwrap(),
            "{f} differs after resuming a version 1 folder"
        );
    }
    let st = state::read(&old.join("state.json")).unwrap();
    assert_eq!(
        st.builds,
        vec![Build::this()],
        "the new checkpoint says who"
    );
    let text = std::fs::read_to_string(old.join("state.json")).unwrap();
    assert!(text.contains(&format!("\"version\": {}", state::VERSION_WITH_BOX)));
}

#[test]
fn another_version_is_named_on_resume_and_kept_in_the_list() {
    let dir = tempdir();
    let out = dir.path().join("run");
    run_quiet(&scene(dir.path()), &out, &["--max-steps", "30"]);
    rewrite_state(&out, state::VERSION_WITH_BOX, |st| {
        st.builds[0].version = "0.0.1".into()
    });
    let o = ok(voxpack(&["resume", s(&out), "--steps", "5"]));
    let err = stderr(&o);
    assert!(
        err.contains("last written by voxpack 0.0.1") && err.contains(&Build::this().describe()),
        "{err}"
    );
    // Once resumed, the folder's last build is this one: no warning.
    let o = ok(voxpack(&["resume", s(&out), "--steps", "5", "-q"]));
    assert_eq!(stderr(&o), "");
    let st = state::read(&out.join("state.json")).unwrap();
    let versions: Vec<&str> = st.builds.iter().map(|b| b.version.as_str()).collect();
    assert_eq!(versions, ["0.0.1", env!("CARGO_PKG_VERSION")]);
}

#[test]
fn the_citation_file_names_this_version_and_both_papers() {
    let cff =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/CITATION.cff")).unwrap();
    assert!(cff.starts_with('#') && cff.contains("cff-version: 1.2.0"));
    assert!(cff.contains(&format!("\nversion: {}\n", env!("CARGO_PKG_VERSION"))));
    for needle in [
        "Jia",
        "Williams",
        "Byholm",
        "Toivakka",
        "Westerholm",
        "Powder Technology",
    ] {
        assert!(cff.contains(needle), "CITATION.cff lacks {needle}");
    }
}
