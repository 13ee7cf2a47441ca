//! Differential test: every committed generated model against the oracle.
//!
//! The generated code (`generated::paper`, `generated::paper_3x3`, `generated::three_plates`)
//! and the oracle (`oracle::Evaluator`: Gauss–Legendre quadrature and dense linear algebra)
//! share nothing but the spec types, so agreement to rounding level on many random states is
//! strong evidence that both evaluate the model's equations (README, "The model"). For each model and BOTH
//! formulations, [`CASES`] random states and torques are drawn from a fixed-seed xorshift
//! generator (deterministic: a failure reproduces), and `rhs`, `control`, `closed_loop` and
//! `lyapunov` are compared.
//!
//! Tolerance: the true relative max-norm error
//! `max_i |gen_i - oracle_i| <= 1e-10 * max_i |oracle_i|`. No absolute floor is added, except
//! when the oracle's vector is identically zero, where `1e-14` is used (0 relative to 0 is
//! meaningless); with random states this never happens for the quantities compared here.
//! 1e-10 leaves room for the oracle's quadrature (accurate to ~1e-15 relative) and for the
//! different elimination (the oracle's consistent formulation solves the full `(3+N)` Lagrange
//! system by Cholesky, the generated code uses the closed-form Schur complement).
//!
//! States: `g~` comes from a uniformly random rotation (unit quaternion, `g~ = G - Id`,
//! row-major into `X[0..9]`) in 7 of 8 cases and is uniform in `[-1, 1]` otherwise (the
//! equations do not need `G` orthogonal); rates uniform with `|w_i| <= 10`; modal amplitudes
//! `q_k` log-uniform in `[1e-2, 1e-1]` divided by `m n` (higher modes are smaller), random
//! sign; `qdot_k` uniform in `[0.1, 1]` in magnitude, random sign; torques uniform in `[-10, 10]`.
//!
//! The last tests check `Params::default()` against the spec, the positive-definiteness error
//! (generated and oracle wording) and the structural-zero error.

use model_spec::{Formulation, Spec};
use oracle::Evaluator;
use plate_tests::compare::{MaxNorm, max_abs, worst_difference};
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::specs;
use plate_tests::to_generated;

/// Random cases per model and formulation.
const CASES: usize = 1000;
/// Relative max-norm tolerance.
const TOLERANCE: f64 = 1e-10;
/// Only used when the reference vector is identically zero.
const ZERO_FLOOR: f64 = 1e-14;

/// `m * n` of every sine mode, the rank `k` (from 1, by frequency) of every Ritz mode and the
/// mode number in its plane of every beam mode, in state order (used to scale the amplitudes).
fn mode_scales(spec: &Spec) -> Vec<f64> {
    let plates = spec.plates.iter().flat_map(|p| {
        let scales: Vec<f64> = if p.is_simply_supported() {
            p.mode_numbers().map(|(m, n)| (m * n) as f64).collect()
        } else {
            (1..=p.mode_count()).map(|k| k as f64).collect()
        };
        scales
    });
    let beams = spec
        .beams
        .iter()
        .flat_map(|b| b.mode_planes().map(|(_, k)| f64::from(k)));
    let modals = spec
        .modals
        .iter()
        .flat_map(|m| (1..=m.modes).map(|k| k as f64));
    plates.chain(beams).chain(modals).collect()
}

/// A random state as described above: a rotation in 7 of 8 cases, arbitrary `g~` otherwise.
fn random_state<const D: usize>(rng: &mut Rng, scales: &[f64], case: usize) -> [f64; D] {
    // Arbitrary g~ in 1 of 8 cases: the right-hand side is defined off SO(3) too.
    let attitude = if case % 8 == 7 {
        Attitude::Arbitrary
    } else {
        Attitude::Rotation
    };
    random::state(
        rng,
        attitude,
        Amplitudes::LogUniform(scales),
        ModalRates::AwayFromZero,
    )
}

