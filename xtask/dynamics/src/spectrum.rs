//! The spectrum of the closed loop linearised at `X = 0` on the attitude manifold, in
//! `O(N^2)` work and `O(N)` memory per eigenvector, exact to rounding.
//!
//! **The linearisation.** In the chart `y = (theta, w, q, qdot)` (`6 + 2N` states) the closed
//! loop at the equilibrium reads, for either formulation (`A = L` paper, `A = S` consistent),
//!
//! ```text
//! theta' = w
//! A w'   = -P theta - k w + sum_k b_k (omega_k^2 q_k + delta_k qdot_k)
//! q_k''  = -omega_k^2 q_k - delta_k qdot_k - (b_k . w') / mu_k
//! ```
//!
//! with `P = diag(alpha2 + alpha3, alpha1 + alpha3, alpha1 + alpha2)`, `omega_k^2 = kappa_k /
//! mu_k` and `delta_k = d_k / mu_k`. In the scaled coordinates `eta_k = sqrt(mu_k) q_k`, with
//! `u_k = b_k / sqrt(mu_k)` and `Q_k(s) = s^2 + delta_k s + omega_k^2`, a solution
//! `e^(s t) (theta, eta)` satisfies `Q_k(s) eta_k = -s^2 u_k . theta` and, eliminating every
//! `eta_k`, the 3x3 rational eigenproblem `F(s) theta = 0`:
//!
//! ```text
//! F(s) = s^2 H(s) + s k Id + P,   H(s) = A + sum_k u_k u_k^T (omega_k^2 + delta_k s) / Q_k(s)
//! ```
//!
//! (for `A = S = I + J - sum u u^T` this is the consistent formulation's
//! `s^2 (I + J) + s k Id + P - sum_k b_k b_k^T s^4 / (mu_k s^2 + d_k s + kappa_k)`; the paper
//! formulation differs only by `A = L`). The eigenvalues are the `6 + 2N` roots of the
//! polynomial `f(s) = det F(s) prod_k Q_k(s)`, and the eigenvector of a root has the closed form
//! `eta_k = -s^2 (u_k . theta) / Q_k(s)`.
//!
//! **Deflation** (as in divide-and-conquer eigensolvers). A mode with `u_k = 0` does not reach
//! the body: its two eigenvalues are the roots of `Q_k`. Modes with the same `Q` form a group;
//! an orthogonal rotation of the group's `eta` (a Householder QR of its `3 x r` couplings) leaves
//! at most three combinations that couple, and the rest are again roots of `Q` with the
//! combination as eigenvector. An axis with `P_ii = 0` contributes the eigenvalue 0, once with
//! `k > 0` and twice (a Jordan pair) with `k = 0`; its column of `F` is divided by `s` (`s^2`),
//! which leaves a function regular at 0.
//!
//! **Roots.** The remaining polynomial of degree `6 - zeros + 2 N_active` is solved by the
//! Aberth–Ehrlich iteration, which moves all approximations at once and repels them from each
//! other, so every root is found once: the count is the degree by construction. `f'/f` costs
//! `O(N)` (`tr(F^-1 F') + sum Q'/Q`), a sweep `O(N^2)`. The starting points are the poles moved
//! by their first-order shift, and the rigid roots of the statically condensed body
//! `s^2 H(0) + s k + P`. Each root is then polished by Newton's method on the determinant of the
//! bordered matrix `T_K(s)`, which keeps the modes `K` whose poles are nearest as unknowns
//! beside `theta` (so that a root next to a pole is computed from a function that is smooth
//! there); clusters of nearly equal roots are polished together by the method of successive
//! linear problems (the small eigenvalues of `T'(s)^-1 T(s)`), which converges quadratically
//! also to a multiple root. The eigenvector is the null vector of `T_K` at the root (refined
//! with its components balanced, so that the body's small part of a weakly coupled mode is
//! computed to its own relative accuracy), extended by the closed form.
//!
//! **Checks.** Every eigenpair's backward error (the residuals of the body equation and of the
//! bordered modes' equations, each relative to its terms) and the separation of the roots (each
//! polished root within `1e-6` of its own approximation, one to one) are verified; the root
//! iteration fails if it does not converge; [`solve`] fails rather than return
//! a spectrum that does not pass, and the callers fall back to the dense eigen-solver of the
//! `(6 + 2N)`-square Jacobian ([`LinearModel::jacobian`]) where it is affordable.

// Index loops over the three body axes read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, Matrix3};

/// A complex number.
pub type Complex64 = nalgebra::Complex<f64>;

/// A scaled coupling `|u_k| <= COUPLING_TOLERANCE * max |u|` (`u = b / sqrt(mu)`) counts as
/// zero (quadrature leaves ~1e-16).
pub const COUPLING_TOLERANCE: f64 = 1e-9;
/// Modes whose `omega^2` and `delta` agree within this relative difference form one group.
pub const FREQUENCY_TOLERANCE: f64 = 1e-12;
/// Largest accepted backward error of an eigenpair.
pub const BACKWARD_ERROR_LIMIT: f64 = 1e-10;
/// Largest `6 + 2N` for which the dense solver stands in when the structured one cannot
/// certify its result (`O(N^3)`: about a second at this size).
pub const DENSE_LIMIT: usize = 1200;
/// Poles kept as unknowns when a root is polished.
const BORDER: usize = 4;
/// Aberth sweeps before the iteration gives up.
const MAX_SWEEPS: usize = 300;

/// The attitude stiffness `P = diag(alpha2 + alpha3, alpha1 + alpha3, alpha1 + alpha2)` of the
/// weights `alpha` (the linearised torque `tau = -P theta`).
pub fn attitude_spring(alpha: [f64; 3]) -> [f64; 3] {
    [
        alpha[1] + alpha[2],
        alpha[0] + alpha[2],
        alpha[0] + alpha[1],
    ]
}

/// The data of the linearisation: what the model supplies, nothing derived.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `A` of the formulation (`L` or `S`), symmetric positive definite, row-major.
    pub mass: [[f64; 3]; 3],
    /// The damping gain `k`.
    pub gain: f64,
    /// The diagonal of the attitude stiffness `P`.
    pub spring: [f64; 3],
    /// The modal coordinates in state order.
    pub modes: Vec<LinearMode>,
}

