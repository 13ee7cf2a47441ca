//! The quadrature constants against the paper's printed formulas and against closed forms.
//!
//! Closed forms appear only here, in the tests: the oracle itself integrates numerically.

// Matrix entries read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Draws, Rng, assert_close, axes_of, generic_spec, paper_spec};
use model_spec::{Damping, Edge, Formulation, Plate, Spec};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use oracle::PlateConstants;
use std::f64::consts::PI;

fn mat(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

fn paper_constants(modes: [u32; 2]) -> PlateConstants {
    PlateConstants::new(&paper_spec().with_modes(modes).unwrap(), Formulation::Paper).unwrap()
}

/// `∫_0^l (x + d)^2 dx`, `∫_0^l (x + d) dx`: the polynomial pieces of the paper's J_ij.
fn int_sq(l: f64, d: f64) -> f64 {
    ((l + d).powi(3) - d.powi(3)) / 3.0
}
fn int_lin(l: f64, d: f64) -> f64 {
    ((l + d).powi(2) - d.powi(2)) / 2.0
}

/// The paper's J_ij (after (Z-N-8)), summed over plates, each in its own primed frame. Valid
/// for the paper's geometry where each R_p = +-Id (so J' = R J' R^T).
fn paper_printed_j(spec: &Spec) -> [[f64; 3]; 3] {
    let mut j = [[0.0; 3]; 3];
    for p in &spec.plates {
        let ([l1, l2], [d1, d2, d3], rho) = (p.size, p.offset, p.density);
        let area = l1 * l2;
        j[0][0] += rho * (l1 * int_sq(l2, d2) + d3 * d3 * area);
        j[1][1] += rho * (l2 * int_sq(l1, d1) + d3 * d3 * area);
        j[2][2] += rho * (l2 * int_sq(l1, d1) + l1 * int_sq(l2, d2));
        j[0][1] -= rho * int_lin(l1, d1) * int_lin(l2, d2);
        j[1][2] -= rho * d3 * l1 * int_lin(l2, d2);
        j[0][2] -= rho * d3 * l2 * int_lin(l1, d1);
    }
    j[1][0] = j[0][1];
    j[2][1] = j[1][2];
    j[2][0] = j[0][2];
    j
}

#[test]
fn paper_frozen_inertia_matches_printed_formulas() {
    let spec = paper_spec();
    let c = paper_constants([1, 1]);
    let printed = paper_printed_j(&spec);
    for i in 0..3 {
        for j in 0..3 {
            assert_close(
                c.frozen_inertia[i][j],
                printed[i][j],
                1e-14,
                &format!("J{i}{j}"),
            );
        }
    }
    // The numbers themselves: J11 = 2 * 26/3, J22 = 2 * 2/3, J33 = 2 * 28/3, J12 = -2 * 2.
    assert_close(c.frozen_inertia[0][0], 52.0 / 3.0, 1e-14, "J11");
    assert_close(c.frozen_inertia[1][1], 4.0 / 3.0, 1e-14, "J22");
    assert_close(c.frozen_inertia[2][2], 56.0 / 3.0, 1e-14, "J33");
    assert_close(c.frozen_inertia[0][1], -4.0, 1e-14, "J12");
    assert!(c.frozen_inertia[0][2].abs() < 1e-14 && c.frozen_inertia[1][2].abs() < 1e-14);
}

#[test]
fn paper_l_has_the_structure_of_z_n_11_and_its_inverse_is_j_hat() {
    let spec = paper_spec();
    let c = paper_constants([1, 1]);
    let j = c.frozen_inertia;
    let inertia = spec.body.inertia;
    // (Z-N-11): L11 = I1 + sum rho d3^2 l1 l2, L12 = 0, L13 = J13, L22 = I2 + same,
    // L23 = J23, L33 = I3 + J33 (plate normals are +-e3).
    let d3_term: f64 = spec
        .plates
        .iter()
        .map(|p| p.density * p.offset[2].powi(2) * p.size[0] * p.size[1])
        .sum();
    let l = c.paper_l;
    assert_close(l[0][0], inertia[0] + d3_term, 1e-14, "L11");
    assert_close(l[1][1], inertia[1] + d3_term, 1e-14, "L22");
    assert_close(l[2][2], inertia[2] + j[2][2], 1e-14, "L33");
    assert!(l[0][1].abs() < 1e-14 && l[1][0].abs() < 1e-14, "L12 = 0");
    assert_close(l[0][2], j[0][2], 1e-14, "L13");
    assert_close(l[1][2], j[1][2], 1e-14, "L23");
    // For the paper's case: L = diag(1, 1, 1 + 56/3).
    assert_close(l[2][2], 1.0 + 56.0 / 3.0, 1e-14, "L33 value");

    // (Jinv): the paper's J-hat with its D.
    let (p1, p2) = (inertia[0] + d3_term, inertia[1] + d3_term);
    let p3 = inertia[2] + j[2][2];
    let (j13, j23) = (j[0][2], j[1][2]);
    let d = p1 * p2 * p3 - j13 * j13 * p2 - j23 * j23 * p1;
    let j_hat = Matrix3::new(
        (p2 * p3 - j23 * j23) / d,
        j13 * j23 / d,
        -p2 * j13 / d,
        j13 * j23 / d,
        (p1 * p3 - j13 * j13) / d,
        -p1 * j23 / d,
        -p2 * j13 / d,
        -p1 * j23 / d,
        p1 * p2 / d,
    );
    let inv = mat(&l).try_inverse().unwrap();
    assert!((inv - j_hat).abs().max() < 1e-14, "inv(L) vs J-hat");
}

#[test]
fn paper_c_matrix() {
    let c = paper_constants([1, 1]);
    // r0 x n = (x2 + 1, -x1, 0) on both plates.
    let want = [
        [52.0 / 3.0, -4.0, 0.0],
        [-4.0, 4.0 / 3.0, 0.0],
        [0.0, 0.0, 0.0],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert_close(c.c_matrix[i][j], want[i][j], 1e-14, &format!("C{i}{j}"));
        }
    }
}

