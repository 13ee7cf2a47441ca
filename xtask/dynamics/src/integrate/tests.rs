//! White-box tests of the coefficient tables and of the steppers run at fixed
//! step sizes: every Runge–Kutta order condition (rooted trees, Butcher) of the
//! main, embedded and dense-output formulas, and the observed convergence order.

use super::dop853::{self, Dop853};
use super::dopri5::{self, Dopri5};
use super::{Rhs, Scheme, Tolerance};

/// Rooted trees up to a given order, each as the list of its subtrees'
/// indices (non-increasing, so every tree appears exactly once).
struct Trees {
    children: Vec<Vec<usize>>,
    order: Vec<usize>,
    gamma: Vec<f64>,
}

impl Trees {
    fn up_to(max_order: usize) -> Self {
        let mut t = Trees {
            children: vec![vec![]],
            order: vec![1],
            gamma: vec![1.0],
        };
        for n in 2..=max_order {
            let existing = t.children.len();
            let mut found = Vec::new();
            let mut current = Vec::new();
            t.partitions(n - 1, existing, &mut current, &mut found);
            for ch in found {
                let gamma = n as f64 * ch.iter().map(|&c| t.gamma[c]).product::<f64>();
                t.children.push(ch);
                t.order.push(n);
                t.gamma.push(gamma);
            }
        }
        t
    }

    /// Multisets of existing trees (indices < `below`, non-increasing) whose
    /// orders sum to `remaining`.
    fn partitions(
        &self,
        remaining: usize,
        below: usize,
        current: &mut Vec<usize>,
        found: &mut Vec<Vec<usize>>,
    ) {
        if remaining == 0 {
            found.push(current.clone());
            return;
        }
        for i in (0..below).rev() {
            if self.order[i] <= remaining {
                current.push(i);
                self.partitions(remaining - self.order[i], i + 1, current, found);
                current.pop();
            }
        }
    }

    /// Stage vectors Φ(t) (elementary weights before the final quadrature)
    /// for the full Butcher matrix `a`.
    fn weights(&self, a: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let s = a.len();
        let mut phi: Vec<Vec<f64>> = Vec::new();
        let mut a_phi: Vec<Vec<f64>> = Vec::new();
        for ch in &self.children {
            let mut v = vec![1.0; s];
            for &c in ch {
                for (vi, ai) in v.iter_mut().zip(&a_phi[c]) {
                    *vi *= ai;
                }
            }
            let av: Vec<f64> = (0..s)
                .map(|i| (0..s).map(|j| a[i][j] * v[j]).sum())
                .collect();
            phi.push(v);
            a_phi.push(av);
        }
        phi
    }
}

fn dense_matrix(rows: &[&[(usize, f64)]]) -> Vec<Vec<f64>> {
    let s = rows.len();
    rows.iter()
        .map(|row| {
            let mut r = vec![0.0; s];
            for &(j, a) in *row {
                r[j] = a;
            }
            r
        })
        .collect()
}

fn dense_vec(w: &[(usize, f64)], s: usize) -> Vec<f64> {
    let mut v = vec![0.0; s];
    for &(j, c) in w {
        v[j] += c;
    }
    v
}

/// Largest violation of the order conditions Σ b_i Φ_i(t) = θ^|t| / γ(t)
/// over all trees of order <= `order`, relative to Σ |b_i Φ_i(t)| so that
/// rounding of large coefficients does not count as a violation.
fn max_violation(trees: &Trees, phi: &[Vec<f64>], b: &[f64], order: usize, theta: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (k, p) in phi.iter().enumerate() {
        if trees.order[k] > order {
            continue;
        }
        let sum: f64 = b.iter().zip(p).map(|(bi, pi)| bi * pi).sum();
        let scale: f64 = 1.0 + b.iter().zip(p).map(|(bi, pi)| (bi * pi).abs()).sum::<f64>();
        let exact = theta.powi(trees.order[k] as i32) / trees.gamma[k];
        worst = worst.max((sum - exact).abs() / scale);
    }
    worst
}

/// Smallest order at which some condition fails (above `tol`); None if all
/// conditions up to the tree set's order hold.
fn first_failing_order(trees: &Trees, phi: &[Vec<f64>], b: &[f64], tol: f64) -> Option<usize> {
    let max = *trees.order.iter().max().unwrap();
    (1..=max).find(|&q| max_violation(trees, phi, b, q, 1.0) > tol)
}

#[test]
fn tree_counts_match_oeis_a000081() {
    let trees = Trees::up_to(8);
    let counts: Vec<usize> = (1..=8)
        .map(|q| trees.order.iter().filter(|&&o| o == q).count())
        .collect();
    assert_eq!(counts, [1, 1, 2, 4, 9, 20, 48, 115]);
}

