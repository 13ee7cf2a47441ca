//! Euler–Bernoulli beams in the oracle, checked against outside numbers and identities:
//! the clamped-free roots, the tip conditions and the mass orthogonality of the modes with a
//! tip body, `kappa = omega^2 mu`, the sum rule `sum b b^T / mu -> C_b` from below (Bessel),
//! the exact hub-beam frequency equation (its tabulated roots, and the linearised 3-D model
//! reproducing it in both bending planes, with and without tip bodies, also in a mirrored
//! frame), the damped Lyapunov identity with plates and beams, and the refusals.

// Matrix entries read best with explicit indices.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Draws, Rng, axes_of, generic_spec};
use model_spec::{Beam, Body, Control, Damping, Formulation, Spec};
use nalgebra::{DMatrix, Matrix3, SymmetricEigen, Vector3};
use oracle::cantilever::{self, CantileverMode};
use oracle::hub_beam::HubBeam;
use oracle::quadrature::GaussLegendre;
use oracle::{Error, Evaluator, PlateConstants};

const IDENTITY_AXES: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A beam along e1 from `(r, 0, 0)`, undamped, without a tip body.
fn beam_along_e1(r: f64, modes: [u32; 2]) -> Beam {
    Beam {
        name: "boom".into(),
        root: [r, 0.0, 0.0],
        axes: IDENTITY_AXES,
        length: 2.0,
        mass_per_length: 0.7,
        bending_stiffness: [1.3, 2.9],
        modes,
        tip_mass: 0.0,
        tip_inertia: 0.0,
        tip_axial_inertia: 0.0,
        damping: Damping::none(),
    }
}

fn beam_spec(inertia: [f64; 3], beams: Vec<Beam>) -> Spec {
    Spec {
        name: "beams".into(),
        formulation: Formulation::Consistent,
        body: Body { inertia },
        control: Control {
            k: 0.0,
            alpha: [0.0; 3],
        },
        plates: Vec::new(),
        beams,
        modals: Vec::new(),
    }
}

fn mat(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn abs_dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x * y).abs()).sum()
}

#[test]
fn clamped_free_roots_are_the_tabulated_ones() {
    let want = [1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349];
    let got = cantilever::roots(0.0, 0.0, 4);
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-10, "root {g} vs {w}");
    }
    // Asymptotically (2k - 1) pi / 2: the 64th root, the largest a beam plane may use.
    let many = cantilever::roots(0.0, 0.0, 64);
    let last = 127.0 * std::f64::consts::PI / 2.0;
    assert!((many[63] - last).abs() < 1e-12 * last, "{}", many[63]);
    for k in 0..64 {
        // 1 + cos cosh = 0, written as cos = -1/cosh (no overflow).
        let l = many[k];
        assert!((l.cos() + 1.0 / l.cosh()).abs() < 1e-13, "root {k}: {l}");
    }
}

/// The tip conditions evaluated on the mode itself, as relative residuals:
/// `phi''(1) - lambda^4 j phi'(1)` and `phi'''(1) + lambda^4 m phi(1)` (in `xi`), each against
/// the size of its terms before they cancel (`lambda^n` times the O(1) amplitudes of the four
/// exponentials and trigonometric functions). The tip term `lambda^5 j phi'` is that large
/// although `phi'(1)` itself is small: a root good to one ulp leaves `~lambda ulp` of it.
fn tip_residuals(mode: &CantileverMode, m: f64, j: f64) -> [f64; 2] {
    let [p0, p1, p2, p3] = mode.shape(1.0);
    let l = mode.lambda;
    let l4 = l.powi(4);
    let amplitude = 1.0 + mode.sigma.abs() + mode.tau.abs();
    let moment = (p2 - l4 * j * p1).abs() / ((l * l + l4 * j * l) * amplitude);
    let shear = (p3 + l4 * m * p0).abs() / ((l * l * l + l4 * m) * amplitude);
    [moment, shear]
}

const TIP_BODIES: [(f64, f64); 5] = [(0.0, 0.0), (0.5, 0.0), (0.0, 0.02), (0.3, 0.01), (2.0, 0.3)];

