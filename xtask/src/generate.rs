//! `cargo xtask gen` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask gen`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other("`cargo xtask gen` is not implemented yet"))
}
