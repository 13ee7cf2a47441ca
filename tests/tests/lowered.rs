//! The interpreter of the lowered code against the emitted Rust.
//!
//! For each committed model the spec is compiled again with `derive::compile::compile`, and
//! the lowered straight-line programs are run by `derive::lower::interpret`:
//!
//! 1. the mass program with the spec's parameter values gives the upper triangles of `L`
//!    (outputs 0..6) and `S` (6..12); `A` of the formulation is inverted here with the same
//!    cofactor formula as the emitted `inverse_positive_definite`;
//! 2. the constants program, fed the parameters and `inv(A)`, gives the constant slots, which
//!    are compared with `Model::constants()` of the committed module;
//! 3. the rhs, control, closed-loop and Lyapunov programs, fed a random state, a torque and
//!    the slots, are compared with the module's functions.
//!
//! Agreement here and disagreement in `differential.rs` would point at the derivation;
//! disagreement here points at emission (or at a committed module that is stale with respect
//! to the generator: regenerate with `cargo xtask gen`). The slot count is asserted last, so
//! that a stale module is reported as such after every slot it shares with the generator
//! (the state programs are lowered first, so their slots come first) has been compared.
//!
//! Expected precision: bit-identical. The emitter writes every instruction as one Rust
//! binary operation in program order, literals in their shortest round-tripping form, and
//! Rust neither reassociates nor contracts floating-point operations into FMAs, so the
//! interpreter performs exactly the same IEEE operations. The tests assert the tolerances of
//! the brief (constants 1e-15 relative per slot, state functions 1e-14 relative in the max
//! norm) and print how many values were bit-identical.

use derive::compile::compile;
use model_spec::{Formulation, Spec};
use plate_tests::compare::{MaxNorm, relative_max_error};
use plate_tests::interpreter::{self, run};
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::specs;
use plate_tests::to_generated;

const CASES: usize = 300;
const CONSTANT_TOLERANCE: f64 = 1e-15;
const FUNCTION_TOLERANCE: f64 = 1e-14;

/// A state with arbitrary `g~` and rates of order one and realistic modal amplitudes; the
/// programs are polynomials in `X`, so a generic state exercises every instruction.
fn random_state<const D: usize>(rng: &mut Rng) -> [f64; D] {
    random::state(
        rng,
        Attitude::Arbitrary,
        Amplitudes::Uniform,
        ModalRates::Uniform,
    )
}

fn identical(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

macro_rules! lowered {
    ($test:ident, $module:ident, $spec:expr, $seed:expr) => {
        #[test]
        fn $test() {
            use generated::$module as m;
            let spec: Spec = $spec;
            let compiled = compile(&spec);
            assert_eq!(compiled.rhs.outputs.len(), m::DIM);
            assert_eq!(compiled.closed_loop.outputs.len(), m::DIM);
            assert_eq!(compiled.control.outputs.len(), 3);
            assert_eq!(compiled.lyapunov.outputs.len(), 1);
            let name = stringify!($module);
            for (fi, formulation) in Formulation::ALL.into_iter().enumerate() {
                let mut params = m::Params::default();
                params.formulation = to_generated!(m, formulation);
                let model = m::Model::new(&params).expect("valid parameters");
                let (_, constants) = interpreter::constants(&compiled, formulation);
                let emitted = model.constants();
                // The state programs are lowered first, so their slots come first; the slots
                // the committed module has are compared one by one here and the count at the
                // end, so that a stale module (generator changed, not regenerated) is
                // reported after everything it still shares has been checked.
                assert!(constants.len() >= emitted.len(), "{name}: the generator has fewer slots");
                let mut worst_constant = 0.0f64;
                for (slot, (a, b)) in constants.iter().zip(emitted.iter()).enumerate() {
                    let err = if a == b { 0.0 } else { (a - b).abs() / b.abs() };
                    worst_constant = worst_constant.max(err);
                    assert!(
                        approx::relative_eq!(
                            MaxNorm(&[*a]),
                            MaxNorm(&[*b]),
                            epsilon = 0.0,
                            max_relative = CONSTANT_TOLERANCE
                        ),
                        "{name} ({}): constant slot {slot}: interpreter {a:e}, emitted {b:e}",
                        formulation.as_str()
                    );
                }
                let constants_identical = identical(&constants[..emitted.len()], emitted);

                let mut rng = Rng::new($seed + fi as u64);
                let mut worst = [0.0f64; 4];
                let mut bit_identical = 0usize;
                for case in 0..CASES {
                    let x: [f64; m::DIM] = random_state(&mut rng);
                    let f = random::torque(&mut rng);
                    let pairs: [(&str, Vec<f64>, Vec<f64>); 4] = [
                        ("rhs", run(&compiled.rhs, &x, &f, &constants), model.rhs(&x, &f).to_vec()),
                        ("control", run(&compiled.control, &x, &f, &constants), model.control(&x).to_vec()),
                        ("closed_loop", run(&compiled.closed_loop, &x, &f, &constants), model.closed_loop(&x).to_vec()),
                        ("lyapunov", run(&compiled.lyapunov, &x, &f, &constants), vec![model.lyapunov(&x)]),
                    ];
                    for (q, (what, interpreted, emitted)) in pairs.iter().enumerate() {
                        let err = relative_max_error(interpreted, emitted);
                        worst[q] = worst[q].max(err);
                        bit_identical += identical(interpreted, emitted) as usize;
                        assert!(
                            approx::relative_eq!(
                                MaxNorm(interpreted),
                                MaxNorm(emitted),
                                epsilon = 0.0,
                                max_relative = FUNCTION_TOLERANCE
                            ),
                            "{name} ({}) case {case}: {what}: interpreter and emitted code differ \
                             by {err:e}\nX = {x:?}\nf = {f:?}\ninterpreted = {interpreted:?}\n\
                             emitted = {emitted:?}",
                            formulation.as_str()
                        );
                    }
                }
                eprintln!(
                    "{name:<13} {:<10} constants: {} of {} generator slots compared, max rel {worst_constant:.1e}, bit-identical: {constants_identical}; \
                     functions max rel: rhs {:.1e}, control {:.1e}, closed_loop {:.1e}, lyapunov {:.1e}; \
                     bit-identical {bit_identical}/{}",
                    formulation.as_str(),
                    emitted.len(),
                    constants.len(),
                    worst[0],
                    worst[1],
                    worst[2],
                    worst[3],
                    4 * CASES
                );
            }
            assert_eq!(
                compiled.constants.slots.len(),
                m::CONSTANTS,
                "{name}: the generator now hoists {} constants, the committed module has {}: \
                 generated/src/{name}.rs is stale, regenerate it (cargo xtask gen)",
                compiled.constants.slots.len(),
                m::CONSTANTS
            );
        }
    };
}

lowered!(
    paper_lowered_matches_emitted,
    paper,
    specs::paper(),
    0x1234_5678_9ABC_DEF1
);
lowered!(
    paper_3x3_lowered_matches_emitted,
    paper_3x3,
    specs::paper_3x3(),
    0x0F0E_0D0C_0B0A_0908
);
lowered!(
    three_plates_lowered_matches_emitted,
    three_plates,
    specs::three_plates(),
    0x5151_7272_9393_B4B5
);
