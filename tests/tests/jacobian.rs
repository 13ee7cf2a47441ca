//! The generated Jacobians (`closed_loop_jacobian`, `rhs_jacobian_state`, `rhs_jacobian_torque`)
//! against central differences of the oracle, which shares nothing with the symbolic
//! differentiation but the spec.
//!
//! Step and tolerance: the right-hand side is a quadratic polynomial in `X` (bilinear Poisson
//! and gyroscopic terms, `wdot` and `qddot` linear in the rest) and linear in `f`, so central
//! differences have no truncation error at all; what is left is rounding,
//! `~ eps |Phi| / h`. With `h = 1e-6 max(1, |x_j|)` that is about `1e-10` of the scale of
//! `Phi`, so a tolerance of `1e-6` relative to the largest entry of the Jacobian (or of the
//! row's values, whichever is larger) leaves four orders of margin without hiding a wrong
//! coefficient, which would be off by O(1) relative.

use model_spec::{Formulation, Spec};
use plate_tests::compare::MaxNorm;
use plate_tests::random::Rng;
use plate_tests::specs;

/// A state of typical magnitude: attitude error 0.3, rates 1, deflections 0.1, their rates 0.5.
fn random_state(r: &mut Rng, n: usize) -> Vec<f64> {
    let mut x = vec![0.0; 12 + 2 * n];
    for (i, v) in x.iter_mut().enumerate() {
        let scale = match i {
            0..9 => 0.3,
            9..12 => 1.0,
            _ if i < 12 + n => 0.1,
            _ => 0.5,
        };
        *v = scale * r.uniform(-1.0, 1.0);
    }
    x
}

/// Central differences of `phi` at `x` along every coordinate: `out[i][j] = d phi_i / d x_j`.
fn central(phi: impl Fn(&[f64]) -> Vec<f64>, x: &[f64], rows: usize) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; x.len()]; rows];
    let mut y = x.to_vec();
    for j in 0..x.len() {
        let h = 1e-6 * x[j].abs().max(1.0);
        y[j] = x[j] + h;
        let plus = phi(&y);
        y[j] = x[j] - h;
        let minus = phi(&y);
        y[j] = x[j];
        // The actual step, as represented, not the intended one.
        let step = (x[j] + h) - (x[j] - h);
        for i in 0..rows {
            out[i][j] = (plus[i] - minus[i]) / step;
        }
    }
    out
}

/// Compares a generated Jacobian with central differences. `structure` lists the entries the
/// generator kept (not exactly zero as expressions); every other entry must be 0 in the
/// generated code and zero in the differences too, up to `zero_tol` relative to the scale
/// (exactly 0 when the oracle's arithmetic has nothing to cancel). An entry of the structure
/// may still evaluate to 0 for particular parameters (the paper's `L` has an identity block).
fn compare(
    what: &str,
    structure: &[(usize, usize)],
    generated: &[Vec<f64>],
    numeric: &[Vec<f64>],
    zero_tol: f64,
) {
    let scale = generated
        .iter()
        .flatten()
        .fold(1.0_f64, |m, v| m.max(v.abs()));
    for (i, (g_row, n_row)) in generated.iter().zip(numeric).enumerate() {
        for (j, (&g, &n)) in g_row.iter().zip(n_row).enumerate() {
            if structure.contains(&(i, j)) {
                assert!(
                    approx::abs_diff_eq!(g, n, epsilon = 1e-6 * scale),
                    "{what}: [{i}][{j}] generated {g} vs differences {n}"
                );
            } else {
                assert_eq!(g, 0.0, "{what}: structural zero [{i}][{j}] written as {g}");
                assert!(
                    approx::abs_diff_eq!(n, 0.0, epsilon = zero_tol * scale),
                    "{what}: structural zero [{i}][{j}] is {n:e} in the differences"
                );
            }
        }
    }
}

