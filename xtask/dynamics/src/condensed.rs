//! The closed loop in the eigen-coordinates of its linear part, with the fast ones condensed
//! ([`crate::integrate::Method::Condensed`]).
//!
//! **Structure.** In the closed loop `Phi(X, G(X))` of either formulation the feedback cancels
//! the gyroscopic terms, so the only nonlinear terms are the Poisson equations
//! `d/dt g~_i = -w x (g~_i + e_i)` (checked on the engine when the method starts). The rates and
//! the modes `u = (w, q, qdot)` obey a linear time-invariant system driven by the attitude
//! torque `tau(g~)` (linear in `g~`). In generalised coordinates `x = (theta, q)`, `theta' = w`,
//! it is the symmetric second-order system
//!
//! ```text
//! M x'' + C x' + K x = (tau, 0),   M = [[A + sum_j b_j b_j^T / mu_j, B^T], [B, diag mu]],
//! C = diag(k Id, mu_j delta_j),   K = diag(0, mu_j omega_j^2)
//! ```
//!
//! whose eigenpairs `(lambda_k, y_k)` are those of [`crate::spectrum`] with a zero attitude
//! stiffness (exact to rounding, `O(N^2)` work). They are orthogonal in the symmetric form
//! `<y, z> = x_y^T C x_z + x_y^T M x_z' + x_y'^T M x_z` of the first-order pencil, so with
//! `u = Re sum_k xi_k y_k` every eigen-coordinate obeys its own scalar equation
//!
//! ```text
//! xi_k' = lambda_k xi_k + beta_k . tau(g~),   beta_k = theta_k / <y_k, y_k>
//! ```
//!
//! and the body sees them only through `w = Re sum_k xi_k lambda_k theta_k`. All the coupling
//! of the modes with each other through the body is in the eigenpairs; nothing is dropped.
//!
//! **Condensed.** The coordinates with `|lambda_k| <= omega_c`, and `g~`, are integrated (by
//! DOP853: the step is paced by `omega_c` and the body, not by `omega_max`). A coordinate above
//! `omega_c`, and one that does not reach the body, is carried in closed form: its free motion
//! `e^(lambda t) (xi_k(0) - r_k(0))` and its quasi-static response
//! `r_k = -beta_k . tau / lambda_k - beta_k . tau' / lambda_k^2` to the slowly varying torque.
//! The response's share of `w` is a fixed 3 x 3 matrix times `tau` and one times `tau'`. The
//! free motion's share of `w` is left out of the Poisson equations and added to every sample,
//! with the rotation it gives, `g_i x theta_v(t)` on the actual rows `g_i`; the integrated
//! attitude starts turned back by `theta_v(0)`, so the controller sees the free motion's mean
//! rotation as in the whole model. What this neglects, the free motion's effect on the Poisson
//! term and the response's terms beyond `tau'`, is of the order of the free vibration's rotation
//! of the body: [`Split::ByTolerance`] puts `omega_c` where that rotation is
//! [`SPLIT_ROTATION`]` * rtol`. No integrated coordinate is faster than `omega_c`, and no
//! closed-form one is stepped, so a step can meet no resonance with an unresolved vibration.
//!
//! **Samples.** The modal coordinates of a sample are `Re sum_k xi_k q_k`: a dense product for
//! the integrated coordinates, a `3 x N` one for the responses (per unit `tau` and `tau'`), and
//! the free motion's entries whose largest contribution reaches the cut (`rtol`).

// Index loops over the body's axes read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use crate::engine::Engine;
use crate::linear_part::{BODY, LinearPart, inverse3};
use crate::spectrum::{self, Complex64, LinearModel};

/// Index of `w1` in the state.
const RATE: usize = 9;

/// An eigenvalue with `|Im| <= REAL |lambda|` is real.
const REAL: f64 = 1e-12;

