//! The JSON protocol between `cargo xtask` and a compiled model runner.
//!
//! A runner is a small binary (a scratch crate around one generated model) whose `main` is
//! [`runner_main`]: it reads ONE [`Request`] from stdin and writes ONE response to stdout,
//! an [`Evaluation`] for `eval`, a [`Trajectory`] for `simulate`, or an [`ErrorResponse`]
//! (with a non-zero exit status). The same [`serve`] function answers requests in process,
//! so the protocol is tested without spawning anything.
//!
//! With `"progress": true` a `simulate` request also reports the time reached on stderr,
//! lines `progress <t>` (see [`PROGRESS_PREFIX`]), at most every 50 ms.

use crate::engine::Engine;
use crate::integrate::Options;
use crate::trajectory::{Trajectory, simulate};
use model_spec::Formulation;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::time::{Duration, Instant};

/// Prefix of the progress lines a runner writes to stderr.
pub const PROGRESS_PREFIX: &str = "progress ";

/// One request, tagged by `"task"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "task", rename_all = "lowercase")]
pub enum Request {
    /// Evaluate everything at one state.
    Eval(EvalRequest),
    /// Simulate the closed loop.
    Simulate(SimulateRequest),
}

/// Which model instance: formulation and feedback gains (the geometry is compiled in).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineParams {
    /// `paper` or `consistent`; any other name is refused when the request is read.
    pub formulation: Formulation,
    /// Damping gain `k >= 0`.
    pub k: f64,
    /// Attitude weights `alpha`.
    pub alpha: [f64; 3],
}

/// `{"task":"eval", "formulation":.., "k":.., "alpha":[..], "x":[..], "f":[..]}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalRequest {
    /// The model instance.
    pub formulation: Formulation,
    /// Damping gain.
    pub k: f64,
    /// Attitude weights.
    pub alpha: [f64; 3],
    /// The state.
    pub x: Vec<f64>,
    /// The torque of the open-loop `rhs`; zero if absent.
    #[serde(default)]
    pub f: [f64; 3],
}

/// The integrator, as spelled in requests (`"auto"`, `"imex"`, `"dop853"`, ...).
pub use crate::integrate::Method as MethodName;

/// `{"task":"simulate", ..engine params.., "x0":[..], "t_end":.., "dt":.., "rtol":.., "atol":.., "method":"dop853"}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulateRequest {
    /// The model instance.
    pub formulation: Formulation,
    /// Damping gain.
    pub k: f64,
    /// Attitude weights.
    pub alpha: [f64; 3],
    /// Initial state.
    pub x0: Vec<f64>,
    /// Final time.
    pub t_end: f64,
    /// Output grid spacing.
    pub dt: f64,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The integrator.
    #[serde(default)]
    pub method: MethodName,
    /// Report the time reached on stderr.
    #[serde(default)]
    pub progress: bool,
    /// The condensed method's split frequency (rad/s); `None`: chosen from `rtol`.
    #[serde(default)]
    pub split_frequency: Option<f64>,
}

impl SimulateRequest {
    /// The integrator options of this request.
    pub fn options(&self) -> Options {
        Options {
            method: self.method,
            rtol: self.rtol,
            atol: self.atol,
            split_frequency: self.split_frequency,
            ..Options::default()
        }
    }
}

/// The answer to `eval`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// State dimension.
    pub dim: usize,
    /// `Phi(X, f)`.
    pub rhs: Vec<f64>,
    /// `G(X)`.
    pub control: [f64; 3],
    /// `Phi(X, G(X))`.
    pub closed_loop: Vec<f64>,
    /// `V(X)`.
    pub lyapunov: f64,
}

/// What kind of failure an [`ErrorResponse`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ErrorKind {
    /// The request names a model instance or a state the runner refuses (a non-positive
    /// definite `A`, a negative gain, a state of the wrong length): the user's input.
    Input,
    /// The integration failed (non-finite state, step size collapse).
    Integration,
    /// The request could not be read (not JSON, unknown task): a bug of the caller.
    Protocol,
}

/// `{"error": "...", "kind": "input"|"integration"|"protocol"}`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorResponse {
    /// The message, for the user.
    pub error: String,
    /// What failed.
    pub kind: ErrorKind,
}

impl ErrorResponse {
    fn new(kind: ErrorKind, error: impl Into<String>) -> ErrorResponse {
        ErrorResponse {
            error: error.into(),
            kind,
        }
    }
}

