//! Eigenfunctions of the Euler–Bernoulli beam on `[0, 1]`: the one-dimensional factors of the
//! Ritz basis of a plate whose edges are not all simply supported.
//!
//! A family is fixed by the conditions at the two ends (`left` at `xi = 0`, `right` at
//! `xi = 1`): clamped (`X = X' = 0`), simply supported (`X = X'' = 0`) or free
//! (`X'' = X''' = 0`). Its members are, ascending: the rigid motions the ends allow (`1` and
//! `2 xi - 1` for free-free, the rotation about the supported end for supported-free), then
//! the elastic modes `X'''' = beta^4 X`.
//!
//! Nothing here is a tabulated closed form. Every elastic mode is written as
//! `A cos(beta xi) + B sin(beta xi) + C e^(-beta xi) + D e^(-beta (1 - xi))`, a basis that
//! stays well conditioned for any `beta` (the textbook `cosh - s sinh` loses every digit by
//! `beta ~ 40`). The four boundary conditions are a 4x4 matrix in `(A, B, C, D)`, each row
//! divided by `beta^n` for the derivative order `n`; its determinant is bounded and vanishes
//! exactly at the eigenvalues, which are bracketed on a grid and bisected to rounding. The
//! coefficients are the null vector of the matrix at the root (SVD). Both-ends simply
//! supported is the exact `sin(i pi xi)`. Every function is scaled to `∫_0^1 X^2 = 1` by the
//! quadrature of [`beam_rule`].

use crate::quadrature::GaussLegendre;
use model_spec::Edge;
use nalgebra::{Matrix4, Vector4};
use std::f64::consts::PI;

/// Panels of the composite rule on `[0, 1]` used for every beam integral.
pub const BEAM_PANELS: usize = 16;

/// Gauss–Legendre points per panel of [`beam_rule`] (before any extra points).
///
/// The worst integrand is a product of two second derivatives at `beta ~ 33 pi`, an
/// oscillation of about 210 rad over `[0, 1]` plus boundary layers `e^(-2 beta xi)`: about
/// 6.6 rad and one e-fold per 0.15 of the reference interval of a panel, far inside what 20
/// points integrate to rounding.
pub const BEAM_POINTS_PER_PANEL: usize = 20;

/// One member of a beam family, before scaling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BeamShape {
    /// `amplitude sin(beta xi)` with `beta = i pi` (both ends simply supported).
    Sine {
        /// The wave number `i pi`.
        beta: f64,
        /// The factor in front.
        amplitude: f64,
    },
    /// A rigid motion `c0 + c1 xi`.
    Rigid {
        /// Value at `xi = 0`.
        c0: f64,
        /// Slope.
        c1: f64,
    },
    /// `A cos(beta xi) + B sin(beta xi) + C e^(-beta xi) + D e^(-beta (1 - xi))`.
    Elastic {
        /// The root `beta` of the frequency equation.
        beta: f64,
        /// `(A, B, C, D)`.
        coefficients: [f64; 4],
    },
}

impl BeamShape {
    /// `beta` of the member (0 for a rigid motion).
    pub fn beta(&self) -> f64 {
        match *self {
            BeamShape::Sine { beta, .. } | BeamShape::Elastic { beta, .. } => beta,
            BeamShape::Rigid { .. } => 0.0,
        }
    }

    /// `(X, X', X'')` at `xi`.
    pub fn derivatives(&self, xi: f64) -> [f64; 3] {
        match *self {
            BeamShape::Sine { beta, amplitude } => {
                let (s, c) = (beta * xi).sin_cos();
                let (s, c) = (amplitude * s, amplitude * c);
                [s, beta * c, -beta * beta * s]
            }
            BeamShape::Rigid { c0, c1 } => [c0 + c1 * xi, c1, 0.0],
            BeamShape::Elastic { beta, coefficients } => {
                let [a, b, c, d] = coefficients;
                let (s, co) = (beta * xi).sin_cos();
                let e0 = (-beta * xi).exp();
                let e1 = (-beta * (1.0 - xi)).exp();
                [
                    a * co + b * s + c * e0 + d * e1,
                    beta * (-a * s + b * co - c * e0 + d * e1),
                    beta * beta * (-a * co - b * s + c * e0 + d * e1),
                ]
            }
        }
    }
}