/// One integrated eigen-coordinate.
#[derive(Clone, Debug)]
struct Coordinate {
    value: Complex64,
    /// 2 for a complex pair (the conjugate is not stored), 1 for a real eigenvalue.
    weight: f64,
    /// `theta_k`.
    theta: [Complex64; 3],
    /// `beta_k`.
    gain: [Complex64; 3],
    /// `xi_k(0)`.
    start: Complex64,
    /// `q_kj` for every mode `j`.
    modal: Vec<Complex64>,
}

/// One eigen-coordinate carried in closed form.
#[derive(Clone, Debug)]
struct Fast {
    value: Complex64,
    /// The eigenvalue of the free motion: `lambda_k` shifted by the attitude stiffness.
    free_value: Complex64,
    weight: f64,
    theta: [Complex64; 3],
    /// The free amplitude `xi_k(0) - r_k(0)`.
    start: Complex64,
    /// The modal entries through which the free motion reaches the samples.
    free: Vec<Entry>,
}

/// One modal entry of an eigenvector: `q_kj` and `qdot_kj = lambda_k q_kj`.
#[derive(Clone, Copy, Debug)]
struct Entry {
    mode: u32,
    q: Complex64,
    qdot: Complex64,
}

/// What the fast coordinates' quasi-static response puts on one mode, per unit `tau`
/// (`q`, `qdot`) and per unit `tau'` (`q_lag`; on `qdot` that is `q`).
#[derive(Clone, Copy, Debug, Default)]
struct Response {
    q: [f64; 3],
    q_lag: [f64; 3],
    qdot: [f64; 3],
}

/// The condensed closed loop of one engine.
#[derive(Clone, Debug)]
pub struct Condensation {
    modes: usize,
    /// The split frequency `omega_c`.
    pub omega_c: f64,
    /// `tau = T g~`.
    torque: [[f64; RATE]; 3],
    slow: Vec<Coordinate>,
    fast: Vec<Fast>,
    /// Per mode.
    response: Vec<Response>,
    /// The fast coordinates' quasi-static share of `w` per unit torque.
    fast_rate: [[f64; 3]; 3],
    /// Their lag: the share of `w` per unit `tau'` (the response's next term,
    /// `-beta . tau' / lambda^2`).
    fast_rate_lag: [[f64; 3]; 3],
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cdot3(a: &[Complex64; 3], b: &[f64; 3]) -> Complex64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn apply3(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| dot3(&m[i], v))
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The start of one eigen-coordinate (the first pass over the spectrum).
#[derive(Clone, Copy, Debug)]
struct Start {
    /// Index in the spectrum.
    pair: usize,
    value: Complex64,
    weight: f64,
    theta: [Complex64; 3],
    gain: [Complex64; 3],
    /// `xi_k(0)`.
    integrated: Complex64,
    /// `xi_k(0) - r_k(0)`: the free amplitude if the coordinate is carried in closed form.
    free: Complex64,
    /// The free motion's rotation of the body, `weight |free| |theta|` (0 for a coordinate that
    /// does not reach the body).
    rotation: f64,
}

/// Where the split is put: at a given frequency, or where the free vibration above it turns the
/// body by at most this many times `rtol` radians in all ([`Condensation::new`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Split {
    /// `omega_c` in rad/s.
    At(f64),
    /// By the rotation budget `SPLIT_ROTATION * rtol`.
    ByTolerance { rtol: f64 },
}

/// The free vibration carried in closed form may turn the body by `SPLIT_ROTATION * rtol`
/// radians (sum of the amplitudes). Measured on the paper's spec at 20 x 20 modes: the error in
/// `w` (relative to its largest value) was 0.2 to 0.3 times that sum for `omega_c` from 100 to
/// 600 rad/s (README, "Simulation paced by the body").
pub const SPLIT_ROTATION: f64 = 1e3;

/// [`Split::ByTolerance`] keeps `omega_c` at least this many times the body's own frequency
/// ([`body_frequency`]): the quasi-static response is good for a torque that varies slowly on
/// the coordinate's time scale, whatever the tolerance.
pub const BODY_MARGIN: f64 = 10.0;

