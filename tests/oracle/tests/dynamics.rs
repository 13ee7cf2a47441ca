//! The evaluator against the physics: Lyapunov identity, energy balance, the Lagrange/Schur
//! equivalence, the Poisson invariant, and the refusals (indefinite A, wrong lengths).

// Matrix entries read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Draws, Rng, assert_close, generic_spec, paper_initial_state, paper_spec};
use model_spec::{Formulation, Spec};
use nalgebra::{Matrix3, Vector3};
use oracle::{Error, Evaluator, PlateConstants};

fn mat(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `sum |a_i b_i|`: the scale against which a cancelling dot product is judged.
fn abs_dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x * y).abs()).sum()
}

fn rate(x: &[f64]) -> Vector3<f64> {
    Vector3::new(x[9], x[10], x[11])
}

/// The specs every identity is checked on.
fn specs(formulation: Formulation) -> Vec<Spec> {
    let mut paper = paper_spec();
    paper.formulation = formulation;
    vec![
        paper.clone(),
        paper.with_modes([3, 3]).unwrap(),
        paper.with_modes([2, 5]).unwrap(),
        generic_spec(formulation),
    ]
}

#[test]
fn consistent_lyapunov_derivative_is_minus_k_w_squared() {
    let mut rng = Rng::spread(1);
    for spec in specs(Formulation::Consistent) {
        let eval = Evaluator::from_spec(&spec).unwrap();
        let k = spec.control.k;
        for trial in 0..200 {
            let x = rng.state(eval.dim(), trial % 2 == 0);
            let grad = eval.lyapunov_gradient(&x).unwrap();
            let phi = eval.closed_loop(&x).unwrap();
            let vdot = dot(&grad, &phi);
            let want = -k * rate(&x).norm_squared();
            let scale = abs_dot(&grad, &phi) + want.abs();
            assert!(
                (vdot - want).abs() <= 1e-10 * scale,
                "{}: Vdot {vdot} vs -k|w|^2 {want}",
                spec.name
            );
        }
    }
}

#[test]
fn paper_formulation_breaks_the_identity_after_truncation() {
    // the README's model section: Vdot = -k|w|^2 + w^T (S - L) wdot for the paper's A; it does not vanish.
    let mut rng = Rng::spread(2);
    let eval = Evaluator::from_spec(&paper_spec()).unwrap();
    let c = eval.constants();
    let gap = mat(&c.schur) - mat(&c.paper_l);
    let mut worst: f64 = 0.0;
    for _ in 0..50 {
        let x = rng.state(eval.dim(), true);
        let grad = eval.lyapunov_gradient(&x).unwrap();
        let phi = eval.closed_loop(&x).unwrap();
        let vdot = dot(&grad, &phi);
        let wdot = Vector3::new(phi[9], phi[10], phi[11]);
        let w = rate(&x);
        let want = -5.0 * w.norm_squared() + w.dot(&(gap * wdot));
        assert!(
            (vdot - want).abs() <= 1e-10 * abs_dot(&grad, &phi),
            "paper Vdot formula"
        );
        worst = worst.max((vdot + 5.0 * w.norm_squared()).abs());
    }
    assert!(
        worst > 1e-2,
        "the paper formulation should miss -k|w|^2, worst {worst}"
    );
}

#[test]
fn consistent_free_motion_conserves_energy() {
    let mut rng = Rng::spread(3);
    for spec in specs(Formulation::Consistent) {
        let eval = Evaluator::new(&spec, Formulation::Consistent, 0.0, [0.0; 3]).unwrap();
        for _ in 0..100 {
            let x = rng.state(eval.dim(), false);
            let grad = eval.lyapunov_gradient(&x).unwrap();
            let phi = eval.rhs(&x, [0.0; 3]).unwrap();
            let vdot = dot(&grad, &phi);
            assert!(
                vdot.abs() <= 1e-10 * abs_dot(&grad, &phi),
                "{}: Vdot {vdot}",
                spec.name
            );
            // With a torque, the power balance: Vdot = w . f.
            let f = [rng.signed(), rng.signed(), rng.signed()];
            let phi = eval.rhs(&x, f).unwrap();
            let vdot = dot(&grad, &phi);
            let power = rate(&x).dot(&Vector3::from(f));
            assert!(
                (vdot - power).abs() <= 1e-10 * (abs_dot(&grad, &phi) + power.abs()),
                "{}: power balance",
                spec.name
            );
        }
    }
}