/// One modal coordinate of the linearisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMode {
    /// `omega_k^2 = kappa_k / mu_k` (rad^2/s^2).
    pub omega_squared: f64,
    /// `delta_k = d_k / mu_k` (1/s): the structural damping rate.
    pub damping_rate: f64,
    /// `mu_k`, the modal mass.
    pub mass: f64,
    /// `b_k`, body coordinates.
    pub coupling: [f64; 3],
}

/// Where an eigenpair comes from.
#[derive(Clone, Debug, PartialEq)]
enum Origin {
    /// A root of the reduced rational problem: the attitude part `theta` and the scaled
    /// amplitudes of the bordered modes (indices into the active modes).
    Coupled {
        theta: [Complex64; 3],
        bordered: Vec<(usize, Complex64)>,
    },
    /// A root of `Q` of a motion that does not reach the body: the coefficients of its scaled
    /// modal amplitudes `eta` (indices into the modes).
    Decoupled { eta: Vec<(usize, f64)> },
    /// The eigenvalue 0 of a body axis without attitude stiffness.
    Rigid { axis: usize },
}

/// One eigenvalue with what its eigenvector is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Eigenpair {
    /// The eigenvalue.
    pub value: Complex64,
    origin: Origin,
}

impl Eigenpair {
    /// Whether the eigenvalue belongs to a modal motion that does not reach the body (a mode
    /// with zero coupling, or a combination of equal-frequency modes), found by deflation.
    pub fn is_decoupled(&self) -> bool {
        matches!(self.origin, Origin::Decoupled { .. })
    }
}

/// A coupled combination of modes after deflation.
#[derive(Clone, Debug)]
struct Active {
    omega_squared: f64,
    damping_rate: f64,
    /// The scaled coupling `u` of the combination.
    u: [f64; 3],
    /// `u u^T`, upper triangle `(11, 12, 13, 22, 23, 33)`.
    uu: [f64; 6],
    /// The combination: `eta_i += c eta~` for each `(i, c)`.
    members: Vec<(usize, f64)>,
}

/// The spectrum: `6 + 2N` eigenpairs, in no particular order.
#[derive(Clone, Debug)]
pub struct Spectrum {
    /// The eigenpairs.
    pub pairs: Vec<Eigenpair>,
    /// The largest backward error of a coupled eigenpair.
    pub backward_error: f64,
    active: Vec<Active>,
    exponents: [u32; 3],
}

impl LinearModel {
    /// `6 + 2N`.
    pub fn dim(&self) -> usize {
        6 + 2 * self.modes.len()
    }

    /// The dense `(6 + 2N)`-square Jacobian of the linearisation, state order
    /// `(theta, w, q, qdot)`: the check of the structured solver, and its fallback.
    pub fn jacobian(&self) -> DMatrix<f64> {
        let n = self.modes.len();
        let dim = self.dim();
        let a = Matrix3::from_fn(|i, j| self.mass[i][j]);
        let a_inv = a.try_inverse().unwrap_or_else(Matrix3::zeros);
        let mut j = DMatrix::zeros(dim, dim);
        for i in 0..3 {
            j[(i, 3 + i)] = 1.0;
        }
        for r in 0..3 {
            for s in 0..3 {
                j[(3 + r, s)] = -a_inv[(r, s)] * self.spring[s];
                j[(3 + r, 3 + s)] = -a_inv[(r, s)] * self.gain;
            }
        }
        for (kk, m) in self.modes.iter().enumerate() {
            let ab = a_inv * nalgebra::Vector3::from(m.coupling);
            for r in 0..3 {
                j[(3 + r, 6 + kk)] = ab[r] * m.omega_squared;
                j[(3 + r, 6 + n + kk)] = ab[r] * m.damping_rate;
            }
            j[(6 + kk, 6 + n + kk)] = 1.0;
        }
        for (kk, m) in self.modes.iter().enumerate() {
            let row = 6 + n + kk;
            for col in 0..dim {
                let dot: f64 = (0..3).map(|r| m.coupling[r] * j[(3 + r, col)]).sum();
                j[(row, col)] = -dot / m.mass;
            }
            j[(row, 6 + kk)] -= m.omega_squared;
            j[(row, 6 + n + kk)] -= m.damping_rate;
        }
        j
    }

    /// The eigenvalues of [`LinearModel::jacobian`] by the dense real Schur form (`O(N^3)`),
    /// after the diagonal similarity that measures `q_k` in units of `1 / omega_k`: it leaves
    /// the eigenvalues as they are and balances the rows of the fast modes (`omega_k^2` in the
    /// Jacobian becomes `omega_k`), which takes the dense solver's own error from
    /// `eps |J| ~ eps omega_max^2` down to `eps omega_max`.
    pub fn dense_eigenvalues(&self) -> Vec<Complex64> {
        let mut j = self.jacobian();
        for (k, m) in self.modes.iter().enumerate() {
            let scale = m.omega_squared.sqrt();
            // Row q_k times omega_k, column q_k divided by it.
            j.row_mut(6 + k).scale_mut(scale);
            j.column_mut(6 + k).unscale_mut(scale);
        }
        j.complex_eigenvalues().iter().copied().collect()
    }
}

/// A value and its derivative in `s`.
#[derive(Clone, Copy, Debug)]
struct Dual {
    v: Complex64,
    d: Complex64,
}

impl Dual {
    fn constant(v: Complex64) -> Dual {
        Dual {
            v,
            d: Complex64::new(0.0, 0.0),
        }
    }
}

fn c(re: f64) -> Complex64 {
    Complex64::new(re, 0.0)
}

/// The two roots of `s^2 + delta s + omega^2`, the one with `Im >= 0` first (for real roots,
/// the larger first).
fn oscillator_roots(omega_squared: f64, delta: f64) -> [Complex64; 2] {
    let half = -0.5 * delta;
    let disc = half * half - omega_squared;
    if disc < 0.0 {
        let im = (-disc).sqrt();
        [Complex64::new(half, im), Complex64::new(half, -im)]
    } else {
        // The root of larger magnitude first, the other from the product (no cancellation).
        let big = half - disc.sqrt();
        let small = if big != 0.0 { omega_squared / big } else { 0.0 };
        [c(small), c(big)]
    }
}

