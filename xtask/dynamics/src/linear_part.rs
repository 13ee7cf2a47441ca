//! The stiff linear part `L` of a model's equations, read from its engine, and the `O(N)`
//! solves `(I - h' L) y = r` that the implicit–explicit integrator
//! ([`crate::integrate::Method::Imex`]) needs.
//!
//! **Structure.** With `z = (g~, w)` the twelve body coordinates, the right-hand side of either
//! formulation, closed or open loop, linearised at `X = 0`, reads (README, "The model")
//!
//! ```text
//! (g~)' = B_g z
//! w'    = a,   a = B_w z + sum_j (s_j q_j + d_j qdot_j)
//! q_j'  = qdot_j
//! qdot_j' = -omega_j^2 q_j - delta_j qdot_j - c_j . a
//! ```
//!
//! with `s_j = omega_j^2 A^-1 b_j` and `d_j = delta_j A^-1 b_j` (the body's acceleration per
//! unit modal displacement and velocity), `c_j = b_j / mu_j`, and the 12 x 12 body block `B`:
//! `e_i x w` in the Poisson rows, `A^-1 (tau(g~) - k w)` in the rate rows of the closed loop,
//! zero there in the open loop (the gyroscopic terms are quadratic). All the stiffness of the
//! model, the modal oscillators and their rank-3 coupling through `A^-1`, is in `L`; the
//! remainder `f(X) - L X` (the Poisson bilinear terms, and the gyroscopic ones in the open
//! loop) is not stiff.
//!
//! **Reading it.** Nothing is derived a second time: [`LinearPart::closed_loop_of`] and
//! [`LinearPart::open_loop_of`] probe the engine. The open loop at `X = 0` with the unit
//! torque `e_m` gives `w' = A^-1 e_m` and `qdot_j' = -c_j . A^-1 e_m`, so `A` and every `c_j`
//! (for any gain, `k = 0` included); the unit body states give the columns of `B` (by symmetric
//! differences `(f(e) - f(-e)) / 2`, exact because every term of the model is at most
//! quadratic); the unit `q_j` gives `w' = s_j` and `qdot_j' = -omega_j^2 - c_j . s_j`, the unit
//! `qdot_j` gives `d_j` and `delta_j`. That is `2N + 27` evaluations, `O(N^2)` work once per
//! simulation. A last pair of evaluations checks the whole structure: `L y` must equal
//! `(f(y) - f(-y)) / 2` for a state `y` with every coordinate set.
//!
//! **Solving with it.** With `h' = h gamma`, `q_j = r_qj + h' qdot_j` and the modal rows give
//! `qdot_j = (r_pj - h' omega_j^2 r_qj - h' c_j . a) / D_j`, `D_j = 1 + h' delta_j + h'^2
//! omega_j^2`. Substituted into the rate rows this leaves `(I + M) a - B_w z = sigma` with
//! `M = h' sum_j (h' s_j + d_j) c_j^T / D_j` and
//! `sigma = sum_j [s_j r_qj + (h' s_j + d_j)(r_pj - h' omega_j^2 r_qj) / D_j]`. With
//! `a = (w - r_w) / h'` (the rate rows) this is `(I + M) w - h' B_w z = h' sigma + (I + M) r_w`,
//! which with the Poisson rows `z_g - h' B_g z = r_g` is one 12 x 12 system in `z` whose entries
//! stay of order one for any `h'` (the acceleration `a`, of order `omega^2`, is never an
//! unknown). It is assembled in `O(N)` and factored once per `h'`
//! ([`ImplicitSolver::prepare`]); every solve is then `O(N)` without allocation
//! ([`ImplicitSolver::solve`]).

// Index loops over the body's axes and rows read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]
use crate::engine::Engine;

/// The number of body coordinates `(g~, w)` at the start of the state.
pub const BODY: usize = 12;
/// Index of `w1` in the state.
const RATE: usize = 9;
/// Unknowns of the condensed body system: `z = (g~, w)`.
const CONDENSED: usize = BODY;