#[test]
fn row_sums_equal_nodes() {
    for (name, a, c) in [
        ("dopri5", dense_matrix(&dopri5::A), dopri5::C.to_vec()),
        ("dop853", dense_matrix(&dop853::A), dop853::C.to_vec()),
    ] {
        for (i, row) in a.iter().enumerate() {
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - c[i]).abs() < 1e-14,
                "{name} stage {i}: Σa = {sum}, c = {}",
                c[i]
            );
        }
    }
}

const TOL: f64 = 1e-14;

#[test]
fn dopri5_order_conditions() {
    let trees = Trees::up_to(6);
    let a = dense_matrix(&dopri5::A);
    let phi = trees.weights(&a);
    let s = a.len();
    let b = dense_vec(&dopri5::B, s);
    let e = dense_vec(&dopri5::E, s);
    let b_hat: Vec<f64> = b.iter().zip(&e).map(|(b, e)| b - e).collect();
    // Exactly order 5 and 4: the first failing order proves the tables are
    // not accidentally of higher or lower order.
    assert_eq!(first_failing_order(&trees, &phi, &b, TOL), Some(6));
    assert_eq!(first_failing_order(&trees, &phi, &b_hat, TOL), Some(5));
}

#[test]
fn dop853_order_conditions() {
    let trees = Trees::up_to(8);
    let a = dense_matrix(&dop853::A);
    let phi = trees.weights(&a);
    let s = a.len();
    let b = dense_vec(&dop853::B, s);
    let er = dense_vec(&dop853::ER, s);
    let bhh = dense_vec(&dop853::BHH, s);
    let b5: Vec<f64> = b.iter().zip(&er).map(|(b, e)| b - e).collect();
    let worst = max_violation(&trees, &phi, &b, 8, 1.0);
    assert!(worst < TOL, "8th-order conditions violated by {worst:e}");
    // The 5th-order embedded solution uses only the 12 main stages.
    let worst5 = max_violation(&trees, &phi, &b5, 5, 1.0);
    assert!(
        worst5 < TOL,
        "5th-order embedded conditions violated by {worst5:e}"
    );
    assert_eq!(first_failing_order(&trees, &phi, &bhh, TOL), Some(4));
}

/// Weights b_i(θ) of the continuous extension y(t + θh) = y + h Σ b_i(θ) k_i,
/// read off the production dense-output code by feeding it unit stages (each
/// state component i sees k_j = δ_ij, y = 0, h = 1).
fn dense_weights<S: Scheme>(
    s: usize,
    b: &[f64],
    setup: impl Fn(&mut S) -> (&mut Vec<f64>, &mut Vec<f64>),
    build: impl Fn(&mut S, &[f64]),
    theta: f64,
) -> Vec<f64> {
    let mut scheme = S::new(s);
    let (k, y_new) = setup(&mut scheme);
    for j in 0..s {
        k[j * s + j] = 1.0;
    }
    y_new.copy_from_slice(b);
    let y = vec![0.0; s];
    build(&mut scheme, &y);
    let mut out = vec![0.0; s];
    scheme.dense(theta, &mut out);
    out
}

#[test]
fn dense_output_order_conditions() {
    let thetas = [0.1, 0.25, 0.5, 0.8, 1.0];

    let trees = Trees::up_to(5);
    let a = dense_matrix(&dopri5::A);
    let phi = trees.weights(&a);
    let b = dense_vec(&dopri5::B, a.len());
    for theta in thetas {
        let bt = dense_weights::<Dopri5>(
            a.len(),
            &b,
            |s| (&mut s.k, &mut s.y_new),
            |s, y| s.dense_coefficients(y, 1.0),
            theta,
        );
        let worst = max_violation(&trees, &phi, &bt, 4, theta);
        assert!(worst < TOL, "dopri5 dense θ = {theta}: {worst:e}");
        // 4th order, not 5th (except at the step end θ = 1).
        if theta < 1.0 {
            assert!(max_violation(&trees, &phi, &bt, 5, theta) > 1e-6);
        }
    }

    let trees = Trees::up_to(8);
    let a = dense_matrix(&dop853::A);
    let phi = trees.weights(&a);
    let b = dense_vec(&dop853::B, a.len());
    for theta in thetas {
        let bt = dense_weights::<Dop853>(
            a.len(),
            &b,
            |s| (&mut s.k, &mut s.y_new),
            |s, y| s.dense_coefficients(y, 1.0),
            theta,
        );
        let worst = max_violation(&trees, &phi, &bt, 7, theta);
        assert!(worst < TOL, "dop853 dense θ = {theta}: {worst:e}");
        if theta < 1.0 {
            assert!(max_violation(&trees, &phi, &bt, 8, theta) > 1e-8);
        }
    }
}

