//! The closed-loop simulation task: integrate `Xdot = Phi(X, G(X))` of any [`Engine`] on a
//! regular output grid and record, per sample, what the paper's Fig. 2 and the dissipativity
//! argument need: `||X||`, `V(X)`, the feedback `f = G(X)` and the drift of the attitude off
//! SO(3). Both the in-process (interpreted) path and the compiled runner call [`simulate`],
//! so the two engines differ in nothing but their right-hand sides.
//!
//! [`Method::Imex`], [`Method::Condensed`] (and [`Method::Auto`], which needs `omega_max`) read
//! the closed loop's linear part from the engine first ([`LinearPart::closed_loop_of`],
//! `2N + 29` evaluations); [`Method::Condensed`] then integrates the closed loop in its
//! eigen-coordinates ([`crate::condensed`]) and rebuilds every sample's state from them.

use crate::engine::{Engine, norm, orthogonality_error};
use crate::integrate::{Error, Method, Options, integrate_split, integrate_with_progress};
use crate::linear_part::{BODY, LinearPart};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One output sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time.
    pub t: f64,
    /// The state `X(t)`.
    pub x: Vec<f64>,
    /// `||X(t)||`.
    pub norm: f64,
    /// `V(X(t))`.
    pub lyapunov: f64,
    /// The feedback torque `f = G(X(t))`.
    pub control: [f64; 3],
    /// `max |G G^T - Id|`, `G = g~ + Id`.
    pub orthogonality: f64,
}

impl Sample {
    /// The sample of state `x` at time `t`, with its diagnostics from `engine`.
    fn of(engine: &dyn Engine, t: f64, x: Vec<f64>) -> Sample {
        Sample {
            t,
            norm: norm(&x),
            lyapunov: engine.lyapunov(&x),
            control: engine.control(&x),
            orthogonality: orthogonality_error(&x),
            x,
        }
    }
}

/// Work counters and wall time of one simulation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunStats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Evaluations of the closed-loop right-hand side.
    pub rhs_calls: usize,
    /// Wall time of the integration (with the per-sample diagnostics and, for the
    /// implicit-explicit method, reading the linear part), seconds.
    pub wall_seconds: f64,
    /// The part of `wall_seconds` spent in the right-hand side (sampled: every 16th call is
    /// timed and counted 16 times, so that timing costs nothing on small models).
    #[serde(default)]
    pub rhs_seconds: f64,
    /// The method that integrated ([`Method::Auto`] resolved).
    #[serde(default)]
    pub method: Method,
    /// [`Method::Condensed`]: the split frequency `omega_c` (rad/s) and how many
    /// eigen-coordinates were integrated and carried in closed form.
    #[serde(default)]
    pub condensed: Option<CondensedStats>,
}

impl RunStats {
    /// The statistics of an integration that started at `start` and spent `rhs_time` (sampled
    /// every [`TIMING_STRIDE`]th call) in the right-hand side.
    fn of(
        stats: &crate::integrate::Stats,
        start: Instant,
        rhs_time: std::time::Duration,
        method: Method,
    ) -> RunStats {
        RunStats {
            steps: stats.steps,
            rejected: stats.rejected,
            rhs_calls: stats.rhs_calls,
            wall_seconds: start.elapsed().as_secs_f64(),
            rhs_seconds: rhs_time.as_secs_f64() * TIMING_STRIDE as f64,
            method,
            condensed: None,
        }
    }
}

/// What [`Method::Condensed`] split.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CondensedStats {
    /// `omega_c`, rad/s.
    pub split_frequency: f64,
    /// Eigen-coordinates integrated (the complex ones counted once).
    pub integrated: usize,
    /// Eigen-coordinates carried in closed form.
    pub closed_form: usize,
}

/// The attitude coordinates `g~11 .. g~33` are `X[..ATTITUDE]`, the body's rate `w` follows.
const ATTITUDE: usize = 9;

/// A trajectory's distance from a reference on the same grid ([`Trajectory::deviation_from`]):
/// `max_t |w - w_ref| / max_t |w_ref|` (Euclidean norms of the three rates), the same for the
/// nine `g~`, and `max_t | ||X|| - ||X_ref|| | / max_t ||X_ref||`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Deviation {
    /// Of the body's rate `w`.
    pub rate: f64,
    /// Of the attitude `g~`.
    pub attitude: f64,
    /// Of `||X||`.
    pub norm: f64,
}