#[test]
fn paper_modal_constants() {
    let c = paper_constants([1, 1]);
    assert_eq!(c.mu.len(), 2);
    assert_eq!(c.mode_plate, vec![0, 1]);
    assert_eq!(c.mode_numbers, vec![(1, 1), (1, 1)]);
    let pi2 = PI * PI;
    for k in 0..2 {
        assert_close(c.mu[k], 0.5, 1e-14, "mu");
        // rho a^2 beta^2 l1 l2 / 4, beta = pi^2 (1 + 1/4).
        assert_close(c.kappa[k], 25.0 * pi2 * pi2 / 128.0, 1e-13, "kappa");
        // rho ∫ (x2 + 1, -x1, 0) phi: (2/pi * 4/pi + 2/pi * 4/pi, -(1/pi)(4/pi), 0).
        assert_close(c.b[k][0], 16.0 / pi2, 1e-14, "b_x");
        assert_close(c.b[k][1], -4.0 / pi2, 1e-14, "b_y");
        assert!(c.b[k][2].abs() < 1e-15, "b_z");
    }
}

#[test]
fn paper_schur_complement_explicit() {
    let c = paper_constants([1, 1]);
    let mut s = mat(&c.total_inertia());
    for (b, mu) in c.b.iter().zip(&c.mu) {
        let b = Vector3::from(*b);
        s -= b * b.transpose() / *mu;
    }
    // And the numbers: S = I + J - 4 b b^T with b = (16, -4, 0)/pi^2.
    let b = Vector3::new(16.0, -4.0, 0.0) / (PI * PI);
    let want = Matrix3::identity() + mat(&c.frozen_inertia) - 4.0 * b * b.transpose();
    assert!((mat(&c.schur) - s).abs().max() < 1e-14);
    assert!((mat(&c.schur) - want).abs().max() < 1e-13);
    let consistent = PlateConstants::new(&paper_spec(), Formulation::Consistent).unwrap();
    assert_eq!(consistent.a_matrix, consistent.schur);
    assert_eq!(c.a_matrix, c.paper_l);
}

