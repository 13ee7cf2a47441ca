//! The exact planar frequency equation of a free hub with one cantilevered beam (README,
//! "Euler–Bernoulli beams", the exact check), and its roots.
//!
//! A hub of inertia `I_h` turns about e3; a beam along e1 with its root at `r e1` bends along
//! e2 and carries a tip body (mass `m_t`, rotary inertia `j_t`). With `lambda = beta l`,
//! `eta = I_h / (m' l^3)`, `p = r / l`, `m = m_t / (m' l)`, `j = j_t / (m' l^3)`,
//! `s, c, S, C = sin, cos, sinh, cosh (lambda)`, `A = sC - cS`, `B = sC + cS`, `P = sS`,
//! `Q = cC`, the system frequencies `omega = lambda^2 sqrt(EI / (m' l^4))` are the roots of
//!
//! `A + 2 p lambda P + p^2 lambda^2 B + m (2 lambda P + 2 p lambda^2 B + 2 p^2 lambda^3 Q)`
//! `+ j (2 lambda^3 Q - 2 p lambda^4 A - 2 p^2 lambda^5 P) - m j (lambda^4 A + 2 p lambda^5 P + p^2 lambda^6 B)`
//! `+ eta [lambda^3 (1 + Q) - m lambda^4 A - j lambda^6 B - m j lambda^7 (Q - 1)] = 0`.
//!
//! It is evaluated divided by `cosh lambda` (then `A/C = s - c tanh`, `P/C = s tanh`, ...):
//! bounded by a polynomial, no overflow and no cancellation of exponentials, so the roots
//! bisect to full precision at any `lambda`. `eta = infinity` keeps only the bracket of `eta`
//! (the hub held still: the clamped beam of [`crate::cantilever`]).

use crate::cantilever::grid_roots;

/// The dimensionless parameters of the hub-beam system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HubBeam {
    /// `I_h / (m' l^3)`; `f64::INFINITY` is a hub that does not turn.
    pub eta: f64,
    /// `r / l`, the root's distance from the hub axis over the length.
    pub p: f64,
    /// `m_t / (m' l)`.
    pub m: f64,
    /// `j_t / (m' l^3)`.
    pub j: f64,
}

impl HubBeam {
    /// No tip body.
    pub fn bare(eta: f64, p: f64) -> HubBeam {
        HubBeam {
            eta,
            p,
            m: 0.0,
            j: 0.0,
        }
    }

    /// The left-hand side of the frequency equation divided by `cosh lambda`.
    pub fn determinant(&self, lambda: f64) -> f64 {
        let HubBeam { eta, p, m, j } = *self;
        let (s, c) = lambda.sin_cos();
        let sech = 1.0 / lambda.cosh();
        let tanh = lambda.tanh();
        // A, B, P, Q, 1 + Q, Q - 1, all over C.
        let a = s - c * tanh;
        let b = s + c * tanh;
        let pp = s * tanh;
        let q = c;
        let q_plus = sech + c;
        let q_minus = c - sech;
        let l = lambda;
        let l2 = l * l;
        let l3 = l2 * l;
        let l4 = l3 * l;
        let l5 = l4 * l;
        let l6 = l5 * l;
        let l7 = l6 * l;
        let hub = l3 * q_plus - m * l4 * a - j * l6 * b - m * j * l7 * q_minus;
        if eta.is_infinite() {
            return hub;
        }
        a + 2.0 * p * l * pp
            + p * p * l2 * b
            + m * (2.0 * l * pp + 2.0 * p * l2 * b + 2.0 * p * p * l3 * q)
            + j * (2.0 * l3 * q - 2.0 * p * l4 * a - 2.0 * p * p * l5 * pp)
            - m * j * (l4 * a + 2.0 * p * l5 * pp + p * p * l6 * b)
            + eta * hub
    }

    /// The first `count` positive roots `lambda`, ascending, bisected to adjacent
    /// floating-point numbers.
    ///
    /// The left-hand side vanishes like `lambda^3` at 0 (the rigid rotation of the free
    /// system); the grid starts just above it, with a step far below the roots' spacing
    /// (about `pi`).
    ///
    /// # Panics
    /// On non-finite parameters other than `eta = infinity`.
    pub fn roots(&self, count: usize) -> Vec<f64> {
        grid_roots(|x| self.determinant(x), 1e-2, 0.005, count)
    }

    /// `omega = lambda^2 sqrt(EI / (m' l^4))` of each of the first `count` roots.
    pub fn frequencies(
        &self,
        count: usize,
        stiffness: f64,
        mass_per_length: f64,
        length: f64,
    ) -> Vec<f64> {
        let scale = (stiffness / (mass_per_length * length.powi(4))).sqrt();
        self.roots(count)
            .into_iter()
            .map(|l| l * l * scale)
            .collect()
    }
}
