//! Every exit code of the binary in one place (the README's table lists
//! the same).

/// A failure: an error (one line on stderr), or `verify` finding a check
/// that fails.
pub const EXIT_FAILURE: i32 = 1;

/// A run that stopped because the box was full, before all its particles
/// were in: its results are written, but it did not do what the scene
/// asked.
pub const EXIT_BOX_FULL: i32 = 3;

/// A run stopped by Ctrl-C (SIGINT) or SIGTERM after its checkpoint:
/// 128 + SIGINT, as shells report an interrupted command.
pub const EXIT_INTERRUPTED: i32 = 130;
