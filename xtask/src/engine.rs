//! The two ways a task evaluates a model, behind one interface ([`dynamics::Engine`]):
//!
//! - [`EngineKind::Interp`]: the oracle's run-time [`oracle::Evaluator`], in process;
//! - [`EngineKind::Generated`]: the module `derive::generate` emits for the spec, compiled into
//!   a scratch runner (`target/scratch/runner-<name>/`) whose `main` is
//!   [`dynamics::runner::runner_main`]. The model is regenerated from the spec on every call,
//!   so an edited spec is picked up; cargo's cache makes an unchanged one cost only a no-op
//!   build. Requests go to the runner as JSON on stdin, answers come back on stdout.
//!
//! Both paths answer the same [`EvalRequest`] and [`SimulateRequest`] with the same code
//! ([`dynamics::runner::evaluate`], [`dynamics::simulate`]); only the right-hand side differs.

use crate::Failure;
use crate::scratch;
use crate::workspace;
use dynamics::Engine;
use dynamics::runner::{
    ErrorKind, ErrorResponse, EvalRequest, Evaluation, PROGRESS_PREFIX, Request, SimulateRequest,
};
use dynamics::trajectory::Trajectory;
use model_spec::{Formulation, Spec};
use serde::de::DeserializeOwned;
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;

/// Which implementation of the model equations a task uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum EngineKind {
    /// The oracle's interpreting evaluator (no code generation, no build).
    #[default]
    Interp,
    /// The generated module, compiled into a scratch runner.
    Generated,
}

impl EngineKind {
    /// The spelling on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            EngineKind::Interp => "interp",
            EngineKind::Generated => "generated",
        }
    }
}

/// The oracle as an [`Engine`]. Its only failure mode at evaluation time is a slice of the
/// wrong length, answered with NaN as the trait documents.
pub struct Interpreted(pub oracle::Evaluator);

impl Engine for Interpreted {
    fn dim(&self) -> usize {
        self.0.dim()
    }

    fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]) {
        if self.0.rhs_into(x, *f, out).is_err() {
            out.fill(f64::NAN);
        }
    }

    fn control(&self, x: &[f64]) -> [f64; 3] {
        self.0.control(x).unwrap_or([f64::NAN; 3])
    }

    fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
        if self.0.closed_loop_into(x, out).is_err() {
            out.fill(f64::NAN);
        }
    }

    fn lyapunov(&self, x: &[f64]) -> f64 {
        self.0.lyapunov(x).unwrap_or(f64::NAN)
    }
}

/// Refuses gains neither engine accepts, with the same wording for both: `k` finite and
/// `>= 0`, every `alpha_i` finite and `>= 0` (the generated `Model::new` checks the same).
pub fn check_gains(k: f64, alpha: &[f64; 3]) -> Result<(), Failure> {
    if !(k.is_finite() && k >= 0.0) {
        return Err(Failure::input(format!(
            "the gain k must be finite and >= 0, found {k}"
        )));
    }
    if let Some((i, a)) = alpha
        .iter()
        .enumerate()
        .find(|(_, a)| !(a.is_finite() && **a >= 0.0))
    {
        return Err(Failure::input(format!(
            "the attitude weight alpha{} must be finite and >= 0, found {a}",
            i + 1
        )));
    }
    Ok(())
}

/// The interpreting engine for one formulation and gains; a non-positive-definite `A` is
/// the user's input error (exit 2).
pub fn interpreted(
    spec: &Spec,
    formulation: Formulation,
    k: f64,
    alpha: [f64; 3],
) -> Result<Interpreted, Failure> {
    check_gains(k, &alpha)?;
    oracle::Evaluator::new(spec, formulation, k, alpha)
        .map(Interpreted)
        .map_err(|e| Failure::input(e.to_string()))
}

/// The generated `model::Model` as a [`dynamics::Engine`], shared by the runners' mains.
const GENERATED_ENGINE: &str = r#"
/// The generated model as an engine; slices of the wrong length give NaN (see the trait).
struct Generated(model::Model);

