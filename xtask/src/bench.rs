//! `cargo xtask bench` (not implemented yet).

use crate::Failure;

/// Options of `cargo xtask bench`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the task.
pub fn run(_args: &Args) -> Result<(), Failure> {
    Err(Failure::other("`cargo xtask bench` is not implemented yet"))
}