/// The rates at which the feedback moves the rigid body: `k |A^-1|` and `sqrt(|T| |A^-1|)`
/// (Frobenius norms; `T` the attitude torque per unit `g~`), the larger.
fn body_frequency(part: &LinearPart, torque: &[[f64; RATE]; 3], gain: f64) -> f64 {
    let frobenius = |rows: &mut dyn Iterator<Item = f64>| rows.map(|v| v * v).sum::<f64>().sqrt();
    let inverse = frobenius(&mut part.inverse_mass.iter().flatten().copied());
    let stiffness = frobenius(&mut torque.iter().flatten().copied());
    (gain * inverse).max((stiffness * inverse).sqrt())
}

impl Condensation {
    /// Splits the closed loop of `engine` (whose linear part is `part`) from the initial state
    /// `x0` where `split` says. Returns the condensation and the integrated initial state
    /// ([`Condensation::integrated_dim`] entries). A free-motion entry whose largest
    /// contribution to a sample is below `cut` is left out of the samples.
    pub fn new(
        engine: &dyn Engine,
        part: &LinearPart,
        x0: &[f64],
        split: Split,
        cut: f64,
    ) -> Result<(Condensation, Vec<f64>), String> {
        let n = part.modes.len();
        if x0.len() != part.dim() || engine.dim() != part.dim() {
            return Err(format!(
                "the initial state has {} entries, the model {}",
                x0.len(),
                part.dim()
            ));
        }
        only_poisson_is_nonlinear(engine, part)?;
        let (model, torque) = linear_model(part)?;
        if model.gain.is_nan() || model.gain <= 0.0 {
            return Err(format!(
                "the condensed method needs a damping gain k > 0, found {}",
                model.gain
            ));
        }
        let spectrum = spectrum::solve(&model)?;
        let starts = starts(&model, &spectrum, &torque, x0)?;
        let omega_c = match split {
            Split::At(omega) => omega,
            Split::ByTolerance { rtol } => split_frequency(&starts, SPLIT_ROTATION * rtol)
                .max(BODY_MARGIN * body_frequency(part, &torque, model.gain)),
        };
        let mut split = Condensation {
            modes: n,
            omega_c,
            torque,
            slow: Vec::new(),
            fast: Vec::new(),
            response: vec![Response::default(); n],
            fast_rate: [[0.0; 3]; 3],
            fast_rate_lag: [[0.0; 3]; 3],
        };
        // The eigenvectors again (O(N) each, as in `starts`): all of them at once would be
        // N^2 numbers, and which are integrated is known only now.
        for c in &starts {
            let v = spectrum.vector(&model, c.pair);
            let q = &v[6..6 + n];
            let s = c.value;
            if !is_fast(c, omega_c) {
                split.slow.push(Coordinate {
                    value: s,
                    weight: c.weight,
                    theta: c.theta,
                    gain: c.gain,
                    start: c.integrated,
                    modal: q.to_vec(),
                });
                continue;
            }
            for r in 0..3 {
                for k in 0..3 {
                    split.fast_rate[r][k] -= c.weight * (c.theta[r] * c.gain[k]).re;
                    split.fast_rate_lag[r][k] -= c.weight * (c.theta[r] * c.gain[k] / s).re;
                }
            }
            // The response's share of every mode per unit tau and tau'; the free motion's
            // entries down to the cut.
            let per_tau: [Complex64; 3] = c.gain.map(|g| -g * c.weight / s);
            let per_dtau: [Complex64; 3] = per_tau.map(|g| g / s);
            let reach = c.weight * c.free.norm() * s.norm().max(1.0);
            let mut free = Vec::new();
            for (j, &v) in q.iter().enumerate() {
                let response = &mut split.response[j];
                for r in 0..3 {
                    response.q[r] += (v * per_tau[r]).re;
                    response.q_lag[r] += (v * per_dtau[r]).re;
                    response.qdot[r] += (v * per_tau[r] * s).re;
                }
                if v.norm_sqr() * reach * reach >= cut * cut {
                    free.push(Entry {
                        mode: j as u32,
                        q: v,
                        qdot: v * s,
                    });
                }
            }
            // The attitude stiffness acting on the coordinate's own rotation shifts its
            // frequency (the torque tau = T g~ of theta_k at G = Id): first order,
            // delta lambda = beta_k . T g~(theta_k). Over many periods that is phase.
            let t = c.theta;
            let z = Complex64::new(0.0, 0.0);
            let turned = [z, -t[2], t[1], t[2], z, -t[0], -t[1], t[0], z];
            let own_torque: [Complex64; 3] =
                std::array::from_fn(|r| (0..RATE).map(|k| turned[k] * split.torque[r][k]).sum());
            let shift: Complex64 = (0..3).map(|r| c.gain[r] * own_torque[r]).sum();
            split.fast.push(Fast {
                value: s,
                free_value: s + shift,
                weight: c.weight,
                theta: c.theta,
                start: c.free,
                free,
            });
        }
        // The free motion turns the body by theta_v(t) about the integrated attitude, which
        // starts turned back by theta_v(0): so the controller sees (and removes) the free
        // motion's mean rotation as it would in the whole model.
        let mut theta0 = [0.0; 3];
        for c in &split.fast {
            for r in 0..3 {
                theta0[r] -= c.weight * (c.start * c.theta[r]).re;
            }
        }
        let mut y0 = vec![0.0; split.integrated_dim()];
        y0[..RATE].copy_from_slice(&x0[..RATE]);
        turn(&mut y0[..RATE], &x0[..RATE], &theta0);
        for (i, c) in split.slow.iter().enumerate() {
            y0[RATE + 2 * i] = c.start.re;
            y0[RATE + 2 * i + 1] = c.start.im;
        }
        Ok((split, y0))
    }