#[test]
fn tip_body_roots_satisfy_the_tip_conditions() {
    for (m, j) in TIP_BODIES {
        let modes = cantilever::modes(m, j, 64);
        for (k, mode) in modes.iter().enumerate() {
            // The expanded determinant against the 2x2 matrix of the rows, written out
            // directly in scaled form (every entry divided by cosh lambda).
            let l = mode.lambda;
            let (s, c) = l.sin_cos();
            let (ch, th) = (1.0, l.tanh());
            let sech = 1.0 / l.cosh();
            let l3 = l * l * l;
            let a1 = ch + c * sech - l3 * j * (th + s * sech);
            let b1 = th + s * sech - l3 * j * (ch - c * sech);
            let a2 = th - s * sech + l * m * (ch - c * sech);
            let b2 = ch + c * sech + l * m * (th - s * sech);
            let det = a1 * b2 - a2 * b1;
            let size = (a1 * b2).abs() + (a2 * b1).abs();
            // The 2x2 form cancels terms of size 1 down to e^-lambda: it confirms the root
            // only to rounding of its entries; the tip conditions below are the sharp check.
            assert!(
                det.abs() < 1e-13 * size,
                "m {m} j {j} mode {k}: det {det:e} of size {size:e}"
            );
            let [moment, shear] = tip_residuals(mode, m, j);
            assert!(
                moment < 1e-10 && shear < 1e-10,
                "m {m} j {j} mode {k} (lambda {l}): tip residuals {moment:e} {shear:e}"
            );
            // Clamped root.
            let [p0, p1, _, _] = mode.shape(0.0);
            assert!(p0.abs() < 1e-13 && p1.abs() < 1e-13 * l);
        }
        for w in modes.windows(2) {
            assert!(w[1].lambda - w[0].lambda > 1.0, "roots too close: {w:?}");
        }
    }
    // A tip body lowers every frequency (Rayleigh).
    let bare = cantilever::roots(0.0, 0.0, 8);
    let loaded = cantilever::roots(0.3, 0.01, 8);
    for (b, l) in bare.iter().zip(&loaded) {
        assert!(l < b, "{l} !< {b}");
    }
}

/// The composite rule on `[0, 1]` used by the tests' own integrals: 80 panels of 24 points,
/// finer than the oracle's.
fn test_rule() -> (Vec<f64>, Vec<f64>) {
    GaussLegendre::new(24).on_panels(0.0, 1.0, 80)
}

#[test]
fn modes_are_orthogonal_in_the_mass_inner_product_with_the_tip_body() {
    let (xs, ws) = test_rule();
    for (m, j) in TIP_BODIES {
        let modes = cantilever::modes(m, j, 64);
        // Values at the nodes, once.
        let table: Vec<Vec<[f64; 4]>> = modes
            .iter()
            .map(|mode| xs.iter().map(|&x| mode.shape(x)).collect())
            .collect();
        let tips: Vec<[f64; 4]> = modes.iter().map(|mode| mode.shape(1.0)).collect();
        // Dimensionless (m' = l = 1): mass and stiffness inner products.
        let mass = |a: usize, b: usize| {
            let int: f64 = (0..xs.len())
                .map(|i| ws[i] * table[a][i][0] * table[b][i][0])
                .sum();
            int + m * tips[a][0] * tips[b][0] + j * tips[a][1] * tips[b][1]
        };
        let stiff = |a: usize, b: usize| -> f64 {
            (0..xs.len())
                .map(|i| ws[i] * table[a][i][2] * table[b][i][2])
                .sum()
        };
        let n = modes.len();
        let diag: Vec<f64> = (0..n).map(|a| mass(a, a)).collect();
        let kdiag: Vec<f64> = (0..n).map(|a| stiff(a, a)).collect();
        let mut worst: f64 = 0.0;
        let mut worst_k: f64 = 0.0;
        for a in 0..n {
            // phi'''' = lambda^4 phi: Rayleigh quotient = lambda^4.
            let l4 = modes[a].lambda.powi(4);
            assert!(
                (kdiag[a] / diag[a] - l4).abs() < 1e-10 * l4,
                "m {m} j {j} mode {a}: {} vs {l4}",
                kdiag[a] / diag[a]
            );
            for b in 0..a {
                worst = worst.max(mass(a, b).abs() / (diag[a] * diag[b]).sqrt());
                worst_k = worst_k.max(stiff(a, b).abs() / (kdiag[a] * kdiag[b]).sqrt());
            }
        }
        println!("m {m} j {j}: worst mass {worst:.2e}, stiffness {worst_k:.2e}");
        assert!(worst < 1e-10, "m {m} j {j}: mass orthogonality {worst:e}");
        assert!(
            worst_k < 1e-10,
            "m {m} j {j}: stiffness orthogonality {worst_k:e}"
        );
    }
}