/// One modal coordinate's row and column of `L`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ModeRow {
    /// `omega_j^2`.
    pub omega_squared: f64,
    /// `delta_j = d_j / mu_j`.
    pub damping_rate: f64,
    /// `s_j = omega_j^2 A^-1 b_j`: `w'` per unit `q_j`.
    pub stiffness_load: [f64; 3],
    /// `d_j = delta_j A^-1 b_j`: `w'` per unit `qdot_j`.
    pub damping_load: [f64; 3],
    /// `c_j = b_j / mu_j`.
    pub coupling: [f64; 3],
}

/// The linear part `L` of a model's right-hand side at `X = 0` in the structure of the module
/// documentation.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearPart {
    /// `A^-1` of the formulation (row-major), from the unit torques.
    pub inverse_mass: [[f64; 3]; 3],
    /// The body block `B`, row-major: rows and columns `(g~11 .. g~33, w1 .. w3)`.
    pub body: [[f64; BODY]; BODY],
    /// The modal rows, in state order.
    pub modes: Vec<ModeRow>,
}

/// Which right-hand side of an engine a [`LinearPart`] linearises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Loop {
    Closed,
    Open,
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The inverse of a 3 x 3 matrix, `None` if it is singular.
pub(crate) fn inverse3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cof =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    let adj = [
        [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
        [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
        [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
    ];
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    if !(det.is_finite() && det != 0.0) {
        return None;
    }
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| adj[i][j] / det)
    }))
}

impl LinearPart {
    /// `L` of the engine's closed loop `Phi(X, G(X))`.
    pub fn closed_loop_of(engine: &dyn Engine) -> Result<LinearPart, String> {
        Self::read(engine, Loop::Closed)
    }

    /// `L` of the engine's open loop `Phi(X, 0)` (the torque enters as an explicit term).
    pub fn open_loop_of(engine: &dyn Engine) -> Result<LinearPart, String> {
        Self::read(engine, Loop::Open)
    }

    fn read(engine: &dyn Engine, which: Loop) -> Result<LinearPart, String> {
        let dim = engine.dim();
        if dim < BODY || !(dim - BODY).is_multiple_of(2) {
            return Err(format!("state dimension {dim} is not 12 + 2N"));
        }
        let n = (dim - BODY) / 2;
        let (q0, p0) = (BODY, BODY + n);
        let f = |x: &[f64], out: &mut [f64]| match which {
            Loop::Closed => engine.closed_loop(x, out),
            Loop::Open => engine.rhs(x, &[0.0; 3], out),
        };
        let mut x = vec![0.0; dim];
        let mut out = vec![0.0; dim];
        let mut minus = vec![0.0; dim];

        // A^-1 and A^-1 c_j from unit torques on the open loop at rest.
        let mut a_inv = [[0.0; 3]; 3];
        let mut reach = vec![[0.0; 3]; n];
        for m in 0..3 {
            let mut torque = [0.0; 3];
            torque[m] = 1.0;
            engine.rhs(&x, &torque, &mut out);
            for i in 0..3 {
                a_inv[i][m] = out[RATE + i];
            }
            for (j, r) in reach.iter_mut().enumerate() {
                r[m] = -out[p0 + j];
            }
        }
        let a = inverse3(&a_inv).ok_or("the probed A^-1 is singular")?;
        let mul = |m: &[[f64; 3]; 3], v: &[f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| dot(&m[i], v))
        };

        // The body block by symmetric differences.
        let mut body = [[0.0; BODY]; BODY];
        for c in 0..BODY {
            x[c] = 1.0;
            f(&x, &mut out);
            x[c] = -1.0;
            f(&x, &mut minus);
            x[c] = 0.0;
            for (r, row) in body.iter_mut().enumerate() {
                row[c] = 0.5 * (out[r] - minus[r]);
            }
        }