/// `max_i |a_i - b_i| / max_i |b_i|` (or the absolute error over [`ZERO_FLOOR`] if `b = 0`),
/// and the index of the worst component.
fn relative_error(a: &[f64], b: &[f64]) -> (f64, usize) {
    let scale = max_abs(b);
    let (worst, at) = worst_difference(a, b);
    if scale == 0.0 {
        (worst / ZERO_FLOOR * TOLERANCE, at)
    } else {
        (worst / scale, at)
    }
}

/// Worst relative error seen per quantity.
#[derive(Default)]
struct Worst {
    rhs: f64,
    control: f64,
    closed_loop: f64,
    lyapunov: f64,
}

#[allow(clippy::too_many_arguments)]
fn check(
    what: &str,
    model: &str,
    formulation: Formulation,
    case: usize,
    generated: &[f64],
    reference: &[f64],
    x: &[f64],
    f: &[f64; 3],
    worst: &mut f64,
) {
    let (err, at) = relative_error(generated, reference);
    *worst = worst.max(err);
    assert!(
        approx::relative_eq!(
            MaxNorm(generated),
            MaxNorm(reference),
            epsilon = if max_abs(reference) == 0.0 {
                ZERO_FLOOR
            } else {
                0.0
            },
            max_relative = TOLERANCE
        ),
        "{model} ({formulation}) case {case}: {what} differs from the oracle by {err:e} \
         (relative, max norm) at component {at}: generated {} vs oracle {}\n\
         X = {x:?}\nf = {f:?}\ngenerated = {generated:?}\noracle = {reference:?}",
        generated[at],
        reference[at],
    );
}

macro_rules! differential {
    ($test:ident, $module:ident, $spec:expr, $seed:expr) => {
        differential!($test, $module, $spec, $seed, self::CASES);
    };
    ($test:ident, $module:ident, $spec:expr, $seed:expr, $cases:expr) => {
        #[test]
        fn $test() {
            let cases: usize = $cases;
            use generated::$module as m;
            let spec: Spec = $spec;
            assert_eq!(m::DIM, spec.dim(), "DIM of the committed module");
            let scales = mode_scales(&spec);
            for (fi, formulation) in Formulation::ALL.into_iter().enumerate() {
                let mut params = m::Params::default();
                params.formulation = to_generated!(m, formulation);
                let model = m::Model::new(&params).expect("the spec's parameters are valid");
                let oracle = Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha)
                    .expect("the oracle accepts the spec");
                let mut rng = Rng::new($seed + fi as u64);
                let mut worst = Worst::default();
                let name = stringify!($module);
                for case in 0..cases {
                    let x: [f64; m::DIM] = random_state(&mut rng, &scales, case);
                    let f = random::torque(&mut rng);
                    let rhs = oracle.rhs(&x, f).unwrap();
                    check(
                        "rhs",
                        name,
                        formulation,
                        case,
                        &model.rhs(&x, &f),
                        &rhs,
                        &x,
                        &f,
                        &mut worst.rhs,
                    );
                    let control = oracle.control(&x).unwrap();
                    check(
                        "control",
                        name,
                        formulation,
                        case,
                        &model.control(&x),
                        &control,
                        &x,
                        &f,
                        &mut worst.control,
                    );
                    let closed = oracle.closed_loop(&x).unwrap();
                    check(
                        "closed_loop",
                        name,
                        formulation,
                        case,
                        &model.closed_loop(&x),
                        &closed,
                        &x,
                        &f,
                        &mut worst.closed_loop,
                    );
                    let v = oracle.lyapunov(&x).unwrap();
                    check(
                        "lyapunov",
                        name,
                        formulation,
                        case,
                        &[model.lyapunov(&x)],
                        &[v],
                        &x,
                        &f,
                        &mut worst.lyapunov,
                    );
                }
                eprintln!(
                    "{name:<13} {:<10} max relative error over {cases} cases: \
                     rhs {:.2e}, control {:.2e}, closed_loop {:.2e}, lyapunov {:.2e}",
                    formulation.as_str(),
                    worst.rhs,
                    worst.control,
                    worst.closed_loop,
                    worst.lyapunov
                );
            }
        }
    };
}

