//! `cargo xtask simulate`: the closed loop of a spec from the paper's X(0) (or a given one),
//! for each formulation and gain k: CSV trajectories, the paper's Fig. 2 (`||X(t)||`, log
//! scale) and `V(t)` as SVG and PNG, and a summary table on stdout.
//!
//! By default the spec's formulation is simulated; `--formulation paper,consistent` runs both
//! so that the figures compare the paper's (`A = L`, whose truncation is not exactly
//! dissipative) with the consistent one (`A = S`, the truncated Lagrange equations, for which
//! `dV/dt = -k |w|^2`), as the README's quick start does. Every (formulation, k) is one run of
//! [`dynamics::simulate`], in process with the interpreting engine or inside the generated
//! model's scratch runner. `--k` and `--alpha` set the feedback's gains as for `eval`.
//! The runs go one per core at a time (`--threads`), each followed by its reference; they come
//! back in the plan's order, the same bit for bit as one after another.
//!
//! The files go into `target/simulate/<model name>/` unless `--out` says otherwise, so that
//! the runs of two specs do not mix; the summary ends with the paths written.

use crate::Failure;
use crate::engine::{self, EngineKind};
use crate::options::ModelOptions;
use crate::workspace;
use dynamics::integrate::Method;
use dynamics::plot::{Figure, PlotKind, Series, write_png, write_svg};
use dynamics::runner::SimulateRequest;
use dynamics::trajectory::{Deviation, Trajectory};
use model_spec::{Formulation, Spec};
use rayon::prelude::*;
use serde::Deserialize;
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Default horizon.
pub const DEFAULT_T_END: f64 = 40.0;
/// Default relative tolerance; the absolute one is `rtol * 1e-3`.
pub const DEFAULT_RTOL: f64 = 1e-9;
/// Default output grid spacing.
pub const DEFAULT_DT: f64 = 0.05;
/// The directory under which the default output directory of each model,
/// `target/simulate/<model name>/`, lies (relative to the current directory).
pub const DEFAULT_OUT: &str = "target/simulate";
/// Times at which the summary reports `||X||` (those within `t_end`; `t_end` itself is
/// always reported as well).
pub const REPORT_TIMES: [f64; 4] = [5.0, 10.0, 20.0, 40.0];

/// Options of `cargo xtask simulate`.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: ModelOptions,
    /// Comma-separated formulations, `paper` and/or `consistent`; default: the spec's.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub formulation: Vec<Formulation>,
    /// Comma-separated gains, each kept as typed in file names (`2.5` -> `paper-k2.5.csv`);
    /// default: the spec's k. The paper's Fig. 2 compares `--k 1,5`.
    #[arg(long, allow_hyphen_values = true)]
    pub k: Option<String>,
    /// Attitude weights `A1,A2,A3` (>= 0) of every run; default: the spec's.
    #[arg(long, value_name = "A1,A2,A3", allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// Final time.
    #[arg(long, default_value_t = DEFAULT_T_END)]
    pub t_end: f64,
    /// Relative tolerance (absolute tolerance: rtol * 1e-3).
    #[arg(long, default_value_t = DEFAULT_RTOL)]
    pub rtol: f64,
    /// The integrator: `auto` (`condensed` when omega_max * t_end > 1e4 and the closed loop has
    /// the structure it needs, else `dop853`), `condensed` (the fast eigen-coordinates in closed
    /// form, the step paced by the body), `dop853`, `dopri5`, or `imex` (implicit in the stiff
    /// modal part; experimental, see the README).
    #[arg(long, default_value = "auto", value_parser = crate::options::parse_method)]
    pub method: Method,
    /// With `--method condensed`: carry the eigen-coordinates above this frequency (rad/s) in
    /// closed form; default: the lowest frequency at which their free vibration turns the
    /// body by at most 1e3 * rtol radians.
    #[arg(long, value_name = "OMEGA")]
    pub condense_above: Option<f64>,
    /// Output grid spacing.
    #[arg(long, default_value_t = DEFAULT_DT)]
    pub dt: f64,
    /// Initial state, JSON `{"x": [...]}` or a bare array; default: the paper's X(0).
    #[arg(long, value_name = "FILE")]
    pub x0: Option<PathBuf>,
    /// Which implementation evaluates the model.
    #[arg(long, value_enum, default_value_t = EngineKind::Generated)]
    pub engine: EngineKind,
    /// Output directory (CSV, SVG, PNG); default `target/simulate/<model name>/`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also integrate every run with DOP853 at this relative tolerance (e.g. `1e-12`) and
    /// report the run's deviation from it in `w`, `g~` and `||X||` over the output grid, with
    /// both wall times: the achieved accuracy of the method and tolerance asked for.
    #[arg(long, value_name = "RTOL")]
    pub reference: Option<f64>,
    /// How many runs (formulation, k) are integrated at once, each with its reference;
    /// default: one per core. `--threads 1` for wall times measured without a neighbour.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

