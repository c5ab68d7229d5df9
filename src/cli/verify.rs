//! `voxpack verify DIR`: checks a run folder without changing it and
//! prints one line per check (or, with `--json`, one JSON document);
//! exits non-zero when any fails.

use super::VerifyArgs;
use super::common::one_line;
use super::exit::EXIT_FAILURE;
use serde::Serialize;
use voxpack::run::RunFolder;

/// What `verify --json` prints.
#[derive(Serialize)]
struct VerifyReport<'a> {
    dir: String,
    passed: bool,
    failures: usize,
    checks: Vec<CheckJson<'a>>,
    exit_code: i32,
}

#[derive(Serialize)]
struct CheckJson<'a> {
    ok: bool,
    message: &'a str,
}

pub fn verify(args: VerifyArgs) -> anyhow::Result<()> {
    let report = RunFolder::open_shared(&args.dir)
        .and_then(|folder| folder.verify_within(args.memory_mib.saturating_mul(1 << 20)))
        .map_err(|e| one_line(e.into()))?;
    let n = report.checks.len();
    if args.json {
        super::json::print(&VerifyReport {
            dir: args.dir.display().to_string(),
            passed: report.passed(),
            failures: report.failures(),
            checks: report
                .checks
                .iter()
                .map(|c| CheckJson {
                    ok: c.ok,
                    message: &c.message,
                })
                .collect(),
            exit_code: if report.passed() { 0 } else { EXIT_FAILURE },
        })?;
        if !report.passed() {
            // The document says it all; no second one for the error.
            std::process::exit(EXIT_FAILURE);
        }
        return Ok(());
    }
    for check in &report.checks {
        say!(
            "{}  {}",
            if check.ok { "ok  " } else { "FAIL" },
            check.message
        );
    }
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
