//! The engine-agnostic face of a model: whatever evaluates the model's equations (README, "The model") (the
//! interpreting oracle, or a generated module compiled into a runner) implements [`Engine`],
//! and every task ([`crate::trajectory::simulate`], the runner's `eval`) is written against it.
//!
//! State order is the README's: `X = (g~11..g~33, w1..w3, q_1..q_N, qdot_1..qdot_N)`.

/// One model in one formulation with fixed feedback gains.
///
/// The methods take slices so that one trait fits every state dimension. A slice of the wrong
/// length is a caller's bug, not a panic: implementations fill `out` with NaN (and return
/// NaN), which the integrator reports as a non-finite state. Callers check [`Engine::dim`]
/// before they start.
pub trait Engine {
    /// The state dimension `12 + 2 N`.
    fn dim(&self) -> usize;
    /// Open-loop right-hand side `Phi(X, f)` into `out`.
    fn rhs(&self, x: &[f64], f: &[f64; 3], out: &mut [f64]);
    /// The feedback `G(X) = -k w + w x K + tau`.
    fn control(&self, x: &[f64]) -> [f64; 3];
    /// Closed loop `Phi(X, G(X))` into `out`.
    fn closed_loop(&self, x: &[f64], out: &mut [f64]);
    /// The Lyapunov functional `V(X)`.
    fn lyapunov(&self, x: &[f64]) -> f64;
}

/// Euclidean norm `||X||`, the quantity of the paper's Fig. 2.
pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// `max_ij |(G G^T - Id)_ij|` with `G = g~ + Id`, `g~` row-major in `x[0..9]`: how far the
/// attitude has drifted off SO(3). The Poisson equations keep it at zero; numerically it
/// measures the integration error. NaN if `x` is shorter than 9.
pub fn orthogonality_error(x: &[f64]) -> f64 {
    if x.len() < 9 {
        return f64::NAN;
    }
    let g = |i: usize, j: usize| x[3 * i + j] + if i == j { 1.0 } else { 0.0 };
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in i..3 {
            let dot: f64 = (0..3).map(|m| g(i, m) * g(j, m)).sum();
            let defect = dot - if i == j { 1.0 } else { 0.0 };
            // NaN must not vanish in max(): propagate it explicitly.
            if defect.is_nan() {
                return f64::NAN;
            }
            worst = worst.max(defect.abs());
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthogonal() {
        // g1 = e1, g2 = e3, g3 = -e2 (the paper's X(0)) minus the identity.
        let x = [0.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, -1.0, -1.0];
        assert_eq!(orthogonality_error(&x), 0.0);
        let mut y = x;
        y[0] = 1e-3;
        assert!((orthogonality_error(&y) - (2e-3 + 1e-6)).abs() < 1e-15);
        assert!(orthogonality_error(&[0.0; 4]).is_nan());
    }

    #[test]
    fn euclidean_norm() {
        assert_eq!(norm(&[3.0, 4.0]), 5.0);
    }
}