/// Runs `steps` fixed steps of size h from (t0, y0); returns the final state
/// and the largest dense-output error at θ = 0.3, 0.7 against `exact`.
fn fixed_steps<S: Scheme>(
    f: fn(f64, &[f64], &mut [f64]),
    exact: fn(f64) -> Vec<f64>,
    t0: f64,
    y0: &[f64],
    h: f64,
    steps: usize,
) -> (Vec<f64>, f64) {
    let n = y0.len();
    let mut rhs = Rhs { f, calls: 0 };
    let mut s = S::new(n);
    let mut y = y0.to_vec();
    let mut out = vec![0.0; n];
    let tol = Tolerance {
        rtol: 1.0,
        atol: 1.0,
    };
    rhs.eval(t0, &y, s.k1_mut());
    let mut dense_err: f64 = 0.0;
    for i in 0..steps {
        let t = t0 + i as f64 * h;
        s.attempt(&mut rhs, t, h, &y, tol);
        assert!(s.finish(&mut rhs, t, h));
        s.prepare_dense(&mut rhs, t, h, &y);
        for theta in [0.3, 0.7] {
            s.dense(theta, &mut out);
            let ex = exact(t + theta * h);
            for (o, e) in out.iter().zip(&ex) {
                dense_err = dense_err.max((o - e).abs());
            }
        }
        s.advance(&mut y);
    }
    (y, dense_err)
}

fn exp_rhs(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = y[0];
}
fn exp_exact(t: f64) -> Vec<f64> {
    vec![t.exp()]
}
/// y' = −2t y², y(0) = 1: nonlinear and non-autonomous, y = 1 / (1 + t²).
fn riccati_rhs(t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = -2.0 * t * y[0] * y[0];
}
fn riccati_exact(t: f64) -> Vec<f64> {
    vec![1.0 / (1.0 + t * t)]
}

struct OrderResult {
    global: Vec<f64>,
    dense: Vec<f64>,
}

/// Observed orders log2(e(h) / e(h/2)) for the step counts in `ns`.
fn observed_orders<S: Scheme>(
    f: fn(f64, &[f64], &mut [f64]),
    exact: fn(f64) -> Vec<f64>,
    t_end: f64,
    ns: &[usize],
) -> OrderResult {
    let errs: Vec<(f64, f64)> = ns
        .iter()
        .map(|&n| {
            let h = t_end / n as f64;
            let (y, dense) = fixed_steps::<S>(f, exact, 0.0, &exact(0.0), h, n);
            ((y[0] - exact(t_end)[0]).abs(), dense)
        })
        .collect();
    let p = |a: f64, b: f64| (a / b).log2();
    OrderResult {
        global: errs.windows(2).map(|w| p(w[0].0, w[1].0)).collect(),
        dense: errs.windows(2).map(|w| p(w[0].1, w[1].1)).collect(),
    }
}

fn check_orders(name: &str, r: &OrderResult, order: f64) {
    eprintln!("{name}: global {:.3?}, dense {:.3?}", r.global, r.dense);
    for p in &r.global {
        assert!(
            (p - order).abs() < 0.5,
            "{name}: observed order {p:.3}, nominal {order}"
        );
    }
    // The dense output is one order lower locally (q + 1 = order), so the
    // error at interior points converges at the method's global order too.
    for p in &r.dense {
        assert!(
            (p - order).abs() < 0.5,
            "{name}: dense order {p:.3}, nominal {order}"
        );
    }
}

#[test]
fn dopri5_fixed_step_order_5() {
    let r = observed_orders::<Dopri5>(exp_rhs, exp_exact, 1.0, &[10, 20, 40]);
    check_orders("dopri5 y'=y", &r, 5.0);
    let r = observed_orders::<Dopri5>(riccati_rhs, riccati_exact, 3.0, &[40, 80, 160]);
    check_orders("dopri5 riccati", &r, 5.0);
}

#[test]
fn dop853_fixed_step_order_8() {
    let r = observed_orders::<Dop853>(exp_rhs, exp_exact, 1.0, &[2, 4, 8]);
    check_orders("dop853 y'=y", &r, 8.0);
    let r = observed_orders::<Dop853>(riccati_rhs, riccati_exact, 3.0, &[10, 20, 40]);
    check_orders("dop853 riccati", &r, 8.0);
}
