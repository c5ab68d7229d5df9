//! The `voxpack` binary: parses the command line and reports errors with a
//! non-zero exit code.

#![deny(unsafe_code)]

mod cli;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    #[cfg(feature = "mpi")]
    if cli::distributed::wanted(&args) {
        std::process::exit(cli::distributed::main(args));
    }
    #[cfg(not(feature = "mpi"))]
    if let Some(message) = ranks_without_mpi(&args) {
        eprintln!("error: {message}");
        std::process::exit(1);
    }
    let json = args.json();
    if let Err(e) = cli::dispatch(args) {
        std::process::exit(cli::report_error(&e, json));
    }
}

/// A build without the distributed mode started as several MPI ranks
/// would run the command once per rank, all on one folder: refused, rank 0
/// saying why.
#[cfg(not(feature = "mpi"))]
fn ranks_without_mpi(args: &cli::Cli) -> Option<String> {
    use cli::Command::{Resume, Run};
    let env = |names: [&str; 2]| {
        names
            .iter()
            .find_map(|v| std::env::var(v).ok()?.parse::<u64>().ok())
    };
    let ranks = env(["OMPI_COMM_WORLD_SIZE", "PMI_SIZE"])?;
    if ranks < 2 || !matches!(args.command, Run(_) | Resume(_)) {
        return None;
    }
    if env(["OMPI_COMM_WORLD_RANK", "PMI_RANK"]).unwrap_or(0) != 0 {
        std::process::exit(1);
    }
    Some(format!(
        "started as {ranks} MPI ranks, but this voxpack is built without the distributed mode; \
         build it with `cargo build --release --features mpi` (docs/distributed.md)"
    ))
}
