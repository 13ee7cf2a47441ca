//! Plates with clamped and free edges, and modal damping, checked against outside numbers.
//!
//! The Ritz frequencies are compared with Leissa's tables and with the exact Levy solution of
//! a plate simply supported on two opposite edges (computed here from its own frequency
//! determinant, nothing shared with the oracle); the beam roots with their classical values;
//! mirror images and quarter turns of a plate must have the same spectrum. The damped
//! equations are checked through the energy identity of the consistent formulation, the
//! paper formulation's explicit formula, and undamped specs must evaluate bit for bit as
//! the undamped equations.

// Matrix entries read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Draws, Rng, axes_of, paper_spec};
use model_spec::{Body, Control, Damping, Edge, Formulation, Plate, Spec};
use nalgebra::{DVector, Matrix3, Matrix4, Vector3};
use oracle::beam::{BeamFunctions, beam_rule, elastic_roots};
use oracle::ritz::RitzModes;
use oracle::{Error, Evaluator, PlateConstants};
use std::f64::consts::PI;

use Edge::{Clamped as C, Free as F, SimplySupported as S};

/// A unit-density, unit-stiffness plate in the body frame, nu = 0.3, undamped.
fn plate(edges: [Edge; 4], size: [f64; 2], modes: [u32; 2]) -> Plate {
    Plate {
        name: edges.iter().map(|e| e.letter()).collect(),
        size,
        offset: [0.0; 3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        density: 1.0,
        stiffness: 1.0,
        modes,
        edges,
        poisson_ratio: Some(0.3),
        damping: Damping::none(),
    }
}

fn within(got: f64, want: f64, rel: f64) -> bool {
    (got - want).abs() <= rel * want.abs()
}

#[test]
fn square_plates_match_leissa() {
    // omega l^2 sqrt(rho / D) with l = 1, rho = 1, a = sqrt(D / rho) = 1: omega itself.
    let cases: [([Edge; 4], [f64; 5]); 2] = [
        ([C, F, F, F], [3.4917, 8.5246, 21.429, 27.331, 31.111]),
        ([C, C, C, C], [35.992, 73.413, 73.413, 108.27, 131.64]),
    ];
    for (edges, leissa) in cases {
        let p = plate(edges, [1.0, 1.0], [8, 8]);
        let omega = PlateConstants::frequencies(&p).unwrap();
        assert_eq!(omega.len(), 64);
        for (k, (&got, &want)) in omega.iter().zip(&leissa).enumerate() {
            assert!(
                within(got, want, 5e-3),
                "{}: omega_{k} = {got}, Leissa {want}",
                p.name
            );
        }
        assert!(omega.windows(2).all(|w| w[0] <= w[1]), "ascending");
    }
    // All simply supported: the sine path, pi^2 (m^2 + n^2) sorted.
    let p = plate([S; 4], [1.0, 1.0], [5, 4]);
    let omega = PlateConstants::frequencies(&p).unwrap();
    let mut want: Vec<f64> = p
        .mode_numbers()
        .map(|(m, n)| PI * PI * (m * m + n * n) as f64)
        .collect();
    want.sort_by(f64::total_cmp);
    assert_eq!(omega.len(), want.len());
    for (got, want) in omega.iter().zip(&want) {
        assert!(within(*got, *want, 1e-14), "SSSS {got} vs {want}");
    }
}

#[test]
fn ritz_on_the_sine_basis_gives_the_exact_modes() {
    // The Ritz solver itself, fed an all-S plate: the basis is then the exact modes, so
    // lambda = ((m pi / l1)^2 + (n pi / l2)^2)^2 and each mode is +-sin sin (l1 != l2 keeps
    // the spectrum simple).
    let (l1, l2) = (1.0, 1.37);
    let p = plate([S; 4], [l1, l2], [4, 3]);
    let modes = RitzModes::new(&p, 0).unwrap();
    let mut want: Vec<(f64, u32, u32)> = p
        .mode_numbers()
        .map(|(m, n)| {
            let k = PI * PI * ((m * m) as f64 / (l1 * l1) + (n * n) as f64 / (l2 * l2));
            (k * k, m, n)
        })
        .collect();
    want.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (k, &(lambda, m, n)) in want.iter().enumerate() {
        assert!(within(modes.eigenvalues()[k], lambda, 1e-13), "lambda_{k}");
        assert!(
            within(modes.mean_square()[k], l1 * l2 / 4.0, 1e-14),
            "∫phi^2"
        );
        let mut sign = 0.0;
        for &(x1, x2) in &[(0.31, 0.52), (0.77, 1.1), (0.13, 0.2)] {
            let exact = (m as f64 * PI * x1 / l1).sin() * (n as f64 * PI * x2 / l2).sin();
            let got = modes.value(k, x1, x2)[0];
            if sign == 0.0 {
                sign = (got / exact).signum();
            }
            assert!((got - sign * exact).abs() < 1e-12, "mode {k} = ({m},{n})");
        }
    }
}

#[test]
fn beam_roots_and_functions() {
    let classical: [(Edge, Edge, [f64; 3]); 4] = [
        (C, F, [1.875_104_068_7, 4.694_091_133_0, 7.854_757_438_2]),
        (C, C, [4.730_040_744_9, 7.853_204_624_1, 10.995_607_838_0]),
        (C, S, [3.926_602_312_0, 7.068_582_745_6, 10.210_176_122_8]),
        (F, F, [4.730_040_744_9, 7.853_204_624_1, 10.995_607_838_0]),
    ];
    for (l, r, want) in classical {
        let got = elastic_roots(l, r, 3);
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).abs() < 2e-10, "{l:?}-{r:?}: {g} vs {w}");
        }
        // Mirrored ends, same roots.
        assert_eq!(elastic_roots(r, l, 3), got);
    }
    // The frequency equations in forms without overflow, deep into the large roots:
    // cos b cosh b = -1 (C-F), = 1 (C-C, F-F), tan b = tanh b (C-S, S-F).
    type Equation = fn(f64) -> f64;
    let equations: [(Edge, Edge, Equation); 5] = [
        (C, F, |b| b.cos() + 1.0 / b.cosh()),
        (C, C, |b| b.cos() - 1.0 / b.cosh()),
        (F, F, |b| b.cos() - 1.0 / b.cosh()),
        (C, S, |b| b.sin() - b.cos() * b.tanh()),
        (S, F, |b| b.sin() - b.cos() * b.tanh()),
    ];
    for (l, r, residual) in equations {
        let roots = elastic_roots(l, r, 34);
        for (i, &b) in roots.iter().enumerate() {
            assert!(residual(b).abs() < 1e-13 * b, "{l:?}-{r:?} root {i}: {b}");
            // No root missed: past the first two they are pi apart.
            if i >= 2 {
                let gap = b - roots[i - 1];
                assert!(
                    (gap - PI).abs() < 0.05,
                    "{l:?}-{r:?}: roots {i} apart by {gap}"
                );
            }
        }
    }
    // Every family: orthonormal, ∫X''^2 = beta^4 (integration by parts with the end
    // conditions), the end conditions themselves, and no blow-up up to beta ~ 105.
    let ends = [C, S, F];
    let (nodes, weights) = beam_rule(0);
    for l in ends {
        for r in ends {
            let f = BeamFunctions::new(l, r, 33);
            let betas = f.betas();
            let table: Vec<Vec<[f64; 3]>> = (0..f.len())
                .map(|i| nodes.iter().map(|&x| f.derivatives(i, x)).collect())
                .collect();
            for i in 0..f.len() {
                for k in 0..f.len() {
                    let gram: f64 = (0..nodes.len())
                        .map(|q| weights[q] * table[i][q][0] * table[k][q][0])
                        .sum();
                    let want = if i == k { 1.0 } else { 0.0 };
                    assert!(
                        (gram - want).abs() < 1e-13,
                        "{l:?}-{r:?} gram {i},{k}: {gram}"
                    );
                }
                let curv: f64 = (0..nodes.len())
                    .map(|q| weights[q] * table[i][q][2] * table[i][q][2])
                    .sum();
                let b4 = betas[i].powi(4);
                assert!(
                    (curv - b4).abs() <= 1e-13 * b4.max(1.0),
                    "{l:?}-{r:?} member {i}: ∫X''^2 = {curv}, beta^4 = {b4}"
                );
                let max = table[i].iter().fold(0.0f64, |m, d| m.max(d[0].abs()));
                assert!(max < 2.0 + 1e-9, "{l:?}-{r:?} member {i}: max |X| = {max}");
                for (xi, edge) in [(0.0, l), (1.0, r)] {
                    let d = f.derivatives(i, xi);
                    let b = betas[i].max(1.0);
                    let (first, second) = match edge {
                        C => (d[0], d[1] / b),
                        S => (d[0], d[2] / (b * b)),
                        F => (d[2] / (b * b), 0.0),
                    };
                    assert!(
                        first.abs() < 1e-12 && second.abs() < 1e-12,
                        "{l:?}-{r:?} member {i} at {xi}: {d:?}"
                    );
                }
            }
        }
    }
}