#[test]
fn lagrange_solve_equals_schur_elimination() {
    // M [wdot; qddot] = [f - w x K; -kappa q]  <=>  S wdot = f - w x K + sum (kappa/mu) b q,
    // qddot = -(kappa/mu) q - (b . wdot)/mu.
    let mut rng = Rng::spread(4);
    for spec in specs(Formulation::Consistent) {
        let eval = Evaluator::from_spec(&spec).unwrap();
        let c = eval.constants();
        let n = c.modal_count();
        let s = mat(&c.schur);
        let total = mat(&c.total_inertia());
        for _ in 0..50 {
            let x = rng.state(eval.dim(), false);
            let f = Vector3::new(rng.signed(), rng.signed(), rng.signed());
            let phi = eval.rhs(&x, [f.x, f.y, f.z]).unwrap();
            let w = rate(&x);
            let (q, qd) = (&x[12..12 + n], &x[12 + n..]);
            let mut momentum = total * w;
            let mut rhs = Vector3::zeros();
            for k in 0..n {
                let b = Vector3::from(c.b[k]);
                momentum += b * qd[k];
                rhs += b * (c.kappa[k] / c.mu[k] * q[k]);
            }
            rhs += f - w.cross(&momentum);
            let wdot = s.lu().solve(&rhs).unwrap();
            for i in 0..3 {
                assert_close(phi[9 + i], wdot[i], 1e-11, "wdot");
            }
            for k in 0..n {
                let b = Vector3::from(c.b[k]);
                let qddot = -(c.kappa[k] / c.mu[k]) * q[k] - b.dot(&wdot) / c.mu[k];
                assert_close(phi[12 + n + k], qddot, 1e-11, "qddot");
                assert_eq!(phi[12 + k], qd[k], "d/dt q = qdot");
            }
        }
    }
}

#[test]
fn closed_loop_cancels_the_gyroscopic_terms() {
    // A wdot = -k w + tau + sum (kappa/mu) b q in both formulations.
    let mut rng = Rng::spread(5);
    for formulation in Formulation::ALL {
        for spec in specs(formulation) {
            let eval = Evaluator::from_spec(&spec).unwrap();
            let c = eval.constants();
            let n = c.modal_count();
            let [a1, a2, a3] = spec.control.alpha;
            for _ in 0..30 {
                let x = rng.state(eval.dim(), false);
                let phi = eval.closed_loop(&x).unwrap();
                let wdot = Vector3::new(phi[9], phi[10], phi[11]);
                let g = |i: usize, j: usize| x[3 * (i - 1) + (j - 1)];
                let tau = Vector3::new(
                    a2 * g(2, 3) - a3 * g(3, 2),
                    a3 * g(3, 1) - a1 * g(1, 3),
                    a1 * g(1, 2) - a2 * g(2, 1),
                );
                let mut want = -spec.control.k * rate(&x) + tau;
                for k in 0..n {
                    want += Vector3::from(c.b[k]) * (c.kappa[k] / c.mu[k] * x[12 + k]);
                }
                let got = mat(&c.a_matrix) * wdot;
                for i in 0..3 {
                    assert_close(got[i], want[i], 1e-11, &format!("{formulation}: A wdot"));
                }
            }
        }
    }
}

#[test]
fn cached_factorisation_matches_a_fresh_lu_and_rhs_into() {
    let mut rng = Rng::spread(6);
    for formulation in Formulation::ALL {
        for spec in specs(formulation) {
            let eval = Evaluator::from_spec(&spec).unwrap();
            for _ in 0..20 {
                let x = rng.state(eval.dim(), false);
                let f = [rng.signed(), rng.signed(), rng.signed()];
                let cached = eval.rhs(&x, f).unwrap();
                let fresh = eval.rhs_uncached(&x, f).unwrap();
                for (a, b) in cached.iter().zip(&fresh) {
                    assert_close(*a, *b, 1e-12, "cached vs fresh LU");
                }
                let mut out = vec![f64::NAN; eval.dim()];
                eval.rhs_into(&x, f, &mut out).unwrap();
                assert_eq!(out, cached);
                eval.closed_loop_into(&x, &mut out).unwrap();
                assert_eq!(out, eval.closed_loop(&x).unwrap());
            }
        }
    }
}

