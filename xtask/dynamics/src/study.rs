//! The metrics of a design study's point, for any engine, and the protocol of the sweep
//! runner (a generated model compiled once, evaluating batches of points with their
//! parameters set at run time).
//!
//! Linearisation at `X = 0` on the attitude manifold: the data of the `6 + 2N` chart
//! `(theta, w, q, qdot)` (`A`, and per mode `omega^2`, `delta`, `mu`, `b`) from the linear part
//! read from any engine ([`crate::linear_part`], [`linear_model`], `O(N^2)`), its spectrum from
//! the structured
//! solver of [`crate::spectrum`]. Then, with the classification tolerance of `analyze`,
//! `decay_rate`, `undamped` and `slowest_frequency`; and from a simulation the five
//! trajectory metrics (see `cargo xtask sweep`).
//!
//! [`reduce`] maps a full `(12 + 2N)`-square Jacobian to that chart by `J_r = P J E`, with
//! `E` embedding `theta` as the skew attitude `g~_i = e_i x theta` and `P` reading `theta`
//! back from the skew part (`theta_1 = (g~32 - g~23) / 2`, ...). The skew directions with
//! `(w, q, qdot)` are invariant under `J`, so this is exact; the six symmetric directions,
//! which leave SO(3), drop out (the tests compare the emitted Jacobians this way).

use crate::Engine;
use crate::integrate::{Method, Options};
use crate::spectrum::{self, LinearMode, LinearModel};
use model_spec::Formulation;
/// The matrix type of [`reduce`] and [`eigenvalues`].
pub use nalgebra::DMatrix;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};

/// A complex number (nalgebra re-exports num-complex).
pub type Complex64 = nalgebra::Complex<f64>;

/// `|Re| <= TOLERANCE * spectral radius` counts as on the imaginary axis.
pub const TOLERANCE: f64 = 1e-9;

/// Where an eigenvalue lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// `Re < -tol`: the mode decays.
    Damped,
    /// `|Re| <= tol`: on the imaginary axis.
    Undamped,
    /// `Re > tol`: the mode grows (possible only where dissipativity fails, i.e. the paper
    /// formulation after truncation).
    Growing,
}

/// The absolute tolerance on `Re` of a spectrum: [`TOLERANCE`] times its spectral radius.
pub fn tolerance(values: &[Complex64]) -> f64 {
    let radius = values.iter().map(|z| z.norm()).fold(0.0, f64::max);
    TOLERANCE * radius.max(f64::MIN_POSITIVE)
}

/// Where an eigenvalue with real part `re` lies, given the spectrum's [`tolerance`].
pub fn status(re: f64, tolerance: f64) -> Status {
    if re < -tolerance {
        Status::Damped
    } else if re > tolerance {
        Status::Growing
    } else {
        Status::Undamped
    }
}

/// All eigenvalues of a real square matrix (real Schur form).
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex64> {
    m.clone().complex_eigenvalues().iter().copied().collect()
}

/// The reduced `(6 + 2N)`-square Jacobian `P J E` of the full row-major `dim x dim` one.
pub fn reduce(full: &[f64], dim: usize) -> DMatrix<f64> {
    let n = dim - 6;
    // E: column c of the reduced chart as a full state direction.
    let embed = DMatrix::from_fn(dim, n, |r, c| match (r, c) {
        // g~12 = -theta3, g~13 = theta2, g~21 = theta3, g~23 = -theta1, g~31 = -theta2,
        // g~32 = theta1 (row-major g~ in X[0..9]).
        (1, 2) | (5, 0) | (6, 1) => -1.0,
        (2, 1) | (3, 2) | (7, 0) => 1.0,
        (r, c) if r >= 9 && c >= 3 && r - 9 == c - 3 => 1.0,
        _ => 0.0,
    });
    // P: theta from the skew part, the rest as it is.
    let project = DMatrix::from_fn(n, dim, |r, c| match (r, c) {
        (0, 7) | (1, 2) | (2, 3) => 0.5,
        (0, 5) | (1, 6) | (2, 1) => -0.5,
        (r, c) if r >= 3 && c >= 9 && r - 3 == c - 9 => 1.0,
        _ => 0.0,
    });
    let j = DMatrix::from_row_slice(dim, dim, full);
    project * j * embed
}