    /// The integrated state: `g~` and `(Re xi_k, Im xi_k)` of every slow coordinate.
    pub fn integrated_dim(&self) -> usize {
        RATE + 2 * self.slow.len()
    }

    /// The number of eigen-coordinates integrated.
    pub fn integrated_coordinates(&self) -> usize {
        self.slow.len()
    }

    /// The number of eigen-coordinates carried in closed form.
    pub fn fast_coordinates(&self) -> usize {
        self.fast.len()
    }

    /// `w` of the integrated state (without the fast free motion), `tau` and `tau'`.
    fn rate(&self, y: &[f64]) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let tau = apply9(&self.torque, &y[..RATE]);
        let mut w = apply3(&self.fast_rate, &tau);
        for (c, xi) in self.slow.iter().zip(y[RATE..].chunks_exact(2)) {
            let xi = Complex64::new(xi[0], xi[1]) * c.value * c.weight;
            for r in 0..3 {
                w[r] += (xi * c.theta[r]).re;
            }
        }
        // tau' from the rate without the lag (the lag's own share is of order 1 / omega_c^2).
        let mut dg = [0.0; RATE];
        poisson(&y[..RATE], &w, &mut dg);
        let dtau = apply9(&self.torque, &dg);
        let lag = apply3(&self.fast_rate_lag, &dtau);
        for r in 0..3 {
            w[r] += lag[r];
        }
        (w, tau, dtau)
    }

    /// The integrated system's right-hand side.
    pub fn rhs(&self, y: &[f64], out: &mut [f64]) {
        let (w, tau, _) = self.rate(y);
        poisson(&y[..RATE], &w, &mut out[..RATE]);
        for ((c, xi), d) in self
            .slow
            .iter()
            .zip(y[RATE..].chunks_exact(2))
            .zip(out[RATE..].chunks_exact_mut(2))
        {
            let dxi = Complex64::new(xi[0], xi[1]) * c.value + cdot3(&c.gain, &tau);
            d[0] = dxi.re;
            d[1] = dxi.im;
        }
    }

    /// The full state `X(t)` of the integrated state `y`.
    pub fn full_state(&self, t: f64, y: &[f64], x: &mut [f64]) {
        let n = self.modes;
        x.fill(0.0);
        let (w, tau, dtau) = self.rate(y);
        x[..RATE].copy_from_slice(&y[..RATE]);
        x[RATE..BODY].copy_from_slice(&w);
        let (body, modal) = x.split_at_mut(BODY);
        let (q, p) = modal.split_at_mut(n);
        for ((response, qj), pj) in self.response.iter().zip(q.iter_mut()).zip(p.iter_mut()) {
            *qj = dot3(&response.q, &tau) + dot3(&response.q_lag, &dtau);
            *pj = dot3(&response.qdot, &tau) + dot3(&response.q, &dtau);
        }
        for (c, xi) in self.slow.iter().zip(y[RATE..].chunks_exact(2)) {
            let xi = Complex64::new(xi[0], xi[1]) * c.weight;
            let zeta = xi * c.value;
            for ((v, qj), pj) in c.modal.iter().zip(q.iter_mut()).zip(p.iter_mut()) {
                *qj += v.re * xi.re - v.im * xi.im;
                *pj += v.re * zeta.re - v.im * zeta.im;
            }
        }
        // The fast free motion, its rotation theta_v(t) and its rate.
        let mut theta = [0.0; 3];
        for c in &self.fast {
            let free = c.start * (c.free_value * t).exp() * c.weight;
            for e in &c.free {
                let j = e.mode as usize;
                q[j] += e.q.re * free.re - e.q.im * free.im;
                p[j] += e.qdot.re * free.re - e.qdot.im * free.im;
            }
            for r in 0..3 {
                theta[r] += (free * c.theta[r]).re;
                body[RATE + r] += (free * c.value * c.theta[r]).re;
            }
        }
        turn(&mut x[..RATE], &y[..RATE], &theta);
    }
}