impl Default for Args {
    /// The command line's defaults.
    fn default() -> Args {
        Args {
            model: ModelOptions::default(),
            formulation: Vec::new(),
            k: None,
            alpha: None,
            t_end: DEFAULT_T_END,
            rtol: DEFAULT_RTOL,
            method: Method::Auto,
            condense_above: None,
            dt: DEFAULT_DT,
            x0: None,
            engine: EngineKind::Generated,
            out: None,
            reference: None,
            threads: None,
        }
    }
}

/// One gain as typed and as a number.
#[derive(Clone, Debug, PartialEq)]
pub struct Gain {
    /// The user's spelling, used in file names and legends.
    pub label: String,
    /// Its value.
    pub value: f64,
}

/// One simulated (formulation, k).
#[derive(Clone, Debug)]
pub struct Run {
    /// The formulation.
    pub formulation: Formulation,
    /// The gain.
    pub gain: Gain,
    /// The samples and statistics.
    pub trajectory: Trajectory,
    /// With `--reference`: the DOP853 reference run and the deviation from it.
    pub reference: Option<Reference>,
}

/// A run's reference (`--reference`): DOP853 at a tight tolerance on the same grid.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Its relative tolerance.
    pub rtol: f64,
    /// Its work counters and wall time.
    pub stats: dynamics::trajectory::RunStats,
    /// The run's deviation from it.
    pub deviation: Deviation,
}

impl Run {
    /// `paper, k = 5`.
    pub fn label(&self) -> String {
        format!("{}, k = {}", self.formulation, self.gain.label)
    }

    /// `paper-k5`.
    pub fn file_stem(&self) -> String {
        format!("{}-k{}", self.formulation, self.gain.label)
    }
}

/// Everything a simulation needs, checked.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The spec (with `--modes` applied).
    pub spec: Spec,
    /// Formulations, in order.
    pub formulations: Vec<Formulation>,
    /// Gains, in the user's order.
    pub gains: Vec<Gain>,
    /// The attitude weights of every run.
    pub alpha: [f64; 3],
    /// `X(0)`.
    pub x0: Vec<f64>,
    /// The parts of the runner request shared by all runs.
    pub t_end: f64,
    /// Output spacing.
    pub dt: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The integrator as asked for (`auto` is resolved per run).
    pub method: Method,
    /// `--condense-above`.
    pub split_frequency: Option<f64>,
    /// Engine.
    pub engine: EngineKind,
    /// The relative tolerance of the DOP853 reference runs, if asked for.
    pub reference: Option<f64>,
    /// Runs integrated at once (at least 1).
    pub threads: usize,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let plan = plan(args)?;
    let out = output_dir(args, &plan.spec);
    let runs = simulate_plan(&plan, std::io::stderr().is_terminal())?;
    let written = write_outputs(&plan, &runs, &out)?;
    let root = workspace::root();
    let mut text = summary(&plan, &runs);
    text.push('\n');
    for path in written {
        let _ = writeln!(text, "wrote {}", workspace::relative(&root, &path));
    }
    crate::terminal::print(&text)
}

/// `--out`, or `target/simulate/<model name>/`.
pub fn output_dir(args: &Args, spec: &Spec) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| Path::new(DEFAULT_OUT).join(&spec.name))
}

/// Parses `--k 1,2.5,5`: finite gains >= 0, each once.
pub fn parse_gains(text: &str) -> Result<Vec<Gain>, Failure> {
    let mut gains: Vec<Gain> = Vec::new();
    for part in text.split(',') {
        let label = part.trim();
        let value: f64 = label.parse().map_err(|_| {
            Failure::input(format!(
                "--k: `{label}` is not a number (expected e.g. `1,5`)"
            ))
        })?;
        engine::check_gains(value, &[0.0; 3])?;
        if gains.iter().any(|g| g.label == label) {
            return Err(Failure::input(format!(
                "--k: gain `{label}` is given twice"
            )));
        }
        gains.push(Gain {
            label: label.to_string(),
            value,
        });
    }
    Ok(gains)
}