/// The exact frequencies `omega l^0` (rho = a = 1) of the modes `sin(pi x1 / l1) Y(x2)` of a
/// plate simply supported at `x1 = 0, l1`, clamped at `x2 = 0`, free at `x2 = l2`: the roots
/// of the Levy determinant, ascending, above `k^2 = (pi / l1)^2`.
fn levy_scsf(l1: f64, l2: f64, nu: f64, count: usize) -> Vec<f64> {
    let k2 = (PI / l1).powi(2);
    let det = |omega: f64| -> f64 {
        // Y = A cosh(al y) + B sinh(al y) + C cos(be y) + D sin(be y).
        let al = (omega + k2).sqrt();
        let be = (omega - k2).sqrt();
        let (ch, sh) = ((al * l2).cosh(), (al * l2).sinh());
        let (c, s) = ((be * l2).cos(), (be * l2).sin());
        let moment_a = al * al - nu * k2;
        let moment_b = be * be + nu * k2;
        let shear_a = al * (al * al - (2.0 - nu) * k2);
        let shear_b = be * (be * be + (2.0 - nu) * k2);
        let m = Matrix4::new(
            1.0,
            0.0,
            1.0,
            0.0,
            0.0,
            al,
            0.0,
            be,
            moment_a * ch,
            moment_a * sh,
            -moment_b * c,
            -moment_b * s,
            shear_a * sh,
            shear_a * ch,
            shear_b * s,
            -shear_b * c,
        );
        m.determinant() / ch
    };
    let mut roots = Vec::new();
    let mut lo = k2 * (1.0 + 1e-9);
    let step = 0.05;
    let mut f_lo = det(lo);
    while roots.len() < count {
        let hi = lo + step;
        let f_hi = det(hi);
        if f_lo.signum() != f_hi.signum() {
            let (mut a, mut b, mut fa) = (lo, hi, f_lo);
            for _ in 0..200 {
                let mid = 0.5 * (a + b);
                if mid <= a || mid >= b {
                    break;
                }
                let fm = det(mid);
                if fm.signum() == fa.signum() {
                    a = mid;
                    fa = fm;
                } else {
                    b = mid;
                }
            }
            roots.push(0.5 * (a + b));
        }
        lo = hi;
        f_lo = f_hi;
    }
    roots
}