/// A beam off every symmetry: a random frame (`det = -1` when `mirrored`), root off the
/// axes, unequal stiffnesses, a tip body.
fn generic_beam(rng: &mut Rng, name: &str, modes: [u32; 2], mirrored: bool) -> Beam {
    let mut r = rng.rotation();
    if mirrored {
        r.iter_mut().flatten().for_each(|v| *v = -*v);
    }
    Beam {
        name: name.into(),
        root: [
            0.4 * rng.signed(),
            0.8 + 0.2 * rng.signed(),
            0.3 * rng.signed(),
        ],
        axes: axes_of(r),
        length: 1.5 + 0.5 * rng.unit(),
        mass_per_length: 0.4 + 0.2 * rng.unit(),
        bending_stiffness: [0.8 + rng.unit(), 2.0 + rng.unit()],
        modes,
        tip_mass: 0.2,
        tip_inertia: 0.03,
        tip_axial_inertia: 0.01,
        damping: Damping::none(),
    }
}

#[test]
fn kappa_is_omega_squared_mu_and_frequencies_are_in_state_order() {
    let mut rng = Rng::spread(7);
    let mut bare = beam_along_e1(0.3, [64, 64]);
    bare.name = "bare".into();
    let loaded = generic_beam(&mut rng, "loaded", [64, 5], true);
    let spec = beam_spec([5.0, 6.0, 7.0], vec![bare.clone(), loaded.clone()]);
    let c = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    assert_eq!(c.modal_count(), 128 + 69);
    assert_eq!(c.beams.len(), 2);
    assert_eq!(c.beams[1].first_mode, 128);
    assert_eq!(c.mode_plate[0], 0);
    assert_eq!(c.mode_plate[128], 1);
    assert_eq!(c.mode_numbers[63], (2, 64));
    assert_eq!(c.mode_numbers[64], (3, 1));
    assert_eq!(c.mode_numbers[128 + 64], (3, 1));
    for (beam, bc) in [&bare, &loaded].into_iter().zip(&c.beams) {
        let omega = PlateConstants::beam_frequencies(beam).unwrap();
        assert_eq!(omega, bc.frequencies);
        let (m, j) = oracle::tip_parameters(beam);
        let roots = cantilever::roots(m, j, 64);
        for (slot, (plane, k)) in beam.mode_planes().enumerate() {
            let g = bc.first_mode + slot;
            let ei = beam.bending_stiffness[plane];
            let want = roots[k as usize - 1].powi(2)
                * (ei / (beam.mass_per_length * beam.length.powi(4))).sqrt();
            assert!((omega[slot] - want).abs() <= 1e-15 * want);
            let kappa = omega[slot] * omega[slot] * c.mu[g];
            assert!(
                (c.kappa[g] - kappa).abs() < 1e-10 * kappa,
                "{} slot {slot}: kappa {} vs omega^2 mu {kappa}",
                beam.name,
                c.kappa[g]
            );
        }
    }
    // The same roots as a free function of the beam: plane e'_2 first.
    let omega = PlateConstants::beam_frequencies(&loaded).unwrap();
    assert!(omega[0] < omega[63] && omega[64] > omega[0] && omega[64] < omega[1]);
}