differential!(
    paper_matches_oracle,
    paper,
    specs::paper(),
    0x9E37_79B9_7F4A_7C15
);
differential!(
    paper_3x3_matches_oracle,
    paper_3x3,
    specs::paper_3x3(),
    0xD1B5_4A32_D192_ED03
);
differential!(
    three_plates_matches_oracle,
    three_plates,
    specs::three_plates(),
    0xA076_1D64_78BD_642F
);

differential!(
    paper_10x10_matches_oracle,
    paper_10x10,
    specs::paper_10x10(),
    0x2545_F491_4F6C_DD1D
);
differential!(
    three_plates_6x6_matches_oracle,
    three_plates_6x6,
    specs::three_plates_6x6(),
    0x94D0_49BB_1331_11EB
);

// Plates held by clamped and free edges, with damping: Ritz modes in the straight-line form
// (with a per-mode damping profile) and in the table form.
differential!(
    cantilever_pair_matches_oracle,
    cantilever_pair,
    specs::cantilever_pair(),
    0x4F1B_BCDC_BFA5_3E0B
);
// Booms: beams with a tip body and damping beside plates (straight-line form), and four
// booms in the table form.
differential!(
    boom_craft_matches_oracle,
    boom_craft,
    specs::boom_craft(),
    0x3C6E_F372_FE94_F82B
);
differential!(
    boom_array_matches_oracle,
    boom_array,
    specs::boom_array(),
    0xA54F_F53A_5F1D_36F1
);
// Finite-element modal data beside a plate.
differential!(
    fe_array_matches_oracle,
    fe_array,
    specs::fe_array(),
    0x1F83_D9AB_FB41_BD6B
);
// Modal data of 32 modes beside a plate and a beam: the table form, the modal appendage one
// group coupled on all three body axes.
differential!(
    fe_mast_matches_oracle,
    fe_mast,
    specs::fe_mast(),
    0x5BE0_CD19_137E_2179
);
differential!(
    mixed_spacecraft_matches_oracle,
    mixed_spacecraft,
    specs::mixed_spacecraft(),
    0x6C8E_9CF5_7093_2BD5
);
differential!(
    cantilever_pair_8x8_matches_oracle,
    cantilever_pair_8x8,
    specs::cantilever_pair_8x8(),
    0x2F0B_3A49_1C3D_7E85
);

// N = 4096: the oracle factors the 4099-square mass matrix once and solves with it at every
// call, so a few hundred states per formulation.
differential!(
    four_plates_matches_oracle,
    four_plates,
    specs::four_plates(),
    0xBF58_476D_1CE4_E5B9,
    200
);

/// `Params::default()` carries the spec's values, field by field.
macro_rules! defaults {
    ($test:ident, $module:ident, $spec:expr) => {
        #[test]
        fn $test() {
            use generated::$module as m;
            let spec: Spec = $spec;
            let p = m::Params::default();
            assert_eq!(p.formulation.as_str(), spec.formulation.as_str());
            assert_eq!(p.inertia, spec.body.inertia);
            assert_eq!(p.k, spec.control.k);
            assert_eq!(p.alpha, spec.control.alpha);
            assert_eq!(p.plates.len(), spec.plates.len());
            assert_eq!(m::MODES, spec.modal_count());
            for (i, (pp, sp)) in p.plates.iter().zip(&spec.plates).enumerate() {
                assert_eq!(pp.size, sp.size, "plate {} size", i + 1);
                assert_eq!(pp.offset, sp.offset, "plate {} offset", i + 1);
                assert_eq!(pp.density, sp.density, "plate {} density", i + 1);
                // three-plates gives plate 3 as E, h, nu: the spec holds the derived `a`.
                assert_eq!(pp.stiffness, sp.stiffness, "plate {} stiffness", i + 1);
                assert_eq!(pp.damping, sp.damping.scale, "plate {} damping", i + 1);
            }
        }
    };
}

