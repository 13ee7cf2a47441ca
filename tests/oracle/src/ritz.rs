//! The free-vibration modes of one plate from the Rayleigh–Ritz method on a beam basis.
//!
//! The basis is `psi_(i M2 + j)(x1, x2) = X_i(x1 / l1) Y_j(x2 / l2)`: along `x1` the beam
//! family of the edges `x0`, `x1`, along `x2` that of `y0`, `y1` ([`BeamFunctions`]). With
//! `U = 1/2 ∫ [(w_11 + w_22)^2 - 2 (1 - nu)(w_11 w_22 - w_12^2)] dA` (per unit `rho a^2`) and
//! `T = 1/2 ∫ w^2 dA`, the stiffness and mass matrices of the basis are sums of Kronecker
//! products of one-dimensional integrals, e.g. `∫ psi_a,11 psi_b,22 dA` is `l1 l2 / (l1^2 l2^2)`
//! times `(∫ X_i'' X_k) (∫ Y_j Y_l'')`; each factor is a composite Gauss–Legendre sum
//! ([`crate::beam::beam_rule`]), so the two-dimensional tensor-product quadrature is done in
//! factored form. The pencil `K v = lambda M v` (`lambda = omega^2 / a^2`) is reduced with the
//! Cholesky factor of `M`, itself `L_x (x) L_y`, to one dense symmetric eigenproblem.
//!
//! Each mode `phi_k = sum_j v_jk psi_j`, ascending in `lambda`, is scaled to
//! `∫ phi_k^2 dA = l1 l2 / 4` (the value of the sine modes) and signed so that it is positive
//! at the first of the 16 points of [`sign_points`] where `|phi_k|` is largest. Both rules depend only
//! on the space spanned by the basis, not on how it is scaled or ordered.

use crate::Error;
use crate::beam::{BeamFunctions, beam_rule};
use model_spec::{Edge, Plate};
use nalgebra::{Cholesky, DMatrix, SymmetricEigen};

/// The 16 points, as fractions `(x1 / l1, x2 / l2)`, at which the sign of a mode is fixed:
/// `(frac(j 0.6180339887498949), frac(j 0.7548776662466927))`, `j = 1..=16`.
pub fn sign_points() -> [(f64, f64); 16] {
    std::array::from_fn(|idx| {
        let j = (idx + 1) as f64;
        let frac = |v: f64| v - v.floor();
        (
            frac(j * 0.618_033_988_749_894_9),
            frac(j * 0.754_877_666_246_692_7),
        )
    })
}

/// The number of points of [`sign_points`].
pub const SIGN_POINTS: usize = 16;

/// One-dimensional integrals of a beam family and its derivatives (`' = d/dxi`).
struct AxisIntegrals {
    /// `∫ X_i X_k`.
    m00: DMatrix<f64>,
    /// `∫ X_i' X_k'`.
    m11: DMatrix<f64>,
    /// `∫ X_i'' X_k''`.
    m22: DMatrix<f64>,
    /// `∫ X_i'' X_k`.
    m20: DMatrix<f64>,
    /// `∫ X_i`.
    moment0: Vec<f64>,
    /// `∫ xi X_i`.
    moment1: Vec<f64>,
}

fn axis_integrals(f: &BeamFunctions, nodes: &[f64], weights: &[f64]) -> AxisIntegrals {
    let n = f.len();
    // tables[p][i][q] = X_i^(p)(xi_q).
    let values: Vec<Vec<[f64; 3]>> = (0..n)
        .map(|i| nodes.iter().map(|&x| f.derivatives(i, x)).collect())
        .collect();
    let tables: Vec<Vec<Vec<f64>>> = (0..3)
        .map(|p| {
            values
                .iter()
                .map(|row| row.iter().map(|d| d[p]).collect())
                .collect()
        })
        .collect();
    let gram = |p: usize, r: usize| {
        DMatrix::from_fn(n, n, |i, k| {
            tables[p][i]
                .iter()
                .zip(&tables[r][k])
                .zip(weights)
                .map(|((a, b), w)| w * a * b)
                .sum::<f64>()
        })
    };
    let symmetric = |m: DMatrix<f64>| (&m + m.transpose()) * 0.5;
    let moment = |power: i32| -> Vec<f64> {
        (0..n)
            .map(|i| {
                tables[0][i]
                    .iter()
                    .zip(nodes.iter().zip(weights))
                    .map(|(v, (x, w))| w * x.powi(power) * v)
                    .sum()
            })
            .collect()
    };
    AxisIntegrals {
        m00: symmetric(gram(0, 0)),
        m11: symmetric(gram(1, 1)),
        m22: symmetric(gram(2, 2)),
        m20: gram(2, 0),
        moment0: moment(0),
        moment1: moment(1),
    }
}