#[test]
fn one_mode_across_two_supported_edges_is_the_levy_strip() {
    // S on x0 and x1, C on y0, F on y1; M1 = 1 keeps only sin(pi x1 / l1) across: the plate
    // becomes the one-dimensional Levy problem in x2, whose exact roots bound the Ritz
    // values from below and are approached as M2 grows. Slowly: every beam function has
    // Y'' = Y''' = 0 at the free end, the plate needs Y'' = nu k^2 Y there, so the error of
    // the lowest mode falls only like 1/M2 (0.09 % at M2 = 32).
    let square = levy_scsf(1.0, 1.0, 0.3, 3);
    for (got, leissa) in square.iter().zip([12.687, 33.065, 72.398]) {
        assert!(
            within(*got, leissa, 5e-5),
            "Levy reference {got} vs Leissa {leissa}"
        );
    }
    let (l1, l2, nu) = (1.0, 0.8, 0.3);
    let exact = levy_scsf(l1, l2, nu, 4);
    let mut first_error = Vec::new();
    let mut previous: Option<Vec<f64>> = None;
    for m2 in [8, 16, 32] {
        let mut p = plate([S, C, S, F], [l1, l2], [1, m2]);
        p.poisson_ratio = Some(nu);
        let omega = PlateConstants::frequencies(&p).unwrap();
        for k in 0..4 {
            assert!(
                omega[k] >= exact[k] * (1.0 - 1e-12),
                "M2 = {m2}, mode {k}: Ritz {} below exact {}",
                omega[k],
                exact[k]
            );
            if let Some(prev) = &previous {
                assert!(
                    omega[k] <= prev[k] * (1.0 + 1e-12),
                    "Ritz values must not rise"
                );
            }
        }
        first_error.push(omega[0] / exact[0] - 1.0);
        if m2 == 32 {
            for k in 0..4 {
                let tol = if k == 0 { 1.5e-3 } else { 2e-4 };
                assert!(
                    within(omega[k], exact[k], tol),
                    "mode {k}: Ritz {} vs Levy {}",
                    omega[k],
                    exact[k]
                );
            }
        }
        // Every mode is sin(pi x1 / l1) g(x2): the ratio to the sine does not depend on x1.
        let modes = RitzModes::new(&p, 0).unwrap();
        for k in 0..modes.len() {
            for &x2 in &[0.23, 0.61, 0.79] {
                let g = |x1: f64| modes.value(k, x1, x2)[0] / (PI * x1 / l1).sin();
                let (a, b) = (g(0.17), g(0.64));
                assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "separable");
            }
        }
        previous = Some(omega);
    }
    assert!(
        first_error[2] < 0.5 * first_error[0],
        "convergence {first_error:?}"
    );
}

