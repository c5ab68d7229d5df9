//! `voxpack run` and `voxpack resume` started by an MPI launcher
//! (`mpirun -np R voxpack run SCENE --out DIR`, Slurm's `srun`), in a
//! build with `--features mpi`: rank 0 runs the command as in one
//! process, its session's loop the distributed one; the other ranks follow
//! it. Errors print once: rank 0's as always, another rank's with its
//! number.

use super::{Cli, Command};
use voxpack::distributed;

/// Whether `cli` is a run or resume under an MPI launcher.
pub fn wanted(cli: &Cli) -> bool {
    matches!(cli.command, Command::Run(_) | Command::Resume(_)) && distributed::launched()
}

/// Runs `cli` as this rank's part; returns the exit code.
pub fn main(cli: Cli) -> i32 {
    let Some((rank, size)) = distributed::start() else {
        eprintln!("error: MPI could not be started");
        return 1;
    };
    if rank == 0 {
        let json = cli.json();
        let code = match super::dispatch(cli) {
            Ok(()) => 0,
            Err(e) => super::report_error(&e, json),
        };
        if code != 0 {
            distributed::failed(code);
        }
        distributed::finish();
        return code;
    }
    // Ctrl-C or SIGTERM reaching this rank stops the run at the same step
    // on every rank (rank 0 says so).
    let interrupt = voxpack::run::Interrupt::new();
    let flag = interrupt.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.request()) {
        eprintln!("error: rank {rank} of {size}: installing the Ctrl-C handler: {e}");
        distributed::abort(1);
    }
    match distributed::follow(&interrupt) {
        Ok(code) => {
            distributed::finish();
            code
        }
        Err(e) => {
            eprintln!("error: rank {rank} of {size}: {e}");
            distributed::abort(1)
        }
    }
}