/// Adds `g_i x theta` to the rows of `out`, `g_i = g~_i + e_i` the rows of `g`: the attitude
/// turned by a small `theta` to first order.
fn turn(out: &mut [f64], g: &[f64], theta: &[f64; 3]) {
    for i in 0..3 {
        let mut row = [g[3 * i], g[3 * i + 1], g[3 * i + 2]];
        row[i] += 1.0;
        let d = cross(&row, theta);
        for c in 0..3 {
            out[3 * i + c] += d[c];
        }
    }
}

/// The Poisson equations `d/dt g~_i = -w x (g~_i + e_i)` (checked against the engine by
/// [`only_poisson_is_nonlinear`]).
fn poisson(g: &[f64], w: &[f64; 3], out: &mut [f64]) {
    for i in 0..3 {
        let mut row = [g[3 * i], g[3 * i + 1], g[3 * i + 2]];
        row[i] += 1.0;
        let d = cross(&row, w);
        out[3 * i..3 * i + 3].copy_from_slice(&d);
    }
}

/// Whether a coordinate is carried in closed form: above `omega_c`, or not reaching the body.
fn is_fast(c: &Start, omega_c: f64) -> bool {
    c.value.norm() > omega_c || c.theta.iter().all(|t| t.norm() == 0.0)
}

/// The lowest `omega_c` (the frequency of a coordinate, which stays integrated) at which the
/// free vibration of the coordinates above it turns the body by at most `budget` radians.
fn split_frequency(starts: &[Start], budget: f64) -> f64 {
    let mut by_frequency: Vec<&Start> = starts.iter().collect();
    by_frequency.sort_by(|a, b| b.value.norm().total_cmp(&a.value.norm()));
    let mut rotation = 0.0;
    for c in by_frequency {
        rotation += c.rotation;
        if rotation > budget {
            return c.value.norm();
        }
    }
    0.0
}