pub use dynamics::study::paper_initial_state;

/// The `--x0` document: `{"x": [...]}` or a bare array.
#[derive(Deserialize)]
#[serde(untagged)]
enum InitialState {
    Object { x: Vec<f64> },
    Bare(Vec<f64>),
}

/// Reads and checks an initial state file.
pub fn read_initial_state(path: &Path, dim: usize) -> Result<Vec<f64>, Failure> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::input(format!("cannot read --x0 file `{shown}`: {e}")))?;
    // Untagged enums lose serde_json's position; parse to a value first to keep it.
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Failure::input(format!("--x0 file `{shown}`: malformed JSON: {e}")))?;
    let x = match serde_json::from_value::<InitialState>(value) {
        Ok(InitialState::Object { x } | InitialState::Bare(x)) => x,
        Err(_) => {
            return Err(Failure::input(format!(
                "--x0 file `{shown}`: expected {{\"x\": [numbers]}} or a bare array of numbers"
            )));
        }
    };
    if x.len() != dim {
        return Err(Failure::input(format!(
            "--x0 file `{shown}`: the state has length {}, expected dim X = {dim}",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Failure::input(format!(
            "--x0 file `{shown}`: x[{i}] is not a finite number"
        )));
    }
    Ok(x)
}

/// Checks the options and loads the spec and X(0).
pub fn plan(args: &Args) -> Result<Plan, Failure> {
    let spec = args.model.load()?;
    let mut formulations: Vec<Formulation> = Vec::new();
    for &f in &args.formulation {
        if !formulations.contains(&f) {
            formulations.push(f);
        }
    }
    if formulations.is_empty() {
        formulations.push(spec.formulation);
    }
    let gains = match &args.k {
        Some(text) => parse_gains(text)?,
        None => parse_gains(&format!("{}", spec.control.k))?,
    };
    let alpha = match &args.alpha {
        Some(text) => crate::eval::parse_alpha(text)?,
        None => spec.control.alpha,
    };
    if !(args.t_end.is_finite() && args.t_end > 0.0) {
        return Err(Failure::input(format!(
            "--t-end must be positive, found {}",
            args.t_end
        )));
    }
    if !(args.dt.is_finite() && args.dt > 0.0) {
        return Err(Failure::input(format!(
            "--dt must be positive, found {}",
            args.dt
        )));
    }
    if !(args.rtol.is_finite() && args.rtol > 0.0 && args.rtol < 1.0) {
        return Err(Failure::input(format!(
            "--rtol must be in (0, 1), found {}",
            args.rtol
        )));
    }
    if let Some(r) = args.reference
        && !(r.is_finite() && r > 0.0 && r < 1.0)
    {
        return Err(Failure::input(format!(
            "--reference must be a relative tolerance in (0, 1), found {r}"
        )));
    }
    if let Some(omega) = args.condense_above {
        if !matches!(args.method, Method::Condensed | Method::Auto) {
            return Err(Failure::input(format!(
                "--condense-above needs --method condensed or auto (the method is {})",
                args.method.as_str()
            )));
        }
        if !(omega.is_finite() && omega >= 0.0) {
            return Err(Failure::input(format!(
                "--condense-above must be a frequency >= 0 in rad/s, found {omega}"
            )));
        }
    }
    let threads = match args.threads {
        Some(0) => return Err(Failure::input("--threads must be at least 1, found 0")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let x0 = match &args.x0 {
        Some(path) => read_initial_state(path, spec.dim())?,
        None => paper_initial_state(spec.dim()),
    };
    Ok(Plan {
        spec,
        formulations,
        gains,
        alpha,
        x0,
        t_end: args.t_end,
        dt: args.dt,
        rtol: args.rtol,
        atol: args.rtol * 1e-3,
        method: args.method,
        split_frequency: args.condense_above,
        engine: args.engine,
        reference: args.reference,
        threads,
    })
}

/// The progress of the runs under way, drawn as one updating line on stderr once the
/// command has run for more than a second, at most ten times a second.
struct Progress {
    enabled: bool,
    t_end: f64,
    start: Instant,
    last: Option<Instant>,
    /// (id, label, latest t) of every run under way, in the order they started.
    active: Vec<(usize, String, f64)>,
    /// The id of the next run to begin.
    next_id: usize,
}

impl Progress {
    fn new(enabled: bool, t_end: f64) -> Progress {
        Progress {
            enabled,
            t_end,
            start: Instant::now(),
            last: None,
            active: Vec::new(),
            next_id: 0,
        }
    }

    /// A run begins; its id for `update` and `end`.
    fn begin(&mut self, label: &str) -> usize {
        let id = self.next_id;
        self.next_id += 1;
        self.active.push((id, label.to_string(), 0.0));
        id
    }

    fn update(&mut self, id: usize, t: f64) {
        if let Some(run) = self.active.iter_mut().find(|(i, ..)| *i == id) {
            run.2 = t;
        }
        if !self.enabled || self.start.elapsed() < Duration::from_secs(1) {
            return;
        }
        if self
            .last
            .is_some_and(|l| l.elapsed() < Duration::from_millis(100))
        {
            return;
        }
        self.last = Some(Instant::now());
        let runs: Vec<String> = self
            .active
            .iter()
            .map(|(_, label, t)| format!("{label}: t = {t:.1} / {}", self.t_end))
            .collect();
        let mut err = std::io::stderr().lock();
        let _ = write!(err, "\r\x1b[Ksimulating {}", runs.join(", "));
        let _ = err.flush();
    }

    fn end(&mut self, id: usize) {
        self.active.retain(|(i, ..)| *i != id);
        if self.active.is_empty() && self.last.is_some() {
            eprint!("\r\x1b[K");
            self.last = None;
        }
    }
}

/// Simulates every (formulation, k) of the plan, `plan.threads` at a time, each run followed by
/// its reference; the runs come back in the plan's order, and the first failure in that
/// order is the error. `show_progress` draws the progress line on stderr for long runs.
pub fn simulate_plan(plan: &Plan, show_progress: bool) -> Result<Vec<Run>, Failure> {
    let tasks: Vec<(Formulation, &Gain)> = plan
        .formulations
        .iter()
        .flat_map(|&f| plan.gains.iter().map(move |g| (f, g)))
        .collect();
    let progress = std::sync::Mutex::new(Progress::new(show_progress, plan.t_end));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(plan.threads)
        .build()
        .map_err(|e| Failure::other(format!("cannot start the worker threads: {e}")))?;
    let runs: Vec<Result<Run, Failure>> = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(formulation, gain)| simulate_run(plan, formulation, gain, &progress))
            .collect()
    });
    runs.into_iter().collect()
}