#[test]
fn lyapunov_gradient_matches_central_differences() {
    let mut rng = Rng::spread(7);
    for spec in specs(Formulation::Consistent) {
        let eval = Evaluator::from_spec(&spec).unwrap();
        let x = rng.state(eval.dim(), false);
        let grad = eval.lyapunov_gradient(&x).unwrap();
        let h = 1e-5;
        for i in 0..eval.dim() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[i] += h;
            xm[i] -= h;
            // V is quadratic: central differences are exact up to rounding.
            let fd = (eval.lyapunov(&xp).unwrap() - eval.lyapunov(&xm).unwrap()) / (2.0 * h);
            assert_close(grad[i], fd, 1e-7, &format!("{}: dV/dx{i}", spec.name));
        }
        assert_eq!(eval.lyapunov(&vec![0.0; eval.dim()]).unwrap(), 0.0);
    }
}

#[test]
fn poisson_equations_are_z_n_15_and_keep_g_orthogonal() {
    let mut rng = Rng::spread(8);
    let eval = Evaluator::from_spec(&generic_spec(Formulation::Consistent)).unwrap();
    for trial in 0..100 {
        let x = rng.state(eval.dim(), trial % 2 == 0);
        let d = eval.rhs(&x, [0.0; 3]).unwrap();
        let g = |i: usize, j: usize| x[3 * (i - 1) + (j - 1)];
        let (w1, w2, w3) = (x[9], x[10], x[11]);
        // (Z-N-15), written out as in the paper.
        let printed = [
            w3 * g(1, 2) - w2 * g(1, 3),
            w1 * g(1, 3) - w3 * (g(1, 1) + 1.0),
            w2 * (g(1, 1) + 1.0) - w1 * g(1, 2),
            w3 * (g(2, 2) + 1.0) - w2 * g(2, 3),
            w1 * g(2, 3) - w3 * g(2, 1),
            w2 * g(2, 1) - w1 * (g(2, 2) + 1.0),
            w3 * g(3, 2) - w2 * (g(3, 3) + 1.0),
            w1 * (g(3, 3) + 1.0) - w3 * g(3, 1),
            w2 * g(3, 1) - w1 * g(3, 2),
        ];
        for (i, want) in printed.iter().enumerate() {
            assert_close(d[i], *want, 1e-15, "Poisson");
        }
        // d/dt (G G^T) = Gdot G^T + G Gdot^T = 0, G = g~ + Id.
        let big_g = Matrix3::from_fn(|i, j| x[3 * i + j] + if i == j { 1.0 } else { 0.0 });
        let g_dot = Matrix3::from_fn(|i, j| d[3 * i + j]);
        let drift = g_dot * big_g.transpose() + big_g * g_dot.transpose();
        assert!(drift.abs().max() < 1e-14, "d/dt G G^T = {drift}");
        if trial % 2 == 0 {
            let orth = big_g * big_g.transpose() - Matrix3::identity();
            assert!(orth.abs().max() < 1e-14, "random G is orthogonal");
        }
    }
}

/// Classical RK4 on the closed loop.
fn integrate(eval: &Evaluator, x0: &[f64], dt: f64, steps: usize) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut path = vec![x.clone()];
    let axpy = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + h * b).collect()
    };
    for _ in 0..steps {
        let k1 = eval.closed_loop(&x).unwrap();
        let k2 = eval.closed_loop(&axpy(&x, &k1, dt / 2.0)).unwrap();
        let k3 = eval.closed_loop(&axpy(&x, &k2, dt / 2.0)).unwrap();
        let k4 = eval.closed_loop(&axpy(&x, &k3, dt)).unwrap();
        for i in 0..x.len() {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        path.push(x.clone());
    }
    path
}