/// `decay_rate`, `undamped` (as a number) and `slowest_frequency` of a spectrum.
pub fn spectrum_metrics(values: &[Complex64]) -> [Option<f64>; 3] {
    let tol = tolerance(values);
    let mut undamped = 0usize;
    let mut slowest: Option<(f64, f64)> = None;
    for z in values {
        match status(z.re, tol) {
            Status::Undamped if z.im >= 0.0 => undamped += 1,
            Status::Damped if slowest.is_none_or(|(rate, _)| -z.re < rate) => {
                slowest = Some((-z.re, z.im.abs()));
            }
            _ => {}
        }
    }
    [
        slowest.map(|s| s.0),
        Some(undamped as f64),
        slowest.map(|s| s.1),
    ]
}

/// The eigenvalues of a linearisation: the structured solver, or the dense one where the
/// structured one cannot certify its result and the model is small enough
/// ([`spectrum::DENSE_LIMIT`]).
pub fn linear_eigenvalues(model: &LinearModel) -> Result<Vec<Complex64>, String> {
    match spectrum::solve(model) {
        Ok(s) => Ok(s.values()),
        Err(_) if model.dim() <= spectrum::DENSE_LIMIT => Ok(model.dense_eigenvalues()),
        Err(e) => Err(format!("the structured eigen-solver failed: {e}")),
    }
}

/// The data of the spectrum's linearisation from the linear part read from an engine
/// ([`crate::linear_part::LinearPart::closed_loop_of`], `2N + 29` calls of the emitted code):
/// `A` from `A^-1`, and per mode `b_j = A s_j / omega_j^2` (`s_j` the body's acceleration per
/// unit `q_j`), `mu_j = |b_j| / |c_j|`, `delta_j`; `gain` and `spring` (`P`) are the point's.
pub fn linear_model(
    part: &crate::linear_part::LinearPart,
    gain: f64,
    spring: [f64; 3],
) -> Result<LinearModel, String> {
    let a = Matrix3::from_fn(|i, j| part.inverse_mass[i][j])
        .try_inverse()
        .ok_or("the probed A^-1 is singular")?;
    let modes = part
        .modes
        .iter()
        .map(|m| {
            let b = a * Vector3::from(m.stiffness_load) / m.omega_squared;
            let c = Vector3::from(m.coupling);
            LinearMode {
                omega_squared: m.omega_squared,
                damping_rate: m.damping_rate.max(0.0),
                mass: if c.norm() > 0.0 {
                    b.norm() / c.norm()
                } else {
                    1.0
                },
                coupling: [b[0], b[1], b[2]],
            }
        })
        .collect();
    // A is symmetric; the probe gives it to rounding.
    let mass = std::array::from_fn(|i| std::array::from_fn(|j| 0.5 * (a[(i, j)] + a[(j, i)])));
    Ok(LinearModel {
        mass,
        gain,
        spring,
        modes,
    })
}

/// The simulation of a study's point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Simulation {
    /// Final time `T`.
    pub t_end: f64,
    /// Output spacing.
    pub dt: f64,
    /// Relative tolerance (absolute: `rtol * 1e-3`).
    pub rtol: f64,
    /// The integrator ([`Method::Auto`] chooses by `omega_max * t_end`).
    #[serde(default)]
    pub method: Method,
}

/// The paper's `X(0)`: `g1 = e1, g2 = e3, g3 = -e2` (a rotation by pi/2 about x1), at rest,
/// plates undeformed.
pub fn paper_initial_state(dim: usize) -> Vec<f64> {
    let mut x = vec![0.0; dim];
    for (i, v) in [(4, -1.0), (5, 1.0), (7, -1.0), (8, -1.0)] {
        x[i] = v;
    }
    x
}

/// `final_norm`, `settling_time`, `peak_lyapunov`, `peak_torque`, `peak_deflection` of a
/// simulation from the paper's `X(0)`; `plate_modes` are the plates' numbers of modal
/// coordinates, in state order.
pub fn simulated_metrics(
    engine: &dyn Engine,
    plate_modes: &[usize],
    sim: Simulation,
) -> Result<[Option<f64>; 5], String> {
    let x0 = paper_initial_state(engine.dim());
    let options = Options {
        method: sim.method,
        rtol: sim.rtol,
        atol: sim.rtol * 1e-3,
        ..Options::default()
    };
    let trajectory = crate::simulate(engine, &x0, sim.t_end, sim.dt, &options, &mut |_| {})
        .map_err(|e| e.to_string())?;
    let samples = &trajectory.samples;
    let norm0 = samples.first().map_or(0.0, |s| s.norm);
    let settling_time = match samples.iter().rposition(|s| s.norm >= 0.01 * norm0) {
        None => Some(0.0),
        Some(i) => samples.get(i + 1).map(|s| s.t),
    };
    let layout = model_spec::StateLayout::with_modal(plate_modes.iter().sum());
    let mut peak_deflection: f64 = 0.0;
    for s in samples {
        let q = &s.x[layout.deflection_range()];
        let mut start = 0;
        for &n in plate_modes {
            let sum: f64 = q[start..start + n].iter().map(|v| v.abs()).sum();
            peak_deflection = peak_deflection.max(sum);
            start += n;
        }
    }
    let max = |f: &dyn Fn(&crate::Sample) -> f64| samples.iter().map(f).fold(0.0f64, f64::max);
    Ok([
        samples.last().map(|s| s.norm),
        settling_time,
        Some(max(&|s| s.lyapunov)),
        Some(max(&|s| {
            s.control.iter().map(|v| v * v).sum::<f64>().sqrt()
        })),
        Some(peak_deflection),
    ])
}