macro_rules! check_model {
    ($test:ident, $module:ident, $spec:expr, $zero_tol:expr) => {
        #[test]
        fn $test() {
            use generated::$module::{
                DIM, Formulation as GenFormulation, JACOBIANS, Model, Params,
            };
            assert!(JACOBIANS);
            let s: Spec = $spec;
            let n = s.modal_count();
            assert_eq!(DIM, 12 + 2 * n);
            // The structure the generator found, from the same derivation.
            let compiled = derive::compile::compile(&s);
            let structure = compiled.jacobians.as_ref().expect("N <= 64");
            let cl_structure = &structure.closed_loop.entries;
            let xs_structure = &structure.rhs_state.entries;
            let fs_structure = &structure.rhs_torque.entries;
            let mut r = Rng::new(0x9e37_79b9_7f4a_7c15);
            for (formulation, gen_formulation) in [
                (Formulation::Paper, GenFormulation::Paper),
                (Formulation::Consistent, GenFormulation::Consistent),
            ] {
                let params = Params {
                    formulation: gen_formulation,
                    ..Params::default()
                };
                let model = Model::new(&params).expect("model");
                let oracle = oracle::Evaluator::new(&s, formulation, s.control.k, s.control.alpha)
                    .expect("oracle");
                for _ in 0..3 {
                    let x = random_state(&mut r, n);
                    let f = [0, 1, 2].map(|_| r.uniform(-1.0, 1.0));
                    let xa: [f64; DIM] = x.clone().try_into().expect("DIM");

                    // Closed loop, d/dX.
                    let mut jac = [[f64::NAN; DIM]; DIM];
                    model.closed_loop_jacobian(&xa, &mut jac);
                    let generated: Vec<Vec<f64>> = jac.iter().map(|r| r.to_vec()).collect();
                    let numeric = central(|y| oracle.closed_loop(y).expect("eval"), &x, DIM);
                    // The oracle forms `f = ... + w x K` and then subtracts `w x K`: the
                    // cancellation the generator does exactly leaves rounding noise of order
                    // eps |w x K| / h ~ 1e-10 in the differences of the closed loop.
                    compare("closed loop", cl_structure, &generated, &numeric, 1e-9);
                    // Row 12 + k is d(q_k)/dt = qdot_k: the unit vector at qdot_k, exactly in
                    // the generated code and to rounding in the differences.
                    for k in 0..n {
                        for j in 0..DIM {
                            let want = if j == 12 + n + k { 1.0 } else { 0.0 };
                            assert_eq!(jac[12 + k][j], want);
                            assert!(approx::abs_diff_eq!(
                                numeric[12 + k][j],
                                want,
                                epsilon = 1e-9
                            ));
                        }
                    }

                    // Open loop, d/dX at fixed f.
                    let mut jac = [[f64::NAN; DIM]; DIM];
                    model.rhs_jacobian_state(&xa, &f, &mut jac);
                    let generated: Vec<Vec<f64>> = jac.iter().map(|r| r.to_vec()).collect();
                    let numeric = central(|y| oracle.rhs(y, f).expect("eval"), &x, DIM);
                    compare("rhs / dX", xs_structure, &generated, &numeric, $zero_tol);

                    // Open loop, d/df at fixed X.
                    let mut jac = [[f64::NAN; 3]; DIM];
                    model.rhs_jacobian_torque(&xa, &f, &mut jac);
                    let generated: Vec<Vec<f64>> = jac.iter().map(|r| r.to_vec()).collect();
                    let numeric = central(
                        |g| oracle.rhs(&x, [g[0], g[1], g[2]]).expect("eval"),
                        &f,
                        DIM,
                    );
                    compare("rhs / df", fs_structure, &generated, &numeric, $zero_tol);
                    // f enters only wdot (3 rows) and qddot (N rows).
                    assert!(
                        fs_structure
                            .iter()
                            .all(|&(i, _)| (9..12).contains(&i) || i >= 12 + n)
                    );
                    for row in jac.iter().take(9) {
                        assert_eq!(row, &[0.0; 3]);
                    }
                }
            }
        }
    };
}