/// Every eigen-coordinate's start from `x0`: `xi_k(0) = <y_k, y0> / <y_k, y_k>` with
/// `y0 = (0, q0, w0, qdot0)` (the attitude does not enter the motion of `u`), and its free
/// amplitude `xi_k(0) - r_k(0)`, `r_k = -beta . tau / lambda - beta . tau' / lambda^2`.
fn starts(
    model: &LinearModel,
    spectrum: &spectrum::Spectrum,
    torque: &[[f64; RATE]; 3],
    x0: &[f64],
) -> Result<Vec<Start>, String> {
    let n = model.modes.len();
    let w0 = [x0[RATE], x0[RATE + 1], x0[RATE + 2]];
    let (q0, p0) = x0[BODY..].split_at(n);
    let mut full_mass = model.mass;
    let mut bq = [0.0; 3];
    let mut bp = [0.0; 3];
    for ((m, &q), &p) in model.modes.iter().zip(q0).zip(p0) {
        for r in 0..3 {
            bq[r] += m.coupling[r] * q;
            bp[r] += m.coupling[r] * p;
            for s in 0..3 {
                full_mass[r][s] += m.coupling[r] * m.coupling[s] / m.mass;
            }
        }
    }
    let momentum: [f64; 3] = std::array::from_fn(|r| dot3(&full_mass[r], &w0) + bp[r]);
    let tau0 = apply9(torque, &x0[..RATE]);
    let mut dg0 = [0.0; RATE];
    poisson(&x0[..RATE], &w0, &mut dg0);
    let dtau0 = apply9(torque, &dg0);
    let zero = Complex64::new(0.0, 0.0);
    let (mut positive, mut negative) = (0usize, 0usize);
    let mut starts = Vec::new();
    for (i, pair) in spectrum.pairs.iter().enumerate() {
        let s = pair.value;
        // A real eigenvalue may come with a rounding's imaginary part of either sign: each
        // copy then counts once (weight 1), a complex pair by its upper half (weight 2).
        let real = s.im.abs() <= REAL * s.norm();
        if s.im < 0.0 && !real {
            negative += 1;
            continue;
        }
        if s.norm() == 0.0 {
            // The attitude's own eigenvalues: theta is not a coordinate of u.
            continue;
        }
        positive += usize::from(!real);
        let v = spectrum.vector(model, i);
        let theta = [v[0], v[1], v[2]];
        let q = &v[6..6 + n];
        let (mut x_m_x, mut x_c_x) = (zero, zero);
        for r in 0..3 {
            for c in 0..3 {
                x_m_x += theta[r] * full_mass[r][c] * theta[c];
            }
            x_c_x += theta[r] * theta[r] * model.gain;
        }
        let mut numerator = cdot3(&theta, &momentum) + s * cdot3(&theta, &bq);
        let mut b_q = [zero; 3];
        for (k, m) in model.modes.iter().enumerate() {
            let qk = q[k];
            numerator +=
                qk * (dot3(&m.coupling, &w0) + m.mass * (p0[k] + (s + m.damping_rate) * q0[k]));
            for r in 0..3 {
                b_q[r] += qk * m.coupling[r];
            }
            x_m_x += qk * qk * m.mass;
            x_c_x += qk * qk * m.mass * m.damping_rate;
        }
        x_m_x += 2.0 * (theta[0] * b_q[0] + theta[1] * b_q[1] + theta[2] * b_q[2]);
        let norm = x_c_x + 2.0 * s * x_m_x;
        if !(norm.norm() > 0.0 && norm.is_finite()) {
            return Err(format!("the eigenvector of {s} has no finite norm"));
        }
        let gain = theta.map(|t| t / norm);
        let weight = if real { 1.0 } else { 2.0 };
        let integrated = numerator / norm;
        let free = integrated + cdot3(&gain, &tau0) / s + cdot3(&gain, &dtau0) / (s * s);
        let theta_size = theta.iter().map(|t| t.norm_sqr()).sum::<f64>().sqrt();
        starts.push(Start {
            pair: i,
            value: s,
            weight,
            theta,
            gain,
            integrated,
            free,
            rotation: weight * free.norm() * theta_size,
        });
    }
    if positive != negative {
        return Err(format!(
            "the spectrum has {positive} eigenvalues above the real axis and {negative} below"
        ));
    }
    Ok(starts)
}

