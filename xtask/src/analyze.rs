//! `cargo xtask analyze` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other(
        "`cargo xtask analyze` is not implemented yet",
    ))
}
