//! `cargo xtask spec` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask spec`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other("`cargo xtask spec` is not implemented yet"))
}
