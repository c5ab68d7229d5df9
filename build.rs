//! Build script: records the git commit voxpack is built from (for the
//! provenance that `summary.json` and `state.json` carry, see
//! `src/provenance.rs`) and the build profile. Without git, or outside a
//! checkout, the commit is "unknown": the build never fails for it.

use std::path::Path;
use std::process::Command;

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into());
    let dir = Path::new(&dir);
    let (commit, modified) = match git(dir, &["rev-parse", "HEAD"]) {
        Some(c) => {
            // Only the files that go into the binary count as a change.
            let status = git(
                dir,
                &[
                    "status",
                    "--porcelain",
                    "--untracked-files=no",
                    "--",
                    "src",
                    "build.rs",
                    "Cargo.toml",
                    "Cargo.lock",
                ],
            );
            let modified = match status {
                Some(s) if s.is_empty() => "false",
                Some(_) => "true",
                None => "unknown",
            };
            (c, modified)
        }
        None => ("unknown".to_string(), "unknown"),
    };
    println!("cargo:rustc-env=VOXPACK_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=VOXPACK_GIT_MODIFIED={modified}");
    let profile = std::env::var("PROFILE").unwrap_or_else(|_| "unknown".into());
    println!("cargo:rustc-env=VOXPACK_BUILD_PROFILE={profile}");
    // Run again when the commit or the sources change (a new commit moves
    // HEAD or the branch it names; an edit may change `modified`).
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.lock");
    let branch = git(dir, &["symbolic-ref", "-q", "HEAD"]);
    for name in ["HEAD", "packed-refs"].into_iter().chain(branch.as_deref()) {
        watch_git_file(dir, name);
    }
}

/// Asks cargo to run the script again when the git file `name` changes;
/// only a file that exists, since cargo runs the script at every build
/// for a path that is missing.
fn watch_git_file(dir: &Path, name: &str) {
    if let Some(p) = git(dir, &["rev-parse", "--git-path", name]) {
        let p = dir.join(p);
        if p.exists() {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
}

/// The trimmed output of `git ARGS` in `dir`, or `None` when git is
/// missing or fails (not a checkout).
fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    Some(String::from_utf8(out.stdout).ok()?.trim().to_string())
}
