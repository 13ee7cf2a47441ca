//! Physics of the generated models: dissipation, energy conservation, orthogonality.
//!
//! - Consistent formulation: `grad V . Phi(X) = -k |w|^2` exactly (README, "The model"), checked with the
//!   oracle's exact gradient of V and the GENERATED closed loop (paper_3x3, three_plates, and
//!   the paper model too). Tolerance 1e-10 relative to the size of the computation,
//!   `sum_i |dV/dX_i Phi_i| + k |w|^2`: the dot product has terms of order `|K| |wdot|` that
//!   cancel, so this is the scale its rounding error lives on.
//! - Paper formulation: the identity fails after truncation; the relative defect
//!   `|grad V . Phi + k |w|^2| / (k |w|^2)` is measured and printed (median and max); the test
//!   asserts it is finite and, for the paper spec, not at rounding level. It also checks that
//!   the defect is exactly `w^T (S - L) wdot` (1e-10 of the terms): from the model's equations (README, "The model"),
//!   `grad V . Phi = w^T S wdot - w . elastic + ...` while the paper's `wdot` solves
//!   `L wdot = ...`, so this is the only defect truncation can cause.
//! - With `f = 0` and `alpha = 0`, `grad V . Phi(X, 0) = 0` for the consistent formulation
//!   (energy conserved), 1e-10 relative to the sum of absolute values of the terms.
//! - Poisson: at a rotation `G = g~ + Id`, `Gdot G^T + G Gdot^T = 0` to 1e-12 (absolute; the
//!   entries of `Gdot` are of order `|w| <= 10`), with `Gdot` from the generated `rhs`.
//!
//! States are drawn from a fixed-seed xorshift generator as in `differential.rs`.

use model_spec::{Formulation, Spec};
use oracle::Evaluator;
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::specs;
use plate_tests::to_generated;

const CASES: usize = 1000;

/// A state on SO(3) (`g~` from a random rotation) with log-uniform modal amplitudes.
fn random_state<const D: usize>(rng: &mut Rng) -> [f64; D] {
    let unscaled = vec![1.0; (D - 12) / 2];
    random::state(
        rng,
        Attitude::Rotation,
        Amplitudes::LogUniform(&unscaled),
        ModalRates::Uniform,
    )
}

/// `(grad V . Phi, sum_i |grad_i V Phi_i|)`.
fn directional(grad: &[f64], phi: &[f64]) -> (f64, f64) {
    grad.iter()
        .zip(phi)
        .fold((0.0, 0.0), |(s, a), (g, p)| (s + g * p, a + (g * p).abs()))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

/// `grad V . Phi(X)` against `-k |w|^2`; returns the relative defects per state.
macro_rules! dissipation_defects {
    ($module:ident, $spec:expr, $formulation:expr, $seed:expr, $tolerance:expr) => {{
        use generated::$module as m;
        let spec: Spec = $spec;
        let formulation: Formulation = $formulation;
        let mut params = m::Params::default();
        params.formulation = to_generated!(m, formulation);
        let model = m::Model::new(&params).unwrap();
        let oracle =
            Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha).unwrap();
        let k = spec.control.k;
        let mut rng = Rng::new($seed);
        let mut defects = Vec::with_capacity(CASES);
        let mut worst_scaled = 0.0f64;
        let mut worst_unexplained = 0.0f64;
        let mut rising = 0usize;
        for case in 0..CASES {
            let x: [f64; m::DIM] = random_state(&mut rng);
            let grad = oracle.lyapunov_gradient(&x).unwrap();
            let phi = model.closed_loop(&x);
            let (vdot, size) = directional(&grad, &phi);
            // The dissipation: k |w|^2 through the feedback plus sum_k d_k qdot_k^2 through the
            // plates' structural damping (zero for undamped plates).
            let n = (m::DIM - 12) / 2;
            let structural: f64 = oracle
                .constants()
                .damping
                .iter()
                .zip(&x[12 + n..])
                .map(|(d, qd)| d * qd * qd)
                .sum();
            let w2 = x[9] * x[9] + x[10] * x[10] + x[11] * x[11];
            let dissipation = k * w2 + structural;
            let defect = (vdot + dissipation).abs();
            rising += (vdot > 0.0) as usize;
            defects.push(defect / dissipation);
            let scaled = defect / (size + dissipation);
            worst_scaled = worst_scaled.max(scaled);
            // The whole defect is explained by the two matrices (the model's equations (README, "The model")):
            // grad V . Phi + k |w|^2 = w^T (S - L) wdot in the paper formulation, 0 in the
            // consistent one. A defect of any other form would be a bug, not the truncation.
            if formulation == Formulation::Paper {
                let c = oracle.constants();
                let mut predicted = 0.0;
                let mut predicted_size = 0.0;
                for i in 0..3 {
                    for j in 0..3 {
                        let t = x[9 + i] * (c.schur[i][j] - c.paper_l[i][j]) * phi[9 + j];
                        predicted += t;
                        predicted_size += t.abs();
                    }
                }
                let unexplained = (vdot + dissipation - predicted).abs();
                let rel = unexplained / (size + dissipation + predicted_size);
                worst_unexplained = worst_unexplained.max(rel);
                assert!(
                    approx::abs_diff_eq!(
                        vdot + dissipation,
                        predicted,
                        epsilon = 1e-10 * (size + dissipation + predicted_size)
                    ),
                    "{} (paper) case {case}: grad V . Phi + k|w|^2 + sum d qdot^2 = {:e} but \
                     w^T (S - L) wdot = {predicted:e}\nX = {x:?}",
                    stringify!($module),
                    vdot + dissipation
                );
            }
            if let Some(tol) = $tolerance {
                assert!(
                    approx::abs_diff_eq!(vdot, -dissipation, epsilon = tol * (size + dissipation)),
                    "{} ({}) case {case}: grad V . Phi = {vdot:e}, -k|w|^2 - sum d qdot^2 = {:e}, \
                     defect {defect:e} ({scaled:e} of the terms)\nX = {x:?}",
                    stringify!($module),
                    formulation.as_str(),
                    -dissipation
                );
            }
        }
        (defects, worst_scaled, worst_unexplained, rising)
    }};
}