#[test]
fn mirror_images_and_quarter_turns_have_the_same_spectrum() {
    let (l1, l2) = (1.0, 1.4);
    let base = PlateConstants::frequencies(&plate([C, F, F, F], [l1, l2], [6, 5])).unwrap();
    // x1 -> l1 - x1 swaps x0 and x1; x2 -> l2 - x2 swaps y0 and y1; a quarter turn swaps the
    // axes (and the sides and grids with them).
    let images = [
        plate([F, F, C, F], [l1, l2], [6, 5]),
        plate([F, C, F, F], [l2, l1], [5, 6]),
        plate([F, F, F, C], [l2, l1], [5, 6]),
    ];
    for p in &images {
        let omega = PlateConstants::frequencies(p).unwrap();
        for (k, (a, b)) in base.iter().zip(&omega).enumerate() {
            assert!(within(*b, *a, 1e-10), "{}: omega_{k} {b} vs {a}", p.name);
        }
    }
    let base = PlateConstants::frequencies(&plate([S, C, S, F], [l1, l2], [4, 7])).unwrap();
    let mirrored = PlateConstants::frequencies(&plate([S, F, S, C], [l1, l2], [4, 7])).unwrap();
    for (a, b) in base.iter().zip(&mirrored) {
        assert!(within(*b, *a, 1e-10), "SCSF vs SFSC: {b} vs {a}");
    }
}

