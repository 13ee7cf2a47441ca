//! Bending modes of a cantilevered Euler–Bernoulli beam, clamped at `s = 0`, free at `s = l`
//! or carrying a rigid tip body there: the modes of a spacecraft boom (README, "Euler–Bernoulli
//! beams"), computed here from the differential equation, not taken from the generator.
//!
//! In the dimensionless coordinate `xi = s / l` and with `x = lambda xi` a mode is
//! `phi = cosh x - cos x - sigma (sinh x - sin x)` (coefficient of `cosh - cos` exactly 1).
//! The tip conditions `EI phi''(l) = omega^2 j_t phi'(l)`, `EI phi'''(l) = -omega^2 m_t phi(l)`
//! with `omega^2 = EI beta^4 / m'`, `beta = lambda / l`, read, with `m = m_t / (m' l)`,
//! `j = j_t / (m' l^3)` and `s, c, S, C = sin, cos, sinh, cosh (lambda)`:
//!
//! - row 1 (moment):  `(C + c - lambda^3 j (S + s)) - sigma (S + s - lambda^3 j (C - c)) = 0`,
//! - row 2 (shear):   `(S - s + lambda m (C - c)) - sigma (C + c + lambda m (S - s)) = 0`.
//!
//! Their determinant, expanded with `C^2 - S^2 = 1` (so that nothing cancels), is
//! `2 [1 + cC - lambda m (sC - cS) - lambda^3 j (sC + cS) - lambda^4 m j (cC - 1)]`; without a
//! tip body it is `2 (1 + cos lambda cosh lambda)`. [`tip_determinant`] returns the bracket
//! divided by `C`, which is bounded by a polynomial for every `lambda`, and [`roots`] brackets
//! its sign changes on a fine grid and bisects them to adjacent floating-point numbers.
//!
//! `cosh x - sigma sinh x` loses every digit for large `lambda` (`sigma -> 1`); the modes are
//! evaluated as `((1 - sigma) e^x + (1 + sigma) e^-x) / 2` with `tau = (1 - sigma) e^lambda`
//! computed from the row's closed form without cancellation, so
//! `phi = (tau e^(x - lambda) + (1 + sigma) e^-x) / 2 - cos x + sigma sin x` stays accurate to
//! `lambda ~ 200` (64 modes) and beyond.

/// The scaled frequency determinant of a cantilever with a tip body:
/// `[1 + cC - lambda m A - lambda^3 j B - lambda^4 m j (cC - 1)] / C`, `A = sC - cS`,
/// `B = sC + cS`. Zero exactly at the roots `lambda` of the tip conditions; `m = j = 0` gives
/// `(1 + cos lambda cosh lambda) / cosh lambda`.
pub fn tip_determinant(lambda: f64, m: f64, j: f64) -> f64 {
    let (s, c) = lambda.sin_cos();
    // 1/cosh and tanh stay finite for any lambda; cosh itself overflows past ~710.
    let sech = 1.0 / lambda.cosh();
    let tanh = lambda.tanh();
    let a = s - c * tanh;
    let b = s + c * tanh;
    let l3 = lambda * lambda * lambda;
    sech + c - lambda * m * a - l3 * j * b - l3 * lambda * m * j * (c - sech)
}