/// The symmetric 3x3 matrix of an upper triangle.
fn sym(u: &[Complex64; 6]) -> [[Complex64; 3]; 3] {
    [[u[0], u[1], u[2]], [u[1], u[3], u[4]], [u[2], u[4], u[5]]]
}

/// Determinant and adjugate of a complex 3x3 matrix.
fn det_adj(m: &[[Complex64; 3]; 3]) -> (Complex64, [[Complex64; 3]; 3]) {
    let mut adj = [[c(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let (r0, r1) = ((j + 1) % 3, (j + 2) % 3);
            let (c0, c1) = ((i + 1) % 3, (i + 2) % 3);
            adj[i][j] = m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
        }
    }
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    (det, adj)
}

/// The reduced problem after deflation.
struct Reduced<'a> {
    model: &'a LinearModel,
    active: Vec<Active>,
    /// The power of `s` divided out of each column of `F` (1 or 2 on an axis with `P_ii = 0`).
    exponents: [u32; 3],
}

impl Reduced<'_> {
    /// `H(s)` and `H'(s)` summed over the active modes not in `skip`, and `sum Q'/Q` over all.
    fn sums(&self, s: Complex64, skip: &[usize]) -> ([Complex64; 6], [Complex64; 6], Complex64) {
        let mut h = [c(0.0); 6];
        let mut dh = [c(0.0); 6];
        let mut log_q = c(0.0);
        for (a, m) in self.active.iter().enumerate() {
            let q = s * s + s * m.damping_rate + m.omega_squared;
            let dq = s * 2.0 + m.damping_rate;
            let inv = q.inv();
            log_q += dq * inv;
            if skip.contains(&a) {
                continue;
            }
            let hv = (s * m.damping_rate + m.omega_squared) * inv;
            let hd = (c(m.damping_rate) - hv * dq) * inv;
            for i in 0..6 {
                h[i] += hv * m.uu[i];
                dh[i] += hd * m.uu[i];
            }
        }
        (h, dh, log_q)
    }

    /// The column-scaled `F(s)` and its derivative, with the active modes `skip` left out of
    /// `H` (they are bordered).
    fn body_matrix(
        &self,
        s: Complex64,
        h_sum: &[Complex64; 6],
        dh_sum: &[Complex64; 6],
    ) -> ([[Complex64; 3]; 3], [[Complex64; 3]; 3]) {
        let a = self.model.mass;
        let h = sym(h_sum);
        let dh = sym(dh_sum);
        let mut f = [[c(0.0); 3]; 3];
        let mut df = [[c(0.0); 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let hij = h[i][j] + a[i][j];
                let diag = if i == j { 1.0 } else { 0.0 };
                let k = self.model.gain * diag;
                let p = self.model.spring[j] * diag;
                (f[i][j], df[i][j]) = match self.exponents[j] {
                    0 => (
                        s * s * hij + s * k + p,
                        s * 2.0 * hij + s * s * dh[i][j] + k,
                    ),
                    1 => (s * hij + k, hij + s * dh[i][j]),
                    _ => (hij, dh[i][j]),
                };
            }
        }
        (f, df)
    }

    /// `f'/f` of the deflated characteristic polynomial, `O(N)`.
    fn log_derivative(&self, s: Complex64) -> Complex64 {
        let (h, dh, log_q) = self.sums(s, &[]);
        let (f, df) = self.body_matrix(s, &h, &dh);
        let (det, adj) = det_adj(&f);
        let mut trace = c(0.0);
        for i in 0..3 {
            for j in 0..3 {
                trace += adj[i][j] * df[j][i];
            }
        }
        trace / det + log_q
    }

    /// `s^(2 - e)` times `u_i` in the bordered row, as a [`Dual`].
    fn border_row(&self, s: Complex64, u: f64, axis: usize) -> Dual {
        match self.exponents[axis] {
            0 => Dual {
                v: s * s * u,
                d: s * 2.0 * u,
            },
            1 => Dual { v: s * u, d: c(u) },
            _ => Dual::constant(c(u)),
        }
    }

    /// The bordered matrix `T_K(s)` and `T_K'(s)` (size `3 + |K|`): the rigid equation with the
    /// modes `K` as unknowns beside `theta`, and their modal equations.
    fn bordered(&self, s: Complex64, border: &[usize]) -> (DMatrix<Complex64>, DMatrix<Complex64>) {
        let size = 3 + border.len();
        let (h, dh, _) = self.sums(s, border);
        let (f, df) = self.body_matrix(s, &h, &dh);
        let mut t = DMatrix::from_element(size, size, c(0.0));
        let mut dt = t.clone();
        for i in 0..3 {
            for j in 0..3 {
                t[(i, j)] = f[i][j];
                dt[(i, j)] = df[i][j];
            }
        }
        for (col, &a) in border.iter().enumerate() {
            let m = &self.active[a];
            let r = 3 + col;
            for i in 0..3 {
                // -(omega^2 + delta s) u in the rigid rows.
                t[(i, r)] = -(s * m.damping_rate + m.omega_squared) * m.u[i];
                dt[(i, r)] = c(-m.damping_rate * m.u[i]);
                let row = self.border_row(s, m.u[i], i);
                t[(r, i)] = row.v;
                dt[(r, i)] = row.d;
            }
            t[(r, r)] = s * s + s * m.damping_rate + m.omega_squared;
            dt[(r, r)] = s * 2.0 + m.damping_rate;
        }
        (t, dt)
    }

    /// The active modes whose poles are nearest to `s` (at most [`BORDER`], within a tenth of
    /// `|s|`), which a root near `s` is polished with as unknowns.
    fn border_of(&self, s: Complex64, poles: &[(Complex64, usize)]) -> Vec<usize> {
        let mut near: Vec<(f64, usize)> = poles
            .iter()
            .map(|&(p, a)| ((p - s).norm(), a))
            .filter(|&(d, _)| d <= 0.1 * s.norm().max(f64::MIN_POSITIVE))
            .collect();
        near.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut out: Vec<usize> = Vec::new();
        for (_, a) in near {
            if !out.contains(&a) {
                out.push(a);
            }
            if out.len() == BORDER {
                break;
            }
        }
        out.sort_unstable();
        out
    }
}