// The paper's geometry is exact (axes ±e_i, offsets on the axes), so the oracle's structural
// zeros are exact zeros as well.
check_model!(paper_jacobians_match_the_oracle, paper, specs::paper(), 0.0);
check_model!(
    paper_3x3_jacobians_match_the_oracle,
    paper_3x3,
    specs::paper_3x3(),
    0.0
);
// Plate 3 is tilted by decimal cosines: the generator's exact rationals cancel what the
// oracle's floating-point quadrature leaves at rounding level.
check_model!(
    three_plates_jacobians_match_the_oracle,
    three_plates,
    specs::three_plates(),
    1e-12
);

// Ritz modes: the oracle's moments come from quadrature, so its exact zeros are rounding
// level; damping adds the qdot columns.
check_model!(
    cantilever_pair_jacobians_match_the_oracle,
    cantilever_pair,
    specs::cantilever_pair(),
    1e-12
);
// Beams: numbers from the generation-time root solve, tip body and damping.
check_model!(
    boom_craft_jacobians_match_the_oracle,
    boom_craft,
    specs::boom_craft(),
    1e-12
);
check_model!(
    fe_array_jacobians_match_the_oracle,
    fe_array,
    specs::fe_array(),
    1e-12
);
check_model!(
    mixed_spacecraft_jacobians_match_the_oracle,
    mixed_spacecraft,
    specs::mixed_spacecraft(),
    1e-12
);

/// The largest difference between two matrices, relative to the largest entry of either.
fn worst_relative(generated: &[Vec<f64>], numeric: &[Vec<f64>]) -> f64 {
    let scale = generated
        .iter()
        .chain(numeric)
        .flatten()
        .fold(1.0_f64, |m, v| m.max(v.abs()));
    generated
        .iter()
        .flatten()
        .zip(numeric.iter().flatten())
        .fold(0.0_f64, |m, (g, n)| m.max((g - n).abs()))
        / scale
}

/// Whether two matrices agree to `tolerance` of the largest entry of either (the scale of
/// [`worst_relative`]), entry by entry in the max norm.
fn matrices_close(generated: &[Vec<f64>], numeric: &[Vec<f64>], tolerance: f64) -> bool {
    let scale = generated
        .iter()
        .chain(numeric)
        .flatten()
        .fold(1.0_f64, |m, v| m.max(v.abs()));
    let flat = |m: &[Vec<f64>]| m.iter().flatten().copied().collect::<Vec<f64>>();
    let (g, n) = (flat(generated), flat(numeric));
    approx::abs_diff_eq!(MaxNorm(&g), MaxNorm(&n), epsilon = tolerance * scale)
}

/// A `DIM x W` matrix on the heap, filled with NaN so that an entry left unwritten shows.
fn heap_matrix<const W: usize, const D: usize>() -> Box<[[f64; W]; D]> {
    vec![[f64::NAN; W]; D]
        .into_boxed_slice()
        .try_into()
        .expect("D rows")
}