/// Bisection of a sign change of `f` on `[lo, hi]` (`f_lo = f(lo)`) down to adjacent
/// floating-point numbers.
pub(crate) fn bisect(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, mut f_lo: f64) -> f64 {
    for _ in 0..2000 {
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

/// The first `count` positive roots of `f`, ascending, by sign changes on the grid
/// `start + i step` and bisection. The caller picks `step` below half the smallest gap
/// between roots.
///
/// # Panics
/// If `f` turns non-finite (NaN parameters) or the roots run out before `count` were found
/// below `4 count + 100` (consecutive roots of every equation here are about `pi` apart),
/// instead of searching forever.
pub(crate) fn grid_roots(f: impl Fn(f64) -> f64, start: f64, step: f64, count: usize) -> Vec<f64> {
    let limit = start + 4.0 * count as f64 + 100.0;
    let mut roots = Vec::with_capacity(count);
    let mut i = 0usize;
    let mut lo = start;
    let mut f_lo = f(lo);
    while roots.len() < count {
        i += 1;
        // Grid points by multiplication, not accumulation: no drift over 20000 steps.
        let hi = start + step * i as f64;
        let f_hi = f(hi);
        assert!(
            f_hi.is_finite() && hi < limit,
            "root search failed at {hi} after {} of {count} roots (non-finite parameters?)",
            roots.len()
        );
        if f_lo == 0.0 {
            roots.push(lo);
        } else if f_hi != 0.0 && f_lo.signum() != f_hi.signum() {
            roots.push(bisect(&f, lo, hi, f_lo));
        }
        lo = hi;
        f_lo = f_hi;
    }
    roots
}

/// Grid step of the root search in `lambda`. Consecutive cantilever roots are about `pi` apart
/// (asymptotically exactly), and a tip body only moves each root within its interval, so a
/// step of 0.01 sees every sign change once.
const ROOT_STEP: f64 = 0.01;

/// The first `count` roots `lambda_k` of the cantilever with tip parameters `m = m_t/(m' l)`,
/// `j = j_t / (m' l^3)` (both `>= 0`; 0 and 0 is the free tip), ascending.
///
/// # Panics
/// On non-finite `m` or `j` (the beam validation refuses those first).
pub fn roots(m: f64, j: f64, count: usize) -> Vec<f64> {
    // The determinant is 2 at lambda = 0 and no root lies below the grid's start for
    // tip bodies up to hundreds of times the beam's mass.
    grid_roots(|x| tip_determinant(x, m, j), 1e-3, ROOT_STEP, count)
}

/// One mode of a cantilever: the root `lambda`, `sigma`, and `tau = (1 - sigma) e^lambda`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CantileverMode {
    /// The root of the frequency equation (`beta l`).
    pub lambda: f64,
    /// The coefficient of `-(sinh - sin)`.
    pub sigma: f64,
    /// `(1 - sigma) e^lambda`, computed without cancellation.
    pub tau: f64,
}

impl CantileverMode {
    /// The mode at the root `lambda` of the tip parameters `m`, `j`. Without a tip inertia
    /// (`j = 0`) sigma is row 1's `(C + c) / (S + s)` (the README's free-tip formula, which
    /// holds for any tip mass); otherwise row 2's `(S - s + lambda m (C - c)) / (C + c +
    /// lambda m (S - s))`, whose denominator is positive for every `lambda > 0`.
    pub fn new(lambda: f64, m: f64, j: f64) -> CantileverMode {
        let (s, c) = lambda.sin_cos();
        let e = (-lambda).exp();
        let e2 = e * e;
        // tau = (denominator - numerator) e^lambda / denominator, both scaled by e^-lambda;
        // C - S = e^-lambda is used exactly instead of subtracting two huge numbers.
        let tau = if j == 0.0 {
            // (S + s) - (C + c) = s - c - e^-lambda.
            (s - c - e) / (0.5 * (1.0 - e2) + s * e)
        } else {
            let mm = lambda * m;
            // (C + c + M (S - s)) - (S - s + M (C - c)) = e^-l (1 - M) + c + s + M (c - s).
            let num = e * (1.0 - mm) + c + s + mm * (c - s);
            let den = 0.5 * (1.0 + e2) + c * e + mm * (0.5 * (1.0 - e2) - s * e);
            num / den
        };
        CantileverMode {
            lambda,
            sigma: 1.0 - tau * e,
            tau,
        }
    }

    /// `(phi, dphi/dxi, d^2phi/dxi^2, d^3phi/dxi^3)` at `xi = s / l` in `[0, 1]` (divide the
    /// `n`-th by `l^n` for derivatives in `s`).
    pub fn shape(&self, xi: f64) -> [f64; 4] {
        let lambda = self.lambda;
        let x = lambda * xi;
        let (sx, cx) = x.sin_cos();
        // The growing exponential, referred to the tip: e^(x - lambda) <= 1.
        let grow = 0.5 * self.tau * (x - lambda).exp();
        let decay = 0.5 * (1.0 + self.sigma) * (-x).exp();
        let sigma = self.sigma;
        let (l1, l2) = (lambda, lambda * lambda);
        [
            grow + decay - cx + sigma * sx,
            l1 * (grow - decay + sx + sigma * cx),
            l2 * (grow + decay + cx - sigma * sx),
            l2 * l1 * (grow - decay - sx - sigma * cx),
        ]
    }
}

/// The first `count` modes of the cantilever with tip parameters `m`, `j`.
pub fn modes(m: f64, j: f64, count: usize) -> Vec<CantileverMode> {
    roots(m, j, count)
        .into_iter()
        .map(|lambda| CantileverMode::new(lambda, m, j))
        .collect()
}
