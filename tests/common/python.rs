//! The Python readers users open voxpack's files with (NumPy, pynrrd,
//! tifffile, ase, VTK), run from the tests on the files a test wrote. The
//! interpreter is `$VOXPACK_READERS_PYTHON`, else the virtual environment
//! that `.ci/run` makes (`target/readers-venv`), else `python3`. When it
//! lacks a reader the check is skipped, saying so on stderr, unless
//! `$VOXPACK_REQUIRE_READERS` is set (as `.ci/run` sets it), which makes a
//! missing reader a failure: CI never hides a skipped check.

use std::path::PathBuf;
use std::process::Command;

/// The interpreter to run the readers with.
pub fn interpreter() -> PathBuf {
    if let Some(p) = std::env::var_os("VOXPACK_READERS_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = super::repo("target/readers-venv/bin/python");
    if venv.exists() {
        return venv;
    }
    PathBuf::from("python3")
}

/// Whether a missing reader fails the test instead of skipping it.
pub fn required() -> bool {
    std::env::var_os("VOXPACK_REQUIRE_READERS").is_some_and(|v| !v.is_empty() && v != "0")
}

/// Whether the interpreter imports every module of `modules`; if not, says
/// which are missing (and fails when readers are required).
pub fn has(modules: &[&str], check: &str) -> bool {
    let py = interpreter();
    let code = format!(
        "import importlib.util, sys\nmissing = [m for m in {modules:?} if importlib.util.find_spec(m) is None]\n\
         print(' '.join(missing))\nsys.exit(1 if missing else 0)"
    );
    let out = Command::new(&py).args(["-c", &code]).output();
    let why = match out {
        Ok(o) if o.status.success() => return true,
        Ok(o) => format!("lacks {}", String::from_utf8_lossy(&o.stdout).trim()),
        Err(e) => format!("does not start ({e})"),
    };
    assert!(
        !required(),
        "{check}: {} {why}, and VOXPACK_REQUIRE_READERS is set (run .ci/run, or pip install the readers)",
        py.display()
    );
    eprintln!(
        "skipped: {check}: {} {why} (.ci/run installs the readers into target/readers-venv)",
        py.display()
    );
    false
}

/// Runs `tests/python/SCRIPT` with `args`; its failure fails the test
/// with what it printed. Returns its stdout.
pub fn run(script: &str, args: &[&str]) -> String {
    let path = super::repo(&format!("tests/python/{script}"));
    let o = Command::new(interpreter())
        .arg(&path)
        .args(args)
        .output()
        .expect("run the Python reader");
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{script} failed:\n{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}