#[test]
fn frozen_inertia_and_coupling_of_a_beam_along_e1() {
    // Closed forms for a beam on the e1 axis: J_33 = J_22 = m' ((r+l)^3 - r^3)/3 + m_t (r+l)^2
    // + j_t, J_11 = j_1; C_33 (plane e'_2) = C_22 (plane e'_3) = the same without j_1.
    let mut beam = beam_along_e1(0.4, [3, 0]);
    beam.tip_mass = 0.3;
    beam.tip_inertia = 0.05;
    beam.tip_axial_inertia = 0.02;
    let c =
        PlateConstants::new(&beam_spec([1.0; 3], vec![beam.clone()]), Formulation::Paper).unwrap();
    let (r, l, mp) = (0.4, beam.length, beam.mass_per_length);
    let lateral = mp * ((r + l).powi(3) - r.powi(3)) / 3.0 + 0.3 * (r + l).powi(2) + 0.05;
    let want_j = [[0.02, 0.0, 0.0], [0.0, lateral, 0.0], [0.0, 0.0, lateral]];
    let want_c = [[0.0, 0.0, 0.0], [0.0, lateral, 0.0], [0.0, 0.0, lateral]];
    for i in 0..3 {
        for k in 0..3 {
            assert!((c.frozen_inertia[i][k] - want_j[i][k]).abs() < 1e-13 * lateral);
            // C_b sums both planes although plane e'_3 retains no modes.
            assert!((c.c_matrix[i][k] - want_c[i][k]).abs() < 1e-13 * lateral);
        }
    }
    // Plane e'_2 couples to e3 only.
    for b in &c.b {
        assert!(b[0] == 0.0 && b[1].abs() < 1e-15 * b[2].abs());
    }
}

/// `trace(sum_k b_k b_k^T / mu_k) / trace(C_b)` of a beam with `n` modes per plane, and the
/// smallest eigenvalue of `C_b - sum` relative to the trace.
fn sum_rule(beam: &Beam, n: u32) -> (f64, f64) {
    let mut beam = beam.clone();
    beam.modes = [n, n];
    let c = PlateConstants::new(&beam_spec([1.0; 3], vec![beam]), Formulation::Paper).unwrap();
    let mut sum = Matrix3::zeros();
    for (b, mu) in c.b.iter().zip(&c.mu) {
        let b = Vector3::from(*b);
        sum += b * b.transpose() / *mu;
    }
    let cb = mat(&c.beams[0].c_matrix);
    let rest = SymmetricEigen::new(cb - sum).eigenvalues.min();
    (sum.trace() / cb.trace(), rest / cb.trace())
}

#[test]
fn the_modal_sum_approaches_the_complete_coupling_from_below() {
    let mut rng = Rng::spread(11);
    let bare = generic_beam(&mut rng, "bare", [1, 1], false);
    let bare = Beam {
        tip_mass: 0.0,
        tip_inertia: 0.0,
        tip_axial_inertia: 0.0,
        ..bare
    };
    let loaded = generic_beam(&mut rng, "loaded", [1, 1], true);
    let centred = Beam {
        name: "root at O".into(),
        root: [0.0; 3],
        ..bare.clone()
    };
    for beam in [bare, loaded, centred] {
        let mut last = 0.0;
        let mut missing = Vec::new();
        for n in [1, 2, 4, 8, 16, 32, 64] {
            let (share, rest) = sum_rule(&beam, n);
            missing.push(1.0 - share);
            println!(
                "sum rule, {}: {n:2} modes per plane capture {:.10} of trace C_b \
                 (missing {:.3e}); min eig (C_b - sum)/tr {rest:.3e}",
                beam.name,
                share,
                1.0 - share
            );
            assert!(share > last, "the share must grow with the modes");
            assert!(share < 1.0, "Bessel: the modal sum stays below C_b");
            // C_b - sum is positive semidefinite (Bessel), to rounding.
            assert!(rest > -1e-13, "C_b - sum has eigenvalue {rest:e}");
            last = share;
        }
        // The lever r_b x e'_c is constant along the beam and ∫ phi_k ~ 1/lambda_k, so
        // with the root off O the missing share falls like 1/n; with the root at O only
        // s e'_1 x e'_c is left, ∫ s phi_k ~ 1/lambda_k^2, and it falls like n^-3.
        let rate = missing[6] / missing[5];
        println!("{}: missing(64)/missing(32) = {rate:.4}", beam.name);
        if beam.root == [0.0; 3] {
            assert!(
                rate < 0.15 && last > 1.0 - 1e-5,
                "{}: {rate} {last}",
                beam.name
            );
        } else {
            assert!(rate < 0.55 && last > 0.99, "{}: {rate} {last}", beam.name);
        }
    }
}

