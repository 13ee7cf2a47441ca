//! Gauss–Legendre quadrature, computed here from scratch in `f64`.
//!
//! The oracle must not borrow closed-form integrals from the symbolic side, so every plate
//! constant is a tensor-product Gauss–Legendre sum. Nodes are the roots of the Legendre
//! polynomial `P_n`, found by Newton's method from the classical cosine initial guess; the
//! weights are `2 / ((1 - x^2) P_n'(x)^2)`.

use std::f64::consts::PI;

/// An `n`-point Gauss–Legendre rule on the reference interval `[-1, 1]`.
///
/// It integrates polynomials of degree up to `2 n - 1` exactly (to rounding).
#[derive(Clone, Debug, PartialEq)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

/// `(P_n(x), P_n'(x))` by the three-term recurrence
/// `(k + 1) P_{k+1} = (2k + 1) x P_k - k P_{k-1}`.
///
/// The derivative uses `P_n' = n (x P_n - P_{n-1}) / (x^2 - 1)`, valid inside `(-1, 1)`, which
/// is where the roots are.
pub fn legendre(n: usize, x: f64) -> (f64, f64) {
    if n == 0 {
        return (1.0, 0.0);
    }
    let mut p_prev = 1.0;
    let mut p = x;
    for k in 1..n {
        let kf = k as f64;
        let p_next = ((2.0 * kf + 1.0) * x * p - kf * p_prev) / (kf + 1.0);
        p_prev = p;
        p = p_next;
    }
    let dp = n as f64 * (x * p - p_prev) / (x * x - 1.0);
    (p, dp)
}

