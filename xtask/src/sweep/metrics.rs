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
//! has `|sin(m pi x / l1) sin(n pi y / l2)| <= 1`. The modes of a Ritz basis have the sines'
//! norm, `∫ phi^2 = l1 l2 / 4`, but peaks up to about 4 (at free corners): for such plates the
//! metric is a modal amplitude, not a bound.

use crate::analyze::linear;
use crate::engine::Interpreted;
use crate::sweep::space::Point;
use dynamics::study::{self, Simulation};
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

/// The unit of a metric, where it has one: rates in 1/s, frequencies in rad/s, times in s
/// (the spec's numbers are in a consistent system of units with the second as time).
pub fn unit(metric: &str) -> Option<&'static str> {
    match metric {
        "decay_rate" => Some("1/s"),
        "slowest_frequency" => Some("rad/s"),
        "settling_time" => Some("s"),
        _ => None,
    }
}

/// A metric's name for an axis: with its unit in brackets where it has one
/// (`decay_rate [1/s]`), else the name alone.
pub fn axis_label(metric: &str) -> String {
    match unit(metric) {
        Some(u) => format!("{metric} [{u}]"),
        None => metric.to_string(),
    }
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

/// The spec with the point's parameters set, checked for the values the evaluator cannot
/// take (the generated model's `Model::new` checks the same).
pub fn with_point(spec: &Spec, point: &Point) -> Result<Spec, String> {
    let mut s = spec.clone();
    for &(param, value) in &point.settings {
        // The requirement table of `Model::new`, with its wording.
        let requirement = param.requirement(spec, false);
        if !requirement.admits(value) {
            return Err(format!(
                "the {} must be {}, found {value:e}",
                param.describe(spec),
                requirement.phrase()
            ));
        }
        param.set(&mut s, value);
    }
    Ok(s)
}

/// The plates' numbers of modal coordinates, in state order.
pub fn plate_modes(spec: &Spec) -> Vec<usize> {
    spec.plates.iter().map(|p| p.mode_count()).collect()
}

/// The metrics of `point` on the evaluator (`None` where a metric is undefined, e.g. no
/// damped mode), or why the point could not be evaluated (a non-physical parameter, an `A`
/// that is not positive definite, a failed integration). The linearisation is that of the
/// evaluator's constants, solved by the structured solver (as `analyze`).
pub fn evaluate(
    spec: &Spec,
    point: &Point,
    settings: &Settings,
) -> Result<Vec<Option<f64>>, String> {
    let s = with_point(spec, point)?;
    let (k, alpha) = (s.control.k, s.control.alpha);
    let linear = |c: &oracle::PlateConstants| linear::linear_model(c, k, alpha);
    let mut out: Vec<Option<f64>>;
    if let Some(sim) = settings.simulation {
        let evaluator = oracle::Evaluator::new(&s, settings.formulation, k, alpha)
            .map_err(|e| e.to_string())?;
        let values = study::linear_eigenvalues(&linear(evaluator.constants()))?;
        out = study::spectrum_metrics(&values).to_vec();
        out.extend(study::simulated_metrics(
            &Interpreted(evaluator),
            &plate_modes(&s),
            sim,
        )?);
    } else {
        // The constants alone: the evaluator's (3 + N)-square mass matrix is not needed.
        let constants =
            oracle::PlateConstants::new(&s, settings.formulation).map_err(|e| e.to_string())?;
        constants
            .check_positive_definite()
            .map_err(|e| e.to_string())?;
        out = study::spectrum_metrics(&study::linear_eigenvalues(&linear(&constants))?).to_vec();
    }
    Ok(out)
}
