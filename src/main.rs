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
    let json = args.json();
    if let Err(e) = cli::dispatch(args) {
        std::process::exit(cli::report_error(&e, json));
    }
}