impl Deviation {
    /// The largest of the three.
    pub fn worst(&self) -> f64 {
        self.rate.max(self.attitude).max(self.norm)
    }
}

/// Every how many right-hand side calls one is timed.
const TIMING_STRIDE: usize = 16;

/// The time spent in the right-hand side, sampled: every [`TIMING_STRIDE`]th call is timed.
#[derive(Default)]
struct RhsClock {
    calls: usize,
    /// The sampled calls' time (scaled by [`RunStats::of`]).
    spent: std::time::Duration,
}

impl RhsClock {
    fn time(&mut self, rhs: impl FnOnce()) {
        self.calls += 1;
        if self.calls.is_multiple_of(TIMING_STRIDE) {
            let timer = Instant::now();
            rhs();
            self.spent += timer.elapsed();
        } else {
            rhs();
        }
    }
}

/// A simulated closed-loop trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The state dimension.
    pub dim: usize,
    /// Samples on the grid `0, dt, 2 dt, ..., t_end`.
    pub samples: Vec<Sample>,
    /// Integrator statistics.
    pub stats: RunStats,
}

impl Trajectory {
    /// `||X||` at the sample nearest to `t` (within half a grid step), if any.
    pub fn norm_at(&self, t: f64) -> Option<f64> {
        let nearest = self
            .samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))?;
        let spacing = match self.samples.as_slice() {
            [a, b, ..] => b.t - a.t,
            _ => 0.0,
        };
        ((nearest.t - t).abs() <= 0.5 * spacing + 1e-12 * t.abs().max(1.0)).then_some(nearest.norm)
    }

    /// The largest rise of `V` between consecutive samples, `max_i (V_{i+1} - V_i)`, clipped
    /// at 0: zero when V never increases on the grid (dissipativity).
    pub fn max_lyapunov_increase(&self) -> f64 {
        self.samples
            .windows(2)
            .map(|w| w[1].lyapunov - w[0].lyapunov)
            .fold(0.0, f64::max)
    }

    /// The largest orthogonality error over all samples.
    pub fn max_orthogonality(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.orthogonality)
            .fold(0.0, f64::max)
    }

    /// How far this trajectory is from `reference` on their common output grid: per
    /// quantity, the largest deviation over the grid relative to the reference's largest
    /// magnitude ([`Deviation`]). `None` when the grids differ (another `dt`, `t_end` or
    /// state dimension).
    pub fn deviation_from(&self, reference: &Trajectory) -> Option<Deviation> {
        if self.dim != reference.dim
            || self.dim < BODY
            || self.samples.len() != reference.samples.len()
            || self
                .samples
                .iter()
                .zip(&reference.samples)
                .any(|(a, b)| (a.t - b.t).abs() > 1e-9 * b.t.abs().max(1.0))
        {
            return None;
        }
        let euclid = |a: &[f64], b: Option<&[f64]>| -> f64 {
            a.iter()
                .enumerate()
                .map(|(i, v)| (v - b.map_or(0.0, |b| b[i])).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        // (largest deviation, largest reference magnitude) per quantity.
        let mut rate = (0.0f64, 0.0f64);
        let mut attitude = (0.0f64, 0.0f64);
        let mut norm = (0.0f64, 0.0f64);
        for (s, r) in self.samples.iter().zip(&reference.samples) {
            let (w, w_ref) = (&s.x[ATTITUDE..BODY], &r.x[ATTITUDE..BODY]);
            let (g, g_ref) = (&s.x[..ATTITUDE], &r.x[..ATTITUDE]);
            rate.0 = rate.0.max(euclid(w, Some(w_ref)));
            rate.1 = rate.1.max(euclid(w_ref, None));
            attitude.0 = attitude.0.max(euclid(g, Some(g_ref)));
            attitude.1 = attitude.1.max(euclid(g_ref, None));
            norm.0 = norm.0.max((s.norm - r.norm).abs());
            norm.1 = norm.1.max(r.norm);
        }
        let relative = |(d, m): (f64, f64)| if m > 0.0 { d / m } else { d };
        Some(Deviation {
            rate: relative(rate),
            attitude: relative(attitude),
            norm: relative(norm),
        })
    }
}

/// Integrates the closed loop of `engine` from `x0` at `t = 0` to `t_end`, sampling every
/// `dt_output`; `progress(t)` is called after every accepted step.
pub fn simulate(
    engine: &dyn Engine,
    x0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    progress: &mut dyn FnMut(f64),
) -> Result<Trajectory, Error> {
    let dim = engine.dim();
    if x0.len() != dim {
        return Err(Error::InvalidInput {
            reason: format!("initial state has length {}, expected {dim}", x0.len()),
        });
    }
    let start = Instant::now();
    let part = match options.method {
        Method::Imex | Method::Imex4 | Method::Condensed => Some(
            LinearPart::closed_loop_of(engine).map_err(|reason| Error::InvalidInput { reason })?,
        ),
        // Auto without a readable linear part falls back to DOP853.
        Method::Auto => LinearPart::closed_loop_of(engine).ok(),
        Method::Dop853 | Method::Dopri5 => None,
    };
    let mut method = options
        .method
        .resolve(part.as_ref().map(LinearPart::omega_max), t_end);
    if let (Method::Condensed, Some(part)) = (method, &part) {
        match condensed_simulate(engine, part, x0, t_end, dt_output, options, progress, start) {
            Ok(trajectory) => return Ok(trajectory),
            // Auto falls back to DOP853 on a model without the structure (or k = 0).
            Err(Error::InvalidInput { .. }) if options.method == Method::Auto => {
                method = Method::Dop853;
            }
            Err(e) => return Err(e),
        }
    }
    let options = Options {
        method,
        ..options.clone()
    };
    let mut samples = Vec::new();
    let mut clock = RhsClock::default();
    let rhs = |_t: f64, x: &[f64], dx: &mut [f64]| clock.time(|| engine.closed_loop(x, dx));
    let output = |t: f64, x: &[f64]| samples.push(Sample::of(engine, t, x.to_vec()));
    let stats = match &part {
        Some(part) if matches!(method, Method::Imex | Method::Imex4) => integrate_split(
            rhs, part, 0.0, x0, t_end, dt_output, &options, output, progress,
        ),
        _ => integrate_with_progress(rhs, 0.0, x0, t_end, dt_output, &options, output, progress),
    }?;
    let stats = RunStats::of(&stats, start, clock.spent, method);
    Ok(Trajectory {
        dim,
        samples,
        stats,
    })
}

/// [`simulate`] with [`Method::Condensed`].
#[allow(clippy::too_many_arguments)]
fn condensed_simulate(
    engine: &dyn Engine,
    part: &LinearPart,
    x0: &[f64],
    t_end: f64,
    dt_output: f64,
    options: &Options,
    progress: &mut dyn FnMut(f64),
    start: Instant,
) -> Result<Trajectory, Error> {
    use crate::condensed::{Condensation, Split};
    let invalid = |reason: String| Error::InvalidInput { reason };
    let split = match options.split_frequency {
        Some(omega) => Split::At(omega),
        None => Split::ByTolerance { rtol: options.rtol },
    };
    // The samples' modal coordinates leave out free-vibration entries below rtol.
    let (split, y0) = Condensation::new(engine, part, x0, split, options.rtol).map_err(invalid)?;
    let condensed = CondensedStats {
        split_frequency: split.omega_c,
        integrated: split.integrated_coordinates(),
        closed_form: split.fast_coordinates(),
    };
    let dim = engine.dim();
    let mut samples = Vec::new();
    let mut clock = RhsClock::default();
    let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| clock.time(|| split.rhs(y, dy));
    let output = |t: f64, y: &[f64]| {
        let mut x = vec![0.0; dim];
        split.full_state(t, y, &mut x);
        samples.push(Sample::of(engine, t, x))
    };
    let rest_options = Options {
        method: Method::Dop853,
        ..options.clone()
    };
    let stats = integrate_with_progress(
        rhs,
        0.0,
        &y0,
        t_end,
        dt_output,
        &rest_options,
        output,
        progress,
    )?;
    let stats = RunStats {
        condensed: Some(condensed),
        ..RunStats::of(&stats, start, clock.spent, Method::Condensed)
    };
    Ok(Trajectory {
        dim,
        samples,
        stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_spec::StateLayout;

    /// A rigid body spinning about e3 with no plates and no feedback torque: the attitude
    /// rotates, `||w||` is conserved, V is constant.
    struct FreeSpin;

    impl Engine for FreeSpin {
        fn dim(&self) -> usize {
            12
        }
        fn rhs(&self, x: &[f64], _f: &[f64; 3], out: &mut [f64]) {
            let rate = StateLayout::with_modal(0).rate_range();
            let w = [x[rate.start], x[rate.start + 1], x[rate.start + 2]];
            for i in 0..3 {
                let g = [
                    x[3 * i] + f64::from(u8::from(i == 0)),
                    x[3 * i + 1] + f64::from(u8::from(i == 1)),
                    x[3 * i + 2] + f64::from(u8::from(i == 2)),
                ];
                // d/dt g_i = -w x g_i
                out[3 * i] = -(w[1] * g[2] - w[2] * g[1]);
                out[3 * i + 1] = -(w[2] * g[0] - w[0] * g[2]);
                out[3 * i + 2] = -(w[0] * g[1] - w[1] * g[0]);
            }
            out[rate].fill(0.0);
        }
        fn control(&self, _x: &[f64]) -> [f64; 3] {
            [0.0; 3]
        }
        fn closed_loop(&self, x: &[f64], out: &mut [f64]) {
            self.rhs(x, &[0.0; 3], out)
        }
        fn lyapunov(&self, x: &[f64]) -> f64 {
            let w = &x[StateLayout::with_modal(0).rate_range()];
            0.5 * w.iter().map(|v| v * v).sum::<f64>()
        }
    }

    #[test]
    fn free_spin_stays_orthogonal() {
        let mut x0 = vec![0.0; 12];
        x0[11] = 1.0;
        let options = Options {
            rtol: 1e-10,
            atol: 1e-12,
            ..Options::default()
        };
        let mut calls = 0;
        let traj = simulate(&FreeSpin, &x0, 3.0, 0.5, &options, &mut |_| calls += 1).unwrap();
        assert_eq!(traj.samples.len(), 7);
        assert_eq!(traj.stats.steps, calls);
        assert!(traj.max_orthogonality() < 1e-9);
        assert!(traj.max_lyapunov_increase() < 1e-12);
        // g~11 = cos t - 1 for a spin about e3 (g_1 rotates by -t).
        let last = traj.samples.last().unwrap();
        assert!((last.x[0] - (3f64.cos() - 1.0)).abs() < 1e-8);
        assert_eq!(traj.norm_at(1.0), Some(traj.samples[2].norm));
        assert_eq!(traj.norm_at(7.0), None);
    }

    /// The deviation from a tight reference falls with the tolerance, is zero against itself,
    /// and is refused across different grids.
    #[test]
    fn deviation_measures_against_a_reference() {
        let mut x0 = vec![0.0; 12];
        x0[9] = 0.3;
        x0[11] = 1.0;
        let run = |rtol: f64, dt: f64| {
            let options = Options {
                rtol,
                atol: rtol * 1e-3,
                ..Options::default()
            };
            simulate(&FreeSpin, &x0, 10.0, dt, &options, &mut |_| {}).unwrap()
        };
        let reference = run(1e-13, 0.5);
        let loose = run(1e-4, 0.5).deviation_from(&reference).unwrap();
        let tight = run(1e-8, 0.5).deviation_from(&reference).unwrap();
        // The rate is constant, exact for any tolerance; the attitude carries the error.
        assert!(
            loose.rate < 1e-14 && tight.rate < 1e-14,
            "{loose:?} {tight:?}"
        );
        assert!(loose.attitude > 1e-9, "{loose:?}");
        assert!(
            tight.attitude < 1e-3 * loose.attitude,
            "{loose:?} {tight:?}"
        );
        assert_eq!(loose.worst(), loose.attitude.max(loose.norm));
        let same = reference.deviation_from(&reference).unwrap();
        assert_eq!(same.worst(), 0.0);
        assert_eq!(run(1e-8, 0.25).deviation_from(&reference), None);
    }

    #[test]
    fn wrong_initial_length_is_refused() {
        let err = simulate(
            &FreeSpin,
            &[0.0; 3],
            1.0,
            0.1,
            &Options::default(),
            &mut |_| {},
        );
        assert!(matches!(err, Err(Error::InvalidInput { .. })));
    }
}
