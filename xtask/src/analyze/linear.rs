//! The linearisation of the closed loop at the equilibrium `X = 0`, in two charts.
//!
//! **Reduced (attitude manifold), `6 + 2N` states `y = (theta, w, q, qdot)`.** Near `G = Id`
//! write `G = g~ + Id = exp([theta]x) ≈ Id + [theta]x`, so to first order row `i` of `g~` is
//! `g~_i = e_i x theta` (`g~12 = -theta3, g~13 = theta2, g~21 = theta3, g~23 = -theta1,
//! g~31 = -theta2, g~32 = theta1`, diagonal 0). The Poisson equations
//! `d/dt g~_i = -w x (g~_i + e_i) ≈ -w x e_i = e_i x w` then read `e_i x theta_dot = e_i x w`
//! for all `i`, i.e. `theta_dot = w`. The attitude torque becomes
//! `tau = -P theta`, `P = diag(alpha2 + alpha3, alpha1 + alpha3, alpha1 + alpha2)`, a restoring
//! spring. The gyroscopic terms cancel exactly in closed loop, so with `B = [b_1 .. b_N]`,
//! `Omega = diag(kappa_k / mu_k)`, `Delta = diag(d_k / mu_k)` (structural damping),
//! `M = diag(mu_k)`:
//!
//! ```text
//! theta_dot = w
//! wdot      = A^-1 (-P theta - k w + B Omega q + B Delta qdot)
//! q_dot     = qdot
//! qddot     = -Omega q - Delta qdot - M^-1 B^T wdot
//! ```
//!
//! with `A = L` (paper) or `A = S` (consistent), all from the oracle's quadrature constants.
//!
//! **Full, `12 + 2N` states.** The Jacobian of the oracle's closed loop at `X = 0` by central
//! differences. The closed loop is a quadratic polynomial in `X` (bilinear Poisson terms, the
//! rest linear once `w x K` cancels), so central differences are exact up to rounding for
//! any step. The skew part of `g~` together with `(w, q, qdot)` is an invariant subspace on
//! which the full Jacobian is the reduced one; on the quotient (the 6 symmetric directions of
//! `g~`, which leave SO(3)) it is zero, because `d/dt g~` is always skew at first order. So the
//! full spectrum is the reduced one plus six meaningless zeros.

pub use dynamics::study::{Complex64, eigenvalues};
use nalgebra::{DMatrix, DVector, Matrix3};
use oracle::{Evaluator, PlateConstants};

/// The reduced Jacobian (`6 + 2N` square), state order `(theta, w, q, qdot)`.
pub fn reduced_jacobian(c: &PlateConstants, k: f64, alpha: [f64; 3]) -> DMatrix<f64> {
    let n = c.modal_count();
    let dim = 6 + 2 * n;
    let a = Matrix3::from_fn(|i, j| c.a_matrix[i][j]);
    // A is positive definite (the oracle checked it), so the inverse exists.
    let a_inv = a.try_inverse().unwrap_or_else(Matrix3::zeros);
    let p = Matrix3::from_diagonal(&nalgebra::Vector3::new(
        alpha[1] + alpha[2],
        alpha[0] + alpha[2],
        alpha[0] + alpha[1],
    ));
    let omega: Vec<f64> = c.kappa.iter().zip(&c.mu).map(|(k, m)| k / m).collect();
    let mut j = DMatrix::zeros(dim, dim);
    // theta_dot = w
    for i in 0..3 {
        j[(i, 3 + i)] = 1.0;
    }
    // wdot rows: A^-1 (-P theta - k w + B Omega q)
    let wdot_theta = -a_inv * p;
    let wdot_w = -a_inv * k;
    // d_k / mu_k, the damping rate of each mode.
    let damping: Vec<f64> = c.damping.iter().zip(&c.mu).map(|(d, m)| d / m).collect();
    let mut wdot_q = DMatrix::zeros(3, n);
    let mut wdot_qdot = DMatrix::zeros(3, n);
    for (kk, b) in c.b.iter().enumerate() {
        let ab = a_inv * nalgebra::Vector3::from(*b);
        wdot_q.set_column(kk, &(ab * omega[kk]));
        wdot_qdot.set_column(kk, &(ab * damping[kk]));
    }
    for r in 0..3 {
        for s in 0..3 {
            j[(3 + r, s)] = wdot_theta[(r, s)];
            j[(3 + r, 3 + s)] = wdot_w[(r, s)];
        }
        for kk in 0..n {
            j[(3 + r, 6 + kk)] = wdot_q[(r, kk)];
            j[(3 + r, 6 + n + kk)] = wdot_qdot[(r, kk)];
        }
    }
    // q_dot = qdot
    for kk in 0..n {
        j[(6 + kk, 6 + n + kk)] = 1.0;
    }
    // qddot_k = -Omega_k q_k - (d_k / mu_k) qdot_k - (b_k . wdot) / mu_k, wdot taken row by
    // row from above.
    for (kk, b) in c.b.iter().enumerate() {
        let row = 6 + n + kk;
        for col in 0..dim {
            let dot: f64 = (0..3).map(|r| b[r] * j[(3 + r, col)]).sum();
            j[(row, col)] = -dot / c.mu[kk];
        }
        j[(row, 6 + kk)] -= omega[kk];
        j[(row, 6 + n + kk)] -= damping[kk];
    }
    j
}

