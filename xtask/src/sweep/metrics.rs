//! The metrics of one point of a design study, evaluated with the parameters set at run time
//! (the evaluator built from the spec with the point's values; nothing is regenerated).
//!
//! From the linearisation at `X = 0` on the attitude manifold (as `cargo xtask analyze`, with
//! its classification tolerance): `decay_rate`, the slowest decay rate among damped modes
//! (`-max Re lambda` over the eigenvalues with `Re lambda < 0`, 1/s); `undamped`, the number of
//! undamped modes (a conjugate pair counts once); `slowest_frequency`, `|Im lambda|` of that
//! slowest damped mode (rad/s).
//!
//! From a simulation of the closed loop from the paper's `X(0)` (with `--simulate`):
//! `final_norm` `||X(T)||`; `settling_time`, the first output time after which `||X||` stays
//! below 1 % of `||X(0)||` (none if it does not settle by `T`); `peak_lyapunov`, `max V`;
//! `peak_torque`, `max |f|` (Euclidean norm of the feedback torque); `peak_deflection`, the
//! largest over plates and output times of `sum_k |q_k|` over the plate's modal coordinates,
//! which bounds the plate's largest deflection `max |w(x, y)|` because every sine mode shape
//! has `|sin(m pi x / l1) sin(n pi y / l2)| <= 1`.

use crate::analyze::classify::{self, Status};
use crate::analyze::linear;
use crate::engine::Interpreted;
use crate::sweep::space::Point;
use model_spec::{Formulation, Spec};

/// The linearisation metrics, always computed.
pub const LINEAR: [&str; 3] = ["decay_rate", "undamped", "slowest_frequency"];
/// The simulation metrics of `--simulate`.
pub const SIMULATED: [&str; 5] = [
    "final_norm",
    "settling_time",
    "peak_lyapunov",
    "peak_torque",
    "peak_deflection",
];

/// Whether the best value of a metric is its largest (`decay_rate`) or smallest (the rest
/// that have a best; `undamped` and `slowest_frequency` have none).
pub fn best_is_largest(metric: &str) -> Option<bool> {
    match metric {
        "decay_rate" => Some(true),
        "undamped" | "slowest_frequency" => None,
        _ => Some(false),
    }
}

/// The simulation of `--simulate`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Simulation {
    /// Final time `T`.
    pub t_end: f64,
    /// Output spacing.
    pub dt: f64,
    /// Relative tolerance of DOP853 (absolute: `rtol * 1e-3`).
    pub rtol: f64,
}

/// How every point is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The formulation.
    pub formulation: Formulation,
    /// The simulation, if metrics of the trajectory are wanted.
    pub simulation: Option<Simulation>,
}

impl Settings {
    /// The names of the metrics, in column order.
    pub fn metrics(&self) -> Vec<&'static str> {
        let mut out = LINEAR.to_vec();
        if self.simulation.is_some() {
            out.extend(SIMULATED);
        }
        out
    }
}

/// The metrics of `point` (`None` where a metric is undefined, e.g. no damped mode), or why
/// the point could not be evaluated (a non-physical parameter, an `A` that is not positive
/// definite, a failed integration).
pub fn evaluate(
    spec: &Spec,
    point: &Point,
    settings: &Settings,
) -> Result<Vec<Option<f64>>, String> {
    let mut s = spec.clone();
    for &(param, value) in &point.settings {
        param.set(&mut s, value);
    }
    let (k, alpha) = (s.control.k, s.control.alpha);
    crate::engine::check_gains(k, &alpha).map_err(|f| f.message)?;
    for plate in &s.plates {
        if !(plate.density > 0.0 && plate.stiffness > 0.0 && plate.size.iter().all(|&l| l > 0.0)) {
            return Err(format!(
                "plate `{}` has a size, density or stiffness <= 0",
                plate.name
            ));
        }
    }
    let evaluator =
        oracle::Evaluator::new(&s, settings.formulation, k, alpha).map_err(|e| e.to_string())?;
    let mut out = linear_metrics(&evaluator, k, alpha);
    if let Some(sim) = settings.simulation {
        out.extend(simulated_metrics(&s, Interpreted(evaluator), sim)?);
    }
    Ok(out)
}

/// `decay_rate`, `undamped`, `slowest_frequency` from the reduced linearisation.
fn linear_metrics(evaluator: &oracle::Evaluator, k: f64, alpha: [f64; 3]) -> Vec<Option<f64>> {
    let reduced = linear::reduced_jacobian(evaluator.constants(), k, alpha);
    let values = linear::eigenvalues(&reduced);
    let tolerance = classify::tolerance(&values);
    let mut undamped = 0usize;
    let mut slowest: Option<(f64, f64)> = None;
    for z in &values {
        match classify::status(z.re, tolerance) {
            Status::Undamped if z.im >= 0.0 => undamped += 1,
            Status::Damped if slowest.is_none_or(|(rate, _)| -z.re < rate) => {
                slowest = Some((-z.re, z.im.abs()));
            }
            _ => {}
        }
    }
    vec![
        slowest.map(|s| s.0),
        Some(undamped as f64),
        slowest.map(|s| s.1),
    ]
}

/// The five trajectory metrics of one simulation from the paper's `X(0)`.
fn simulated_metrics(
    spec: &Spec,
    engine: Interpreted,
    sim: Simulation,
) -> Result<Vec<Option<f64>>, String> {
    let x0 = crate::simulate::paper_initial_state(spec.dim());
    let options = dynamics::integrate::Options {
        method: dynamics::integrate::Method::Dop853,
        rtol: sim.rtol,
        atol: sim.rtol * 1e-3,
        ..dynamics::integrate::Options::default()
    };
    let trajectory = dynamics::simulate(&engine, &x0, sim.t_end, sim.dt, &options, &mut |_| {})
        .map_err(|e| e.to_string())?;
    let samples = &trajectory.samples;
    let norm0 = samples.first().map_or(0.0, |s| s.norm);
    let last_above = samples.iter().rposition(|s| s.norm >= 0.01 * norm0);
    let settling_time = match last_above {
        None => Some(0.0),
        Some(i) => samples.get(i + 1).map(|s| s.t),
    };
    let layout = spec.layout();
    let mut peak_deflection: f64 = 0.0;
    for s in samples {
        let q = &s.x[layout.deflection_range()];
        let mut start = 0;
        for plate in &spec.plates {
            let n = plate.mode_count();
            let sum: f64 = q[start..start + n].iter().map(|v| v.abs()).sum();
            peak_deflection = peak_deflection.max(sum);
            start += n;
        }
    }
    let max = |f: &dyn Fn(&dynamics::Sample) -> f64| samples.iter().map(f).fold(0.0f64, f64::max);
    Ok(vec![
        samples.last().map(|s| s.norm),
        settling_time,
        Some(max(&|s| s.lyapunov)),
        Some(max(&|s| {
            s.control.iter().map(|v| v * v).sum::<f64>().sqrt()
        })),
        Some(peak_deflection),
    ])
}
