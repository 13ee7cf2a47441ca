//! `cargo xtask eval` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask eval`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other("`cargo xtask eval` is not implemented yet"))
}