#[test]
fn modes_meet_the_geometric_edge_conditions_and_the_conventions() {
    let (l1, l2) = (1.2, 0.9);
    let p = plate([C, S, F, C], [l1, l2], [5, 6]);
    let modes = RitzModes::new(&p, 0).unwrap();
    let points: Vec<(f64, f64)> = (1..=16)
        .map(|j| {
            let j = j as f64;
            let frac = |v: f64| v - v.floor();
            (
                frac(j * 0.618_033_988_749_894_9) * l1,
                frac(j * 0.754_877_666_246_692_7) * l2,
            )
        })
        .collect();
    for k in 0..modes.len() {
        assert!(
            within(modes.mean_square()[k], l1 * l2 / 4.0, 1e-13),
            "∫phi^2"
        );
        // The sign rule: positive at the (first) largest |phi| of the 16 points.
        let values: Vec<f64> = points
            .iter()
            .map(|&(x1, x2)| modes.value(k, x1, x2)[0])
            .collect();
        let mut best = 0;
        for j in 1..16 {
            if values[j].abs() > values[best].abs() {
                best = j;
            }
        }
        assert!(values[best] > 0.0, "mode {k}: sign");
        let scale = values[best];
        for t in [0.05, 0.37, 0.81] {
            // x0 clamped: phi = dphi/dx1 = 0; y0 supported: phi = 0; y1 clamped.
            let [v, d1, _] = modes.value(k, 0.0, t * l2);
            assert!(
                v.abs() < 1e-12 * scale && d1.abs() * l1 < 1e-11 * scale,
                "x0"
            );
            let [v, _, _] = modes.value(k, t * l1, 0.0);
            assert!(v.abs() < 1e-12 * scale, "y0");
            let [v, _, d2] = modes.value(k, t * l1, l2);
            assert!(
                v.abs() < 1e-12 * scale && d2.abs() * l2 < 1e-11 * scale,
                "y1"
            );
        }
    }
    let lambda = modes.eigenvalues();
    assert!(lambda.windows(2).all(|w| w[0] <= w[1]) && lambda[0] > 0.0);
}

#[test]
fn ritz_constants_have_converged_and_are_consistent() {
    let mut p = plate([C, F, F, F], [1.1, 0.7], [9, 7]);
    p.offset = [0.2, 0.5, -0.1];
    p.axes = axes_of(Rng::spread(11).rotation());
    p.density = 1.3;
    p.stiffness = 0.6;
    let spec = single_plate(p.clone());
    let base = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    let fine = PlateConstants::with_extra_points(&spec, Formulation::Consistent, 12).unwrap();
    let omega = PlateConstants::frequencies(&p).unwrap();
    let by_modes = base.modal_frequencies();
    let b_scale = base.b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..base.modal_count() {
        assert!(within(base.mu[k], 1.3 * 1.1 * 0.7 / 4.0, 1e-13), "mu");
        assert!(within(base.kappa[k], fine.kappa[k], 1e-13), "kappa {k}");
        assert!(within(by_modes[k], omega[k], 1e-13), "omega {k}");
        for i in 0..3 {
            assert!(
                (base.b[k][i] - fine.b[k][i]).abs() < 1e-13 * b_scale,
                "b {k}"
            );
        }
        assert_eq!(base.damping[k], 0.0);
    }
    // b_k = rho ∫ (r0 x n) phi_k by brute force on a fine 2-D grid of the mode's values.
    let modes = RitzModes::new(&p, 0).unwrap();
    let rule = oracle::quadrature::GaussLegendre::new(60);
    let (x1s, w1s) = rule.on_interval(0.0, 1.1);
    let (x2s, w2s) = rule.on_interval(0.0, 0.7);
    let r = nalgebra::Matrix3::from_fn(|i, j| p.axes[j][i]);
    let n = r * Vector3::z();
    for k in [0, 1, 5, 20] {
        let mut b = Vector3::zeros();
        for (x1, w1) in x1s.iter().zip(&w1s) {
            for (x2, w2) in x2s.iter().zip(&w2s) {
                let r0 = r * (Vector3::from(p.offset) + Vector3::new(*x1, *x2, 0.0));
                b += r0.cross(&n) * (w1 * w2 * modes.value(k, *x1, *x2)[0]);
            }
        }
        b *= p.density;
        for i in 0..3 {
            assert!(
                (base.b[k][i] - b[i]).abs() < 1e-12 * b_scale,
                "b {k} brute force"
            );
        }
    }
}

#[test]
fn the_largest_grid_works() {
    let p = plate([C, F, F, F], [1.0, 1.0], [32, 32]);
    let spec = single_plate(p.clone());
    let c = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    assert_eq!(c.modal_count(), 1024);
    let omega = c.modal_frequencies();
    assert!(omega.windows(2).all(|w| w[0] <= w[1] * (1.0 + 1e-14)));
    // More basis functions can only lower the Ritz values, towards Leissa's converged ones.
    let coarse = PlateConstants::frequencies(&plate([C, F, F, F], [1.0, 1.0], [8, 8])).unwrap();
    for k in 0..5 {
        assert!(
            omega[k] <= coarse[k] && omega[k] > 0.99 * coarse[k],
            "omega_{k}"
        );
    }
}

