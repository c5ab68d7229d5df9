//! `--json`: a command's report as one JSON document on stdout (nothing
//! else goes there), and an error as `{"error": ...}` for a script that
//! reads only stdout.

use serde::Serialize;

/// Prints `value` as one pretty JSON document and a newline.
pub fn print<T: Serialize>(value: &T) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    say!("{text}");
    Ok(())
}

/// The document of an error that ends a command with `exit_code`.
#[derive(Serialize)]
pub struct ErrorReport<'a> {
    pub error: &'a str,
    pub exit_code: i32,
}