/// Newton's step on `det T`: `-1 / tr(T^-1 T')`, or `None` where `T` is singular.
fn newton_step(t: &DMatrix<Complex64>, dt: &DMatrix<Complex64>) -> Option<Complex64> {
    if !(all_finite(t) && all_finite(dt)) {
        return None;
    }
    let lu = t.clone().lu();
    let x = lu.solve(dt)?;
    let trace: Complex64 = (0..x.nrows()).map(|i| x[(i, i)]).sum();
    let step = -trace.inv();
    step.is_finite().then_some(step)
}

/// The eigenvalues `mu` of `T(s) v = -mu T'(s) v` (successive linear problems), smallest in
/// magnitude first.
fn linear_problem(t: &DMatrix<Complex64>, dt: &DMatrix<Complex64>) -> Option<Vec<Complex64>> {
    if !(all_finite(t) && all_finite(dt)) {
        return None;
    }
    let m = dt.clone().lu().solve(t)?;
    if !all_finite(&m) {
        return None;
    }
    let values = m.eigenvalues()?;
    let mut mu: Vec<Complex64> = values.iter().map(|z| -z).collect();
    mu.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    Some(mu)
}

/// Whether every entry is finite (nalgebra's iterative decompositions are not given others).
fn all_finite(m: &DMatrix<Complex64>) -> bool {
    m.iter().all(|z| z.is_finite())
}

/// The right singular vectors of `t` for its `count` smallest singular values.
fn smallest_singular_vectors(t: &DMatrix<Complex64>, count: usize) -> Vec<DVector<Complex64>> {
    if !all_finite(t) {
        return Vec::new();
    }
    let svd = t.clone().svd(false, true);
    let sv = &svd.singular_values;
    let mut order: Vec<usize> = (0..sv.len()).collect();
    order.sort_by(|&a, &b| sv[a].total_cmp(&sv[b]));
    let Some(v_t) = svd.v_t else {
        return Vec::new();
    };
    order
        .iter()
        .take(count)
        .map(|&i| v_t.row(i).adjoint().into_owned())
        .collect()
}

/// The null vectors of `t` at a root with `count` copies. A simple root's vector is refined
/// once on `t D`, `D = diag(|v_j|)` (floored at `1e-12 max |v|`): the body's part of a
/// weakly coupled mode is many orders below its own amplitude, and the SVD's error, of the
/// size of the largest component, would swamp it; in the scaled problem every component is
/// of order one, so each is computed to its own relative accuracy.
fn null_vectors(t: &DMatrix<Complex64>, count: usize) -> Vec<DVector<Complex64>> {
    let vectors = smallest_singular_vectors(t, count);
    if count != 1 {
        return vectors;
    }
    vectors
        .into_iter()
        .map(|v| {
            let top = v.iter().map(|x| x.norm()).fold(0.0, f64::max);
            let d: Vec<f64> = v.iter().map(|x| x.norm().max(1e-12 * top)).collect();
            let mut scaled = t.clone();
            for (j, &dj) in d.iter().enumerate() {
                scaled.column_mut(j).scale_mut(dj);
            }
            match smallest_singular_vectors(&scaled, 1).pop() {
                Some(w) => {
                    let x =
                        DVector::from_iterator(w.len(), w.iter().zip(&d).map(|(wj, &dj)| wj * dj));
                    let n = x.norm();
                    if n > 0.0 { x.unscale(n) } else { v }
                }
                None => v,
            }
        })
        .collect()
}

/// Deflation: the modes that do not reach the body and the coupled combinations of each
/// group of equal `Q`.
fn deflate(model: &LinearModel) -> (Vec<Active>, Vec<Eigenpair>) {
    let norm = |b: &[f64; 3]| b.iter().map(|x| x * x).sum::<f64>().sqrt();
    // The scaled coupling |u| = |b| / sqrt(mu) is what moves an eigenvalue (|u|^2 against A).
    let scaled = |m: &LinearMode| norm(&m.coupling) / m.mass.sqrt();
    let u_max = model.modes.iter().map(scaled).fold(0.0, f64::max);
    let mut decoupled = Vec::new();
    let mut push_decoupled = |m: &LinearMode, eta: Vec<(usize, f64)>| {
        for value in oscillator_roots(m.omega_squared, m.damping_rate) {
            decoupled.push(Eigenpair {
                value,
                origin: Origin::Decoupled { eta: eta.clone() },
            });
        }
    };
    let mut coupled: Vec<usize> = Vec::new();
    for (k, m) in model.modes.iter().enumerate() {
        if scaled(m) <= COUPLING_TOLERANCE * u_max {
            push_decoupled(m, vec![(k, 1.0)]);
        } else {
            coupled.push(k);
        }
    }
    // Groups of equal Q: sorted by omega^2 then delta, runs of equal values.
    coupled.sort_by(|&a, &b| {
        let (ma, mb) = (&model.modes[a], &model.modes[b]);
        ma.omega_squared
            .total_cmp(&mb.omega_squared)
            .then(ma.damping_rate.total_cmp(&mb.damping_rate))
            .then(a.cmp(&b))
    });
    let same = |a: &LinearMode, b: &LinearMode| {
        let w = a.omega_squared.abs().max(b.omega_squared.abs());
        (a.omega_squared - b.omega_squared).abs() <= FREQUENCY_TOLERANCE * w
            && (a.damping_rate - b.damping_rate).abs() <= FREQUENCY_TOLERANCE * w.sqrt()
    };
    let mut active = Vec::new();
    let mut start = 0;
    while start < coupled.len() {
        let first = &model.modes[coupled[start]];
        let mut end = start + 1;
        while end < coupled.len() && same(first, &model.modes[coupled[end]]) {
            end += 1;
        }
        let mut group: Vec<usize> = coupled[start..end].to_vec();
        group.sort_unstable();
        let scaled: Vec<[f64; 3]> = group
            .iter()
            .map(|&k| {
                let m = &model.modes[k];
                let s = m.mass.sqrt();
                [m.coupling[0] / s, m.coupling[1] / s, m.coupling[2] / s]
            })
            .collect();
        let (combinations, rank) = if group.len() == 1 {
            (vec![vec![1.0]], 1)
        } else {
            group_rotation(&scaled)
        };
        for (j, column) in combinations.iter().enumerate() {
            let members: Vec<(usize, f64)> = group
                .iter()
                .zip(column)
                .filter(|(_, c)| **c != 0.0)
                .map(|(&k, &c)| (k, c))
                .collect();
            if j < rank {
                let mut u = [0.0; 3];
                for (i, &cj) in column.iter().enumerate() {
                    for r in 0..3 {
                        u[r] += cj * scaled[i][r];
                    }
                }
                active.push(Active {
                    omega_squared: first.omega_squared,
                    damping_rate: first.damping_rate,
                    u,
                    uu: [
                        u[0] * u[0],
                        u[0] * u[1],
                        u[0] * u[2],
                        u[1] * u[1],
                        u[1] * u[2],
                        u[2] * u[2],
                    ],
                    members,
                });
            } else {
                push_decoupled(first, members);
            }
        }
        start = end;
    }
    (active, decoupled)
}