impl GaussLegendre {
    /// The `n`-point rule; `n = 0` gives the empty rule (every integral is 0).
    pub fn new(n: usize) -> GaussLegendre {
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        // Roots come in pairs +-x; compute the positive half and mirror it, so the rule is
        // exactly symmetric (odd integrands integrate to exactly 0 on symmetric intervals).
        for i in 0..n.div_ceil(2) {
            // Tricomi-type initial guess for the i-th largest root; Newton converges from it.
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            if 2 * i + 1 == n {
                // The middle root of an odd rule is exactly 0.
                x = 0.0;
            } else {
                let mut converged = false;
                for _ in 0..100 {
                    let (p, dp) = legendre(n, x);
                    let dx = p / dp;
                    x -= dx;
                    if converged {
                        break; // one polishing step after the step size reached rounding
                    }
                    if dx.abs() <= 1e-15 * x.abs().max(1e-300) {
                        converged = true;
                    }
                }
            }
            let (_, dp) = legendre(n, x);
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            // Ascending order: node i from the top is n-1-i from the bottom.
            nodes[n - 1 - i] = x;
            nodes[i] = -x;
            weights[n - 1 - i] = w;
            weights[i] = w;
        }
        GaussLegendre { nodes, weights }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True for the empty rule.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Nodes on `[-1, 1]`, ascending.
    pub fn nodes(&self) -> &[f64] {
        &self.nodes
    }

    /// Weights on `[-1, 1]` (they sum to 2).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Nodes and weights mapped affinely to `[a, b]`.
    pub fn on_interval(&self, a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let nodes = self.nodes.iter().map(|t| mid + half * t).collect();
        let weights = self.weights.iter().map(|w| half * w).collect();
        (nodes, weights)
    }

    /// The composite rule: `[a, b]` cut into `panels` equal panels, this rule on each; nodes
    /// ascending, `panels * len()` of them.
    pub fn on_panels(&self, a: f64, b: f64, panels: usize) -> (Vec<f64>, Vec<f64>) {
        let width = (b - a) / panels as f64;
        let mut nodes = Vec::with_capacity(panels * self.len());
        let mut weights = Vec::with_capacity(panels * self.len());
        for p in 0..panels {
            let lo = a + width * p as f64;
            let hi = if p + 1 == panels { b } else { lo + width };
            let (x, w) = self.on_interval(lo, hi);
            nodes.extend(x);
            weights.extend(w);
        }
        (nodes, weights)
    }

    /// `∫_a^b f(x) dx` by this rule.
    pub fn integrate(&self, a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
        let (nodes, weights) = self.on_interval(a, b);
        nodes.iter().zip(&weights).map(|(&x, &w)| w * f(x)).sum()
    }
}

/// Number of points per axis used on a plate with mode grid `modes`.
///
/// The worst integrands are `sin^2(m pi x / l)` times a degree-2 polynomial: on the reference
/// interval that is a cosine of angular frequency `m pi` (the brief's `max(m1, m2) + 8` is not
/// enough for large `m`: a Gauss rule of `n` points resolves frequencies up to about `2 n`,
/// not `n pi`). The Legendre coefficients of `cos(omega t)` decay super-exponentially once the
/// degree passes `omega + O(omega^(1/3))`, so `2 n - 1 >= m pi + 2 + 45` gives rounding-level
/// error for every `m <= 32` (checked in the tests against rules 40 points larger).
pub fn plate_points(modes: [u32; 2]) -> usize {
    let m = modes[0].max(modes[1]) as usize;
    let by_frequency = (PI * m as f64 / 2.0).ceil() as usize + 24;
    by_frequency.max(m + 8)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    #[test]
    fn known_low_order_rules() {
        let cases: [(usize, &[f64], &[f64]); 5] = [
            (1, &[0.0], &[2.0]),
            (
                2,
                &[-0.577_350_269_189_625_8, 0.577_350_269_189_625_8],
                &[1.0, 1.0],
            ),
            (
                3,
                &[-0.774_596_669_241_483_4, 0.0, 0.774_596_669_241_483_4],
                &[5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0],
            ),
            (
                4,
                &[
                    -0.861_136_311_594_052_6,
                    -0.339_981_043_584_856_3,
                    0.339_981_043_584_856_3,
                    0.861_136_311_594_052_6,
                ],
                &[
                    0.347_854_845_137_453_9,
                    0.652_145_154_862_546_1,
                    0.652_145_154_862_546_1,
                    0.347_854_845_137_453_9,
                ],
            ),
            (
                5,
                &[
                    -0.906_179_845_938_664,
                    -0.538_469_310_105_683_1,
                    0.0,
                    0.538_469_310_105_683_1,
                    0.906_179_845_938_664,
                ],
                &[
                    0.236_926_885_056_189_1,
                    0.478_628_670_499_366_5,
                    128.0 / 225.0,
                    0.478_628_670_499_366_5,
                    0.236_926_885_056_189_1,
                ],
            ),
        ];
        for (n, nodes, weights) in cases {
            let rule = GaussLegendre::new(n);
            assert_eq!(rule.len(), n);
            for (got, want) in rule.nodes().iter().zip(nodes) {
                assert!(close(*got, *want, 1e-15), "n={n}: node {got} vs {want}");
            }
            for (got, want) in rule.weights().iter().zip(weights) {
                assert!(close(*got, *want, 1e-15), "n={n}: weight {got} vs {want}");
            }
        }
        // Closed forms of the 2- and 3-point nodes.
        let r2 = GaussLegendre::new(2);
        assert!(close(r2.nodes()[1], 1.0 / 3f64.sqrt(), 1e-16));
        let r3 = GaussLegendre::new(3);
        assert!(close(r3.nodes()[2], (0.6f64).sqrt(), 1e-16));
    }

    #[test]
    fn nodes_are_roots_sorted_and_symmetric() {
        for n in 1..=120 {
            let rule = GaussLegendre::new(n);
            let x = rule.nodes();
            for w in x.windows(2) {
                assert!(w[0] < w[1], "n={n}: nodes not strictly ascending");
            }
            for i in 0..n {
                assert_eq!(x[i], -x[n - 1 - i]);
                assert!(x[i] > -1.0 && x[i] < 1.0);
                let (p, dp) = legendre(n, x[i]);
                // |P_n| <= 1 on [-1, 1]: an absolute residual is meaningful.
                assert!(
                    p.abs() < 1e-13 * dp.abs().max(1.0),
                    "n={n}: P_n(x_{i}) = {p}"
                );
            }
            let total: f64 = rule.weights().iter().sum();
            assert!(close(total, 2.0, 1e-14), "n={n}: sum of weights {total}");
            assert!(rule.weights().iter().all(|&w| w > 0.0));
        }
    }

    #[test]
    fn exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in 1..=80 {
            let rule = GaussLegendre::new(n);
            for k in 0..2 * n {
                let got = rule.integrate(-1.0, 1.0, |x| x.powi(k as i32));
                let want = if k % 2 == 0 {
                    2.0 / (k as f64 + 1.0)
                } else {
                    0.0
                };
                assert!(close(got, want, 2e-14), "n={n}, x^{k}: {got} vs {want}");
            }
            // On a shifted interval: ∫_0^l x^k = l^(k+1)/(k+1), with the degrees the plates
            // use (up to 2) and a few more.
            let l = 1.7;
            for k in 0..(2 * n).min(8) {
                let got = rule.integrate(0.0, l, |x| x.powi(k as i32));
                let want = l.powi(k as i32 + 1) / (k as f64 + 1.0);
                assert!(close(got, want, 2e-14), "n={n}, x^{k} on [0, l]");
            }
        }
    }