#[test]
fn hub_beam_roots_are_the_tabulated_ones() {
    let check = |system: HubBeam, want: &[f64], tol: f64| {
        let got = system.roots(want.len());
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < tol, "{system:?}: {g} vs {w}");
        }
    };
    check(HubBeam::bare(f64::INFINITY, 0.3), &[1.87510, 4.69409], 5e-6);
    // eta -> inf is the clamped beam with the tip body too.
    for (m, j) in TIP_BODIES {
        let held = HubBeam {
            eta: f64::INFINITY,
            p: 0.2,
            m,
            j,
        };
        let want = cantilever::roots(m, j, 6);
        for (g, w) in held.roots(6).iter().zip(&want) {
            assert!((g - w).abs() < 1e-12 * w, "held hub {m} {j}: {g} vs {w}");
        }
        // A very heavy hub approaches it.
        let heavy = HubBeam { eta: 1e9, ..held };
        for (g, w) in heavy.roots(4).iter().zip(&want) {
            assert!((g - w).abs() < 1e-6 * w, "heavy hub {m} {j}: {g} vs {w}");
        }
    }
    check(HubBeam::bare(0.0, 0.0), &[3.92660, 7.06858], 5e-6);
    // tan = tanh exactly, to full precision.
    for l in HubBeam::bare(0.0, 0.0).roots(30) {
        assert!(
            (l.tan() - l.tanh()).abs() < 1e-12 * (1.0 + l.tan().abs()),
            "{l}"
        );
    }
    check(
        HubBeam::bare(1.0, 0.0),
        &[2.010003, 4.703794, 7.856824],
        5e-7,
    );
    check(
        HubBeam::bare(1.0, 0.2),
        &[2.075819, 4.730534, 7.868300],
        5e-7,
    );
}

/// The nonzero frequencies of the linearisation about rest of the `(angle, q)` subsystem:
/// rows/columns `axis` of the body and `modes` of the mass matrix, stiffness `kappa` on
/// the modes; `K v = omega^2 M v` by Cholesky reduction to a symmetric problem.
fn linear_frequencies(eval: &Evaluator, axis: usize, modes: std::ops::Range<usize>) -> Vec<f64> {
    let full = eval.mass_matrix();
    let kappa = &eval.constants().kappa;
    let index: Vec<usize> = std::iter::once(axis)
        .chain(modes.clone().map(|k| 3 + k))
        .collect();
    let n = index.len();
    let mass = DMatrix::from_fn(n, n, |a, b| full[(index[a], index[b])]);
    let stiffness = DMatrix::from_fn(n, n, |a, b| {
        if a == b && a > 0 {
            kappa[index[a] - 3]
        } else {
            0.0
        }
    });
    let factor = mass.cholesky().expect("M > 0").l();
    let inv = factor.clone().try_inverse().unwrap();
    let reduced = &inv * stiffness * inv.transpose();
    let reduced = (&reduced + reduced.transpose()) * 0.5;
    let mut eig: Vec<f64> = SymmetricEigen::new(reduced)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    eig.sort_by(f64::total_cmp);
    // The first is the rigid rotation of the free body (omega = 0).
    assert!(eig[0].abs() < 1e-10 * eig[1], "rigid mode {}", eig[0]);
    eig[1..].iter().map(|w2| w2.sqrt()).collect()
}