        let mut modes = Vec::with_capacity(n);
        for (j, r) in reach.iter().enumerate() {
            let coupling = mul(&a, r);
            let rate = |out: &[f64]| [out[RATE], out[RATE + 1], out[RATE + 2]];
            x[q0 + j] = 1.0;
            f(&x, &mut out);
            x[q0 + j] = 0.0;
            let stiffness_load = rate(&out);
            let omega_squared = -out[p0 + j] - dot(&coupling, &stiffness_load);
            x[p0 + j] = 1.0;
            f(&x, &mut out);
            x[p0 + j] = 0.0;
            let damping_load = rate(&out);
            let damping_rate = -out[p0 + j] - dot(&coupling, &damping_load);
            if !(omega_squared.is_finite() && omega_squared > 0.0 && damping_rate.is_finite()) {
                return Err(format!(
                    "modal coordinate {j} has omega^2 = {omega_squared}, delta = {damping_rate}"
                ));
            }
            modes.push(ModeRow {
                omega_squared,
                damping_rate,
                stiffness_load,
                damping_load,
                coupling,
            });
        }
        let part = LinearPart {
            inverse_mass: a_inv,
            body,
            modes,
        };
        part.check(&f, dim)?;
        Ok(part)
    }

    /// `L y == (f(y) - f(-y)) / 2` at a state with every coordinate set (exact for a right-hand
    /// side whose terms are at most quadratic), to a relative 1e-8.
    fn check(&self, f: &dyn Fn(&[f64], &mut [f64]), dim: usize) -> Result<(), String> {
        // Deterministic, incommensurate, every coordinate nonzero; modal coordinates scaled
        // down by their frequency so that no term dominates the others.
        let mut y: Vec<f64> = (0..dim)
            .map(|i| 0.1 * (0.7 + (i as f64 * 0.618_033_988_75).fract()))
            .collect();
        let n = self.modes.len();
        for (j, m) in self.modes.iter().enumerate() {
            y[BODY + j] /= m.omega_squared.sqrt();
        }
        let mut plus = vec![0.0; dim];
        let mut minus = vec![0.0; dim];
        f(&y, &mut plus);
        for v in y.iter_mut() {
            *v = -*v;
        }
        f(&y, &mut minus);
        for v in y.iter_mut() {
            *v = -*v;
        }
        let mut applied = vec![0.0; dim];
        self.apply(&y, &mut applied);
        let scale = plus
            .iter()
            .chain(&minus)
            .fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..dim {
            let symmetric = 0.5 * (plus[i] - minus[i]);
            let agrees = (applied[i] - symmetric).abs() <= 1e-8 * scale;
            if !agrees {
                let what = match i {
                    i if i < BODY => format!("body coordinate {i}"),
                    i if i < BODY + n => format!("q_{}", i - BODY),
                    i => format!("qdot_{}", i - BODY - n),
                };
                return Err(format!(
                    "the model's linear part does not have the modal structure: row {what} \
                     gives {} instead of {symmetric}",
                    applied[i]
                ));
            }
        }
        Ok(())
    }

    /// The state dimension `12 + 2N`.
    pub fn dim(&self) -> usize {
        BODY + 2 * self.modes.len()
    }

    /// The largest modal frequency `omega_max` (0 without modes).
    pub fn omega_max(&self) -> f64 {
        self.modes
            .iter()
            .map(|m| m.omega_squared.sqrt())
            .fold(0.0, f64::max)
    }

    /// The body acceleration `a = B_w z + sum_j (s_j q_j + d_j qdot_j)` of the state `y`.
    fn acceleration(&self, y: &[f64]) -> [f64; 3] {
        let n = self.modes.len();
        let (q, p) = y[BODY..].split_at(n);
        let mut a: [f64; 3] = std::array::from_fn(|i| {
            let row = &self.body[RATE + i];
            (0..BODY).map(|c| row[c] * y[c]).sum()
        });
        for ((m, &qj), &pj) in self.modes.iter().zip(q).zip(p) {
            for i in 0..3 {
                a[i] += m.stiffness_load[i] * qj + m.damping_load[i] * pj;
            }
        }
        a
    }

    /// `out = L y`, `O(N)`.
    pub fn apply(&self, y: &[f64], out: &mut [f64]) {
        let n = self.modes.len();
        let a = self.acceleration(y);
        for r in 0..RATE {
            out[r] = (0..BODY).map(|c| self.body[r][c] * y[c]).sum();
        }
        out[RATE..BODY].copy_from_slice(&a);
        let (q, p) = y[BODY..].split_at(n);
        let (out_q, out_p) = out[BODY..].split_at_mut(n);
        out_q.copy_from_slice(p);
        for (((m, &qj), &pj), o) in self.modes.iter().zip(q).zip(p).zip(out_p) {
            *o = -m.omega_squared * qj - m.damping_rate * pj - dot(&m.coupling, &a);
        }
    }
}