fn single_plate(plate: Plate) -> Spec {
    let mut spec = paper_spec();
    spec.plates = vec![plate];
    spec
}

/// One cantilevered plate with uniform damping and one simply supported plate with a ratio
/// per mode, tilted and offset.
fn damped_spec(formulation: Formulation) -> Spec {
    let mut rng = Rng::spread(7);
    let mut p1 = plate([C, F, F, F], [0.9, 1.3], [3, 2]);
    p1.offset = [0.1, 0.6, 0.2];
    p1.axes = axes_of(rng.rotation());
    p1.density = 0.8;
    p1.stiffness = 0.7;
    p1.damping = Damping::uniform(0.02);
    let mut p2 = plate([S; 4], [1.2, 0.8], [2, 3]);
    p2.offset = [-0.3, 0.4, 0.1];
    let mut r = rng.rotation();
    r.iter_mut().flatten().for_each(|v| *v = -*v);
    p2.axes = axes_of(r);
    p2.density = 0.5;
    p2.stiffness = 0.9;
    p2.poisson_ratio = None;
    p2.damping = Damping::per_mode(vec![0.01, 0.0, 0.05, 0.02, 0.03, 0.1]);
    Spec {
        name: "damped".into(),
        formulation,
        body: Body {
            inertia: [3.0, 4.0, 5.0],
        },
        control: Control {
            k: 2.0,
            alpha: [0.7, 1.3, 2.0],
        },
        plates: vec![p1, p2],
        beams: Vec::new(),
        modals: Vec::new(),
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn abs_dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x * y).abs()).sum()
}

#[test]
fn damping_coefficients_follow_the_ratios() {
    let spec = damped_spec(Formulation::Consistent);
    let c = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    assert_eq!(c.damping.len(), 12);
    let omega = c.modal_frequencies();
    let ratios = [0.02; 6]
        .into_iter()
        .chain([0.01, 0.0, 0.05, 0.02, 0.03, 0.1])
        .collect::<Vec<_>>();
    for k in 0..12 {
        // d = 2 zeta sqrt(kappa mu) = 2 zeta mu omega.
        let want = 2.0 * ratios[k] * c.mu[k] * omega[k];
        assert!(
            (c.damping[k] - want).abs() <= 1e-14 * want.max(1e-300),
            "d_{k}"
        );
    }
    assert_eq!(c.damping[7], 0.0);
}

#[test]
fn damped_consistent_energy_identity_and_the_damped_paper_formula() {
    let mut rng = Rng::spread(5);
    let spec = damped_spec(Formulation::Consistent);
    let eval = Evaluator::from_spec(&spec).unwrap();
    let c = eval.constants().clone();
    let n = c.modal_count();
    let k = spec.control.k;
    let mut worst_damping: f64 = 0.0;
    for trial in 0..200 {
        let x = rng.state(eval.dim(), trial % 2 == 0);
        let grad = eval.lyapunov_gradient(&x).unwrap();
        let phi = eval.closed_loop(&x).unwrap();
        let vdot = dot(&grad, &phi);
        let w = Vector3::new(x[9], x[10], x[11]);
        let dissipation: f64 = (0..n).map(|j| c.damping[j] * x[12 + n + j].powi(2)).sum();
        let want = -k * w.norm_squared() - dissipation;
        let scale = abs_dot(&grad, &phi) + want.abs();
        assert!(
            (vdot - want).abs() <= 1e-12 * scale,
            "Vdot {vdot} vs -k|w|^2 - sum d qdot^2 {want}"
        );
        worst_damping = worst_damping.max(dissipation / scale);

        // The consistent solve equals the damped Schur elimination with A = S.
        let f = [rng.signed(), rng.signed(), rng.signed()];
        let out = eval.rhs(&x, f).unwrap();
        let (wdot, qddot) = eliminated(&c, &c.schur, &x, f);
        for i in 0..3 {
            assert!(
                (out[9 + i] - wdot[i]).abs() < 1e-12 * (1.0 + wdot.norm()),
                "wdot"
            );
        }
        for j in 0..n {
            assert!((out[12 + n + j] - qddot[j]).abs() < 1e-11 * (1.0 + qddot[j].abs()));
        }
    }
    assert!(
        worst_damping > 1e-4,
        "the damping term must matter in the check"
    );

    // Paper formulation: the explicit formula with A = L.
    let spec = damped_spec(Formulation::Paper);
    let eval = Evaluator::from_spec(&spec).unwrap();
    let c = eval.constants().clone();
    for _ in 0..100 {
        let x = rng.state(eval.dim(), false);
        let f = [rng.signed(), rng.signed(), rng.signed()];
        let out = eval.rhs(&x, f).unwrap();
        let (wdot, qddot) = eliminated(&c, &c.paper_l, &x, f);
        for i in 0..3 {
            assert!(
                (out[9 + i] - wdot[i]).abs() < 1e-13 * (1.0 + wdot.norm()),
                "wdot"
            );
        }
        for j in 0..n {
            assert!((out[12 + n + j] - qddot[j]).abs() < 1e-12 * (1.0 + qddot[j].abs()));
            assert_eq!(out[12 + j], x[12 + n + j], "qdot passes through");
        }
    }
}