impl Engine for Generated {
    fn dim(&self) -> usize {
        model::DIM
    }

    fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]) {
        // Straight into `out`: at N = 4096 a copy through a local array would move 64 KB twice
        // per call.
        match (<&[f64; model::DIM]>::try_from(x), <&mut [f64; model::DIM]>::try_from(&mut *out)) {
            (Ok(x), Ok(dx)) => self.0.rhs_into(x, f, dx),
            _ => out.fill(f64::NAN),
        }
    }

    fn control(&self, x: &[f64]) -> [f64; 3] {
        match <&[f64; model::DIM]>::try_from(x) {
            Ok(x) => self.0.control(x),
            Err(_) => [f64::NAN; 3],
        }
    }

    fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
        match (<&[f64; model::DIM]>::try_from(x), <&mut [f64; model::DIM]>::try_from(&mut *out)) {
            (Ok(x), Ok(dx)) => self.0.closed_loop_into(x, dx),
            _ => out.fill(f64::NAN),
        }
    }

    fn lyapunov(&self, x: &[f64]) -> f64 {
        match <&[f64; model::DIM]>::try_from(x) {
            Ok(x) => self.0.lyapunov(x),
            Err(_) => f64::NAN,
        }
    }
}

"#;

/// `src/main.rs` of the runner: the generated `model::Model` behind the runner protocol.
const RUNNER_MAIN: &str = r#"//! Scratch runner written by `cargo xtask` (xtask/src/engine.rs): the generated model of one
//! spec behind the JSON protocol of `dynamics::runner`. Do not edit; it is rewritten.
// The generated module carries more API than a runner uses.
#![allow(dead_code)]

mod model;

use dynamics::Engine;
use model_spec::Formulation;
{GENERATED_ENGINE}
fn main() {
    dynamics::runner::runner_main(|formulation, k, alpha| {
        // Exhaustive: a formulation added to the spec type must be mapped here.
        let formulation = match formulation {
            Formulation::Paper => model::Formulation::Paper,
            Formulation::Consistent => model::Formulation::Consistent,
        };
        let params = model::Params { formulation, k, alpha, ..model::Params::default() };
        match model::Model::new(&params) {
            Ok(m) => Ok(Box::new(Generated(m)) as Box<dyn Engine>),
            Err(e) => Err(e.to_string()),
        }
    })
}
"#;

/// The `[dependencies]` of the runners: the integrators and protocols with `study` (the metrics
/// of design studies and the condensed integrator's spectrum, which pull in nalgebra; no plots:
/// the runners only integrate, and plotters is the slowest dependency), and the spec types.
fn runner_dependencies() -> Vec<String> {
    let root = workspace::root();
    vec![
        format!(
            "dynamics = {{ path = {:?}, default-features = false, features = [\"study\"] }}",
            root.join("xtask/dynamics").display().to_string()
        ),
        format!(
            "model-spec = {{ path = {:?} }}",
            root.join("model-spec").display().to_string()
        ),
    ]
}