/// The orthogonal rotation of a group of `r >= 2` modes with scaled couplings `u` (rows): its
/// `r` columns, the first `rank` of which couple to the body, the rest with `sum c_i u_i = 0`.
/// By Householder reflections on the `r x 3` matrix `U^T`, `Q = H_1 H_2 H_3`.
fn group_rotation(u: &[[f64; 3]]) -> (Vec<Vec<f64>>, usize) {
    let r = u.len();
    let mut m: Vec<[f64; 3]> = u.to_vec();
    let scale = u
        .iter()
        .flat_map(|x| x.iter())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    let mut reflectors: Vec<Vec<f64>> = Vec::new();
    let mut rank = 0;
    for col in 0..3 {
        if rank >= r {
            break;
        }
        let x: Vec<f64> = (rank..r).map(|i| m[i][col]).collect();
        let alpha = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if alpha <= COUPLING_TOLERANCE * scale {
            continue;
        }
        let mut v = x.clone();
        v[0] += alpha.copysign(x[0]);
        let vn = v.iter().map(|a| a * a).sum::<f64>();
        // Apply H = I - 2 v v^T / (v^T v) to the rows rank.. of m.
        for cc in 0..3 {
            let dot: f64 = (0..v.len()).map(|i| v[i] * m[rank + i][cc]).sum();
            for i in 0..v.len() {
                m[rank + i][cc] -= 2.0 * v[i] * dot / vn;
            }
        }
        let mut full = vec![0.0; r];
        full[rank..].copy_from_slice(&v);
        reflectors.push(full);
        rank += 1;
    }
    // Columns of Q = H_1 ... H_rank: Q e_j, applying the last reflector first.
    let columns = (0..r)
        .map(|j| {
            let mut e = vec![0.0; r];
            e[j] = 1.0;
            for v in reflectors.iter().rev() {
                let vn: f64 = v.iter().map(|a| a * a).sum();
                let dot: f64 = v.iter().zip(&e).map(|(a, b)| a * b).sum();
                for (ei, vi) in e.iter_mut().zip(v) {
                    *ei -= 2.0 * vi * dot / vn;
                }
            }
            e
        })
        .collect();
    (columns, rank)
}

/// The spectrum of the linearisation by the structured route, or why it could not be
/// certified (the callers then use the dense solver where affordable).
pub fn solve(model: &LinearModel) -> Result<Spectrum, String> {
    if !(model.gain.is_finite() && model.gain >= 0.0) {
        return Err(format!(
            "the gain k must be finite and >= 0, found {}",
            model.gain
        ));
    }
    if let Some(m) = model
        .modes
        .iter()
        .find(|m| !(m.omega_squared > 0.0 && m.mass > 0.0 && m.damping_rate >= 0.0))
    {
        return Err(format!(
            "a mode with omega^2 = {}, mu = {}, delta = {} has no oscillator",
            m.omega_squared, m.mass, m.damping_rate
        ));
    }
    let finite = |x: &f64| x.is_finite();
    if !(model.mass.iter().flatten().all(finite)
        && model.spring.iter().all(finite)
        && model.modes.iter().all(|m| m.coupling.iter().all(finite)))
    {
        return Err("the linearisation has a non-finite entry".into());
    }
    let (active, mut pairs) = deflate(model);
    let mut exponents = [0u32; 3];
    for axis in 0..3 {
        if model.spring[axis] == 0.0 {
            exponents[axis] = if model.gain > 0.0 { 1 } else { 2 };
            for _ in 0..exponents[axis] {
                pairs.push(Eigenpair {
                    value: c(0.0),
                    origin: Origin::Rigid { axis },
                });
            }
        }
    }
    let reduced = Reduced {
        model,
        active,
        exponents,
    };
    let zeros: u32 = exponents.iter().sum();
    let degree = 6 - zeros as usize + 2 * reduced.active.len();
    let poles: Vec<(Complex64, usize)> = reduced
        .active
        .iter()
        .enumerate()
        .flat_map(|(a, m)| {
            oscillator_roots(m.omega_squared, m.damping_rate)
                .into_iter()
                .map(move |p| (p, a))
        })
        .collect();

    let mut roots = starting_points(&reduced, &poles);
    if roots.len() != degree {
        return Err(format!(
            "{} starting points for a polynomial of degree {degree}",
            roots.len()
        ));
    }
    aberth(&reduced, &mut roots)?;
    let polished = polish(&reduced, &roots, &poles)?;
    separated(&polished, &roots)?;
    let mut backward_error: f64 = 0.0;
    for (value, theta, bordered) in polished {
        let error = body_residual(&reduced, value, &theta, &bordered);
        // A NaN residual must not be dropped by the maximum.
        if error.is_nan() || error > backward_error {
            backward_error = error;
        }
        pairs.push(Eigenpair {
            value,
            origin: Origin::Coupled { theta, bordered },
        });
    }
    if backward_error.is_nan() || backward_error > BACKWARD_ERROR_LIMIT {
        return Err(format!(
            "an eigenpair's backward error is {backward_error:e} (limit {BACKWARD_ERROR_LIMIT:e})"
        ));
    }
    Ok(Spectrum {
        pairs,
        backward_error,
        active: reduced.active,
        exponents,
    })
}