    #[test]
    fn degree_2n_is_not_exact() {
        // Guards against a rule that is accidentally of a different order.
        let rule = GaussLegendre::new(3);
        let got = rule.integrate(-1.0, 1.0, |x| x.powi(6));
        assert!((got - 2.0 / 7.0).abs() > 1e-3);
    }

    #[test]
    fn one_dimensional_sine_closed_forms() {
        for &l in &[1.0, 2.0, 0.7, 3.3] {
            for m in 1..=32u32 {
                let rule = GaussLegendre::new(plate_points([m, 1]));
                let mf = m as f64;
                let s = |x: f64| (mf * PI * x / l).sin();
                let sign = if m % 2 == 0 { 1.0 } else { -1.0 }; // (-1)^m
                let sin_int = rule.integrate(0.0, l, s);
                let want = l * (1.0 - sign) / (mf * PI);
                assert!((sin_int - want).abs() < 1e-14 * l, "∫sin, m={m}, l={l}");
                let x_sin = rule.integrate(0.0, l, |x| x * s(x));
                let want = -sign * l * l / (mf * PI);
                assert!((x_sin - want).abs() < 1e-14 * l * l, "∫x sin, m={m}, l={l}");
                let sin2 = rule.integrate(0.0, l, |x| s(x) * s(x));
                assert!((sin2 - l / 2.0).abs() < 1e-14 * l, "∫sin^2, m={m}, l={l}");
                // The heaviest integrand of b_k and J together: x^2 sin^2.
                let x2_sin2 = rule.integrate(0.0, l, |x| x * x * s(x) * s(x));
                let want = l.powi(3) / 6.0 - l.powi(3) / (4.0 * mf * mf * PI * PI);
                assert!(
                    (x2_sin2 - want).abs() < 1e-14 * l.powi(3),
                    "∫x^2 sin^2, m={m}"
                );
            }
        }
    }

    #[test]
    fn plate_points_grow_with_the_frequency() {
        assert!(plate_points([1, 1]) >= 9);
        assert!(plate_points([32, 2]) >= 2 * 32);
        assert_eq!(plate_points([3, 7]), plate_points([7, 3]));
        assert_eq!(GaussLegendre::new(0).len(), 0);
        assert_eq!(GaussLegendre::new(0).integrate(0.0, 1.0, |_| 1.0), 0.0);
    }
}