/// Table-form models: the Jacobians assembled from the core derivatives and the tables,
/// every entry against central differences of the oracle (1e-6 of the largest entry, as
/// above), and the rows of `dq/dt = qdot` exact.
macro_rules! check_table_model {
    ($test:ident, $module:ident, $spec:expr) => {
        #[test]
        fn $test() {
            use generated::$module::{
                DIM, Formulation as GenFormulation, JACOBIANS, Model, Params,
            };
            assert!(JACOBIANS);
            let s: Spec = $spec;
            let n = s.modal_count();
            let mut r = Rng::new(0x2545_f491_4f6c_dd1d);
            for (formulation, gen_formulation) in [
                (Formulation::Paper, GenFormulation::Paper),
                (Formulation::Consistent, GenFormulation::Consistent),
            ] {
                let params = Params {
                    formulation: gen_formulation,
                    ..Params::default()
                };
                let model = Model::new(&params).expect("model");
                let oracle = oracle::Evaluator::new(&s, formulation, s.control.k, s.control.alpha)
                    .expect("oracle");
                let x = random_state(&mut r, n);
                let f = [0, 1, 2].map(|_| r.uniform(-1.0, 1.0));
                let xa: [f64; DIM] = x.clone().try_into().expect("DIM");
                let rows = |m: &[[f64; DIM]]| -> Vec<Vec<f64>> { m.iter().map(|r| r.to_vec()).collect() };

                let mut jac = heap_matrix::<DIM, DIM>();
                model.closed_loop_jacobian(&xa, &mut jac);
                let numeric = central(|y| oracle.closed_loop(y).expect("eval"), &x, DIM);
                let err = worst_relative(&rows(&jac[..]), &numeric);
                assert!(matrices_close(&rows(&jac[..]), &numeric, 1e-6), "closed loop: {err:e}");
                for k in 0..n {
                    for j in 0..DIM {
                        let want = if j == 12 + n + k { 1.0 } else { 0.0 };
                        assert_eq!(jac[12 + k][j], want);
                    }
                }
                let mut jac_x = heap_matrix::<DIM, DIM>();
                model.rhs_jacobian_state(&xa, &f, &mut jac_x);
                let numeric = central(|y| oracle.rhs(y, f).expect("eval"), &x, DIM);
                let err_x = worst_relative(&rows(&jac_x[..]), &numeric);
                assert!(matrices_close(&rows(&jac_x[..]), &numeric, 1e-6), "rhs / dX: {err_x:e}");
                let mut jac_f = heap_matrix::<3, DIM>();
                model.rhs_jacobian_torque(&xa, &f, &mut jac_f);
                // Phi is linear in f: a unit step has no truncation error and keeps the
                // rounding of the differences (eps |Phi| / h, large with the stiff high modes)
                // far below the entries of d Phi / df.
                let mut numeric = vec![vec![0.0; 3]; DIM];
                for j in 0..3 {
                    let (mut plus, mut minus) = (f, f);
                    plus[j] += 1.0;
                    minus[j] -= 1.0;
                    let (p, m) = (oracle.rhs(&x, plus).expect("eval"), oracle.rhs(&x, minus).expect("eval"));
                    for i in 0..DIM {
                        numeric[i][j] = (p[i] - m[i]) / 2.0;
                    }
                }
                let generated: Vec<Vec<f64>> = jac_f.iter().map(|r| r.to_vec()).collect();
                let err_f = worst_relative(&generated, &numeric);
                assert!(matrices_close(&generated, &numeric, 1e-6), "rhs / df: {err_f:e}");
                for row in jac_f.iter().take(9) {
                    assert_eq!(row, &[0.0; 3]);
                }
                eprintln!(
                    "{} ({}): worst relative difference: closed loop {err:.1e}, rhs/dX {err_x:.1e}, rhs/df {err_f:.1e}",
                    stringify!($module),
                    formulation.as_str()
                );
            }
        }
    };
}

check_table_model!(
    paper_10x10_jacobians_match_the_oracle,
    paper_10x10,
    specs::paper_10x10()
);
check_table_model!(
    boom_array_jacobians_match_the_oracle,
    boom_array,
    specs::boom_array()
);
check_table_model!(
    fe_mast_jacobians_match_the_oracle,
    fe_mast,
    specs::fe_mast()
);
check_table_model!(
    three_plates_6x6_jacobians_match_the_oracle,
    three_plates_6x6,
    specs::three_plates_6x6()
);
check_table_model!(
    cantilever_pair_8x8_jacobians_match_the_oracle,
    cantilever_pair_8x8,
    specs::cantilever_pair_8x8()
);