#[test]
fn consistent_closed_loop_from_the_papers_initial_state() {
    let mut spec = paper_spec();
    spec.formulation = Formulation::Consistent;
    let eval = Evaluator::from_spec(&spec).unwrap();
    let x0 = paper_initial_state(eval.dim());
    let path = integrate(&eval, &x0, 0.005, 4000);
    let values: Vec<f64> = path.iter().map(|x| eval.lyapunov(x).unwrap()).collect();
    for pair in values.windows(2) {
        assert!(
            pair[1] <= pair[0] + 1e-9,
            "V rose: {} -> {}",
            pair[0],
            pair[1]
        );
    }
    let norm = |x: &Vec<f64>| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let end = path.last().unwrap();
    println!(
        "consistent, k = 5: |X(0)| = {}, |X(20)| = {}, V(0) = {}, V(20) = {}",
        norm(&path[0]),
        norm(end),
        values[0],
        values[values.len() - 1]
    );
    assert!(norm(end) < 0.1 * norm(&path[0]), "|X(20)| = {}", norm(end));
    let big_g = Matrix3::from_fn(|i, j| end[3 * i + j] + if i == j { 1.0 } else { 0.0 });
    let orth = (big_g * big_g.transpose() - Matrix3::identity())
        .abs()
        .max();
    assert!(orth < 1e-8, "G G^T - Id = {orth}");
}

fn message(spec: &Spec) -> String {
    Evaluator::from_spec(spec).unwrap_err().to_string()
}

#[test]
fn indefinite_a_is_refused_with_the_exact_message() {
    let mut spec = paper_spec();
    spec.body.inertia = [-1.0, 1.0, 1.0];
    assert_eq!(
        message(&spec),
        "A = I + J - C (formulation \"paper\") is not positive definite: \
         leading principal minor 1 is -1e0"
    );
    // Minor 2 is L11 L22 = I2 + J22 - C22 = -1 up to the rounding of J22 - C22.
    spec.body.inertia = [1.0, -1.0, 1.0];
    let err = Evaluator::from_spec(&spec).unwrap_err();
    let Error::NotPositiveDefinite {
        minor: 2, value, ..
    } = err
    else {
        panic!("expected minor 2, got {err:?}");
    };
    assert_close(value, -1.0, 1e-14, "minor 2");
    assert_eq!(
        err.to_string(),
        format!(
            "A = I + J - C (formulation \"paper\") is not positive definite: \
             leading principal minor 2 is {value:e}"
        )
    );
    spec.body.inertia = [1.0, 1.0, -30.0];
    let err = Evaluator::from_spec(&spec).unwrap_err();
    let Error::NotPositiveDefinite {
        formulation,
        minor,
        value,
    } = err
    else {
        panic!("expected NotPositiveDefinite, got {err:?}");
    };
    assert_eq!((formulation, minor), (Formulation::Paper, 3));
    // L = diag(1, 1, I3 + J33), J33 = 56/3.
    assert_close(value, -30.0 + 56.0 / 3.0, 1e-13, "minor 3");
    assert_eq!(
        err.to_string(),
        format!(
            "A = I + J - C (formulation \"paper\") is not positive definite: \
             leading principal minor 3 is {value:e}"
        )
    );

    // Consistent: S11 = I1 + J11 - 4 b_x^2 is positive for I1 = -1, not for I1 = -100.
    spec.formulation = Formulation::Consistent;
    spec.body.inertia = [-1.0, 1.0, 1.0];
    assert!(Evaluator::from_spec(&spec).is_ok());
    spec.body.inertia = [-100.0, 1.0, 1.0];
    let s11 = PlateConstants::new(&spec, Formulation::Consistent)
        .unwrap()
        .schur[0][0];
    assert!(s11 < 0.0);
    assert_eq!(
        message(&spec),
        format!(
            "A = I + J - sum b b^T / mu (formulation \"consistent\") is not positive definite: \
             leading principal minor 1 is {s11:e}"
        )
    );
    // The paper's "J = I" read literally (A = I + J - C with J := I): the README's model section says A is
    // then indefinite; here the frozen inertia cannot be overridden, so a bare negative body
    // stands in, and `new` with an explicit formulation overrides the spec's.
    assert!(Evaluator::new(&spec, Formulation::Paper, 1.0, [1.0; 3]).is_err());
}