/// `A wdot = f - w x K + sum b (kappa q + d qdot) / mu`,
/// `qddot = -(kappa q + d qdot) / mu - (b . wdot) / mu`, written out here.
fn eliminated(
    c: &PlateConstants,
    a: &[[f64; 3]; 3],
    x: &[f64],
    f: [f64; 3],
) -> (Vector3<f64>, Vec<f64>) {
    let n = c.modal_count();
    let w = Vector3::new(x[9], x[10], x[11]);
    let q = &x[12..12 + n];
    let qd = &x[12 + n..];
    let inertia = Matrix3::from_fn(|i, j| c.total_inertia()[i][j]);
    let b: Vec<Vector3<f64>> = c.b.iter().map(|v| Vector3::from(*v)).collect();
    let mut momentum = inertia * w;
    for j in 0..n {
        momentum += b[j] * qd[j];
    }
    let mut rhs = Vector3::from(f) - w.cross(&momentum);
    for j in 0..n {
        rhs += b[j] * ((c.kappa[j] * q[j] + c.damping[j] * qd[j]) / c.mu[j]);
    }
    let a = Matrix3::from_fn(|i, j| a[i][j]);
    let wdot = a.lu().solve(&rhs).unwrap();
    let qddot = (0..n)
        .map(|j| -(c.kappa[j] * q[j] + c.damping[j] * qd[j]) / c.mu[j] - b[j].dot(&wdot) / c.mu[j])
        .collect();
    (wdot, qddot)
}