#[test]
fn linearised_hub_with_a_beam_has_the_exact_frequencies_in_both_planes() {
    // The truncation error grows with p (the lever r e'_1 x e'_c is constant along the beam
    // and its modal coefficients decay slowly): 8 modes per plane give < 1e-6 up to p ~ 0.3,
    // the roots farther out get 16.
    let cases = [
        // (eta, p, m, j, modes per plane)
        (1.0, 0.0, 0.0, 0.0, 8),
        (1.0, 0.2, 0.0, 0.0, 8),
        (4.0, 0.1, 0.0, 0.0, 8),
        (1.0, 0.2, 0.3, 0.01, 8),
        (0.5, 0.25, 1.0, 0.05, 8),
        (2.0, 0.0, 0.2, 0.1, 8),
        (0.3, 0.5, 0.0, 0.0, 16),
        (0.5, 0.4, 1.0, 0.05, 16),
    ];
    let mut worst: f64 = 0.0;
    for (case, &(eta, p, m, j, n)) in cases.iter().enumerate() {
        for mirrored in [false, true] {
            let mut beam = beam_along_e1(0.0, [n, n]);
            let (l, mp) = (beam.length, beam.mass_per_length);
            beam.root = [p * l, 0.0, 0.0];
            beam.tip_mass = m * mp * l;
            beam.tip_inertia = j * mp * l.powi(3);
            beam.tip_axial_inertia = 0.07;
            if mirrored {
                // e'_2 = e3, e'_3 = e2: det = -1, plane e'_2 now couples to w2. The tip
                // rotation axis must be e'_1 x e'_c (for the tip inertia to come out right).
                beam.axes = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]];
            }
            let ih = eta * mp * l.powi(3);
            let spec = beam_spec([50.0, ih, ih], vec![beam.clone()]);
            let eval = Evaluator::new(&spec, Formulation::Consistent, 0.0, [0.0; 3]).unwrap();
            let system = HubBeam { eta, p, m, j };
            for plane in 0..2 {
                // Deflection along e2 turns about e3 and the other way round.
                let direction = if mirrored { 2 - plane } else { 1 + plane };
                let axis = if direction == 1 { 2 } else { 1 };
                let n = n as usize;
                let modes = n * plane..n * plane + n;
                let got = linear_frequencies(&eval, axis, modes);
                let want = system.frequencies(4, beam.bending_stiffness[plane], mp, l);
                let errors: Vec<f64> = (0..4).map(|k| (got[k] - want[k]) / want[k]).collect();
                if !mirrored {
                    let shown: Vec<String> = errors.iter().map(|e| format!("{e:.2e}")).collect();
                    println!(
                        "eta {eta} p {p} m {m} j {j}, {n} modes, plane e'_{}: {}",
                        plane + 2,
                        shown.join(" ")
                    );
                }
                for k in 0..4 {
                    let rel = (got[k] - want[k]).abs() / want[k];
                    worst = worst.max(rel);
                    assert!(
                        rel < 1e-6,
                        "case {case} mirrored {mirrored} plane e'_{}: omega {} vs {} \
                         (rel {rel:e})",
                        plane + 2,
                        got[k],
                        want[k]
                    );
                    // Ritz: the truncated model is stiffer (upper bounds).
                    assert!(got[k] >= want[k] * (1.0 - 1e-12));
                }
            }
        }
    }
    println!("hub-beam: worst relative error of the first four {worst:.2e}");
}

/// Two beams (one mirrored, one with a single plane retained) next to the generic plates,
/// all damped.
fn damped_beam_spec() -> Spec {
    let mut rng = Rng::spread(23);
    let mut spec = generic_spec(Formulation::Consistent);
    spec.plates[0].damping = Damping::uniform(0.03);
    let mut b1 = generic_beam(&mut rng, "b1", [3, 2], false);
    b1.damping = Damping::uniform(0.05);
    let mut b2 = generic_beam(&mut rng, "b2", [0, 4], true);
    b2.damping = Damping::per_mode(vec![0.02, 0.0, 0.1, 0.04]);
    spec.beams = vec![b1, b2];
    spec.name = "damped beams".into();
    spec
}

#[test]
fn damped_consistent_lyapunov_identity_with_beams() {
    let spec = damped_beam_spec();
    let eval = Evaluator::from_spec(&spec).unwrap();
    let c = eval.constants();
    let n = eval.modal_count();
    assert_eq!(n, 6 + 1 + 6 + 5 + 4);
    assert_eq!(eval.dim(), 12 + 2 * n);
    assert_eq!(c.damping[13 + 5 + 1], 0.0, "b2's second mode is undamped");
    // d_k = 2 zeta_k sqrt(kappa_k mu_k) on the beams' modes.
    let zeta = [0.05, 0.05, 0.05, 0.05, 0.05, 0.02, 0.0, 0.1, 0.04];
    for (i, z) in zeta.iter().enumerate() {
        let g = 13 + i;
        let want = 2.0 * z * (c.kappa[g] * c.mu[g]).sqrt();
        assert!((c.damping[g] - want).abs() <= 1e-15 * want, "d_{g}");
    }
    let k = spec.control.k;
    let mut rng = Rng::spread(5);
    let mut worst_damping: f64 = 0.0;
    let mut worst_beam: f64 = 0.0;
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
            "Vdot {vdot} vs -k|w|^2 - sum d qdot^2 {want} (scale {scale:e})"
        );
        worst_damping = worst_damping.max(dissipation / scale);
        // The beams' share of the terms: they must matter in the check.
        let beam_terms: f64 = (13..n)
            .map(|j| (grad[12 + n + j] * phi[12 + n + j]).abs())
            .sum();
        worst_beam = worst_beam.max(beam_terms / scale);
    }
    assert!(worst_damping > 1e-4, "the damping term must matter");
    assert!(worst_beam > 1e-2, "the beams must matter");
    // The paper formulation of the same spec breaks it (truncation), so the check can fail.
    let paper = Evaluator::new(&spec, Formulation::Paper, k, spec.control.alpha).unwrap();
    let x = rng.state(paper.dim(), true);
    let vdot = dot(
        &paper.lyapunov_gradient(&x).unwrap(),
        &paper.closed_loop(&x).unwrap(),
    );
    let dissipation: f64 = (0..n).map(|j| c.damping[j] * x[12 + n + j].powi(2)).sum();
    let want = -k * Vector3::new(x[9], x[10], x[11]).norm_squared() - dissipation;
    assert!((vdot - want).abs() > 1e-6 * want.abs());
}