/// The derivative orders an end condition sets to zero.
fn conditions(edge: Edge) -> [usize; 2] {
    match edge {
        Edge::Clamped => [0, 1],
        Edge::SimplySupported => [0, 2],
        Edge::Free => [2, 3],
    }
}

/// `(cos(theta + n pi / 2), sin(theta + n pi / 2))` from `(cos theta, sin theta)`, exactly.
fn quarter_turns(c: f64, s: f64, n: usize) -> (f64, f64) {
    match n % 4 {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// The boundary-condition matrix of the elastic form at `beta`, rows scaled by `beta^-n`.
fn condition_matrix(left: Edge, right: Edge, beta: f64) -> Matrix4<f64> {
    let decay = (-beta).exp();
    let (s, c) = beta.sin_cos();
    let mut m = Matrix4::zeros();
    for (row, n) in conditions(left).into_iter().enumerate() {
        let (cn, sn) = quarter_turns(1.0, 0.0, n);
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        m.set_row(row, &Vector4::new(cn, sn, sign, decay).transpose());
    }
    for (row, n) in conditions(right).into_iter().enumerate() {
        let (cn, sn) = quarter_turns(c, s, n);
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        m.set_row(
            2 + row,
            &Vector4::new(cn, sn, sign * decay, 1.0).transpose(),
        );
    }
    m
}

/// The frequency determinant of a family: zero exactly at its elastic `beta`.
pub fn frequency_determinant(left: Edge, right: Edge, beta: f64) -> f64 {
    condition_matrix(left, right, beta).determinant()
}

/// Number of rigid motions the ends allow (the zero eigenvalues of the family).
pub fn rigid_count(left: Edge, right: Edge) -> usize {
    match (left, right) {
        (Edge::Free, Edge::Free) => 2,
        (Edge::Free, Edge::SimplySupported) | (Edge::SimplySupported, Edge::Free) => 1,
        _ => 0,
    }
}

/// The ends in the family's canonical order (clamped before supported before free, as in
/// `C-F`, `C-S`, `S-F`), and whether `(left, right)` is the mirror image of it.
fn canonical(left: Edge, right: Edge) -> (Edge, Edge, bool) {
    if left <= right {
        (left, right, false)
    } else {
        (right, left, true)
    }
}

/// The first `count` elastic roots of the family, ascending (not for simply supported at
/// both ends, which is `i pi`). A family and its mirror image have the same roots.
pub fn elastic_roots(left: Edge, right: Edge, count: usize) -> Vec<f64> {
    let (left, right, _) = canonical(left, right);
    let f = |beta: f64| frequency_determinant(left, right, beta);
    // No family has an elastic root below 1.8 (clamped-free: 1.875); consecutive roots are
    // more than 2.5 apart, so a step of 0.1 sees every sign change once.
    let step = 0.1;
    let mut roots = Vec::with_capacity(count);
    let mut lo = 0.5;
    let mut f_lo = f(lo);
    while roots.len() < count {
        let hi = lo + step;
        let f_hi = f(hi);
        if f_hi == 0.0 {
            roots.push(hi);
            lo = hi + 0.5 * step;
            f_lo = f(lo);
            continue;
        }
        if f_lo.signum() != f_hi.signum() {
            roots.push(bisect(&f, lo, hi, f_lo));
        }
        lo = hi;
        f_lo = f_hi;
    }
    roots
}

/// Bisection of a sign change on `[lo, hi]` down to adjacent floating-point numbers.
fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        let f_mid = f(mid);
        if f_mid == 0.0 {
            return mid;
        }
        if f_mid.signum() == f_lo.signum() {
            lo = mid;
            f_lo = f_mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `(A, B, C, D)` of the elastic mode at the root `beta`: the right singular vector of the
/// smallest singular value of the condition matrix, unit length.
fn null_vector(left: Edge, right: Edge, beta: f64) -> [f64; 4] {
    let m = condition_matrix(left, right, beta);
    let svd = m.svd(false, true);
    let v_t = svd.v_t.expect("requested V^T");
    let (k, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (i, &s)| {
                    if s < best.1 { (i, s) } else { best }
                },
            );
    let row = v_t.row(k);
    [row[0], row[1], row[2], row[3]]
}

/// The composite rule on `[0, 1]` of the beam integrals: [`BEAM_PANELS`] equal panels of
/// `BEAM_POINTS_PER_PANEL + extra` points each, nodes ascending.
pub fn beam_rule(extra: usize) -> (Vec<f64>, Vec<f64>) {
    GaussLegendre::new(BEAM_POINTS_PER_PANEL + extra).on_panels(0.0, 1.0, BEAM_PANELS)
}

/// The first `count` members of the beam family with ends `left`, `right`, each scaled to
/// `∫_0^1 X^2 = 1`. The families `F-C`, `S-C`, `F-S` are the canonical `C-F`, `C-S`, `S-F`
/// evaluated at `1 - xi`.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamFunctions {
    left: Edge,
    right: Edge,
    /// Whether the shapes are those of the canonical family, to be read at `1 - xi`.
    mirrored: bool,
    shapes: Vec<BeamShape>,
}

impl BeamFunctions {
    /// The family of the ends `left` (`xi = 0`) and `right` (`xi = 1`), first `count` members.
    pub fn new(left: Edge, right: Edge, count: usize) -> BeamFunctions {
        let (ends, (left, right, mirrored)) = ((left, right), canonical(left, right));
        let raw: Vec<BeamShape> = if left == Edge::SimplySupported && right == Edge::SimplySupported
        {
            (1..=count)
                .map(|i| BeamShape::Sine {
                    beta: i as f64 * PI,
                    amplitude: 1.0,
                })
                .collect()
        } else {
            let rigid: Vec<BeamShape> = match (left, right) {
                (Edge::Free, Edge::Free) => vec![
                    BeamShape::Rigid { c0: 1.0, c1: 0.0 },
                    BeamShape::Rigid { c0: -1.0, c1: 2.0 },
                ],
                (Edge::SimplySupported, Edge::Free) => vec![BeamShape::Rigid { c0: 0.0, c1: 1.0 }],
                _ => Vec::new(),
            };
            let elastic = count.saturating_sub(rigid.len());
            rigid
                .into_iter()
                .take(count)
                .chain(elastic_roots(left, right, elastic).into_iter().map(|beta| {
                    BeamShape::Elastic {
                        beta,
                        coefficients: null_vector(left, right, beta),
                    }
                }))
                .collect()
        };
        let (nodes, weights) = beam_rule(0);
        let shapes = raw
            .into_iter()
            .map(|shape| {
                let norm2: f64 = nodes
                    .iter()
                    .zip(&weights)
                    .map(|(&x, &w)| {
                        let v = shape.derivatives(x)[0];
                        w * v * v
                    })
                    .sum();
                scale(shape, 1.0 / norm2.sqrt())
            })
            .collect();
        BeamFunctions {
            left: ends.0,
            right: ends.1,
            mirrored,
            shapes,
        }
    }

    /// The end conditions `(left, right)`.
    pub fn ends(&self) -> (Edge, Edge) {
        (self.left, self.right)
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The members, ascending (of the canonical family: see [`BeamFunctions::is_mirrored`]).
    pub fn shapes(&self) -> &[BeamShape] {
        &self.shapes
    }

    /// `beta_i` of every member (0 for rigid motions); `beta^4` is the eigenvalue.
    pub fn betas(&self) -> Vec<f64> {
        self.shapes.iter().map(BeamShape::beta).collect()
    }

    /// The members of the canonical family, ascending (read at `1 - xi` when
    /// [`BeamFunctions::is_mirrored`]).
    pub fn is_mirrored(&self) -> bool {
        self.mirrored
    }

    /// `(X_i, X_i', X_i'')` at `xi` (derivatives with respect to `xi`).
    pub fn derivatives(&self, i: usize, xi: f64) -> [f64; 3] {
        if self.mirrored {
            let [v, d1, d2] = self.shapes[i].derivatives(1.0 - xi);
            [v, -d1, d2]
        } else {
            self.shapes[i].derivatives(xi)
        }
    }
}

fn scale(shape: BeamShape, factor: f64) -> BeamShape {
    match shape {
        BeamShape::Sine { beta, amplitude } => BeamShape::Sine {
            beta,
            amplitude: amplitude * factor,
        },
        BeamShape::Rigid { c0, c1 } => BeamShape::Rigid {
            c0: c0 * factor,
            c1: c1 * factor,
        },
        BeamShape::Elastic { beta, coefficients } => BeamShape::Elastic {
            beta,
            coefficients: coefficients.map(|c| c * factor),
        },
    }
}
