//! Running the `voxpack` binary from the tests: one runner, the text it
//! printed, and the paths and scene files its command lines need.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// The path of the binary under test.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_voxpack")
}

/// Runs `voxpack args` to its end.
pub fn voxpack(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("run voxpack")
}

/// `voxpack run SCENE --out OUT -q EXTRA...`, which must succeed.
pub fn run_quiet(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", s(scene), "--out", s(out), "-q"];
    args.extend_from_slice(extra);
    ok(voxpack(&args))
}

/// Starts `voxpack args` without waiting: stdout discarded, stderr piped.
pub fn spawn(args: &[&str]) -> Child {
    Command::new(bin())
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start voxpack")
}

/// What a command printed on stdout.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// What a command printed on stderr.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout then stderr.
pub fn text(o: &Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}

/// Asserts the command succeeded, showing what it printed if not.
pub fn ok(o: Output) -> Output {
    assert!(o.status.success(), "voxpack failed:\n{}", text(&o));
    o
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Writes `body` to `dir/name` and returns the path.
pub fn write_file(dir: &Path, name: &str, body: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}
