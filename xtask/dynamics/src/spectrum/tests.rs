//! The structured solver against the dense eigen-solver of the same linearisation, on random
//! models with every kind of deflation: zero couplings, groups of equal modes, axes without
//! attitude stiffness, no gain, structural damping.

use super::*;
use seeded::Rng;

/// A random positive definite `A`, `N` modes with random frequencies, masses and couplings.
fn random_model(rng: &mut Rng, n: usize, damped: bool) -> LinearModel {
    let r = seeded::rotation(rng);
    let d = [
        rng.uniform(1.0, 3.0),
        rng.uniform(1.0, 3.0),
        rng.uniform(1.0, 3.0),
    ];
    let mut mass = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            mass[i][j] = (0..3).map(|l| r[i][l] * d[l] * r[j][l]).sum();
        }
    }
    let modes = (0..n)
        .map(|_| LinearMode {
            omega_squared: rng.uniform(0.5, 400.0),
            damping_rate: if damped { rng.uniform(0.0, 0.3) } else { 0.0 },
            mass: rng.uniform(0.2, 2.0),
            coupling: [rng.signed() * 0.3, rng.signed() * 0.3, rng.signed() * 0.3],
        })
        .collect();
    LinearModel {
        mass,
        gain: rng.uniform(0.5, 5.0),
        spring: [
            rng.uniform(0.5, 3.0),
            rng.uniform(0.5, 3.0),
            rng.uniform(0.5, 3.0),
        ],
        modes,
    }
}

fn mismatch(a: &[Complex64], b: &[Complex64]) -> f64 {
    assert_eq!(a.len(), b.len(), "eigenvalue counts differ");
    relative_mismatch(a, b)
}

/// `|J v - s v| / (|J| |v|)` of every eigenpair against the dense Jacobian.
fn worst_residual(model: &LinearModel, spectrum: &Spectrum) -> f64 {
    let j = model.jacobian();
    let jc = j.map(|x| Complex64::new(x, 0.0));
    let scale = j.norm();
    (0..spectrum.pairs.len())
        .map(|i| {
            let v = DVector::from_vec(spectrum.vector(model, i));
            let r = &jc * &v - v.map(|x| x * spectrum.pairs[i].value);
            r.norm() / (scale * v.norm())
        })
        .fold(0.0, f64::max)
}

fn check(model: &LinearModel, tolerance: f64) {
    let spectrum = solve(model).expect("structured solve");
    let structured = spectrum.values();
    assert_eq!(structured.len(), model.dim());
    let dense = model.dense_eigenvalues();
    let m = mismatch(&structured, &dense);
    assert!(m <= tolerance, "structured vs dense: {m:e}");
    let r = worst_residual(model, &spectrum);
    assert!(r <= 1e-12, "eigenvector residual {r:e}");
}

#[test]
fn random_models_agree_with_the_dense_solver() {
    let mut rng = Rng::new(21);
    for (n, damped) in [(0, false), (1, false), (5, true), (40, false), (60, true)] {
        let model = random_model(&mut rng, n, damped);
        check(&model, 1e-11);
    }
}

#[test]
fn zero_couplings_and_equal_groups_are_deflated() {
    let mut rng = Rng::new(22);
    let mut model = random_model(&mut rng, 12, false);
    // Modes 0..4: a group of four equal modes (their couplings span three dimensions, so one
    // combination does not reach the body); mode 5 exerts no torque; modes 6, 7 mirror each
    // other (equal mode, equal coupling).
    for k in 1..4 {
        model.modes[k].omega_squared = model.modes[0].omega_squared;
        model.modes[k].damping_rate = model.modes[0].damping_rate;
    }
    model.modes[5].coupling = [0.0; 3];
    model.modes[7] = model.modes[6];
    check(&model, 1e-11);
    let spectrum = solve(&model).unwrap();
    let decoupled = spectrum.pairs.iter().filter(|p| p.is_decoupled()).count();
    // One combination of the group of four, mode 5, and the antisymmetric pair of 6 and 7:
    // two eigenvalues each.
    assert_eq!(decoupled, 6);
}

#[test]
fn axes_without_stiffness_or_gain_give_exact_zeros() {
    let mut rng = Rng::new(23);
    for (gain, spring) in [
        (2.0, [0.0, 1.5, 2.0]),
        (0.0, [0.0, 0.0, 0.0]),
        (0.0, [1.0, 2.0, 0.5]),
        (3.0, [0.0, 0.0, 0.0]),
    ] {
        let mut model = random_model(&mut rng, 8, false);
        model.gain = gain;
        model.spring = spring;
        let spectrum = solve(&model).expect("structured solve");
        let structured = spectrum.values();
        let zeros = structured.iter().filter(|z| z.norm() == 0.0).count();
        let free = spring.iter().filter(|&&p| p == 0.0).count();
        assert_eq!(zeros, free * if gain > 0.0 { 1 } else { 2 });
        // The dense solver puts the Jacobian's zeros (a Jordan pair with k = 0) at rounding
        // level: compare the rest.
        let dense = model.dense_eigenvalues();
        assert!(mismatch(&structured, &dense) <= 1e-7);
        let nonzero = |v: &[Complex64]| {
            let mut out: Vec<Complex64> = v.to_vec();
            out.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
            out.split_off(zeros)
        };
        assert!(mismatch(&nonzero(&structured), &nonzero(&dense)) <= 1e-11);
    }
}

#[test]
fn a_body_without_plates_with_equal_axes_has_triple_roots() {
    // I = Id, P = 2 Id, k = 5: s^2 + 5 s + 2 three times on each root.
    let model = LinearModel {
        mass: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        gain: 5.0,
        spring: [2.0; 3],
        modes: Vec::new(),
    };
    check(&model, 1e-12);
}

#[test]
fn group_rotation_is_orthogonal_and_separates_the_null_space() {
    let u = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
    let (columns, rank) = group_rotation(&u);
    assert_eq!(rank, 2);
    for a in 0..3 {
        for b in 0..3 {
            let dot: f64 = (0..3).map(|i| columns[a][i] * columns[b][i]).sum();
            assert!((dot - if a == b { 1.0 } else { 0.0 }).abs() < 1e-14);
        }
    }
    // The third column combines the couplings to zero: (1, -1, 0) / sqrt 2 up to sign.
    let combined: Vec<f64> = (0..3)
        .map(|r| (0..3).map(|i| columns[2][i] * u[i][r]).sum())
        .collect();
    assert!(combined.iter().all(|x| x.abs() < 1e-14));
}

/// Couplings that fall off as the plates' do (here as `1/k^4`): the high modes' roots sit
/// within `1e-10` of their poles and their eigenvectors have a body part many orders below the
/// mode's own amplitude; the balanced null vector keeps the backward error at rounding level.
#[test]
fn weakly_coupled_modes_keep_the_backward_error_at_rounding() {
    let mut rng = Rng::new(24);
    let mut model = random_model(&mut rng, 80, true);
    for (k, m) in model.modes.iter_mut().enumerate() {
        let fall = 1.0 / ((k + 1) as f64).powi(4);
        m.omega_squared = (10.0 * (k + 1) as f64).powi(2);
        for c in &mut m.coupling {
            *c *= fall;
        }
    }
    let spectrum = solve(&model).expect("structured solve");
    assert!(
        spectrum.backward_error <= 1e-13,
        "{:e}",
        spectrum.backward_error
    );
    check(&model, 1e-11);
}