defaults!(paper_defaults_are_the_spec, paper, specs::paper());
defaults!(
    mixed_spacecraft_defaults_are_the_spec,
    mixed_spacecraft,
    specs::mixed_spacecraft()
);
defaults!(
    paper_3x3_defaults_are_the_spec,
    paper_3x3,
    specs::paper_3x3()
);
defaults!(
    three_plates_defaults_are_the_spec,
    three_plates,
    specs::three_plates()
);

const NOT_PD_PREFIX: &str = "A = I + J - C (formulation \"paper\") is not positive definite: \
                             leading principal minor 1";

/// A negative body inertia I1 makes the first leading minor of `L` negative: both the
/// generated `Model::new` and the oracle refuse it with the same wording.
macro_rules! refuses_negative_inertia {
    ($test:ident, $module:ident, $spec:expr) => {
        #[test]
        fn $test() {
            use generated::$module as m;
            // -100 outweighs the plates' contribution to L11 for every committed model.
            let mut params = m::Params::default();
            params.formulation = m::Formulation::Paper;
            params.inertia[0] = -100.0;
            let err = m::Model::new(&params).expect_err("a negative I1 must be refused");
            let message = err.to_string();
            assert!(
                message.starts_with(NOT_PD_PREFIX),
                "generated message: {message}"
            );
            match err {
                m::Error::NotPositiveDefinite { minor, value, .. } => {
                    assert_eq!(minor, 1);
                    assert!(value < 0.0);
                }
                other => panic!("wrong error {other:?}"),
            }
            let mut spec: Spec = $spec;
            spec.body.inertia[0] = -100.0;
            let err = Evaluator::new(
                &spec,
                Formulation::Paper,
                spec.control.k,
                spec.control.alpha,
            )
            .expect_err("the oracle must refuse a negative I1");
            let message = err.to_string();
            assert!(
                message.starts_with(NOT_PD_PREFIX),
                "oracle message: {message}"
            );
        }
    };
}

refuses_negative_inertia!(paper_refuses_negative_inertia, paper, specs::paper());
refuses_negative_inertia!(
    paper_3x3_refuses_negative_inertia,
    paper_3x3,
    specs::paper_3x3()
);
refuses_negative_inertia!(
    three_plates_refuses_negative_inertia,
    three_plates,
    specs::three_plates()
);
refuses_negative_inertia!(
    paper_10x10_refuses_negative_inertia,
    paper_10x10,
    specs::paper_10x10()
);
refuses_negative_inertia!(
    three_plates_6x6_refuses_negative_inertia,
    three_plates_6x6,
    specs::three_plates_6x6()
);
refuses_negative_inertia!(
    boom_craft_refuses_negative_inertia,
    boom_craft,
    specs::boom_craft()
);
refuses_negative_inertia!(
    boom_array_refuses_negative_inertia,
    boom_array,
    specs::boom_array()
);
refuses_negative_inertia!(fe_mast_refuses_negative_inertia, fe_mast, specs::fe_mast());
refuses_negative_inertia!(
    four_plates_refuses_negative_inertia,
    four_plates,
    specs::four_plates()
);

