//! `cargo xtask eval`: evaluate the right-hand side, the feedback, the closed loop and the
//! Lyapunov functional of a model at one state.
//!
//! The state comes as JSON `{"x": [...], "f": [f1, f2, f3]}` (`f` optional, zero by default)
//! or as a bare array of `x` (then `f = 0`), from a file or stdin (`--state -`); the answer is ONE JSON object on stdout,
//! `{"dim": n, "rhs": [...], "control": [...], "closed_loop": [...], "lyapunov": v}`, with
//! numbers that read back exactly. Every input problem (spec, options, state) is exit 2 with
//! a message on stderr.

use crate::Failure;
use crate::engine::{self, EngineKind};
use crate::options::ModelOptions;
use dynamics::runner::{EvalRequest, Evaluation};
use model_spec::{Formulation, Spec};
use serde::Deserialize;
use std::io::Read;

/// Options of `cargo xtask eval`.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct Args {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: ModelOptions,
    /// Which `A`: `paper` (A = L) or `consistent` (A = S); default: the spec's.
    #[arg(long, value_enum)]
    pub formulation: Option<Formulation>,
    /// Which implementation evaluates the model.
    #[arg(long, value_enum, default_value_t = EngineKind::Interp)]
    pub engine: EngineKind,
    /// Damping gain k >= 0; default: the spec's.
    #[arg(long, allow_hyphen_values = true)]
    pub k: Option<f64>,
    /// Attitude weights `A1,A2,A3`; default: the spec's.
    #[arg(long, value_name = "A1,A2,A3", allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// The state: a JSON file, or `-` for stdin. Either `{"x": [...], "f": [f1, f2, f3]}`
    /// (`f` is the torque of the open-loop `rhs` and may be left out: f = 0) or a bare array
    /// `[...]` of x. x has 12 + 2N numbers in the order g~11..g~33, w1..w3, q_1..q_N,
    /// qdot_1..qdot_N (`cargo xtask spec` prints the layout).
    #[arg(long, value_name = "FILE|-", verbatim_doc_comment)]
    pub state: String,
}

/// Runs the task: prints the evaluation as one JSON object.
pub fn run(args: &Args) -> Result<(), Failure> {
    let text = read_state(&args.state)?;
    let evaluation = evaluate(args, &text)?;
    let json = serde_json::to_string(&evaluation)
        .map_err(|e| Failure::other(format!("cannot encode the result: {e}")))?;
    crate::terminal::print(&format!("{json}\n"))
}

/// Parses `--alpha A1,A2,A3`: three finite numbers >= 0.
pub fn parse_alpha(text: &str) -> Result<[f64; 3], Failure> {
    let values: Vec<f64> = text
        .split(',')
        .map(|part| {
            part.trim().parse::<f64>().map_err(|_| {
                Failure::input(format!(
                    "--alpha: `{}` is not a number (expected A1,A2,A3)",
                    part.trim()
                ))
            })
        })
        .collect::<Result<_, _>>()?;
    let alpha: [f64; 3] = values.as_slice().try_into().map_err(|_| {
        Failure::input(format!(
            "--alpha: expected 3 comma-separated weights A1,A2,A3, found {} in `{text}`",
            values.len()
        ))
    })?;
    engine::check_gains(0.0, &alpha)?;
    Ok(alpha)
}

/// Reads the state text from a file or, for `-`, from stdin.
pub fn read_state(source: &str) -> Result<String, Failure> {
    if source == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|e| Failure::input(format!("cannot read the state from stdin: {e}")))?;
        Ok(text)
    } else {
        std::fs::read_to_string(source)
            .map_err(|e| Failure::input(format!("cannot read the state file `{source}`: {e}")))
    }
}

/// The state document.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateInput {
    x: Vec<f64>,
    #[serde(default)]
    f: Option<Vec<f64>>,
}

/// Checks that every number is finite, naming the first bad one.
fn check_finite(what: &str, values: &[f64]) -> Result<(), Failure> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Failure::input(format!(
            "state: {what}[{i}] = {} is not a finite number",
            values[i]
        ))),
    }
}

/// Parses and checks the state document against the spec's dimension.
pub fn parse_state(text: &str, spec: &Spec) -> Result<(Vec<f64>, [f64; 3]), Failure> {
    // serde_json reports line:column while parsing text; a literal like 1e999 is "number out
    // of range" there. The shape is checked on the parsed value.
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| Failure::input(format!("state: malformed JSON: {e}")))?;
    let input = if value.is_array() {
        let x: Vec<f64> = serde_json::from_value(value).map_err(|e| {
            Failure::input(format!(
                "state: malformed JSON: a bare array must hold the numbers of x: {e}"
            ))
        })?;
        StateInput { x, f: None }
    } else {
        StateInput::deserialize(value).map_err(|e| {
            Failure::input(format!(
                "state: malformed JSON: {e} (expected {{\"x\": [...], \"f\": [f1, f2, f3]}} \
                 or a bare array of x)"
            ))
        })?
    };
    let dim = spec.dim();
    if input.x.len() != dim {
        return Err(Failure::input(format!(
            "state: x has length {}, expected dim X = {dim} for spec `{}` \
             (g~11..g~33, w1..w3, q_1..q_N, qdot_1..qdot_N with N = {})",
            input.x.len(),
            spec.name,
            spec.modal_count()
        )));
    }
    check_finite("x", &input.x)?;
    let f = match input.f {
        None => [0.0; 3],
        Some(f) => {
            let f: [f64; 3] = f.as_slice().try_into().map_err(|_| {
                Failure::input(format!(
                    "state: f has length {}, expected 3 (f1, f2, f3)",
                    f.len()
                ))
            })?;
            check_finite("f", &f)?;
            f
        }
    };
    Ok((input.x, f))
}

/// The task without its I/O: options and the state text in, the evaluation out.
pub fn evaluate(args: &Args, state: &str) -> Result<Evaluation, Failure> {
    let spec = args.model.load()?;
    let formulation = args.formulation.unwrap_or(spec.formulation);
    let k = args.k.unwrap_or(spec.control.k);
    let alpha = match &args.alpha {
        Some(text) => parse_alpha(text)?,
        None => spec.control.alpha,
    };
    engine::check_gains(k, &alpha)?;
    let (x, f) = parse_state(state, &spec)?;
    let request = EvalRequest {
        formulation,
        k,
        alpha,
        x,
        f,
    };
    engine::evaluate(&spec, args.engine, &request)
}