fn apply9(m: &[[f64; RATE]; 3], g: &[f64]) -> [f64; 3] {
    std::array::from_fn(|r| (0..RATE).map(|c| m[r][c] * g[c]).sum())
}

/// Fails unless the engine's closed loop is linear on every row but the Poisson ones, and those
/// are [`poisson`]. Every term of the models is at most quadratic, so the even part
/// `f(y) + f(-y) - 2 f(0)` holds their quadratic terms exactly (the linear ones cancel to
/// rounding): checked at a state with every coordinate set.
fn only_poisson_is_nonlinear(engine: &dyn Engine, part: &LinearPart) -> Result<(), String> {
    let dim = part.dim();
    let y: Vec<f64> = (0..dim)
        .map(|i| {
            let size = if i < BODY { 0.5 } else { 1e-3 };
            size * (1.0 + (i as f64 * 0.618_033_988_7).fract())
        })
        .collect();
    let minus: Vec<f64> = y.iter().map(|v| -v).collect();
    let (mut plus_f, mut minus_f, mut zero_f) = (vec![0.0; dim], vec![0.0; dim], vec![0.0; dim]);
    engine.closed_loop(&y, &mut plus_f);
    engine.closed_loop(&minus, &mut minus_f);
    engine.closed_loop(&vec![0.0; dim], &mut zero_f);
    for i in RATE..dim {
        let even = plus_f[i] + minus_f[i] - 2.0 * zero_f[i];
        let size = plus_f[i].abs() + minus_f[i].abs() + zero_f[i].abs();
        if even.is_nan() || even.abs() > 1e-10 * size + f64::MIN_POSITIVE {
            return Err(format!(
                "the condensed method needs a closed loop whose only nonlinear terms are the \
                 Poisson equations; row {i} has a quadratic part {:e}",
                0.5 * even
            ));
        }
    }
    let mut kinematics = [0.0; RATE];
    poisson(
        &y[..RATE],
        &[y[RATE], y[RATE + 1], y[RATE + 2]],
        &mut kinematics,
    );
    let scale = kinematics.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..RATE {
        let defect = plus_f[i] - kinematics[i];
        if defect.is_nan() || defect.abs() > 1e-12 * scale {
            return Err(format!(
                "the model's attitude row {i} is not the Poisson equation (differs by {:e})",
                defect
            ));
        }
    }
    Ok(())
}

/// The linearisation with a zero attitude stiffness ([`crate::spectrum::LinearModel`]) and the
/// torque rows `tau = T g~`, from the probed linear part: `A` from `A^-1`, `T` and `k` from
/// `A B_w`, per mode `b_j = A s_j / omega_j^2`, `mu_j = |b_j| / |c_j|`.
fn linear_model(part: &LinearPart) -> Result<(LinearModel, [[f64; RATE]; 3]), String> {
    let a = inverse3(&part.inverse_mass).ok_or("the probed A^-1 is singular")?;
    let rows: [[f64; BODY]; 3] = std::array::from_fn(|i| {
        std::array::from_fn(|c| (0..3).map(|r| a[i][r] * part.body[RATE + r][c]).sum())
    });
    let gain = -rows[0][RATE];
    let torque = std::array::from_fn(|r| std::array::from_fn(|c| rows[r][c]));
    Ok((crate::study::linear_model(part, gain, [0.0; 3])?, torque))
}

#[cfg(test)]
mod tests;