/// Evaluates rhs, control, closed loop and V at `x`, refusing a state of the wrong length.
pub fn evaluate(engine: &dyn Engine, x: &[f64], f: &[f64; 3]) -> Result<Evaluation, String> {
    let dim = engine.dim();
    if x.len() != dim {
        return Err(format!(
            "state vector has length {}, expected {dim}",
            x.len()
        ));
    }
    let mut rhs = vec![0.0; dim];
    engine.rhs(x, f, &mut rhs);
    let mut closed_loop = vec![0.0; dim];
    engine.closed_loop(x, &mut closed_loop);
    Ok(Evaluation {
        dim,
        rhs,
        control: engine.control(x),
        closed_loop,
        lyapunov: engine.lyapunov(x),
    })
}

/// The constructor a runner is built around: `(formulation, k, alpha)` to an engine, or the
/// reason it refuses them.
pub type MakeEngine<'a> = &'a dyn Fn(Formulation, f64, [f64; 3]) -> Result<Box<dyn Engine>, String>;

/// Answers one request given as JSON text: the JSON of the response, or of the error.
pub fn serve(
    request: &str,
    make: MakeEngine<'_>,
    progress: &mut dyn FnMut(f64),
) -> Result<String, ErrorResponse> {
    let request: Request = serde_json::from_str(request)
        .map_err(|e| ErrorResponse::new(ErrorKind::Protocol, format!("bad request: {e}")))?;
    let to_json = |r: Result<String, serde_json::Error>| {
        r.map_err(|e| ErrorResponse::new(ErrorKind::Protocol, format!("cannot encode: {e}")))
    };
    match request {
        Request::Eval(r) => {
            let engine = make(r.formulation, r.k, r.alpha)
                .map_err(|e| ErrorResponse::new(ErrorKind::Input, e))?;
            let evaluation = evaluate(engine.as_ref(), &r.x, &r.f)
                .map_err(|e| ErrorResponse::new(ErrorKind::Input, e))?;
            to_json(serde_json::to_string(&evaluation))
        }
        Request::Simulate(r) => {
            let engine = make(r.formulation, r.k, r.alpha)
                .map_err(|e| ErrorResponse::new(ErrorKind::Input, e))?;
            if r.x0.len() != engine.dim() {
                return Err(ErrorResponse::new(
                    ErrorKind::Input,
                    format!(
                        "initial state has length {}, expected {}",
                        r.x0.len(),
                        engine.dim()
                    ),
                ));
            }
            let trajectory: Trajectory = simulate(
                engine.as_ref(),
                &r.x0,
                r.t_end,
                r.dt,
                &r.options(),
                progress,
            )
            .map_err(|e| ErrorResponse::new(ErrorKind::Integration, e.to_string()))?;
            to_json(serde_json::to_string(&trajectory))
        }
    }
}