/// `src/main.rs` of the sweep runner of `spec`: batches of points, each a set of parameters
/// (by their index in `derive::params::Param::all`) set on `Params` at run time, answered with
/// the metrics of `dynamics::study` from the model and its linearisation at `X = 0`.
fn sweep_runner_main(spec: &Spec) -> String {
    let arms: String = derive::params::Param::all(spec)
        .iter()
        .enumerate()
        .map(|(i, p)| format!("        {i} => params.{} = v,\n", p.field()))
        .collect();
    format!(
        r#"//! Sweep runner written by `cargo xtask sweep` (xtask/src/engine.rs): the generated model
//! of one spec evaluating batches of points with their parameters set at run time. Do not
//! edit; it is rewritten.
// The generated module carries more API than a runner uses.
#![allow(dead_code)]

mod model;

use dynamics::Engine;
use model_spec::Formulation;
{GENERATED_ENGINE}
/// Sets parameter `index` (the order of `derive::params::Param::all` for this spec).
fn set(params: &mut model::Params, index: usize, v: f64) -> Result<(), String> {{
    match index {{
{arms}        _ => return Err(format!("no parameter {{index}} in this model")),
    }}
    Ok(())
}}

fn main() {{
    dynamics::study::sweep_runner_main(|formulation, settings| {{
        let formulation = match formulation {{
            Formulation::Paper => model::Formulation::Paper,
            Formulation::Consistent => model::Formulation::Consistent,
        }};
        let mut params = model::Params {{ formulation, ..model::Params::default() }};
        for &(index, v) in settings {{
            set(&mut params, index, v)?;
        }}
        let m = model::Model::new(&params).map_err(|e| e.to_string())?;
        let engine = Box::new(Generated(m)) as Box<dyn Engine>;
        // The linearisation read from the model's own closed loop and open loop.
        let part = dynamics::linear_part::LinearPart::closed_loop_of(engine.as_ref())?;
        let spring = dynamics::spectrum::attitude_spring(params.alpha);
        let linear = dynamics::study::linear_model(&part, params.k, spring)?;
        Ok((engine, linear))
    }})
}}
"#
    )
}

/// Builds (or finds in cargo's cache) the sweep runner of `spec` and returns its binary.
pub fn sweep_runner(spec: &Spec) -> Result<PathBuf, Failure> {
    let main = sweep_runner_main(spec);
    scratch::build(
        spec,
        &scratch::Runner {
            purpose: "sweep",
            main: &main,
            dependencies: &runner_dependencies(),
            rustflags: None,
            form: None,
            jacobians: false,
        },
    )
}

/// Starts `binary args` with `input` written to its stdin (which it closes), stdout and
/// stderr piped. The runners read all of stdin before they write anything, so writing first
/// cannot deadlock.
pub fn spawn_with_input(
    binary: &Path,
    args: &[String],
    input: &str,
) -> Result<std::process::Child, Failure> {
    let mut child = Command::new(binary)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| Failure::other(format!("cannot run {}: {e}", binary.display())))?;
    if let Some(mut stdin) = child.stdin.take() {
        stdin.write_all(input.as_bytes()).map_err(|e| {
            Failure::other(format!(
                "cannot write the input of {}: {e}",
                binary.display()
            ))
        })?;
    }
    Ok(child)
}

