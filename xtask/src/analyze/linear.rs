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

pub use dynamics::spectrum::{LinearMode, LinearModel};
pub use dynamics::study::{Complex64, eigenvalues};
use nalgebra::{DMatrix, DVector};
use oracle::{Evaluator, PlateConstants};

pub use dynamics::spectrum::attitude_spring;

/// The linearisation of the oracle's constants: `A`, `k`, `P` and per mode `kappa/mu`,
/// `d/mu`, `mu`, `b`.
pub fn linear_model(c: &PlateConstants, k: f64, alpha: [f64; 3]) -> LinearModel {
    let modes = (0..c.modal_count())
        .map(|i| LinearMode {
            omega_squared: c.kappa[i] / c.mu[i],
            damping_rate: c.damping[i] / c.mu[i],
            mass: c.mu[i],
            coupling: c.b[i],
        })
        .collect();
    LinearModel {
        mass: c.a_matrix,
        gain: k,
        spring: attitude_spring(alpha),
        modes,
    }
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