/// The factored `I - h' L` for one `h'`: per mode `1 / D_j`, `I + M`, and the LU factors of
/// the condensed 12 x 12 body system. Created once per integration; [`ImplicitSolver::prepare`]
/// refactors it in `O(N)` when `h'` changes.
#[derive(Clone, Debug)]
pub struct ImplicitSolver {
    h: f64,
    inv_d: Vec<f64>,
    /// `I + M`.
    inertia: [[f64; 3]; 3],
    lu: [[f64; CONDENSED]; CONDENSED],
    pivot: [usize; CONDENSED],
}

impl ImplicitSolver {
    /// A solver for `part`, not yet prepared for any `h'`.
    pub fn new(part: &LinearPart) -> ImplicitSolver {
        ImplicitSolver {
            h: f64::NAN,
            inv_d: vec![0.0; part.modes.len()],
            inertia: [[0.0; 3]; 3],
            lu: [[0.0; CONDENSED]; CONDENSED],
            pivot: [0; CONDENSED],
        }
    }

    /// Factors `I - h L` (`h` is the `h' = h gamma` of the stage); a no-op if it already is.
    /// Returns false if the condensed system is singular.
    pub fn prepare(&mut self, part: &LinearPart, h: f64) -> bool {
        if h == self.h {
            return true;
        }
        self.h = f64::NAN;
        let mut m = [[0.0; 3]; 3];
        for (mode, inv) in part.modes.iter().zip(self.inv_d.iter_mut()) {
            *inv = 1.0 / (1.0 + h * mode.damping_rate + h * h * mode.omega_squared);
            let scale = h * *inv;
            for i in 0..3 {
                let load = h * mode.stiffness_load[i] + mode.damping_load[i];
                for (k, mk) in m[i].iter_mut().enumerate() {
                    *mk += scale * load * mode.coupling[k];
                }
            }
        }
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += 1.0;
        }
        self.inertia = m;
        let k = &mut self.lu;
        for r in 0..BODY {
            for c in 0..BODY {
                k[r][c] = -h * part.body[r][c];
            }
        }
        for r in 0..RATE {
            k[r][r] += 1.0;
        }
        for i in 0..3 {
            for j in 0..3 {
                k[RATE + i][RATE + j] += m[i][j];
            }
        }
        // LU with partial pivoting.
        for col in 0..CONDENSED {
            let best = (col..CONDENSED)
                .max_by(|&a, &b| k[a][col].abs().total_cmp(&k[b][col].abs()))
                .unwrap_or(col);
            if !(k[best][col].abs() > 0.0 && k[best][col].is_finite()) {
                return false;
            }
            k.swap(col, best);
            self.pivot[col] = best;
            for r in col + 1..CONDENSED {
                let factor = k[r][col] / k[col][col];
                k[r][col] = factor;
                for c in col + 1..CONDENSED {
                    k[r][c] -= factor * k[col][c];
                }
            }
        }
        self.h = h;
        true
    }

    /// Solves `(I - h' L) y = r` for the prepared `h'`, `O(N)`.
    pub fn solve(&self, part: &LinearPart, r: &[f64], y: &mut [f64]) {
        let h = self.h;
        let n = part.modes.len();
        let (rq, rp) = r[BODY..].split_at(n);
        let mut sigma = [0.0; 3];
        for (((mode, &inv), &rqj), &rpj) in part.modes.iter().zip(&self.inv_d).zip(rq).zip(rp) {
            let free = (rpj - h * mode.omega_squared * rqj) * inv;
            for i in 0..3 {
                sigma[i] += mode.stiffness_load[i] * rqj
                    + (h * mode.stiffness_load[i] + mode.damping_load[i]) * free;
            }
        }
        let mut u = [0.0; CONDENSED];
        u[..RATE].copy_from_slice(&r[..RATE]);
        let rw = [r[RATE], r[RATE + 1], r[RATE + 2]];
        for i in 0..3 {
            u[RATE + i] = h * sigma[i] + dot(&self.inertia[i], &rw);
        }
        let k = &self.lu;
        // The factorisation swapped whole rows: apply every swap first, then the unit lower
        // and the upper triangle.
        for col in 0..CONDENSED {
            u.swap(col, self.pivot[col]);
        }
        for col in 0..CONDENSED {
            for row in col + 1..CONDENSED {
                u[row] -= k[row][col] * u[col];
            }
        }
        for row in (0..CONDENSED).rev() {
            let mut v = u[row];
            for c in row + 1..CONDENSED {
                v -= k[row][c] * u[c];
            }
            u[row] = v / k[row][row];
        }
        // h' a = w - r_w.
        let ha = [u[RATE] - rw[0], u[RATE + 1] - rw[1], u[RATE + 2] - rw[2]];
        y[..BODY].copy_from_slice(&u);
        let (yq, yp) = y[BODY..].split_at_mut(n);
        for (((((mode, &inv), &rqj), &rpj), yqj), ypj) in part
            .modes
            .iter()
            .zip(&self.inv_d)
            .zip(rq)
            .zip(rp)
            .zip(yq)
            .zip(yp)
        {
            let p = (rpj - h * mode.omega_squared * rqj - dot(&mode.coupling, &ha)) * inv;
            *ypj = p;
            *yqj = rqj + h * p;
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A hand-made linear part: the closed loop's body block (`k = 0.5`, `alpha = 1`, `A = Id`)
    /// and two coupled modes, one stiff.
    pub(crate) fn sample() -> LinearPart {
        let mut body = [[0.0; BODY]; BODY];
        // (g~_i)' = e_i x w, the Poisson rows linearised: g~12' = -w3, g~13' = w2, ...
        for (g, w, s) in [
            (1, 11, -1.0),
            (2, 10, 1.0),
            (3, 11, 1.0),
            (5, 9, -1.0),
            (6, 10, -1.0),
            (7, 9, 1.0),
        ] {
            body[g][w] = s;
        }
        // w' = tau(g~) - k w with tau = (g~23 - g~32, g~31 - g~13, g~12 - g~21).
        for (w, plus, minus) in [(9, 5, 7), (10, 6, 2), (11, 1, 3)] {
            body[w][plus] = 1.0;
            body[w][minus] = -1.0;
            body[w][w] = -0.5;
        }
        let mode = |omega2: f64, delta: f64, b: [f64; 3], mu: f64| ModeRow {
            omega_squared: omega2,
            damping_rate: delta,
            stiffness_load: b.map(|v| v * omega2),
            damping_load: b.map(|v| v * delta),
            coupling: b.map(|v| v / mu),
        };
        LinearPart {
            // A = Id in this sample (the stiffness loads are A^-1 b omega^2 with A^-1 = Id).
            inverse_mass: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            body,
            modes: vec![
                mode(4.0, 0.1, [0.3, 0.0, 0.2], 1.0),
                mode(1e6, 0.0, [0.0, 0.1, 0.05], 0.5),
            ],
        }
    }

    /// The structured solve inverts `I - h L` for every `h`, to rounding.
    #[test]
    fn solve_inverts_the_shifted_operator() {
        let part = sample();
        let dim = part.dim();
        let mut solver = ImplicitSolver::new(&part);
        let r: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.37).sin()).collect();
        for h in [1e-6, 1e-2, 0.3, 10.0] {
            assert!(solver.prepare(&part, h));
            let mut y = vec![0.0; dim];
            solver.solve(&part, &r, &mut y);
            let mut ly = vec![0.0; dim];
            part.apply(&y, &mut ly);
            // Rounding relative to the largest result of the stiff rows (whose terms, of order
            // omega^2 q, cancel to it).
            let scale = 1.0 + ly.iter().fold(0.0f64, |m, v| m.max((h * v).abs()));
            for i in 0..dim {
                let back = y[i] - h * ly[i];
                assert!(
                    (back - r[i]).abs() <= 1e-10 * scale,
                    "h = {h}, row {i}: {back} vs {}",
                    r[i]
                );
            }
        }
    }
}