/// A batch of points for the sweep runner: per point the parameters to set, as
/// `(index in the runner's parameter table, value)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRequest {
    /// The formulation of every point.
    pub formulation: Formulation,
    /// The simulation, if its metrics are wanted.
    pub simulation: Option<Simulation>,
    /// The plates' numbers of modal coordinates.
    pub plate_modes: Vec<usize>,
    /// The points.
    pub points: Vec<Vec<(usize, f64)>>,
}

/// One point's answer: its metrics (linearisation, then simulation), or why it failed.
pub type PointAnswer = Result<Vec<Option<f64>>, String>;

/// The metrics of one point: the spectrum of its linearisation, then the simulation's.
pub fn metrics(engine: &dyn Engine, linear: &LinearModel, request: &SweepRequest) -> PointAnswer {
    let values = linear_eigenvalues(linear)?;
    let mut out: Vec<Option<f64>> = spectrum_metrics(&values).to_vec();
    if let Some(sim) = request.simulation {
        out.extend(simulated_metrics(engine, &request.plate_modes, sim)?);
    }
    Ok(out)
}

/// The `main` of a sweep runner: reads one [`SweepRequest`] from stdin, answers one JSON list
/// of [`PointAnswer`]s on stdout. `point` builds the engine of one point and its linearisation
/// at `X = 0` (see [`linear_model`]), or says why the parameters are refused.
pub fn sweep_runner_main(
    point: impl Fn(Formulation, &[(usize, f64)]) -> Result<(Box<dyn Engine>, LinearModel), String>,
) {
    let mut text = String::new();
    if let Err(e) = std::io::stdin().read_to_string(&mut text) {
        eprintln!("cannot read the request: {e}");
        std::process::exit(2);
    }
    let request: SweepRequest = match serde_json::from_str(&text) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("bad sweep request: {e}");
            std::process::exit(2);
        }
    };
    let answers: Vec<PointAnswer> = request
        .points
        .iter()
        .map(|settings| {
            let (engine, linear) = point(request.formulation, settings)?;
            metrics(engine.as_ref(), &linear, &request)
        })
        .collect();
    let json = serde_json::to_string(&answers).unwrap_or_default();
    let mut out = std::io::stdout().lock();
    if out
        .write_all(json.as_bytes())
        .and_then(|()| out.flush())
        .is_err()
    {
        std::process::exit(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reduction of a Jacobian that acts on the skew attitude as a rotation generator:
    /// `d theta / dt = w`, `d w / dt = -theta` gives `+-i` (three times), and the six symmetric
    /// directions of `g~` are gone.
    #[test]
    fn reduction_keeps_the_skew_dynamics() {
        let dim = 12;
        let mut full = vec![0.0; dim * dim];
        let mut set = |r: usize, c: usize, v: f64| full[r * dim + c] = v;
        // g~ rows from theta_dot = w: g~12' = -w3, g~13' = w2, g~21' = w3, g~23' = -w1,
        // g~31' = -w2, g~32' = w1.
        for (g, w, s) in [
            (1, 11, -1.0),
            (2, 10, 1.0),
            (3, 11, 1.0),
            (5, 9, -1.0),
            (6, 10, -1.0),
            (7, 9, 1.0),
        ] {
            set(g, w, s);
        }
        // w' = -theta, theta from the skew part.
        for (w, plus, minus) in [(9, 7, 5), (10, 2, 6), (11, 3, 1)] {
            set(w, plus, -0.5);
            set(w, minus, 0.5);
        }
        let r = reduce(&full, dim);
        assert_eq!(r.shape(), (6, 6));
        let values = eigenvalues(&r);
        assert_eq!(values.len(), 6);
        for z in values {
            assert!(
                z.re.abs() < 1e-12 && (z.im.abs() - 1.0).abs() < 1e-12,
                "{z}"
            );
        }
        assert_eq!(spectrum_metrics(&eigenvalues(&r)), [None, Some(3.0), None]);
    }
}
