//! `cargo xtask simulate` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other(
        "`cargo xtask simulate` is not implemented yet",
    ))
}