#[test]
fn consistent_formulation_dissipates_exactly() {
    let tol = Some(1e-10);
    let cases = [
        (
            "paper_3x3",
            dissipation_defects!(
                paper_3x3,
                specs::paper_3x3(),
                Formulation::Consistent,
                11,
                tol
            ),
        ),
        (
            "three_plates",
            dissipation_defects!(
                three_plates,
                specs::three_plates(),
                Formulation::Consistent,
                12,
                tol
            ),
        ),
        (
            "paper",
            dissipation_defects!(paper, specs::paper(), Formulation::Consistent, 13, tol),
        ),
        (
            "paper_10x10",
            dissipation_defects!(
                paper_10x10,
                specs::paper_10x10(),
                Formulation::Consistent,
                14,
                tol
            ),
        ),
        (
            "three_plates_6x6",
            dissipation_defects!(
                three_plates_6x6,
                specs::three_plates_6x6(),
                Formulation::Consistent,
                15,
                tol
            ),
        ),
    ];
    for (name, (defects, scaled, _, rising)) in cases {
        let max = defects.iter().fold(0.0f64, |m, v| m.max(*v));
        eprintln!(
            "consistent {name:<13} |grad V.Phi + k|w|^2|: max {scaled:.1e} of the terms, \
             max {max:.1e} of k|w|^2"
        );
        // grad V . Phi = -k |w|^2 < 0 at every state with w != 0.
        assert_eq!(rising, 0, "{name}: V rises in the consistent formulation");
    }
}

/// With structural damping the consistent formulation dissipates
/// `dV/dt = -k |w|^2 - sum_k d_k qdot_k^2` exactly: the damped Ritz and beam models, 1e-12 of the
/// terms.
#[test]
fn damped_appendages_dissipate_exactly() {
    let tol = Some(1e-12);
    let cases = [
        (
            "cantilever_pair",
            dissipation_defects!(
                cantilever_pair,
                specs::cantilever_pair(),
                Formulation::Consistent,
                21,
                tol
            ),
        ),
        (
            "mixed_spacecraft",
            dissipation_defects!(
                mixed_spacecraft,
                specs::mixed_spacecraft(),
                Formulation::Consistent,
                22,
                tol
            ),
        ),
        (
            "cantilever_8x8",
            dissipation_defects!(
                cantilever_pair_8x8,
                specs::cantilever_pair_8x8(),
                Formulation::Consistent,
                23,
                tol
            ),
        ),
        (
            "boom_craft",
            dissipation_defects!(
                boom_craft,
                specs::boom_craft(),
                Formulation::Consistent,
                24,
                tol
            ),
        ),
        (
            "fe_array",
            dissipation_defects!(
                fe_array,
                specs::fe_array(),
                Formulation::Consistent,
                26,
                tol
            ),
        ),
        (
            "boom_array",
            dissipation_defects!(
                boom_array,
                specs::boom_array(),
                Formulation::Consistent,
                25,
                tol
            ),
        ),
        (
            "fe_mast",
            dissipation_defects!(fe_mast, specs::fe_mast(), Formulation::Consistent, 27, tol),
        ),
    ];
    for (name, (defects, scaled, _, rising)) in cases {
        let max = defects.iter().fold(0.0f64, |m, v| m.max(*v));
        eprintln!(
            "damped {name:<16} |grad V.Phi + k|w|^2 + sum d qdot^2|: max {scaled:.1e} of the \
             terms, max {max:.1e} of the dissipation"
        );
        // grad V . Phi = -k |w|^2 < 0 at every state with w != 0.
        assert_eq!(rising, 0, "{name}: V rises in the consistent formulation");
    }
}

