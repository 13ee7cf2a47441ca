//! `cargo xtask analyze`: linearise the closed loop at the equilibrium `X = 0` and report which
//! modes the feedback damps — the paper's open question (dissipativity is proved, asymptotic
//! stability is not) answered per configuration.
//!
//! The linearisation is built on the attitude manifold (`6 + 2N` states, see [`linear`]) from
//! the oracle's constants, and its spectrum computed by the structured solver of
//! [`dynamics::spectrum`] in `O(N^2)` (the 3x3 rational eigenproblem `det F(s) = 0` after
//! deflation, eigenvectors in closed form). `--check` adds the dense checks: the dense
//! eigen-solver of the reduced Jacobian, and the full `12 + 2N` Jacobian of the oracle's closed
//! loop, whose spectrum is the reduced one plus six zeros from the directions of `g~` that
//! leave SO(3).
//!
//! Modes the feedback cannot reach stay on the imaginary axis. At an eigenvalue `i omega` the
//! rate `w` must vanish (the feedback only dissipates through `w`), hence `theta = 0` and
//! `B Omega q = 0` with `Omega q = omega^2 q`: `q` lives in one group of modes of equal
//! frequency `kappa/mu = omega^2`, and its coefficients `c` satisfy `sum c_k b_k = 0`. So the
//! unreachable modes are, per equal-frequency group, the null space of the `3 x r` matrix of
//! its couplings: a single mode with `b_k = 0`, or a combination such as
//! "plate-1 (1,1) minus plate-2 (1,1)" of mirror-image plates.

pub mod classify;
pub mod linear;
pub mod report;

pub use classify::*;
pub use report::{json_report, plot, text_report};

use crate::Failure;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Options of `cargo xtask analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: crate::options::ModelOptions,
    /// `--formulation`, `--k` and `--alpha`.
    #[command(flatten)]
    pub closed_loop: crate::options::LoopOptions,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the spectrum in the complex plane to this file (`.svg` or `.png`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also compare with the dense eigen-solver and the full Jacobian (O(N^3) and more: for
    /// models of up to a few hundred modes).
    #[arg(long)]
    pub check: bool,
    /// Use the dense eigen-solver of the reduced Jacobian instead of the structured one.
    #[arg(long)]
    pub dense: bool,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let mut spec = args.model.load()?;
    let (formulation, k) = args.closed_loop.apply(&mut spec)?;
    if let Some(file) = &args.plot {
        report::plot_extension(file)?;
    }
    let options = Options {
        dense: args.dense,
        check: args.check,
    };
    let analysis = analyze_with(&spec, formulation, k, &options)?;
    // The plot first, so that a reader who stops early (`| head`) still gets the file.
    if let Some(file) = &args.plot {
        plot(&analysis, file)?;
    }
    let mut text = if args.json {
        format!("{}\n", json_report(&analysis))
    } else {
        text_report(&analysis)
    };
    if let Some(file) = args.plot.as_ref().filter(|_| !args.json) {
        let _ = write!(text, "\nspectrum plotted to {}\n", file.display());
    }
    crate::terminal::print(&text)
}