/// The poles moved by their first-order shift, and the rigid roots of the statically
/// condensed body `s^2 H(0) + s k + P` (the eigenvalues of its companion matrix, less the
/// deflated zeros). Equal starting points are separated, as Aberth's method needs.
fn starting_points(reduced: &Reduced, poles: &[(Complex64, usize)]) -> Vec<Complex64> {
    let mut out = Vec::with_capacity(poles.len() + 6);
    let model = reduced.model;
    // H(0) = A + sum u u^T (h(0) = 1 for every mode).
    let mut h0 = Matrix3::from_fn(|i, j| model.mass[i][j]);
    for m in &reduced.active {
        let u = nalgebra::Vector3::from(m.u);
        h0 += u * u.transpose();
    }
    let zeros: u32 = reduced.exponents.iter().sum();
    if let Some(h_inv) = h0.try_inverse() {
        let mut companion = DMatrix::<f64>::zeros(6, 6);
        for i in 0..3 {
            companion[(i, 3 + i)] = 1.0;
            for j in 0..3 {
                companion[(3 + i, j)] = -h_inv[(i, j)] * model.spring[j];
                companion[(3 + i, 3 + j)] = -h_inv[(i, j)] * model.gain;
            }
        }
        let mut rigid: Vec<Complex64> = companion.complex_eigenvalues().iter().copied().collect();
        rigid.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        out.extend(rigid.into_iter().skip(zeros as usize));
    }
    let scale = poles
        .iter()
        .map(|p| p.0.norm())
        .chain(out.iter().map(|z| z.norm()))
        .fold(0.0, f64::max)
        .max(1.0);
    for (j, z) in out.iter_mut().enumerate() {
        if z.norm() < 1e-8 * scale {
            *z = Complex64::new(1e-3, 1e-3 * (j as f64 + 1.0)) * scale;
        }
    }
    for &(pole, a) in poles {
        let m = &reduced.active[a];
        // Q_a(s) + s^2 (omega^2 + delta s) u^T F_a(s)^-1 u = 0 to first order at the pole.
        let (h, dh, _) = reduced.sums(pole, &[a]);
        let (f, _) = reduced.body_matrix(pole, &h, &dh);
        let (det, adj) = det_adj(&f);
        // u^T F^-1 u = sum_i (u_i / s^e_i) (F^^-1 u)_i for the column-scaled F^.
        let scaled_u: [Complex64; 3] =
            std::array::from_fn(|i| c(m.u[i]) / pole.powu(reduced.exponents[i]));
        let mut quad = c(0.0);
        for i in 0..3 {
            for j in 0..3 {
                quad += scaled_u[i] * adj[i][j] * m.u[j];
            }
        }
        let dq = pole * 2.0 + m.damping_rate;
        let mut shift =
            -(pole * pole * (pole * m.damping_rate + m.omega_squared)) * quad / (det * dq);
        let limit = 0.1 * pole.norm();
        if !shift.is_finite() || shift.norm() > limit {
            shift = shift.unscale(shift.norm().max(f64::MIN_POSITIVE)) * limit;
            if !shift.is_finite() {
                shift = Complex64::new(-limit, 0.0);
            }
        }
        // Never exactly on the pole, where f'/f is not defined.
        let offset = Complex64::new(-1e-9, 1e-9) * pole.norm();
        out.push(
            pole + shift
                + if shift.norm() < 1e-9 * pole.norm() {
                    offset
                } else {
                    c(0.0)
                },
        );
    }
    // Separate coinciding starting points.
    let mut sorted: Vec<usize> = (0..out.len()).collect();
    sorted.sort_by(|&a, &b| {
        out[a]
            .re
            .total_cmp(&out[b].re)
            .then(out[a].im.total_cmp(&out[b].im))
    });
    for w in 1..sorted.len() {
        let (p, q) = (sorted[w - 1], sorted[w]);
        if (out[p] - out[q]).norm() <= 1e-10 * out[q].norm().max(1.0) {
            let size = out[q].norm().max(1e-3);
            out[q] += Complex64::new(1e-7, 2e-7) * size * (w as f64);
        }
    }
    out
}

/// The Aberth–Ehrlich iteration in Gauss–Seidel order: each approximation moves by
/// `N / (1 - N sum_j 1 / (z - z_j))`, `N = f / f'`; an approximation stops once its step is
/// at rounding level.
fn aberth(reduced: &Reduced, roots: &mut [Complex64]) -> Result<(), String> {
    let n = roots.len();
    let mut done = vec![false; n];
    let mut last = vec![f64::INFINITY; n];
    for _ in 0..MAX_SWEEPS {
        let mut moving = false;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let z = roots[i];
            let newton = reduced.log_derivative(z).inv();
            let mut repulsion = c(0.0);
            for (j, &zj) in roots.iter().enumerate() {
                if j != i {
                    repulsion += (z - zj).inv();
                }
            }
            let step = newton / (c(1.0) - newton * repulsion);
            if !step.is_finite() {
                // f'/f is infinite or undefined: z is a root to rounding. The residual and
                // separation checks after the polish catch an approximation that is not.
                done[i] = true;
                continue;
            }
            roots[i] = z - step;
            let size = step.norm();
            let tiny = z.norm().max(f64::MIN_POSITIVE);
            // Done at rounding level, or once the steps stop shrinking near it (the noise
            // of f'/f).
            if size <= 1e-15 * tiny || (size <= 1e-11 * tiny && size > 0.5 * last[i]) {
                done[i] = true;
            } else {
                moving = true;
            }
            last[i] = size;
        }
        if !moving {
            return Ok(());
        }
    }
    Err(format!(
        "the root iteration did not converge in {MAX_SWEEPS} sweeps ({} of {n} roots moving)",
        done.iter().filter(|d| !**d).count()
    ))
}

/// A polished root: the eigenvalue, the attitude part of its eigenvector and the bordered
/// modes' scaled amplitudes.
type Polished = (Complex64, [Complex64; 3], Vec<(usize, Complex64)>);