#[test]
fn paper_formulation_misses_the_identity() {
    let cases = [
        (
            "paper",
            dissipation_defects!(paper, specs::paper(), Formulation::Paper, 21, None::<f64>),
        ),
        (
            "paper_3x3",
            dissipation_defects!(
                paper_3x3,
                specs::paper_3x3(),
                Formulation::Paper,
                22,
                None::<f64>
            ),
        ),
        (
            "three_plates",
            dissipation_defects!(
                three_plates,
                specs::three_plates(),
                Formulation::Paper,
                23,
                None::<f64>
            ),
        ),
    ];
    for (name, (defects, _, unexplained, rising)) in cases {
        assert!(
            defects.iter().all(|d| d.is_finite()),
            "{name}: non-finite defect"
        );
        let max = defects.iter().fold(0.0f64, |m, v| m.max(*v));
        let med = median(defects);
        eprintln!(
            "paper formulation {name:<13} |grad V.Phi + k|w|^2| / (k|w|^2): median {med:.3e}, max {max:.3e}; \
             unexplained by w^T (S - L) wdot: {unexplained:.1e} of the terms; \
             V rising (grad V . Phi > 0) at {rising}/{CASES} states"
        );
        if name == "paper" {
            // One mode per plate is far from the limit: the defect is not rounding.
            assert!(
                med > 1e-6,
                "paper: the paper formulation unexpectedly dissipates exactly"
            );
        }
    }
}

macro_rules! energy_conserved {
    ($test:ident, $module:ident, $spec:expr, $seed:expr) => {
        #[test]
        fn $test() {
            use generated::$module as m;
            let spec: Spec = $spec;
            let mut params = m::Params::default();
            params.formulation = m::Formulation::Consistent;
            params.alpha = [0.0; 3];
            let model = m::Model::new(&params).unwrap();
            let oracle =
                Evaluator::new(&spec, Formulation::Consistent, spec.control.k, [0.0; 3]).unwrap();
            let mut rng = Rng::new($seed);
            let mut worst = 0.0f64;
            for case in 0..CASES {
                let x: [f64; m::DIM] = random_state(&mut rng);
                let grad = oracle.lyapunov_gradient(&x).unwrap();
                let phi = model.rhs(&x, &[0.0; 3]);
                let (vdot, size) = directional(&grad, &phi);
                let rel = vdot.abs() / size;
                worst = worst.max(rel);
                assert!(
                    approx::abs_diff_eq!(vdot, 0.0, epsilon = 1e-10 * size),
                    "{} case {case}: dV/dt = {vdot:e} with f = 0 ({rel:e} of the terms)\nX = {x:?}",
                    stringify!($module)
                );
            }
            eprintln!(
                "energy {:<13} max |grad V . Phi(X, 0)| / sum |terms| = {worst:.1e}",
                stringify!($module)
            );
        }
    };
}

energy_conserved!(paper_conserves_energy, paper, specs::paper(), 31);
energy_conserved!(
    paper_3x3_conserves_energy,
    paper_3x3,
    specs::paper_3x3(),
    32
);
energy_conserved!(
    three_plates_conserves_energy,
    three_plates,
    specs::three_plates(),
    33
);

macro_rules! stays_orthogonal {
    ($test:ident, $module:ident, $seed:expr) => {
        #[test]
        fn $test() {
            use generated::$module as m;
            let mut worst = 0.0f64;
            for formulation in Formulation::ALL {
                let mut params = m::Params::default();
                params.formulation = to_generated!(m, formulation);
                let model = m::Model::new(&params).unwrap();
                let mut rng = Rng::new($seed);
                for case in 0..CASES {
                    let x: [f64; m::DIM] = random_state(&mut rng);
                    let f = random::torque(&mut rng);
                    let dx = model.rhs(&x, &f);
                    let g = |i: usize, j: usize| x[3 * i + j] + if i == j { 1.0 } else { 0.0 };
                    let gd = |i: usize, j: usize| dx[3 * i + j];
                    for i in 0..3 {
                        for j in 0..3 {
                            // (Gdot G^T + G Gdot^T)_ij
                            let s: f64 = (0..3)
                                .map(|l| gd(i, l) * g(j, l) + g(i, l) * gd(j, l))
                                .sum();
                            worst = worst.max(s.abs());
                            assert!(
                                approx::abs_diff_eq!(s, 0.0, epsilon = 1e-12),
                                "{} case {case}: d/dt (G G^T)_{}{} = {s:e}\nX = {x:?}",
                                stringify!($module),
                                i + 1,
                                j + 1
                            );
                        }
                    }
                }
            }
            eprintln!(
                "orthogonality {:<13} max |Gdot G^T + G Gdot^T| = {worst:.1e}",
                stringify!($module)
            );
        }
    };
}

stays_orthogonal!(paper_keeps_g_orthogonal, paper, 41);
stays_orthogonal!(paper_3x3_keeps_g_orthogonal, paper_3x3, 42);
stays_orthogonal!(three_plates_keeps_g_orthogonal, three_plates, 43);
stays_orthogonal!(paper_10x10_keeps_g_orthogonal, paper_10x10, 44);
energy_conserved!(
    paper_10x10_conserves_energy,
    paper_10x10,
    specs::paper_10x10(),
    34
);