/// Runs the sweep runner on one batch; one answer per point, in order.
pub fn sweep_batch(
    binary: &Path,
    request: &dynamics::study::SweepRequest,
) -> Result<Vec<dynamics::study::PointAnswer>, Failure> {
    let text = serde_json::to_string(request)
        .map_err(|e| Failure::other(format!("cannot encode the sweep request: {e}")))?;
    let child = spawn_with_input(binary, &[], &text)?;
    let output = child
        .wait_with_output()
        .map_err(|e| Failure::other(format!("the sweep runner failed: {e}")))?;
    if !output.status.success() {
        return Err(Failure::other(format!(
            "the sweep runner {} failed ({}): {}",
            binary.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let answers: Vec<dynamics::study::PointAnswer> = serde_json::from_slice(&output.stdout)
        .map_err(|e| Failure::other(format!("cannot read the sweep runner's answer: {e}")))?;
    if answers.len() != request.points.len() {
        return Err(Failure::other(format!(
            "the sweep runner answered {} points of {}",
            answers.len(),
            request.points.len()
        )));
    }
    Ok(answers)
}

/// Builds (or finds in cargo's cache) the runner of `spec` and returns its binary. Within one
/// process a spec is built once; the lock also keeps concurrent callers (parallel tests) from
/// writing the same scratch files at once.
pub fn generated_runner(spec: &Spec) -> Result<PathBuf, Failure> {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let mut built = BUILT
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let key = format!("{spec:?}");
    if let Some(path) = built.as_ref().and_then(|m| m.get(&key)) {
        return Ok(path.clone());
    }
    let dependencies = runner_dependencies();
    let binary = scratch::build(
        spec,
        &scratch::Runner {
            purpose: "runner",
            main: &RUNNER_MAIN.replace("{GENERATED_ENGINE}", GENERATED_ENGINE),
            dependencies: &dependencies,
            rustflags: None,
            form: None,
            jacobians: false,
        },
    )?;
    built
        .get_or_insert_with(HashMap::new)
        .insert(key, binary.clone());
    Ok(binary)
}

/// Sends one request to a runner and decodes the answer. Progress lines on the runner's
/// stderr go to `progress`; any other stderr text is passed through to ours.
pub fn send<T: DeserializeOwned>(
    binary: &Path,
    request: &Request,
    progress: &mut dyn FnMut(f64),
) -> Result<T, Failure> {
    let text = serde_json::to_string(request)
        .map_err(|e| Failure::other(format!("cannot encode the runner request: {e}")))?;
    let mut child = spawn_with_input(binary, &[], &text)?;
    let mut stdout = child.stdout.take();
    let reader = std::thread::spawn(move || {
        let mut answer = String::new();
        if let Some(out) = stdout.as_mut() {
            let _ = std::io::Read::read_to_string(out, &mut answer);
        }
        answer
    });
    if let Some(stderr) = child.stderr.take() {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            match line
                .strip_prefix(PROGRESS_PREFIX)
                .and_then(|t| t.trim().parse::<f64>().ok())
            {
                Some(t) => progress(t),
                None => eprintln!("{line}"),
            }
        }
    }
    let answer = reader
        .join()
        .map_err(|_| Failure::other("the runner's output reader panicked"))?;
    let status = child
        .wait()
        .map_err(|e| Failure::other(format!("cannot wait for the runner: {e}")))?;
    if let Ok(error) = serde_json::from_str::<ErrorResponse>(&answer) {
        return Err(match error.kind {
            ErrorKind::Input => Failure::input(error.error),
            ErrorKind::Integration => Failure::other(error.error),
            ErrorKind::Protocol => {
                Failure::other(format!("runner protocol error: {}", error.error))
            }
        });
    }
    if !status.success() {
        return Err(Failure::other(format!(
            "the runner {} failed ({status}) without an answer",
            binary.display()
        )));
    }
    serde_json::from_str(&answer)
        .map_err(|e| Failure::other(format!("cannot read the runner's answer: {e}")))
}

/// Answers an `eval` request with the chosen engine.
pub fn evaluate(
    spec: &Spec,
    kind: EngineKind,
    request: &EvalRequest,
) -> Result<Evaluation, Failure> {
    check_gains(request.k, &request.alpha)?;
    match kind {
        EngineKind::Interp => {
            let engine = interpreted(spec, request.formulation, request.k, request.alpha)?;
            dynamics::runner::evaluate(&engine, &request.x, &request.f).map_err(Failure::input)
        }
        EngineKind::Generated => {
            let binary = generated_runner(spec)?;
            send(&binary, &Request::Eval(request.clone()), &mut |_| {})
        }
    }
}

/// Answers a `simulate` request with the chosen engine; `progress(t)` follows the time
/// reached (for the generated engine, as reported by the runner).
pub fn simulate(
    spec: &Spec,
    kind: EngineKind,
    request: &SimulateRequest,
    progress: &mut dyn FnMut(f64),
) -> Result<Trajectory, Failure> {
    check_gains(request.k, &request.alpha)?;
    if request.x0.len() != spec.dim() {
        return Err(Failure::input(format!(
            "initial state has length {}, expected {} for spec `{}`",
            request.x0.len(),
            spec.dim(),
            spec.name
        )));
    }
    match kind {
        EngineKind::Interp => {
            let engine = interpreted(spec, request.formulation, request.k, request.alpha)?;
            dynamics::simulate(
                &engine,
                &request.x0,
                request.t_end,
                request.dt,
                &request.options(),
                progress,
            )
            .map_err(|e| Failure::other(e.to_string()))
        }
        EngineKind::Generated => {
            let binary = generated_runner(spec)?;
            send(&binary, &Request::Simulate(request.clone()), progress)
        }
    }
}
