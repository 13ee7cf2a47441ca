//! Entry point of `cargo xtask`: parses the command line and dispatches to one task module.

use clap::{Parser, Subcommand};
use xtask::{analyze, bench, eval, export, generate, import, simulate, spec, sweep, view};

/// Equations of motion of a rigid body with elastic Kirchhoff plates: validate a spec, derive
/// and emit its model as Rust, evaluate, simulate, analyse, study and export it, and time it.
/// Every command has its own `--help`.
#[derive(Parser)]
#[command(name = "cargo xtask", bin_name = "cargo xtask", version)]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

/// The commands, in the order of the README's table; each doc line is the command's one line
/// in `cargo xtask --help`.
#[derive(Subcommand)]
enum Task {
    /// Validate a spec and print its plates, modes, frequencies and state layout.
    Spec(spec::Args),
    /// Derive the models symbolically and emit Rust into generated/ (or check it is fresh).
    Gen(generate::Args),
    /// Evaluate rhs, control, closed loop and Lyapunov functional at one state, as JSON.
    Eval(eval::Args),
    /// Simulate the closed loop: CSV trajectories, plots of ||X|| and V, a summary table.
    Simulate(simulate::Args),
    /// Linearise at the equilibrium: eigenvalues, which modes are damped and why.
    Analyze(analyze::Args),
    /// Design studies over the runtime parameters: grids and Monte Carlo, metrics, plots.
    Sweep(sweep::Args),
    /// The model for use elsewhere: a C library and header, an FMI 2.0 FMU, a Python wheel.
    Export(export::Args),
    /// One HTML page of the spacecraft in 3-D: its parts, its modes animated, its motion.
    View(view::Args),
    /// Modal data of an appendage from another tool's output: `import nastran FILE.f06`.
    Import(import::Args),
    /// Compile time, ns per closed_loop call and flops of the generated code and the evaluator.
    Bench(bench::Args),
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
        Task::View(a) => view::run(a),
        Task::Import(a) => import::run(a),
    };
    if let Err(failure) = result {
        eprintln!("{failure}");
        std::process::exit(failure.status);
    }
}