/// The full Jacobian (`12 + 2N` square) of the oracle's closed loop at `X = 0`, by central
/// differences with step `h` (exact up to rounding: the closed loop is quadratic).
pub fn full_jacobian(evaluator: &Evaluator, h: f64) -> Result<DMatrix<f64>, oracle::Error> {
    let dim = evaluator.dim();
    let mut j = DMatrix::zeros(dim, dim);
    let mut x = vec![0.0; dim];
    for col in 0..dim {
        x[col] = h;
        let plus = evaluator.closed_loop(&x)?;
        x[col] = -h;
        let minus = evaluator.closed_loop(&x)?;
        x[col] = 0.0;
        for row in 0..dim {
            j[(row, col)] = (plus[row] - minus[row]) / (2.0 * h);
        }
    }
    Ok(j)
}

/// An eigenvector of `m` for the eigenvalue `lambda`, by two steps of inverse iteration with a
/// slightly shifted `lambda` (the shift keeps the factorisation regular). Normalised to unit
/// length.
pub fn eigenvector(m: &DMatrix<f64>, lambda: Complex64) -> DVector<Complex64> {
    let dim = m.nrows();
    let scale = m.amax().max(1.0);
    let shift = lambda + Complex64::new(1e-10 * scale, 1e-10 * scale);
    let shifted = DMatrix::from_fn(dim, dim, |i, j| {
        Complex64::new(m[(i, j)], 0.0)
            - if i == j {
                shift
            } else {
                Complex64::new(0.0, 0.0)
            }
    });
    let lu = shifted.lu();
    // A start vector with no special structure, so that it has a component along every
    // eigenvector.
    let mut v = DVector::from_fn(dim, |i, _| Complex64::new(1.0 + 0.37 * i as f64, 0.11));
    for _ in 0..3 {
        match lu.solve(&v) {
            Some(next) => {
                let norm = next.norm();
                if norm == 0.0 || !norm.is_finite() {
                    break;
                }
                v = next.unscale(norm);
            }
            None => break,
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_rotation_generator() {
        // [[0, -1], [1, 0]] has eigenvalues ±i.
        let m = DMatrix::from_row_slice(2, 2, &[0.0, -1.0, 1.0, 0.0]);
        let mut ev = eigenvalues(&m);
        ev.sort_by(|a, b| a.im.total_cmp(&b.im));
        assert!((ev[0] - Complex64::new(0.0, -1.0)).norm() < 1e-12);
        assert!((ev[1] - Complex64::new(0.0, 1.0)).norm() < 1e-12);
        let v = eigenvector(&m, ev[1]);
        let residual = DMatrix::from_fn(2, 2, |i, j| Complex64::new(m[(i, j)], 0.0)) * &v
            - v.scale(1.0).map(|z| z * ev[1]);
        assert!(residual.norm() < 1e-6);
    }
}