/// Smallest and largest eigenvalue of `S - L`.
fn gap_spectrum(c: &PlateConstants) -> (f64, f64) {
    let e = SymmetricEigen::new(mat(&c.schur) - mat(&c.paper_l)).eigenvalues;
    (e.min(), e.max())
}

#[test]
fn schur_dominates_l_and_converges_to_it() {
    // Bessel's inequality: S - L = C - sum b b^T / mu >= 0, and -> 0 as modes are added
    // (slowly: r0 x n does not vanish on the edges, so its sine coefficients decay like 1/m).
    let mut last = f64::INFINITY;
    let first = gap_spectrum(&paper_constants([1, 1])).1;
    for m in [1, 5, 15, 32] {
        let c = paper_constants([m, m]);
        let (lo, hi) = gap_spectrum(&c);
        println!("{m}x{m}: eigenvalues of S - L in [{lo:e}, {hi:e}]");
        assert!(lo >= -1e-12, "{m}x{m}: S - L has eigenvalue {lo}");
        assert!(hi < last, "{m}x{m}: gap {hi} did not decrease from {last}");
        last = hi;
    }
    assert!(last < first / 5.0, "15x15 gap {last} vs 1x1 gap {first}");
    for formulation in Formulation::ALL {
        let c = PlateConstants::new(&generic_spec(formulation), formulation).unwrap();
        let (lo, _) = gap_spectrum(&c);
        assert!(lo >= -1e-12, "generic spec: S - L has eigenvalue {lo}");
    }
}

fn single_plate_spec(plate: Plate) -> Spec {
    let mut spec = paper_spec();
    spec.plates = vec![plate];
    spec
}