/// The whole `main` of a runner: one request from stdin, one response on stdout. Exits with
/// status 1 after writing an [`ErrorResponse`].
pub fn runner_main(make: impl Fn(Formulation, f64, [f64; 3]) -> Result<Box<dyn Engine>, String>) {
    let mut text = String::new();
    let answer = match std::io::stdin().read_to_string(&mut text) {
        Err(e) => Err(ErrorResponse::new(
            ErrorKind::Protocol,
            format!("cannot read the request from stdin: {e}"),
        )),
        Ok(_) => {
            let wants_progress = serde_json::from_str::<Request>(&text)
                .map(|r| matches!(r, Request::Simulate(SimulateRequest { progress: true, .. })))
                .unwrap_or(false);
            let mut last = Instant::now();
            let mut report = |t: f64| {
                // Throttled: a line per step would cost more than the step.
                if wants_progress && last.elapsed() >= Duration::from_millis(50) {
                    last = Instant::now();
                    eprintln!("{PROGRESS_PREFIX}{t}");
                }
            };
            serve(&text, &make, &mut report)
        }
    };
    let mut stdout = std::io::stdout().lock();
    match answer {
        Ok(json) => {
            let _ = writeln!(stdout, "{json}");
        }
        Err(error) => {
            let json = serde_json::to_string(&error).unwrap_or_else(|_| {
                r#"{"error":"cannot encode the error","kind":"protocol"}"#.to_string()
            });
            let _ = writeln!(stdout, "{json}");
            let _ = stdout.flush();
            std::process::exit(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `xdot = -k x` on 12 coordinates, V = |x|^2 / 2: enough to exercise the protocol.
    struct Decay(f64);

    /// Index of `w1`, where the torque `f1` acts.
    const W1: usize = model_spec::StateLayout::with_modal(0).rate;

    impl Engine for Decay {
        fn dim(&self) -> usize {
            12
        }
        fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]) {
            for (o, v) in out.iter_mut().zip(x) {
                *o = -self.0 * v;
            }
            out[W1] += f[0];
        }
        fn control(&self, x: &[f64]) -> [f64; 3] {
            [-x[W1], 0.0, 0.0]
        }
        fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
            self.rhs(x, &self.control(x), out)
        }
        fn lyapunov(&self, x: &[f64]) -> f64 {
            0.5 * x.iter().map(|v| v * v).sum::<f64>()
        }
    }

    fn make(formulation: Formulation, k: f64, _alpha: [f64; 3]) -> Result<Box<dyn Engine>, String> {
        if formulation != Formulation::Paper {
            return Err(format!("formulation `{formulation}` not built in"));
        }
        Ok(Box::new(Decay(k)))
    }

    #[test]
    fn eval_round_trip() {
        let x: Vec<f64> = (0..12).map(|i| 0.1 * f64::from(i) + 1e-17).collect();
        let request = Request::Eval(EvalRequest {
            formulation: Formulation::Paper,
            k: 2.0,
            alpha: [1.0; 3],
            x: x.clone(),
            f: [0.5, 0.0, 0.0],
        });
        let text = serde_json::to_string(&request).unwrap();
        assert!(text.contains(r#""task":"eval""#));
        let answer = serve(&text, &make, &mut |_| {}).unwrap();
        let e: Evaluation = serde_json::from_str(&answer).unwrap();
        assert_eq!(e.dim, 12);
        // Bit-exact through JSON (float_roundtrip).
        assert_eq!(e.rhs[3], -2.0 * x[3]);
        assert_eq!(e.rhs[W1], -2.0 * x[W1] + 0.5);
        assert_eq!(e.lyapunov, Decay(2.0).lyapunov(&x));
    }

    #[test]
    fn simulate_round_trip() {
        let text = r#"{"task":"simulate","formulation":"paper","k":1,"alpha":[1,1,1],
            "x0":[1,0,0,0,0,0,0,0,0,0,0,0],"t_end":1,"dt":0.25,"rtol":1e-10,"atol":1e-13}"#;
        let answer = serve(text, &make, &mut |_| {}).unwrap();
        let t: Trajectory = serde_json::from_str(&answer).unwrap();
        assert_eq!(t.samples.len(), 5);
        assert!((t.samples[4].x[0] - (-1f64).exp()).abs() < 1e-9);
    }

    #[test]
    fn errors_have_kinds() {
        let bad = |text: &str| serve(text, &make, &mut |_| {}).unwrap_err();
        assert_eq!(bad("{").kind, ErrorKind::Protocol);
        assert_eq!(bad(r#"{"task":"fly"}"#).kind, ErrorKind::Protocol);
        // An unknown formulation is refused when the request is read, before any engine.
        let e = bad(r#"{"task":"eval","formulation":"other","k":1,"alpha":[1,1,1],"x":[]}"#);
        assert_eq!(e.kind, ErrorKind::Protocol);
        assert!(e.error.contains("unknown variant `other`"), "{}", e.error);
        let e = bad(r#"{"task":"eval","formulation":"consistent","k":1,"alpha":[1,1,1],"x":[]}"#);
        assert_eq!(e.kind, ErrorKind::Input);
        assert!(e.error.contains("consistent"));
        let e = bad(r#"{"task":"eval","formulation":"paper","k":1,"alpha":[1,1,1],"x":[1]}"#);
        assert_eq!(e.kind, ErrorKind::Input);
        assert!(e.error.contains("length 1, expected 12"), "{}", e.error);
        let e = bad(
            r#"{"task":"simulate","formulation":"paper","k":1,"alpha":[1,1,1],
            "x0":[1,0,0,0,0,0,0,0,0,0,0,0],"t_end":-1,"dt":0.25,"rtol":1e-10,"atol":1e-13}"#,
        );
        assert_eq!(e.kind, ErrorKind::Integration);
    }
}