#[test]
fn beams_are_validated_by_name() {
    let good = beam_along_e1(0.2, [2, 2]);
    assert!(
        PlateConstants::new(&beam_spec([1.0; 3], vec![good.clone()]), Formulation::Paper).is_ok()
    );
    let cases: Vec<(&str, Beam)> = vec![
        (
            "non-finite",
            Beam {
                length: f64::NAN,
                ..good.clone()
            },
        ),
        (
            "non-finite",
            Beam {
                root: [0.0, f64::INFINITY, 0.0],
                ..good.clone()
            },
        ),
        (
            "non-finite",
            Beam {
                tip_inertia: f64::NAN,
                ..good.clone()
            },
        ),
        (
            "positive length",
            Beam {
                length: 0.0,
                ..good.clone()
            },
        ),
        (
            "positive mass per length",
            Beam {
                mass_per_length: -1.0,
                ..good.clone()
            },
        ),
        (
            "positive bending",
            Beam {
                bending_stiffness: [1.0, 0.0],
                ..good.clone()
            },
        ),
        (
            "more than 64",
            Beam {
                modes: [65, 1],
                ..good.clone()
            },
        ),
        (
            "no modes",
            Beam {
                modes: [0, 0],
                ..good.clone()
            },
        ),
        (
            "tip mass",
            Beam {
                tip_mass: -0.1,
                ..good.clone()
            },
        ),
        (
            "damping ratios for",
            Beam {
                damping: Damping::per_mode(vec![0.1]),
                ..good.clone()
            },
        ),
    ];
    let mut second = good.clone();
    second.name = "second".into();
    for (what, bad) in cases {
        let mut bad = bad;
        bad.name = "mast".into();
        let spec = beam_spec([1.0; 3], vec![second.clone(), bad.clone()]);
        let err = PlateConstants::new(&spec, Formulation::Paper).unwrap_err();
        let Error::InvalidSpec { reason } = &err else {
            panic!("{what}: {err:?}")
        };
        assert!(reason.contains("beam 2 (`mast`)"), "{reason}");
        assert!(reason.contains(what), "{what}: {reason}");
        assert!(Evaluator::from_spec(&spec).is_err());
        assert!(PlateConstants::beam_frequencies(&bad).is_err());
    }
}

#[test]
#[should_panic(expected = "root search failed")]
fn a_non_finite_tip_parameter_panics_instead_of_searching_forever() {
    cantilever::roots(f64::NAN, 0.0, 3);
}

#[test]
fn extra_quadrature_points_change_nothing() {
    let mut rng = Rng::spread(3);
    let beam = generic_beam(&mut rng, "b", [64, 64], true);
    let spec = beam_spec([4.0, 5.0, 6.0], vec![beam]);
    let base = PlateConstants::new(&spec, Formulation::Consistent).unwrap();
    let fine = PlateConstants::with_extra_points(&spec, Formulation::Consistent, 20).unwrap();
    for k in 0..base.modal_count() {
        assert!((base.mu[k] - fine.mu[k]).abs() < 1e-13 * fine.mu[k]);
        assert!((base.kappa[k] - fine.kappa[k]).abs() < 1e-12 * fine.kappa[k]);
        let scale = Vector3::from(fine.b[k]).norm();
        let diff = (Vector3::from(base.b[k]) - Vector3::from(fine.b[k])).norm();
        assert!(diff < 1e-12 * scale, "b_{k}: {diff:e} of {scale:e}");
    }
}