/// Polishes every root on its bordered matrix; clusters of roots (relative distance below
/// `1e-6`) together by successive linear problems. Fails when two roots end on one.
fn polish(
    reduced: &Reduced,
    roots: &[Complex64],
    poles: &[(Complex64, usize)],
) -> Result<Vec<Polished>, String> {
    let scale = roots
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
        .max(1e-300);
    // Clusters: connected components of "closer than 1e-6 |z|", found on the sorted roots.
    let mut order: Vec<usize> = (0..roots.len()).collect();
    order.sort_by(|&a, &b| roots[a].re.total_cmp(&roots[b].re));
    let mut cluster_of: Vec<usize> = (0..roots.len()).collect();
    for (w, &i) in order.iter().enumerate() {
        for &j in &order[w + 1..] {
            let gap = 1e-6 * roots[i].norm().max(roots[j].norm()).max(1e-12 * scale);
            if roots[j].re - roots[i].re > gap {
                break;
            }
            if (roots[i] - roots[j]).norm() <= gap {
                let (ri, rj) = (find(&mut cluster_of, i), find(&mut cluster_of, j));
                cluster_of[ri.max(rj)] = ri.min(rj);
            }
        }
    }
    let mut clusters: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..roots.len() {
        let r = find(&mut cluster_of, i);
        clusters.entry(r).or_default().push(i);
    }
    let mut out = Vec::with_capacity(roots.len());
    for members in clusters.values() {
        let centre: Complex64 =
            members.iter().map(|&i| roots[i]).sum::<Complex64>() / members.len() as f64;
        let border = reduced.border_of(centre, poles);
        let values: Vec<Complex64> = if members.len() == 1 {
            vec![newton_polish(reduced, roots[members[0]], &border)]
        } else {
            let values = cluster_polish(reduced, centre, members.len(), &border)
                .unwrap_or_else(|| members.iter().map(|&i| roots[i]).collect());
            // Members that are simple roots after all (apart by more than rounding) get
            // Newton's quadratic convergence too.
            let simple = |i: usize| {
                values.iter().enumerate().all(|(j, w)| {
                    j == i || (*w - values[i]).norm() > 1e-10 * values[i].norm().max(1e-300)
                })
            };
            (0..values.len())
                .map(|i| {
                    if simple(i) {
                        newton_polish(reduced, values[i], &border)
                    } else {
                        values[i]
                    }
                })
                .collect()
        };
        // The eigenvectors: the null space of T at the root (a multiple root gets as many
        // vectors as it has copies, from the same decomposition).
        let mut assigned = 0;
        while assigned < values.len() {
            let s = values[assigned];
            let copies = values[assigned..]
                .iter()
                .take_while(|z| (**z - s).norm() <= 1e-10 * s.norm().max(1e-300))
                .count();
            let (t, _) = reduced.bordered(s, &border);
            let vectors = null_vectors(&t, copies);
            if vectors.len() < copies {
                return Err(format!("no null vector of T at the root {s}"));
            }
            for v in vectors {
                let theta = [v[0], v[1], v[2]];
                let bordered = border
                    .iter()
                    .enumerate()
                    .map(|(i, &a)| (a, v[3 + i]))
                    .collect();
                out.push((values[assigned], theta, bordered));
                assigned += 1;
            }
        }
    }
    if out.len() != roots.len() {
        return Err(format!(
            "{} eigenpairs for {} roots",
            out.len(),
            roots.len()
        ));
    }
    Ok(out)
}

/// Union–find root.
fn find(parent: &mut [usize], i: usize) -> usize {
    let mut r = i;
    while parent[r] != r {
        r = parent[r];
    }
    parent[i] = r;
    r
}

/// Newton's method on `det T_K` from `z`; keeps `z` when a step does not reduce `|det|`-level
/// steps any more.
fn newton_polish(reduced: &Reduced, z: Complex64, border: &[usize]) -> Complex64 {
    let mut s = z;
    let mut last = f64::INFINITY;
    for _ in 0..8 {
        let (t, dt) = reduced.bordered(s, border);
        let Some(step) = newton_step(&t, &dt) else {
            break;
        };
        let size = step.norm();
        if size.is_nan() || size >= last {
            break;
        }
        s += step;
        last = size;
        if size <= 4.0 * f64::EPSILON * s.norm() {
            break;
        }
    }
    s
}

/// The `count` roots of a cluster around `centre` by successive linear problems: the centre
/// moves by the smallest `mu` until it stops, then the roots are `centre + mu_i` for the
/// `count` smallest, each polished by Newton where it is simple.
fn cluster_polish(
    reduced: &Reduced,
    centre: Complex64,
    count: usize,
    border: &[usize],
) -> Option<Vec<Complex64>> {
    let mut s = centre;
    let mut mu = Vec::new();
    for _ in 0..30 {
        let (t, dt) = reduced.bordered(s, border);
        mu = linear_problem(&t, &dt)?;
        let step = mu[0];
        s += step;
        if step.norm() <= 4.0 * f64::EPSILON * s.norm() {
            let (t, dt) = reduced.bordered(s, border);
            mu = linear_problem(&t, &dt)?;
            break;
        }
    }
    if mu.len() < count {
        return None;
    }
    let mut values: Vec<Complex64> = mu[..count].iter().map(|m| s + m).collect();
    values.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Some(values)
}

