//! Which build of voxpack wrote a file: its version, the git commit it was
//! built from (recorded by `build.rs`; "unknown" outside a checkout) and
//! the build profile. `state.json` keeps the builds that stepped a run and
//! `summary.json` the one that measured it, since packings change between
//! versions.

use serde::{Deserialize, Serialize};

/// One build of voxpack.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Build {
    /// The crate version (`Cargo.toml`).
    pub version: String,
    /// The full hash of the git commit built from, or "unknown".
    pub commit: String,
    /// Whether the sources differed from that commit (`src`, `build.rs`,
    /// `Cargo.toml`, `Cargo.lock`); `null` when not known.
    pub modified: Option<bool>,
    /// Cargo's profile: "debug" (the dev profile, which `cargo run` and
    /// `cargo test` use) or "release".
    pub profile: String,
}

impl Build {
    /// This build.
    pub fn this() -> Build {
        Build {
            version: env!("CARGO_PKG_VERSION").into(),
            commit: env!("VOXPACK_GIT_COMMIT").into(),
            modified: match env!("VOXPACK_GIT_MODIFIED") {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            },
            profile: env!("VOXPACK_BUILD_PROFILE").into(),
        }
    }

    /// Whether `self` and `other` are taken to run the same code: the
    /// same version, commit and `modified`. The profile does not change a
    /// packing; two builds with uncommitted changes on the same commit
    /// cannot be told apart.
    pub fn same_code(&self, other: &Build) -> bool {
        self.version == other.version
            && self.commit == other.commit
            && self.modified == other.modified
    }

    /// In words: `voxpack 0.1.0 (commit 9f3615f1c2d4, release)`.
    pub fn describe(&self) -> String {
        let commit = match (self.commit.as_str(), self.modified) {
            ("unknown", _) => "commit unknown".to_string(),
            (c, Some(true)) => format!("commit {} with changes", short(c)),
            (c, _) => format!("commit {}", short(c)),
        };
        format!("voxpack {} ({commit}, {})", self.version, self.profile)
    }
}

/// The first 12 characters of a commit hash.
fn short(commit: &str) -> &str {
    commit.get(..12).unwrap_or(commit)
}

/// What to tell the user who goes on with a run whose checkpoints were
/// written by `builds` (oldest first; empty for a folder of a build that
/// did not record them) with this build; `None` when the last of them is
/// this build's code.
pub fn resume_warning(builds: &[Build]) -> Option<String> {
    let this = Build::this();
    let last = match builds.last() {
        None => {
            return Some(format!(
                "the run was written by a voxpack that did not record its version; this is {}: \
                 the packing may differ from one by a single version",
                this.describe()
            ));
        }
        Some(last) if last.same_code(&this) => return None,
        Some(last) => last,
    };
    Some(format!(
        "the run was last written by {}; this is {}: the packing may differ from one by a single version",
        last.describe(),
        this.describe()
    ))
}

/// `builds` with this build added at the end, unless it is already the
/// last: the list a new checkpoint records.
pub fn with_this(builds: &[Build]) -> Vec<Build> {
    let this = Build::this();
    let mut all = builds.to_vec();
    if all.last() != Some(&this) {
        all.push(this);
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_build_names_its_version_and_profile() {
        let b = Build::this();
        assert_eq!(b.version, env!("CARGO_PKG_VERSION"));
        assert!(["debug", "release"].contains(&b.profile.as_str()), "{b:?}");
        assert!(
            b.commit == "unknown"
                || (b.commit.len() == 40 && b.commit.chars().all(|c| c.is_ascii_hexdigit())),
            "{b:?}"
        );
        assert!(b.describe().starts_with("voxpack "), "{}", b.describe());
    }

    #[test]
    fn another_version_or_commit_is_warned_of_and_the_list_grows_once() {
        let this = Build::this();
        let mut old = this.clone();
        old.version = "0.0.1".into();
        let w = resume_warning(std::slice::from_ref(&old)).unwrap();
        assert!(
            w.contains("voxpack 0.0.1") && w.contains(&this.describe()),
            "{w}"
        );
        assert!(resume_warning(&[]).unwrap().contains("did not record"));
        let clean = Build {
            modified: Some(false),
            commit: "a".repeat(40),
            ..this.clone()
        };
        assert!(clean.same_code(&clean.clone()));
        let mut other = clean.clone();
        other.commit = "b".repeat(40);
        assert!(!clean.same_code(&other));
        let changed = Build {
            modified: Some(true),
            ..clean.clone()
        };
        assert!(!clean.same_code(&changed));
        let release = Build {
            profile: "release".into(),
            ..clean.clone()
        };
        assert!(
            clean.same_code(&release),
            "the profile does not change a packing"
        );
        assert_eq!(with_this(&[old.clone()]), vec![old.clone(), this.clone()]);
        assert_eq!(with_this(&[old.clone(), this.clone()]).len(), 2);
    }
}