/// One (formulation, k) and, with `--reference`, its reference run.
fn simulate_run(
    plan: &Plan,
    formulation: Formulation,
    gain: &Gain,
    progress: &std::sync::Mutex<Progress>,
) -> Result<Run, Failure> {
    let show_progress = progress.lock().is_ok_and(|p| p.enabled);
    let mut request = SimulateRequest {
        formulation,
        k: gain.value,
        alpha: plan.alpha,
        x0: plan.x0.clone(),
        t_end: plan.t_end,
        dt: plan.dt,
        rtol: plan.rtol,
        atol: plan.atol,
        method: plan.method,
        progress: show_progress,
        split_frequency: plan.split_frequency,
    };
    let label = format!("{formulation} k={}", gain.label);
    let trajectory = simulate_one(plan, &request, &label, progress)?;
    let reference = match plan.reference {
        Some(rtol) => {
            request.method = Method::Dop853;
            request.rtol = rtol;
            request.atol = rtol * 1e-3;
            let label = format!("{label} (reference, dop853 rtol {})", short(rtol));
            let reference = simulate_one(plan, &request, &label, progress)?;
            let deviation = trajectory.deviation_from(&reference).ok_or_else(|| {
                Failure::other(format!(
                    "simulating {label}: its output grid differs from the run's"
                ))
            })?;
            Some(Reference {
                rtol,
                stats: reference.stats,
                deviation,
            })
        }
        None => None,
    };
    Ok(Run {
        formulation,
        gain: gain.clone(),
        trajectory,
        reference,
    })
}

/// One integration of the plan's engine, shown on the progress line; errors name the run.
fn simulate_one(
    plan: &Plan,
    request: &SimulateRequest,
    label: &str,
    progress: &std::sync::Mutex<Progress>,
) -> Result<Trajectory, Failure> {
    let lock = || progress.lock().unwrap_or_else(|p| p.into_inner());
    let id = lock().begin(label);
    let result = engine::simulate(&plan.spec, plan.engine, request, &mut |t| {
        lock().update(id, t)
    });
    lock().end(id);
    result.map_err(|f| Failure {
        status: f.status,
        message: format!("simulating {label}: {}", f.message),
    })
}