/// The residual of the body equation `(s^2 A + s k + P) theta - sum u (omega^2 + delta s)
/// eta` relative to the largest of its terms: the backward error of the eigenpair.
fn body_residual(
    reduced: &Reduced,
    s: Complex64,
    theta_scaled: &[Complex64; 3],
    bordered: &[(usize, Complex64)],
) -> f64 {
    let theta = unscale_theta(&reduced.exponents, s, theta_scaled);
    let model = reduced.model;
    let mut residual = [c(0.0); 3];
    let mut size: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let diag = if i == j { 1.0 } else { 0.0 };
            let inertia = s * s * model.mass[i][j] * theta[j];
            let damping = s * model.gain * diag * theta[j];
            let spring = theta[j] * model.spring[j] * diag;
            residual[i] += inertia + damping + spring;
            size = size
                .max(inertia.norm())
                .max(damping.norm())
                .max(spring.norm());
        }
    }
    for (a, m) in reduced.active.iter().enumerate() {
        let eta = match bordered.iter().find(|(b, _)| *b == a) {
            Some(&(_, e)) => e,
            None => eta_closed_form(m, s, &theta),
        };
        let force = s * m.damping_rate + m.omega_squared;
        for i in 0..3 {
            let term = force * m.u[i] * eta;
            residual[i] -= term;
            size = size.max(term.norm());
        }
    }
    let r = residual.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let mut worst = if size > 0.0 { r / size } else { 0.0 };
    if !r.is_finite() || !size.is_finite() {
        return f64::NAN;
    }
    // The bordered modes' own equations `Q eta + s^2 u . theta = 0`, each relative to its own
    // terms (unit-free: the body rows are in the units of A, these in those of eta).
    // Each row relative to its terms before they cancel (near its pole `Q(s)` is a difference
    // of terms of size `|s|^2`), taken at the largest bordered amplitude: a bordered mode that
    // barely takes part has rounding-level terms of its own.
    let amplitude = bordered.iter().map(|b| b.1.norm()).fold(0.0, f64::max);
    for &(a, eta) in bordered {
        let m = &reduced.active[a];
        let q = (s * s + s * m.damping_rate + m.omega_squared) * eta;
        let dot = theta[0] * m.u[0] + theta[1] * m.u[1] + theta[2] * m.u[2];
        let load = s * s * dot;
        let scale = ((s * s).norm() + (s * m.damping_rate).norm() + m.omega_squared)
            .mul_add(amplitude, 0.0)
            .max(load.norm());
        if scale > 0.0 {
            let e = (q + load).norm() / scale;
            if e.is_nan() || e > worst {
                worst = e;
            }
        }
    }
    worst
}

/// `theta` from the column-scaled unknowns `theta^_i = s^e_i theta_i` (`F theta = F^ theta^`).
fn unscale_theta(exponents: &[u32; 3], s: Complex64, scaled: &[Complex64; 3]) -> [Complex64; 3] {
    std::array::from_fn(|i| scaled[i] / s.powu(exponents[i]))
}

/// `eta = -s^2 (u . theta) / Q(s)`.
fn eta_closed_form(m: &Active, s: Complex64, theta: &[Complex64; 3]) -> Complex64 {
    let dot = theta[0] * m.u[0] + theta[1] * m.u[1] + theta[2] * m.u[2];
    -(s * s) * dot / (s * s + s * m.damping_rate + m.omega_squared)
}

/// Every polished root stays with its own approximation: within half the distance from that
/// approximation to its nearest other one (a root that Newton's method carried to a
/// neighbour's would be counted twice and the neighbour's lost), unless the two are one
/// cluster, polished together.
fn separated(polished: &[Polished], roots: &[Complex64]) -> Result<(), String> {
    let mut values: Vec<Complex64> = polished.iter().map(|p| p.0).collect();
    let mut starts: Vec<Complex64> = roots.to_vec();
    let key = |z: &Complex64| (z.im, z.re);
    values.sort_by(|a, b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    starts.sort_by(|a, b| {
        key(a)
            .partial_cmp(&key(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    // Each polished value has a distinct nearest start: match greedily and compare.
    let mismatch = greedy_mismatch(&values, &starts, |z| z.norm().max(f64::MIN_POSITIVE));
    if mismatch.is_nan() || mismatch > 1e-6 {
        return Err(format!(
            "a polished root left its approximation (relative distance {mismatch:e})"
        ));
    }
    Ok(())
}

/// The largest distance of a greedy nearest matching of `a` to `b` (each `b` used once), each
/// distance divided by `scale(z)` of its `z` in `a`; infinite when `b` runs out.
pub fn greedy_mismatch(a: &[Complex64], b: &[Complex64], scale: impl Fn(Complex64) -> f64) -> f64 {
    let mut rest: Vec<Option<Complex64>> = b.iter().copied().map(Some).collect();
    let mut worst: f64 = 0.0;
    for &z in a {
        let best = rest
            .iter()
            .enumerate()
            .filter_map(|(i, w)| w.map(|w| (i, (w - z).norm())))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        match best {
            Some((i, d)) => {
                rest[i] = None;
                worst = worst.max(d / scale(z));
            }
            None => return f64::INFINITY,
        }
    }
    worst
}

/// [`greedy_mismatch`] of two spectra of equal length relative to `max(1, |lambda|)`;
/// infinite when the lengths differ (an eigenvalue lost or duplicated).
pub fn relative_mismatch(a: &[Complex64], b: &[Complex64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    greedy_mismatch(a, b, |z| z.norm().max(1.0))
}

impl Spectrum {
    /// The eigenvalues.
    pub fn values(&self) -> Vec<Complex64> {
        self.pairs.iter().map(|p| p.value).collect()
    }

    /// The eigenvector of pair `i` in the state order `(theta, w, q, qdot)`, `O(N)`.
    pub fn vector(&self, model: &LinearModel, i: usize) -> Vec<Complex64> {
        let n = model.modes.len();
        let pair = &self.pairs[i];
        let s = pair.value;
        let mut theta = [c(0.0); 3];
        let mut eta = vec![c(0.0); n];
        match &pair.origin {
            Origin::Coupled {
                theta: scaled,
                bordered,
            } => {
                theta = unscale_theta(&self.exponents, s, scaled);
                for (a, m) in self.active.iter().enumerate() {
                    let value = match bordered.iter().find(|(b, _)| *b == a) {
                        Some(&(_, e)) => e,
                        None => eta_closed_form(m, s, &theta),
                    };
                    for &(k, coefficient) in &m.members {
                        eta[k] += value * coefficient;
                    }
                }
            }
            Origin::Decoupled { eta: members } => {
                for &(k, coefficient) in members {
                    eta[k] = c(coefficient);
                }
            }
            Origin::Rigid { axis } => theta[*axis] = c(1.0),
        }
        let mut out = Vec::with_capacity(6 + 2 * n);
        out.extend(theta);
        out.extend(theta.iter().map(|t| t * s));
        let q: Vec<Complex64> = eta
            .iter()
            .zip(&model.modes)
            .map(|(e, m)| e / m.mass.sqrt())
            .collect();
        out.extend(q.iter().copied());
        out.extend(q.iter().map(|x| x * s));
        out
    }
}

#[cfg(test)]
mod tests;
