//! `voxpack verify DIR`: checks a run folder without changing it and
//! prints one line per check; exits non-zero when any fails.

use super::VerifyArgs;
use super::common::one_line;
use voxpack::run::RunFolder;

pub fn verify(args: VerifyArgs) -> anyhow::Result<()> {
    let report = RunFolder::open_shared(&args.dir)
        .and_then(|folder| folder.verify())
        .map_err(|e| one_line(e.into()))?;
    for check in &report.checks {
        say!(
            "{}  {}",
            if check.ok { "ok  " } else { "FAIL" },
            check.message
        );
    }
    let n = report.checks.len();
    if report.passed() {
        say!("{}: all {n} checks passed", args.dir.display());
        Ok(())
    } else {
        anyhow::bail!(
            "{}: {} of {n} checks failed",
            args.dir.display(),
            report.failures()
        )
    }
}
