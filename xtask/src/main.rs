//! Entry point of `cargo xtask`: parses the command line and dispatches to one task module.

use clap::{Parser, Subcommand};
use xtask::{analyze, bench, eval, export, generate, simulate, spec, sweep};

/// Derive, generate, check and simulate rigid bodies with elastic Kirchhoff plates.
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Subcommand)]
enum Task {
    /// Validate a spec and print its plates, modes and state layout.
    Spec(spec::Args),
    /// Derive the models symbolically and emit Rust into generated/.
    Gen(generate::Args),
    /// Evaluate rhs, control, closed loop and Lyapunov functional at one state.
    Eval(eval::Args),
    /// Simulate the closed loop, write CSV trajectories and plots.
    Simulate(simulate::Args),
    /// Linearise at the equilibrium and report which modes the feedback damps.
    Analyze(analyze::Args),
    /// Time closed_loop per call for the generated code and the evaluator.
    Bench(bench::Args),
    /// Design studies: parameter grids and Monte Carlo, metrics per point, on every core.
    Sweep(sweep::Args),
    /// The model for use elsewhere: a C library with its header.
    Export(export::Args),
}

fn main() {
    let cli = Cli::parse();
    // Every task acts on the checkout the user stands in, found from the current directory.
    if let Err(failure) = xtask::workspace::locate() {
        eprintln!("{failure}");
        std::process::exit(failure.status);
    }
    let result = match &cli.task {
        Task::Spec(a) => spec::run(a),
        Task::Gen(a) => generate::run(a),
        Task::Eval(a) => eval::run(a),
        Task::Simulate(a) => simulate::run(a),
        Task::Analyze(a) => analyze::run(a),
        Task::Bench(a) => bench::run(a),
        Task::Sweep(a) => sweep::run(a),
        Task::Export(a) => export::run(a),
    };
    if let Err(failure) = result {
        eprintln!("{failure}");
        std::process::exit(failure.status);
    }
}