/// A number that reads back exactly, without Rust's endless zeros for tiny values.
fn csv_number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-4..1e15).contains(&a) || !x.is_finite() {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The CSV of one run: `t`, the state coordinates by name (`g11 .. g33, w1 .. w3, q_1_1_1,
/// ..., qdot_..`, as `cargo xtask spec` lists them), then `norm,lyapunov,f1,f2,f3,orthogonality`.
pub fn csv(trajectory: &Trajectory, state_names: &[String]) -> String {
    let mut out = String::from("t");
    for name in state_names {
        let _ = write!(out, ",{name}");
    }
    out.push_str(",norm,lyapunov,f1,f2,f3,orthogonality\n");
    for s in &trajectory.samples {
        let fields = std::iter::once(s.t)
            .chain(s.x.iter().copied())
            .chain([s.norm, s.lyapunov])
            .chain(s.control)
            .chain([s.orthogonality]);
        let line: Vec<String> = fields.map(csv_number).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

fn figure(
    plan: &Plan,
    runs: &[Run],
    title: &str,
    y_label: &str,
    value: fn(&dynamics::Sample) -> f64,
) -> Figure {
    Figure {
        title: format!("{title}, spec `{}`", plan.spec.name),
        x_label: "time t [s]".to_string(),
        y_label: y_label.to_string(),
        log_y: true,
        kind: PlotKind::Line,
        series: runs
            .iter()
            .map(|r| Series {
                label: r.label(),
                points: r
                    .trajectory
                    .samples
                    .iter()
                    .map(|s| (s.t, value(s)))
                    .collect(),
            })
            .collect(),
    }
}

/// Whether `spec` is the paper's numerical case (the committed `model-spec/paper.toml` with
/// its one mode per plate), whose norm plot is the paper's Fig. 2.
pub fn is_paper_case(spec: &Spec) -> bool {
    let root = workspace::root();
    model_spec::load(&root.join(workspace::DEFAULT_SPEC)).is_ok_and(|(paper, _)| paper == *spec)
}

/// Writes the CSVs and the two figures (SVG and PNG) into `dir`; returns the paths.
pub fn write_outputs(plan: &Plan, runs: &[Run], dir: &Path) -> Result<Vec<PathBuf>, Failure> {
    let mut written = Vec::new();
    for run in runs {
        let path = dir.join(format!("{}.csv", run.file_stem()));
        workspace::write_atomically(&path, &csv(&run.trajectory, &plan.spec.state_names()))?;
        written.push(path);
    }
    let norm_title = if is_paper_case(&plan.spec) {
        "Closed loop ||X(t)|| (the paper's Fig. 2)"
    } else {
        "Closed loop ||X(t)||"
    };
    let figures = [
        (
            "norm",
            figure(plan, runs, norm_title, "||X(t)||", |s| s.norm),
        ),
        (
            "lyapunov",
            figure(plan, runs, "Lyapunov functional V(X(t))", "V(t)", |s| {
                s.lyapunov
            }),
        ),
    ];
    for (stem, fig) in &figures {
        let svg = dir.join(format!("{stem}.svg"));
        let png = dir.join(format!("{stem}.png"));
        write_svg(fig, &svg).map_err(|e| Failure::other(e.to_string()))?;
        write_png(fig, &png).map_err(|e| Failure::other(e.to_string()))?;
        written.extend([svg, png]);
    }
    Ok(written)
}

/// A tolerance for people: 4 significant digits, trailing zeros dropped (`1e-12`, not
/// `1.0000000000000002e-12`).
fn short(x: f64) -> String {
    let text = format!("{x:.3e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => text,
    }
}

/// The times of the summary's `|X|` columns: those of [`REPORT_TIMES`] before `t_end`, then
/// `t_end` itself (a run shorter than the first of them still shows where it ended).
pub fn report_times(t_end: f64) -> Vec<f64> {
    let mut times: Vec<f64> = REPORT_TIMES
        .iter()
        .copied()
        .filter(|&t| t < t_end * (1.0 - 1e-12))
        .collect();
    times.push(t_end);
    times
}

/// The table printed after the runs.
pub fn summary(plan: &Plan, runs: &[Run]) -> String {
    let mut out = String::new();
    let times = report_times(plan.t_end);
    let alpha: Vec<String> = plan.alpha.iter().map(|a| a.to_string()).collect();
    let _ = writeln!(
        out,
        "spec `{}` (dim X = {}), engine {}, method {}, rtol = {}, atol = {}, t_end = {}, output \
         every {}, alpha = ({})",
        plan.spec.name,
        plan.spec.dim(),
        plan.engine.as_str(),
        plan.method.as_str(),
        short(plan.rtol),
        short(plan.atol),
        plan.t_end,
        plan.dt,
        alpha.join(", ")
    );
    let mut header = format!("{:<12} {:>6}", "formulation", "k");
    for t in &times {
        header += &format!(" {:>10}", format!("|X|(t={t})"));
    }
    header += &format!(
        " {:>7} {:>7} {:>8} {:>9} {:>9} {:>6} {:>12} {:>12}",
        "method",
        "steps",
        "rejected",
        "rhs calls",
        "wall [ms]",
        "in rhs",
        "max V rise",
        "max|GG'-I|"
    );
    let _ = writeln!(out, "{header}");
    for run in runs {
        let tr = &run.trajectory;
        let mut line = format!("{:<12} {:>6}", run.formulation.as_str(), run.gain.label);
        for &t in &times {
            let cell = tr
                .norm_at(t)
                .map_or_else(|| "-".to_string(), |v| format!("{v:.4e}"));
            line += &format!(" {cell:>10}");
        }
        let in_rhs = if tr.stats.wall_seconds > 0.0 {
            format!(
                "{:.0}%",
                100.0 * (tr.stats.rhs_seconds / tr.stats.wall_seconds).min(1.0)
            )
        } else {
            "-".to_string()
        };
        line += &format!(
            " {:>7} {:>7} {:>8} {:>9} {:>9.1} {:>6} {:>12.3e} {:>12.3e}",
            tr.stats.method.as_str(),
            tr.stats.steps,
            tr.stats.rejected,
            tr.stats.rhs_calls,
            tr.stats.wall_seconds * 1e3,
            in_rhs,
            tr.max_lyapunov_increase(),
            tr.max_orthogonality()
        );
        let _ = writeln!(out, "{line}");
    }
    for run in runs {
        if let Some(c) = run.trajectory.stats.condensed {
            let _ = writeln!(
                out,
                "condensed {} k={}: omega_c = {:.1} rad/s, {} eigen-coordinates integrated, {} in closed form",
                run.formulation, run.gain.label, c.split_frequency, c.integrated, c.closed_form
            );
        }
    }
    let implicit = runs
        .iter()
        .any(|r| matches!(r.trajectory.stats.method, Method::Imex | Method::Imex4));
    if implicit && runs.iter().all(|r| r.reference.is_none()) {
        let _ = writeln!(
            out,
            "note: imex damps the vibrations its step does not resolve, and with them their share \
             of w (README, \"Simulation paced by the body\"); --reference 1e-12 measures the \
             deviation from DOP853"
        );
    }
    let compared: Vec<(&Run, &Reference)> = runs
        .iter()
        .filter_map(|r| r.reference.as_ref().map(|c| (r, c)))
        .collect();
    if let Some((_, first)) = compared.first() {
        let _ = writeln!(
            out,
            "\ndeviation from DOP853 at rtol = {} over the output grid (max |error| / max |reference|):",
            short(first.rtol)
        );
        let _ = writeln!(
            out,
            "{:<12} {:>6} {:>7} {:>10} {:>10} {:>10} {:>11} {:>9} {:>9} {:>7}",
            "formulation",
            "k",
            "method",
            "in w",
            "in g~",
            "in |X|",
            "ref. steps",
            "wall [ms]",
            "ref. [ms]",
            "ratio"
        );
        for (run, reference) in compared {
            let d = &reference.deviation;
            let wall = run.trajectory.stats.wall_seconds;
            let ratio = if wall > 0.0 {
                format!("{:.2}", reference.stats.wall_seconds / wall)
            } else {
                "-".to_string()
            };
            let _ = writeln!(
                out,
                "{:<12} {:>6} {:>7} {:>10.2e} {:>10.2e} {:>10.2e} {:>11} {:>9.1} {:>9.1} {:>7}",
                run.formulation.as_str(),
                run.gain.label,
                run.trajectory.stats.method.as_str(),
                d.rate,
                d.attitude,
                d.norm,
                reference.stats.steps,
                wall * 1e3,
                reference.stats.wall_seconds * 1e3,
                ratio
            );
        }
    }
    out
}