/// The Ritz modes of one plate, ascending in frequency.
#[derive(Clone, Debug)]
pub struct RitzModes {
    size: [f64; 2],
    stiffness: f64,
    x: BeamFunctions,
    y: BeamFunctions,
    /// `lambda_k = omega_k^2 / a^2`, ascending.
    lambda: Vec<f64>,
    /// Column `k`: the coefficients of `phi_k` on `psi_(i M2 + j)`, scaled and signed.
    coefficients: DMatrix<f64>,
    /// `∫ phi_k^2 dA` by quadrature.
    mean_square: Vec<f64>,
    /// `(∫ phi_k, ∫ x1 phi_k, ∫ x2 phi_k) dA`.
    moments: Vec<[f64; 3]>,
    /// Points per panel of the one-dimensional rule.
    points_per_panel: usize,
}

impl RitzModes {
    /// Solves the Ritz problem of `plate` on its `modes[0] x modes[1]` beam basis, with
    /// `extra` more Gauss points per panel than [`crate::beam::BEAM_POINTS_PER_PANEL`].
    ///
    /// Any edges are accepted, all simply supported included (then the basis is the sines and
    /// the modes are the exact ones, reordered by frequency), as long as the plate is held
    /// and, unless all edges are simply supported, `poisson_ratio` is given.
    pub fn new(plate: &Plate, extra: usize) -> Result<RitzModes, Error> {
        let invalid = |what: &str| Error::InvalidSpec {
            reason: format!("plate `{}`: {what}", plate.name),
        };
        let nu = match plate.poisson_ratio {
            Some(nu) if nu.is_finite() && nu > -1.0 && nu < 0.5 => nu,
            Some(_) => return Err(invalid("the Poisson ratio must satisfy -1 < nu < 0.5")),
            // nu multiplies a null Lagrangian when every edge is simply supported.
            None if plate.is_simply_supported() => 0.0,
            None => {
                return Err(invalid(
                    "edges that are not all simply supported need a Poisson ratio",
                ));
            }
        };
        if !is_held(&plate.edges) {
            return Err(invalid(
                "the plate is not held (needs a clamped edge or two simply supported ones)",
            ));
        }
        let [m1, m2] = plate.modes.map(|m| m as usize);
        let [l1, l2] = plate.size;
        let e = plate.edges;
        let x = BeamFunctions::new(e[0], e[2], m1);
        let y = BeamFunctions::new(e[1], e[3], m2);
        let points_per_panel = crate::beam::BEAM_POINTS_PER_PANEL + extra;
        let (nodes, weights) = beam_rule(extra);
        let ix = axis_integrals(&x, &nodes, &weights);
        let iy = axis_integrals(&y, &nodes, &weights);
        let n = m1 * m2;
        let mut modes = RitzModes {
            size: plate.size,
            stiffness: plate.stiffness,
            x,
            y,
            lambda: Vec::new(),
            coefficients: DMatrix::zeros(n, n),
            mean_square: Vec::new(),
            moments: Vec::new(),
            points_per_panel,
        };
        if n == 0 {
            return Ok(modes);
        }

        // M = Mx (x) My = (Lx Lx^T) (x) (Ly Ly^T); T = Lx^-1 (x) Ly^-1 takes the pencil to
        // T K T^T u = lambda u, and every Kronecker factor transforms on its own.
        let inverse_factor = |m: &DMatrix<f64>| -> Result<DMatrix<f64>, Error> {
            let l = Cholesky::new(m.clone())
                .ok_or_else(|| invalid("the Ritz mass matrix is not positive definite"))?
                .l();
            l.solve_lower_triangular(&DMatrix::identity(m.nrows(), m.nrows()))
                .ok_or_else(|| invalid("the Ritz mass matrix is singular"))
        };
        let tx = inverse_factor(&ix.m00)?;
        let ty = inverse_factor(&iy.m00)?;
        let congruence = |t: &DMatrix<f64>, a: &DMatrix<f64>| t * a * t.transpose();
        let symmetric = |m: DMatrix<f64>| (&m + m.transpose()) * 0.5;
        let x22 = symmetric(congruence(&tx, &ix.m22));
        let x11 = symmetric(congruence(&tx, &ix.m11));
        let x20 = congruence(&tx, &ix.m20);
        let y22 = symmetric(congruence(&ty, &iy.m22));
        let y11 = symmetric(congruence(&ty, &iy.m11));
        let y20 = congruence(&ty, &iy.m20);

        // d/dx1 = (1/l1) d/dxi; the bilinear form of U:
        // w_11 w_11 + w_22 w_22 + nu (w_11 v_22 + w_22 v_11) + 2 (1 - nu) w_12 v_12.
        let c11 = 1.0 / (l1 * l1 * l1 * l1);
        let c22 = 1.0 / (l2 * l2 * l2 * l2);
        let c12 = 1.0 / (l1 * l1 * l2 * l2);
        let (cn, ct) = (nu * c12, 2.0 * (1.0 - nu) * c12);
        let reduced = DMatrix::from_fn(n, n, |a, b| {
            let (i, j) = (a / m2, a % m2);
            let (k, l) = (b / m2, b % m2);
            let mut v = cn * (x20[(i, k)] * y20[(l, j)] + x20[(k, i)] * y20[(j, l)])
                + ct * x11[(i, k)] * y11[(j, l)];
            if j == l {
                v += c11 * x22[(i, k)];
            }
            if i == k {
                v += c22 * y22[(j, l)];
            }
            v
        });
        let eigen = SymmetricEigen::new(reduced);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));

        let points = sign_points();
        let table = |f: &BeamFunctions, coord: fn(&(f64, f64)) -> f64| -> DMatrix<f64> {
            DMatrix::from_fn(f.len(), SIGN_POINTS, |i, p| {
                f.derivatives(i, coord(&points[p]))[0]
            })
        };
        let xp = table(&modes.x, |p| p.0);
        let yp = table(&modes.y, |p| p.1);
        let area = l1 * l2;
        let tx_t = tx.transpose();
        let mut solved = Vec::with_capacity(n);
        for &idx in &order {
            let u = eigen.eigenvectors.column(idx);
            let u = DMatrix::from_row_slice(m1, m2, u.as_slice());
            // v = T^T u, reshaped: V = Tx^T U Ty.
            let mut v = &tx_t * u * &ty;
            let norm = frobenius_inner(&v, &(&ix.m00 * &v * &iy.m00));
            v *= 0.5 / norm.sqrt();
            // Sign: positive where |phi| is largest among the sign points (first on a tie).
            let values = (xp.transpose() * &v * &yp).diagonal();
            let mut best = 0;
            for p in 1..SIGN_POINTS {
                if values[p].abs() > values[best].abs() {
                    best = p;
                }
            }
            if values[best] < 0.0 {
                v = -v;
            }
            let mass_hat = frobenius_inner(&v, &(&ix.m00 * &v * &iy.m00));
            let mean_square = area * mass_hat;
            // The eigenvalue as the Rayleigh quotient of the mode in the original basis. The
            // dense solver's eigenvalues carry an absolute error of order eps * lambda_max
            // (1e-9 relative on the lowest mode of a 32 x 32 basis); the quotient's error is
            // second order in the eigenvector's and its rounding is relative to lambda_k.
            let stiffness_hat = c11 * frobenius_inner(&v, &(&ix.m22 * &v * &iy.m00))
                + c22 * frobenius_inner(&v, &(&ix.m00 * &v * &iy.m22))
                + 2.0 * cn * frobenius_inner(&v, &(&ix.m20 * &v * &iy.m20))
                + ct * frobenius_inner(&v, &(&ix.m11 * &v * &iy.m11));
            let bilinear = |a: &[f64], b: &[f64]| -> f64 {
                let mut s = 0.0;
                for i in 0..m1 {
                    let mut row = 0.0;
                    for j in 0..m2 {
                        row += v[(i, j)] * b[j];
                    }
                    s += a[i] * row;
                }
                s
            };
            let moments = [
                area * bilinear(&ix.moment0, &iy.moment0),
                area * l1 * bilinear(&ix.moment1, &iy.moment0),
                area * l2 * bilinear(&ix.moment0, &iy.moment1),
            ];
            solved.push((stiffness_hat / mass_hat, v, mean_square, moments));
        }
        // Ascending in the refined eigenvalues (a stable sort: the solver's order stays
        // between modes whose refined values tie).
        solved.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (slot, (lambda, v, mean_square, moments)) in solved.into_iter().enumerate() {
            for i in 0..m1 {
                for j in 0..m2 {
                    modes.coefficients[(i * m2 + j, slot)] = v[(i, j)];
                }
            }
            modes.lambda.push(lambda);
            modes.mean_square.push(mean_square);
            modes.moments.push(moments);
        }
        Ok(modes)
    }

    /// Number of modes `M1 M2`.
    pub fn len(&self) -> usize {
        self.lambda.len()
    }

    /// True for an empty mode grid.
    pub fn is_empty(&self) -> bool {
        self.lambda.is_empty()
    }

    /// `lambda_k = omega_k^2 / a^2`, ascending.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.lambda
    }

    /// The natural frequencies `omega_k = a sqrt(lambda_k)` on a fixed body, ascending.
    pub fn frequencies(&self) -> Vec<f64> {
        self.lambda
            .iter()
            .map(|l| self.stiffness * l.max(0.0).sqrt())
            .collect()
    }

    /// `∫ phi_k^2 dA` (`l1 l2 / 4` up to rounding).
    pub fn mean_square(&self) -> &[f64] {
        &self.mean_square
    }

    /// `(∫ phi_k, ∫ x1 phi_k, ∫ x2 phi_k) dA` over the plate, plate coordinates.
    pub fn moments(&self) -> &[[f64; 3]] {
        &self.moments
    }

    /// The coefficients of `phi_k` on the basis `psi_(i M2 + j)`.
    pub fn coefficients(&self, k: usize) -> &[f64] {
        let n = self.coefficients.nrows();
        &self.coefficients.as_slice()[k * n..(k + 1) * n]
    }

    /// The beam family along `x1` (`axis = 0`) or `x2` (`axis = 1`).
    pub fn basis(&self, axis: usize) -> &BeamFunctions {
        if axis == 0 { &self.x } else { &self.y }
    }

    /// Gauss–Legendre points per panel of the one-dimensional rule.
    pub fn points_per_panel(&self) -> usize {
        self.points_per_panel
    }

    /// `(phi_k, dphi_k/dx1, dphi_k/dx2)` at the plate point `(x1, x2)` (physical coordinates).
    pub fn value(&self, k: usize, x1: f64, x2: f64) -> [f64; 3] {
        let [l1, l2] = self.size;
        let (xi, eta) = (x1 / l1, x2 / l2);
        let ys: Vec<[f64; 3]> = (0..self.y.len())
            .map(|j| self.y.derivatives(j, eta))
            .collect();
        let c = self.coefficients(k);
        let m2 = self.y.len();
        let mut out = [0.0; 3];
        for i in 0..self.x.len() {
            let xd = self.x.derivatives(i, xi);
            for (j, yd) in ys.iter().enumerate() {
                let v = c[i * m2 + j];
                out[0] += v * xd[0] * yd[0];
                out[1] += v * xd[1] * yd[0] / l1;
                out[2] += v * xd[0] * yd[1] / l2;
            }
        }
        out
    }
}

/// `sum_ij a_ij b_ij`.
fn frobenius_inner(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

/// A plate is held when it has a clamped edge or at least two simply supported ones; any
/// other set of edges leaves a rigid motion with zero strain energy.
pub fn is_held(edges: &[Edge; 4]) -> bool {
    let clamped = edges.iter().filter(|e| **e == Edge::Clamped).count();
    let supported = edges
        .iter()
        .filter(|e| **e == Edge::SimplySupported)
        .count();
    clamped > 0 || supported >= 2
}