#[test]
fn modal_constants_match_one_dimensional_closed_forms() {
    let (l1, l2) = (0.7, 1.3);
    let [d1, d2, d3] = [0.2, -0.3, 0.4];
    let (rho, a) = (1.7, 0.9);
    let plate = Plate {
        name: "flat".into(),
        size: [l1, l2],
        offset: [d1, d2, d3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        density: rho,
        stiffness: a,
        modes: [4, 3],
        edges: [Edge::SimplySupported; 4],
        poisson_ratio: None,
        damping: Damping::none(),
    };
    let c = PlateConstants::new(&single_plate_spec(plate), Formulation::Paper).unwrap();
    let s = |m: u32, l: f64| l * (1.0 - (-1f64).powi(m as i32)) / (m as f64 * PI);
    let xs = |m: u32, l: f64| -(-1f64).powi(m as i32) * l * l / (m as f64 * PI);
    let mut k = 0;
    for m in 1..=4u32 {
        for n in 1..=3u32 {
            assert_eq!(c.mode_numbers[k], (m, n), "state order: m outer, n inner");
            assert_close(c.mu[k], rho * l1 * l2 / 4.0, 1e-14, "mu");
            let beta = PI * PI * ((m * m) as f64 / (l1 * l1) + (n * n) as f64 / (l2 * l2));
            let kappa = rho * a * a * beta * beta * l1 * l2 / 4.0;
            assert!((c.kappa[k] - kappa).abs() <= 1e-14 * kappa, "kappa {m},{n}");
            // r0 x e3 = (x2 + d2, -(x1 + d1), 0).
            let bx = rho * (s(m, l1) * xs(n, l2) + d2 * s(m, l1) * s(n, l2));
            let by = -rho * (xs(m, l1) * s(n, l2) + d1 * s(m, l1) * s(n, l2));
            assert!((c.b[k][0] - bx).abs() < 1e-15, "b_x {m},{n}");
            assert!((c.b[k][1] - by).abs() < 1e-15, "b_y {m},{n}");
            assert!(c.b[k][2].abs() < 1e-15, "b_z {m},{n}");
            k += 1;
        }
    }
}

#[test]
fn constants_rotate_covariantly() {
    // For r0 = R r, n = R e3: J = R J' R^T, C = R C' R^T, b = det(R) R b', mu, kappa unchanged.
    let mut rng = Rng::spread(7);
    for case in 0..6 {
        let mut r = rng.rotation();
        if case % 2 == 1 {
            r.iter_mut().flatten().for_each(|v| *v = -*v);
        }
        let local = Plate {
            name: "p".into(),
            size: [0.9, 1.4],
            offset: [0.1, 0.6, -0.35],
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            density: 0.8,
            stiffness: 0.6,
            modes: [3, 2],
            edges: [Edge::SimplySupported; 4],
            poisson_ratio: None,
            damping: Damping::none(),
        };
        let rotated = Plate {
            axes: axes_of(r),
            ..local.clone()
        };
        let cl = PlateConstants::new(&single_plate_spec(local), Formulation::Paper).unwrap();
        let cr = PlateConstants::new(&single_plate_spec(rotated), Formulation::Paper).unwrap();
        let rm = mat(&r);
        let det = rm.determinant();
        let j = rm * mat(&cl.frozen_inertia) * rm.transpose();
        let cc = rm * mat(&cl.c_matrix) * rm.transpose();
        assert!(
            (mat(&cr.frozen_inertia) - j).abs().max() < 1e-13,
            "J, case {case}"
        );
        assert!(
            (mat(&cr.c_matrix) - cc).abs().max() < 1e-13,
            "C, case {case}"
        );
        for k in 0..cl.mu.len() {
            let b = det * rm * Vector3::from(cl.b[k]);
            assert!(
                (Vector3::from(cr.b[k]) - b).abs().max() < 1e-14,
                "b, case {case}"
            );
            assert_close(cr.mu[k], cl.mu[k], 1e-14, "mu");
            assert_close(cr.kappa[k], cl.kappa[k], 1e-14, "kappa");
        }
    }
}

#[test]
fn default_quadrature_order_has_converged_at_the_mode_limit() {
    let plate = Plate {
        name: "big".into(),
        size: [1.3, 0.8],
        offset: [0.2, 0.4, 0.3],
        axes: axes_of(Rng::spread(3).rotation()),
        density: 1.1,
        stiffness: 0.7,
        modes: [32, 32],
        edges: [Edge::SimplySupported; 4],
        poisson_ratio: None,
        damping: Damping::none(),
    };
    let spec = single_plate_spec(plate);
    let base = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    let fine = PlateConstants::with_extra_points(&spec, Formulation::Consistent, 40).unwrap();
    assert!(fine.quadrature_points[0] == base.quadrature_points[0] + 40);
    let b_scale = base.b.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for k in 0..base.mu.len() {
        assert_close(base.mu[k], fine.mu[k], 1e-14, "mu");
        assert_close(base.mu[k], 1.1 * 1.3 * 0.8 / 4.0, 1e-14, "mu closed form");
        let rel = (base.kappa[k] - fine.kappa[k]).abs() / fine.kappa[k];
        assert!(rel < 1e-13, "kappa {k}: rel {rel}");
        for i in 0..3 {
            assert!(
                (base.b[k][i] - fine.b[k][i]).abs() < 1e-14 * b_scale,
                "b {k}"
            );
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            assert_close(
                base.frozen_inertia[i][j],
                fine.frozen_inertia[i][j],
                1e-14,
                "J",
            );
            assert_close(base.c_matrix[i][j], fine.c_matrix[i][j], 1e-14, "C");
        }
    }
}

#[test]
fn matrices_are_symmetric_and_a_body_alone_has_no_plate_terms() {
    for formulation in Formulation::ALL {
        let c = PlateConstants::new(&generic_spec(formulation), formulation).unwrap();
        for m in [c.frozen_inertia, c.c_matrix, c.paper_l, c.schur, c.a_matrix] {
            for i in 0..3 {
                for j in 0..3 {
                    assert_eq!(m[i][j], m[j][i]);
                }
            }
        }
        assert_eq!(c.mu.len(), 6 + 1 + 6);
    }
    let mut bare = paper_spec();
    bare.plates.clear();
    let c = PlateConstants::new(&bare, Formulation::Paper).unwrap();
    assert_eq!(c.frozen_inertia, [[0.0; 3]; 3]);
    assert_eq!(c.schur, c.paper_l);
    assert_eq!(c.modal_count(), 0);
}