/// The paper's d1 is 0 in the spec, hence a structural zero of the emitted code: a nonzero
/// value must be refused, not silently ignored.
#[test]
fn paper_refuses_structural_zero_offset() {
    use generated::paper as m;
    let mut params = m::Params::default();
    params.plates[0].offset[0] = 0.25;
    match m::Model::new(&params) {
        Err(m::Error::FixedParameter { parameter }) => {
            assert_eq!(parameter, "offset d1 of plate-1");
        }
        other => panic!("expected Error::FixedParameter, got {other:?}"),
    }
    // The same for plate 2 and for d3, and the d2 that is a symbol is accepted.
    let mut params = m::Params::default();
    params.plates[1].offset[2] = -0.5;
    assert!(matches!(
        m::Model::new(&params),
        Err(m::Error::FixedParameter {
            parameter: "offset d3 of plate-2"
        })
    ));
    let mut params = m::Params::default();
    params.plates[1].offset[1] = 1.25;
    assert!(m::Model::new(&params).is_ok());
}

/// Each parameter's error message states the constraint its check enforces: gains may be 0
/// (">= 0"), offsets and inertia need only be finite (the inertia's sign is left to the
/// positive-definiteness of A), sizes, densities and stiffnesses must be positive. Before, all
/// said "finite and positive". Every message is checked against the value it refuses, and the
/// boundary value the requirement allows is accepted.
#[test]
fn model_new_states_the_real_constraint() {
    use generated::three_plates as m;
    type Edit = fn(&mut m::Params, f64);
    let cases: [(Edit, &str, f64, Option<f64>, &str); 6] = [
        (|p, v| p.k = v, "gain k", -1.0, Some(0.0), "finite and >= 0"),
        (
            |p, v| p.alpha[2] = v,
            "attitude weight alpha3",
            -0.5,
            Some(0.0),
            "finite and >= 0",
        ),
        (
            |p, v| p.inertia[1] = v,
            "body inertia I2",
            f64::NAN,
            None,
            "finite",
        ),
        (
            |p, v| p.plates[2].size[1] = v,
            "size l2 of",
            0.0,
            None,
            "finite and positive",
        ),
        (
            |p, v| p.plates[0].density = v,
            "density rho of",
            -1.0,
            None,
            "finite and positive",
        ),
        (
            |p, v| p.plates[1].stiffness = v,
            "stiffness a of",
            f64::INFINITY,
            None,
            "finite and positive",
        ),
    ];
    for (edit, parameter, bad, boundary, requirement) in cases {
        let mut params = m::Params::default();
        edit(&mut params, bad);
        let err = m::Model::new(&params).expect_err(parameter);
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("the {parameter}"))
                && text.contains(&format!("must be {requirement}, found")),
            "{parameter}: {text}"
        );
        if let Some(v) = boundary {
            let mut params = m::Params::default();
            edit(&mut params, v);
            assert!(m::Model::new(&params).is_ok(), "{parameter} = {v} refused");
        }
    }
    // The error is a `core::error::Error`, so `?` works in a caller returning `Box<dyn Error>`.
    fn build(k: f64) -> Result<m::Model, Box<dyn std::error::Error>> {
        let params = m::Params {
            k,
            ..m::Params::default()
        };
        Ok(m::Model::new(&params)?)
    }
    assert!(build(1.0).is_ok());
    let err = build(-1.0).unwrap_err();
    assert!(
        err.to_string().contains("gain k must be finite and >= 0"),
        "{err}"
    );
}

/// The emitted `Formulation` reads the spelling of the spec's type and refuses anything
/// else (the benchmark runner parses its argument with it).
#[test]
fn emitted_formulation_parses_the_spec_spelling() {
    use generated::paper as m;
    for f in Formulation::ALL {
        let parsed: m::Formulation = f.as_str().parse().expect("known name");
        assert_eq!(parsed.as_str(), f.as_str());
        assert_eq!(f.as_str().parse::<Formulation>(), Ok(f));
    }
    for bad in ["both", "Paper", ""] {
        assert!(bad.parse::<m::Formulation>().is_err(), "{bad}");
        let err = bad.parse::<Formulation>().unwrap_err();
        assert!(err.to_string().contains("expected `paper` or `consistent`"));
    }
}
