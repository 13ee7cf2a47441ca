//! White-box tests of the coefficient tables and of the steppers run at fixed
//! step sizes: every Runge–Kutta order condition (rooted trees, Butcher) of the
//! main, embedded and dense-output formulas, and the observed convergence order.

use super::dop853::{self, Dop853};
use super::dopri5::{self, Dopri5};
use super::{Rhs, Scheme, Tolerance, combine, combine_block, stage_input};

/// The explicit pairs, whose work space depends on the dimension alone.
trait Fresh: Scheme {
    fn fresh(n: usize) -> Self;
}

impl Fresh for Dop853 {
    fn fresh(n: usize) -> Self {
        Dop853::new(n)
    }
}

impl Fresh for Dopri5 {
    fn fresh(n: usize) -> Self {
        Dopri5::new(n)
    }
}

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
fn dense_weights<S: Fresh>(
    s: usize,
    b: &[f64],
    setup: impl Fn(&mut S) -> (&mut Vec<f64>, &mut Vec<f64>),
    build: impl Fn(&mut S, &[f64]),
    theta: f64,
) -> Vec<f64> {
    let mut scheme = S::fresh(s);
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
fn fixed_steps<S: Fresh>(
    f: fn(f64, &[f64], &mut [f64]),
    exact: fn(f64) -> Vec<f64>,
    t0: f64,
    y0: &[f64],
    h: f64,
    steps: usize,
) -> (Vec<f64>, f64) {
    let n = y0.len();
    let mut rhs = Rhs { f, calls: 0 };
    let mut s = S::fresh(n);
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
fn observed_orders<S: Fresh>(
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

// ---------------------------------------------------------------------------------------------
// The implicit-explicit pairs.

use super::ark::{ARK436, ARK548, Ark, Tableau};
use crate::linear_part::{BODY, LinearPart, ModeRow};

fn explicit_matrix(t: &Tableau) -> Vec<Vec<f64>> {
    (0..t.stages)
        .map(|i| {
            let mut row = vec![0.0; t.stages];
            row[..i].copy_from_slice(t.explicit[i]);
            row
        })
        .collect()
}

fn implicit_matrix(t: &Tableau) -> Vec<Vec<f64>> {
    (0..t.stages)
        .map(|i| {
            let mut row = vec![0.0; t.stages];
            row[..i].copy_from_slice(t.implicit[i]);
            if i > 0 {
                row[i] = t.gamma;
            }
            row
        })
        .collect()
}

/// Each tableau of both pairs: rows sum to the nodes, the weights have the stated order (and
/// not more), the embedded weights theirs, and the implicit method is stiffly accurate.
#[test]
fn ark_tableaux_order_conditions() {
    let trees = Trees::up_to(6);
    for (name, t) in [("ark548", &ARK548), ("ark436", &ARK436)] {
        for (kind, a) in [
            ("explicit", explicit_matrix(t)),
            ("implicit", implicit_matrix(t)),
        ] {
            for (i, row) in a.iter().enumerate() {
                let sum: f64 = row.iter().sum();
                assert!(
                    (sum - t.c[i]).abs() < 1e-12,
                    "{name} {kind} stage {i}: sum {sum}, c {}",
                    t.c[i]
                );
            }
            let phi = trees.weights(&a);
            let order = t.order as usize;
            assert_eq!(
                first_failing_order(&trees, &phi, t.b, 1e-11),
                Some(order + 1),
                "{name} {kind} b"
            );
            let embedded = first_failing_order(&trees, &phi, t.b_hat, 1e-11);
            assert!(
                embedded.is_some_and(|q| q > t.embedded_order as usize),
                "{name} {kind} b_hat fails at {embedded:?}"
            );
        }
        let last = &implicit_matrix(t)[t.stages - 1];
        for (a, b) in last.iter().zip(t.b) {
            assert!((a - b).abs() < 1e-15, "{name} is not stiffly accurate");
        }
    }
}

/// `exp(m t)` by scaling and squaring of the Taylor series (a small dense matrix).
fn expm(m: &nalgebra::DMatrix<f64>, t: f64) -> nalgebra::DMatrix<f64> {
    let n = m.nrows();
    let norm = (m * t).abs().row_sum().max();
    let squarings = norm.log2().ceil().max(0.0) as i32 + 1;
    let a = m * (t / 2f64.powi(squarings));
    let mut term = nalgebra::DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..30 {
        term = &term * &a / k as f64;
        sum += &term;
    }
    for _ in 0..squarings {
        sum = &sum * &sum;
    }
    sum
}

/// A body with the closed loop's linear body block and modes `(omega, zeta, b)` with `A = Id`,
/// `mu = 1`.
fn linear_model(modes: &[(f64, f64, [f64; 3])]) -> LinearPart {
    let mut part = crate::linear_part::tests::sample();
    part.modes = modes
        .iter()
        .map(|&(omega, zeta, b)| {
            let omega_squared = omega * omega;
            let damping_rate = 2.0 * zeta * omega;
            ModeRow {
                omega_squared,
                damping_rate,
                stiffness_load: b.map(|v| v * omega_squared),
                damping_load: b.map(|v| v * damping_rate),
                coupling: b,
            }
        })
        .collect();
    part
}

/// The dense matrix of `L`, column by column.
fn dense_linear(part: &LinearPart) -> nalgebra::DMatrix<f64> {
    let n = part.dim();
    let mut m = nalgebra::DMatrix::zeros(n, n);
    let mut e = vec![0.0; n];
    let mut col = vec![0.0; n];
    for c in 0..n {
        e[c] = 1.0;
        part.apply(&e, &mut col);
        e[c] = 0.0;
        for r in 0..n {
            m[(r, c)] = col[r];
        }
    }
    m
}

/// A non-stiff linear coupling of the body coordinates, the explicit part of the linear test.
fn explicit_coupling(n: usize) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from_fn(n, n, |r, c| {
        if r < BODY && c < BODY && r != c {
            0.3 * ((r * 7 + c * 3) as f64).sin()
        } else {
            0.0
        }
    })
}

/// Fixed steps of the pair on `y' = L y + M y` (`M` explicit) to `t_end`; the error in the
/// body coordinates `(g~, w)` against the matrix exponential.
fn ark_linear_error(t: &'static Tableau, part: &LinearPart, steps: usize, t_end: f64) -> f64 {
    let n = part.dim();
    let m = explicit_coupling(n);
    let full = dense_linear(part) + &m;
    let mut y0: Vec<f64> = (0..n)
        .map(|i| {
            if i < BODY {
                0.2 * ((i + 1) as f64).cos()
            } else {
                0.0
            }
        })
        .collect();
    // On the slow manifold: every mode at its quasi-static deflection q_j = -c_j . w' / omega_j^2
    // (two fixed-point sweeps), so that no initial layer of the stiff modes is excited.
    for _ in 0..2 {
        let rate = &full * nalgebra::DVector::from_column_slice(&y0);
        let a = [rate[9], rate[10], rate[11]];
        for (j, m) in part.modes.iter().enumerate() {
            let c = m.coupling;
            y0[BODY + j] = -(c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) / m.omega_squared;
        }
    }
    // exp(F t) = D^-1 exp(D F D^-1 t) D with q_j scaled by omega_j, so that the exponential is
    // taken of a well-scaled matrix (entries omega instead of omega^2).
    let scale: Vec<f64> = (0..n)
        .map(|i| match i.checked_sub(BODY) {
            Some(j) if j < part.modes.len() => part.modes[j].omega_squared.sqrt(),
            _ => 1.0,
        })
        .collect();
    let scaled = nalgebra::DMatrix::from_fn(n, n, |r, c| full[(r, c)] * scale[r] / scale[c]);
    let scaled_y0: Vec<f64> = y0.iter().zip(&scale).map(|(v, s)| v * s).collect();
    let scaled_exact = expm(&scaled, t_end) * nalgebra::DVector::from_column_slice(&scaled_y0);
    let exact: Vec<f64> = scaled_exact
        .iter()
        .zip(&scale)
        .map(|(v, s)| v / s)
        .collect();
    let f = |_t: f64, y: &[f64], dy: &mut [f64]| {
        let v = &full * nalgebra::DVector::from_column_slice(y);
        dy.copy_from_slice(v.as_slice());
    };
    let mut rhs = Rhs { f, calls: 0 };
    let mut s = Ark::new(t, part);
    let mut y = y0.clone();
    let tol = Tolerance {
        rtol: 1.0,
        atol: 1.0,
    };
    let h = t_end / steps as f64;
    rhs.eval(0.0, &y, s.k1_mut());
    for i in 0..steps {
        let time = i as f64 * h;
        s.attempt(&mut rhs, time, h, &y, tol);
        assert!(s.finish(&mut rhs, time, h));
        s.advance(&mut y);
    }
    (0..BODY)
        .map(|i| (y[i] - exact[i]).abs())
        .fold(0.0, f64::max)
}

/// The order on the body's variables, measured against the matrix exponential: with slow modes
/// that the step resolves, the pairs' classical orders 5 and 4; with a stiff damped mode
/// (`h omega` from 12 to 100, never resolved) the body still converges at order 4 and 3.
#[test]
fn ark_order_on_the_body_against_the_matrix_exponential() {
    let slow = linear_model(&[(3.0, 0.02, [0.3, 0.0, 0.2]), (5.0, 0.0, [0.0, 0.2, 0.1])]);
    let stiff = linear_model(&[
        (3.0, 0.02, [0.3, 0.0, 0.2]),
        (2000.0, 0.05, [0.0, 0.1, 0.05]),
    ]);
    for (name, t, slow_order, stiff_order) in
        [("ark548", &ARK548, 5.0, 4.0), ("ark436", &ARK436, 4.0, 3.0)]
    {
        for (case, part, steps, order) in [
            ("slow", &slow, [20, 40, 80], slow_order),
            ("stiff", &stiff, [20, 40, 80], stiff_order),
        ] {
            let errors: Vec<f64> = steps
                .iter()
                .map(|&k| ark_linear_error(t, part, k, 1.0))
                .collect();
            let observed: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
            eprintln!("{name} {case}: errors {errors:?}, orders {observed:.2?}");
            for p in observed {
                assert!(p > order - 0.4, "{name} {case}: observed order {p:.2}");
            }
        }
    }
}

/// One step of the pair on a single undamped mode that does not reach the body: the factor
/// `R(i omega h)` by which the step multiplies `q + i qdot / omega`.
fn mode_factor(t: &'static Tableau, omega_h: f64) -> (f64, f64) {
    let part = linear_model(&[(omega_h, 0.0, [0.0; 3])]);
    let n = part.dim();
    let mut y = vec![0.0; n];
    y[BODY] = 1.0;
    let mut rhs = Rhs {
        f: |_t: f64, y: &[f64], dy: &mut [f64]| part.apply(y, dy),
        calls: 0,
    };
    let mut s = Ark::new(t, &part);
    let tol = Tolerance {
        rtol: 1.0,
        atol: 1.0,
    };
    rhs.eval(0.0, &y, s.k1_mut());
    s.attempt(&mut rhs, 0.0, 1.0, &y, tol);
    let (re, im) = (s.y_new()[BODY], s.y_new()[BODY + 1] / omega_h);
    // The exact step turns (q, qdot / omega) = (1, 0) into (cos omega h, -sin omega h): the
    // amplitude stays 1 and the phase advances by omega h.
    let amplitude = re.hypot(im);
    let phase = (-im).atan2(re);
    (amplitude, phase)
}

/// What the pairs do to a mode they do not resolve: the amplitude factor per step never
/// exceeds 1 (no step size resonates, there is nothing to amplify), is exact to 1e-7 where the
/// step resolves the mode, and goes to 0 for `h omega -> infinity` (L-stability: unresolved
/// vibrations are damped out, never aliased onto the body's time scale).
#[test]
fn ark_high_modes_are_damped_never_amplified() {
    for (name, t) in [("ark548", &ARK548), ("ark436", &ARK436)] {
        let mut table = Vec::new();
        for k in 0..=80 {
            let omega_h = 10f64.powf(-2.0 + 0.075 * k as f64);
            let (amplitude, phase) = mode_factor(t, omega_h);
            assert!(
                amplitude <= 1.0 + 1e-14,
                "{name}: |R| = {amplitude} at {omega_h}"
            );
            if omega_h <= 0.05 {
                assert!(
                    (1.0 - amplitude).abs() < 1e-7,
                    "{name}: {amplitude} at {omega_h}"
                );
                let lag = (phase - omega_h).abs();
                assert!(lag < 1e-7, "{name}: phase error {lag} at {omega_h}");
            }
            if omega_h >= 1e3 {
                // |R(iy)| falls like 1 / y.
                assert!(
                    amplitude * omega_h < 20.0,
                    "{name}: |R| = {amplitude} at {omega_h}"
                );
            }
            table.push((omega_h, amplitude, phase / omega_h));
        }
        for (omega_h, amplitude, phase_ratio) in table.iter().step_by(10) {
            eprintln!(
                "{name}: h omega = {omega_h:.3e}: |R| = {amplitude:.6}, phase / (h omega) = {phase_ratio:.6}"
            );
        }
    }
}

/// The quintic dense output of the ARK pairs reproduces a polynomial of degree 5 from its
/// values and derivatives at the previous step's start, the step's start and its end (steps
/// of unequal length), and is `O(h^6)` on `cos`.
#[test]
fn ark_quintic_dense_output_is_exact_to_degree_five() {
    let part = linear_model(&[(1.0, 0.0, [0.0; 3])]);
    let n = part.dim();
    let mut s = Ark::new(&ARK548, &part);
    let (h_prev, h) = (0.7, 1.3);
    let fill = |s: &mut Ark, y: &dyn Fn(f64) -> f64, dy: &dyn Fn(f64) -> f64, h: f64| {
        for k in 0..n {
            // A different function per component: shifted in time.
            let shift = 0.1 * k as f64;
            s.y_prev[k] = y(-h_prev + shift);
            s.f_prev[k] = dy(-h_prev + shift);
            s.y_old[k] = y(shift);
            s.f[k] = dy(shift);
            s.y_new[k] = y(h + shift);
            s.f_new[k] = dy(h + shift);
        }
        s.h_prev = h_prev;
        s.h_dense = h;
        s.has_prev = true;
    };
    let p = |t: f64| {
        0.3 - 1.1 * t + 0.5 * t.powi(2) + 0.25 * t.powi(3) - 0.4 * t.powi(4) + 0.07 * t.powi(5)
    };
    let dp = |t: f64| -1.1 + t + 0.75 * t.powi(2) - 1.6 * t.powi(3) + 0.35 * t.powi(4);
    fill(&mut s, &p, &dp, h);
    let mut out = vec![0.0; n];
    for theta in [0.0, 0.2, 0.5, 0.9, 1.0] {
        s.dense(theta, &mut out);
        for (k, &o) in out.iter().enumerate() {
            let want = p(theta * h + 0.1 * k as f64);
            assert!(
                (o - want).abs() < 1e-12 * want.abs().max(1.0),
                "{theta} {k}: {o} vs {want}"
            );
        }
    }
    // On cos with both steps halved the error falls by about 2^6.
    let err = |scale: f64| {
        let mut s = Ark::new(&ARK548, &part);
        let (hp, hh) = (h_prev * scale, h * scale);
        for k in 0..n {
            s.y_prev[k] = (-hp).cos();
            s.f_prev[k] = -(-hp).sin();
            s.y_old[k] = 1.0;
            s.f[k] = 0.0;
            s.y_new[k] = hh.cos();
            s.f_new[k] = -hh.sin();
        }
        s.h_prev = hp;
        s.h_dense = hh;
        s.has_prev = true;
        let mut out = vec![0.0; n];
        s.dense(0.5, &mut out);
        (out[0] - (0.5 * hh).cos()).abs()
    };
    let ratio = err(0.2) / err(0.1);
    assert!(ratio > 40.0 && ratio < 90.0, "error ratio {ratio}");
}

/// The stage combinations add up to four stages per pass; each entry must be the sum of the
/// one-stage-at-a-time loop, rounding for rounding, for every number of terms (including none
/// and more than four) and for lengths that are not a multiple of the block.
#[test]
fn stage_combinations_round_as_one_stage_at_a_time() {
    // Entries of mixed magnitude and sign, so that a change of order changes the rounding.
    let value = |i: usize| ((i * 7919 % 1009) as f64 - 504.5) * 10f64.powi((i % 13) as i32 - 6);
    for n in [1, 5, 255, 256, 257, 700] {
        let stages = 13;
        let k: Vec<f64> = (0..stages * n).map(value).collect();
        let y: Vec<f64> = (0..n).map(|i| value(i + 31)).collect();
        for terms in 0..=stages {
            // Stages out of order, so that the order of the row is what counts.
            let row: Vec<(usize, f64)> = (0..terms)
                .map(|t| ((t * 5) % stages, value(t + 3) / 997.0))
                .collect();
            let h = 0.0137;
            let mut ys = vec![f64::NAN; n];
            stage_input(&mut ys, &y, h, &row, &k, n);
            let mut out = vec![f64::NAN; n];
            combine(&mut out, &row, &k, n);
            let tail = n - n.min(3);
            let mut part = vec![f64::NAN; n - tail];
            combine_block(&mut part, &row, &k, n, tail);
            for i in 0..n {
                let (mut with_base, mut sum) = (y[i], 0.0);
                for &(j, a) in &row {
                    with_base += h * a * k[j * n + i];
                    sum += a * k[j * n + i];
                }
                assert_eq!(
                    ys[i].to_bits(),
                    with_base.to_bits(),
                    "stage_input n={n} terms={terms} i={i}"
                );
                assert_eq!(
                    out[i].to_bits(),
                    sum.to_bits(),
                    "combine n={n} terms={terms} i={i}"
                );
            }
            for (p, i) in part.iter().zip(tail..n) {
                assert_eq!(
                    p.to_bits(),
                    out[i].to_bits(),
                    "combine_block n={n} terms={terms}"
                );
            }
        }
    }
}
