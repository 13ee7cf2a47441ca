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

use derive::compile::{UPPER, compile};
use derive::lower::{Operand, Program, interpret};
use model_spec::{Formulation, Spec};
use std::path::{Path, PathBuf};

const CASES: usize = 300;
const CONSTANT_TOLERANCE: f64 = 1e-15;
const FUNCTION_TOLERANCE: f64 = 1e-14;

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

fn load(name: &str) -> Spec {
    let path = workspace().join("model-spec").join(name);
    xtask::spec::load_spec(&path).unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message))
}

/// xorshift64*, fixed seed.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// A state with `g~` and rates of order one and realistic modal amplitudes; the programs are
/// polynomials in `X`, so a generic state exercises every instruction.
fn random_state<const D: usize>(rng: &mut Rng) -> [f64; D] {
    let n = (D - 12) / 2;
    let mut x = [0.0; D];
    for v in &mut x[..9] {
        *v = rng.uniform(-1.0, 1.0);
    }
    for v in &mut x[9..12] {
        *v = rng.uniform(-10.0, 10.0);
    }
    for k in 0..n {
        x[12 + k] = rng.uniform(-0.1, 0.1);
        x[12 + n + k] = rng.uniform(-1.0, 1.0);
    }
    x
}

/// The emitted `inverse_positive_definite`, operation for operation (so that the result is
/// bit-identical): `a = (a11, a12, a13, a22, a23, a33)`.
fn inverse(a: &[f64]) -> [f64; 6] {
    let [a11, a12, a13, a22, a23, a33] = [a[0], a[1], a[2], a[3], a[4], a[5]];
    let c11 = a22 * a33 - a23 * a23;
    let c12 = a13 * a23 - a12 * a33;
    let c13 = a12 * a23 - a13 * a22;
    let minors = [
        a11,
        a11 * a22 - a12 * a12,
        a11 * c11 + a12 * c12 + a13 * c13,
    ];
    assert!(
        minors.iter().all(|&m| m > 0.0),
        "A is not positive definite: {minors:?}"
    );
    let det = minors[2];
    let c22 = a11 * a33 - a13 * a13;
    let c23 = a12 * a13 - a11 * a23;
    let c33 = a11 * a22 - a12 * a12;
    [
        c11 / det,
        c12 / det,
        c13 / det,
        c22 / det,
        c23 / det,
        c33 / det,
    ]
}

/// The constant slots of a compiled spec in one formulation, through the interpreter only.
fn interpreted_constants(c: &derive::compile::Compiled, formulation: Formulation) -> Vec<f64> {
    let spec = &c.spec;
    let mass = interpret(&c.mass, |op| match op {
        Operand::Param(p) => p.value(spec),
        other => panic!("unexpected operand {other:?} in the mass program"),
    });
    assert_eq!(mass.len(), 12);
    let a = match formulation {
        Formulation::Paper => &mass[0..6],
        Formulation::Consistent => &mass[6..12],
    };
    let ainv = inverse(a);
    interpret(&c.constant_program, |op| match op {
        Operand::Param(p) => p.value(spec),
        Operand::InverseMass(i, j) => {
            let k = UPPER
                .iter()
                .position(|&e| e == (i, j))
                .expect("InverseMass is upper-triangular");
            ainv[k]
        }
        other => panic!("unexpected operand {other:?} in the constants program"),
    })
}

fn run(program: &Program, x: &[f64], f: &[f64; 3], constants: &[f64]) -> Vec<f64> {
    interpret(program, |op| match op {
        Operand::State(i) => x[i],
        Operand::Torque(i) => f[i],
        Operand::Constant(i) => constants[i],
        other => panic!("unexpected operand {other:?} in a state program"),
    })
}

/// Max-norm relative error; 0 for two identical zero vectors.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if err == 0.0 { 0.0 } else { err / scale }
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
                params.formulation = match formulation {
                    Formulation::Paper => m::Formulation::Paper,
                    Formulation::Consistent => m::Formulation::Consistent,
                };
                let model = m::Model::new(&params).expect("valid parameters");
                let constants = interpreted_constants(&compiled, formulation);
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
                        err <= CONSTANT_TOLERANCE,
                        "{name} ({}): constant slot {slot}: interpreter {a:e}, emitted {b:e}",
                        formulation.as_str()
                    );
                }
                let constants_identical = identical(&constants[..emitted.len()], emitted);

                let mut rng = Rng($seed + fi as u64);
                let mut worst = [0.0f64; 4];
                let mut bit_identical = 0usize;
                for case in 0..CASES {
                    let x: [f64; m::DIM] = random_state(&mut rng);
                    let f = [0, 1, 2].map(|_| rng.uniform(-10.0, 10.0));
                    let pairs: [(&str, Vec<f64>, Vec<f64>); 4] = [
                        ("rhs", run(&compiled.rhs, &x, &f, &constants), model.rhs(&x, &f).to_vec()),
                        ("control", run(&compiled.control, &x, &f, &constants), model.control(&x).to_vec()),
                        ("closed_loop", run(&compiled.closed_loop, &x, &f, &constants), model.closed_loop(&x).to_vec()),
                        ("lyapunov", run(&compiled.lyapunov, &x, &f, &constants), vec![model.lyapunov(&x)]),
                    ];
                    for (q, (what, interpreted, emitted)) in pairs.iter().enumerate() {
                        let err = relative(interpreted, emitted);
                        worst[q] = worst[q].max(err);
                        bit_identical += identical(interpreted, emitted) as usize;
                        assert!(
                            err <= FUNCTION_TOLERANCE,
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
    load("paper.toml"),
    0x1234_5678_9ABC_DEF1
);
lowered!(
    paper_3x3_lowered_matches_emitted,
    paper_3x3,
    load("paper.toml").with_modes([3, 3]),
    0x0F0E_0D0C_0B0A_0908
);
lowered!(
    three_plates_lowered_matches_emitted,
    three_plates,
    load("three-plates.toml"),
    0x5151_7272_9393_B4B5
);