#[test]
fn wrong_lengths_are_errors_not_panics() {
    let eval = Evaluator::from_spec(&paper_spec()).unwrap();
    assert_eq!(eval.dim(), 16);
    let short = vec![0.0; 15];
    let want = Error::StateLength {
        expected: 16,
        found: 15,
    };
    assert_eq!(eval.rhs(&short, [0.0; 3]).unwrap_err(), want);
    assert_eq!(eval.rhs_uncached(&short, [0.0; 3]).unwrap_err(), want);
    assert_eq!(eval.control(&short).unwrap_err(), want);
    assert_eq!(eval.closed_loop(&short).unwrap_err(), want);
    assert_eq!(eval.lyapunov(&short).unwrap_err(), want);
    assert_eq!(eval.lyapunov_gradient(&short).unwrap_err(), want);
    assert_eq!(
        eval.rhs(&[], [0.0; 3]).unwrap_err(),
        Error::StateLength {
            expected: 16,
            found: 0
        }
    );
    let x = vec![0.0; 16];
    let mut out = vec![0.0; 17];
    assert_eq!(
        eval.rhs_into(&x, [0.0; 3], &mut out).unwrap_err(),
        Error::StateLength {
            expected: 16,
            found: 17
        }
    );
    assert_eq!(want.to_string(), "state vector has length 15, expected 16");
}

#[test]
fn specs_built_in_code_are_checked() {
    let mut spec = paper_spec();
    spec.plates[1].density = 0.0;
    assert!(matches!(
        Evaluator::from_spec(&spec),
        Err(Error::InvalidSpec { .. })
    ));
    let mut spec = paper_spec();
    spec.plates[0].size[1] = f64::NAN;
    assert!(matches!(
        Evaluator::from_spec(&spec),
        Err(Error::InvalidSpec { .. })
    ));
    let mut spec = paper_spec();
    spec.plates[0].modes = [33, 1];
    assert!(matches!(
        Evaluator::from_spec(&spec),
        Err(Error::InvalidSpec { .. })
    ));
    // A NaN inertia fails Sylvester's test rather than slipping through.
    let mut spec = paper_spec();
    spec.body.inertia[0] = f64::NAN;
    assert!(Evaluator::from_spec(&spec).is_err());
}

#[test]
fn from_spec_uses_the_specs_formulation_and_gains() {
    let mut rng = Rng::spread(9);
    for formulation in Formulation::ALL {
        let spec = generic_spec(formulation);
        let a = Evaluator::from_spec(&spec).unwrap();
        let b = Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha).unwrap();
        assert_eq!(a.formulation(), formulation);
        assert_eq!(a.constants().formulation, formulation);
        let x = rng.state(a.dim(), false);
        assert_eq!(a.closed_loop(&x).unwrap(), b.closed_loop(&x).unwrap());
        assert_eq!(a.control(&x).unwrap(), b.control(&x).unwrap());
    }
}

#[test]
fn print_the_papers_numbers() {
    // Not a check: the numbers the report quotes (run with --nocapture).
    for formulation in Formulation::ALL {
        let mut spec = paper_spec();
        spec.formulation = formulation;
        let eval = Evaluator::from_spec(&spec).unwrap();
        let c = eval.constants();
        println!("== paper spec, formulation {formulation}");
        println!("points per axis {:?}", c.quadrature_points);
        println!("mu {:?}", c.mu);
        println!("kappa {:?}", c.kappa);
        println!("b {:?}", c.b);
        println!("J {:?}", c.frozen_inertia);
        println!("C {:?}", c.c_matrix);
        println!("L {:?}", c.paper_l);
        println!("S {:?}", c.schur);
        println!("minors of A {:?}", oracle::leading_minors(&c.a_matrix));
        let x0 = paper_initial_state(eval.dim());
        println!("control(X0) {:?}", eval.control(&x0).unwrap());
        println!("closed_loop(X0) {:?}", eval.closed_loop(&x0).unwrap());
        println!("V(X0) {}", eval.lyapunov(&x0).unwrap());
        let mut x1 = x0.clone();
        for (i, v) in x1.iter_mut().enumerate().skip(9) {
            *v = 0.1 * i as f64;
        }
        println!("X1 = X0 with X[i] = 0.1 i for i >= 9");
        println!("closed_loop(X1) {:?}", eval.closed_loop(&x1).unwrap());
        println!("V(X1) {}", eval.lyapunov(&x1).unwrap());
    }
}