#[test]
fn zero_damping_is_the_undamped_rhs_bit_for_bit() {
    let mut rng = Rng::spread(9);
    for formulation in Formulation::ALL {
        let base = common::generic_spec(formulation);
        let mut zero_profile = base.clone();
        for p in &mut zero_profile.plates {
            p.damping = Damping::per_mode(vec![0.0; p.mode_count()]);
        }
        let mut zero_scale = base.clone();
        for p in &mut zero_scale.plates {
            p.damping = Damping {
                scale: 0.0,
                profile: Some((0..p.mode_count()).map(|k| 0.1 + k as f64).collect()),
            };
        }
        let mut damped = base.clone();
        damped.plates[0].damping = Damping::uniform(0.05);
        let eval = Evaluator::from_spec(&base).unwrap();
        let c = eval.constants();
        assert!(c.damping.iter().all(|d| *d == 0.0));
        let others: Vec<Evaluator> = [&zero_profile, &zero_scale]
            .iter()
            .map(|s| Evaluator::from_spec(s).unwrap())
            .collect();
        let damped = Evaluator::from_spec(&damped).unwrap();
        let n = c.modal_count();
        for _ in 0..50 {
            let x = rng.state(eval.dim(), false);
            let f = [rng.signed(), rng.signed(), rng.signed()];
            let out = eval.rhs(&x, f).unwrap();
            for other in &others {
                assert_eq!(
                    other.rhs(&x, f).unwrap(),
                    out,
                    "zero damping changes nothing"
                );
                assert_eq!(
                    other.closed_loop(&x).unwrap(),
                    eval.closed_loop(&x).unwrap()
                );
            }
            // The undamped equations, spelled out with the old operation order.
            let w = Vector3::new(x[9], x[10], x[11]);
            let b: Vec<Vector3<f64>> = c.b.iter().map(|v| Vector3::from(*v)).collect();
            let mut momentum = Matrix3::from_fn(|i, j| c.total_inertia()[i][j]) * w;
            for j in 0..n {
                momentum += b[j] * x[12 + n + j];
            }
            let torque = Vector3::from(f) - w.cross(&momentum);
            let (wdot, qddot): (Vector3<f64>, Vec<f64>) = match formulation {
                Formulation::Consistent => {
                    let mut g = DVector::zeros(3 + n);
                    g.rows_mut(0, 3).copy_from(&torque);
                    for j in 0..n {
                        g[3 + j] = -c.kappa[j] * x[12 + j];
                    }
                    let a = eval.mass_matrix().clone().cholesky().unwrap().solve(&g);
                    (Vector3::new(a[0], a[1], a[2]), a.as_slice()[3..].to_vec())
                }
                Formulation::Paper => {
                    let mut body = torque;
                    for j in 0..n {
                        body += b[j] * (c.kappa[j] / c.mu[j] * x[12 + j]);
                    }
                    let l = Matrix3::from_fn(|i, j| c.paper_l[i][j]);
                    let wdot = l.lu().solve(&body).unwrap();
                    let qddot = (0..n)
                        .map(|j| -(c.kappa[j] / c.mu[j]) * x[12 + j] - b[j].dot(&wdot) / c.mu[j])
                        .collect();
                    (wdot, qddot)
                }
            };
            assert_eq!(
                &out[9..12],
                wdot.as_slice(),
                "{formulation}: wdot bit for bit"
            );
            assert_eq!(
                &out[12 + n..],
                &qddot[..],
                "{formulation}: qddot bit for bit"
            );
            assert_ne!(
                damped.rhs(&x, f).unwrap(),
                out,
                "damping must change the rhs"
            );
        }
    }
}

#[test]
fn plates_the_oracle_refuses() {
    let refused = |p: Plate| {
        let spec = single_plate(p.clone());
        let a = PlateConstants::new(&spec, Formulation::Paper);
        let b = PlateConstants::frequencies(&p);
        assert!(
            matches!(a, Err(Error::InvalidSpec { .. })),
            "{}: {a:?}",
            p.name
        );
        assert!(matches!(b, Err(Error::InvalidSpec { .. })), "{}", p.name);
    };
    let mut p = plate([C, F, F, F], [1.0, 1.0], [2, 2]);
    p.poisson_ratio = None;
    refused(p);
    let mut p = plate([C, F, F, F], [1.0, 1.0], [2, 2]);
    p.poisson_ratio = Some(0.7);
    refused(p);
    refused(plate([S, F, F, F], [1.0, 1.0], [2, 2]));
    refused(plate([F; 4], [1.0, 1.0], [2, 2]));
    let mut p = plate([S; 4], [1.0, 1.0], [2, 2]);
    p.damping = Damping::per_mode(vec![0.1; 3]);
    refused(p);
    let mut p = plate([C, F, F, F], [1.0, 1.0], [2, 2]);
    p.damping = Damping::uniform(-0.1);
    refused(p);
    let mut p = plate([S; 4], [1.0, 1.0], [2, 2]);
    p.damping = Damping::uniform(f64::NAN);
    refused(p);
    // Held by two supported edges, adjacent or opposite: accepted.
    assert!(PlateConstants::frequencies(&plate([S, S, F, F], [1.0, 1.0], [3, 3])).is_ok());
    assert!(PlateConstants::frequencies(&plate([S, F, S, F], [1.0, 1.0], [3, 3])).is_ok());
}
