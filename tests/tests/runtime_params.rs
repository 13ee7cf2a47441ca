//! Every committed model with its parameters changed at run time. `Model::new` evaluates the
//! closed forms (in the table form: fills the modal tables in loops) from `Params`, so a
//! constant taken from the spec's values instead, or a parameter read from the wrong plate,
//! would pass every test that uses `Params::default()`. Here every runtime field (inertia,
//! gains, sizes of plates simply supported all round, nonzero offsets, densities,
//! stiffnesses, nonzero damping scales; of beams and of appendages from modal data, with
//! `beams`, `modals`, their roots and interface points too) is scaled by a random factor in
//! [0.8, 1.25], the oracle is built from the spec with the same values, and `rhs`,
//! `closed_loop`, `lyapunov` are compared at random states in both formulations, to the
//! differential test's 1e-10 (relative, max norm). 200 parameter sets x 5 states per model
//! and formulation; `four_plates` (N = 4096, where the oracle factors a 4099-square matrix per
//! set) gets 2.

use model_spec::{Formulation, Spec};
use oracle::Evaluator;
use plate_tests::compare::{MaxNorm, relative_max_error};
use plate_tests::random::{self, Amplitudes, Attitude, ModalRates, Rng};
use plate_tests::specs;
use plate_tests::to_generated;

const PARAMETER_SETS: usize = 200;
const STATES: usize = 5;
const TOLERANCE: f64 = 1e-10;

/// Scales the runtime parameters of one kind of appendage in `spec` and `params` alike.
macro_rules! perturb {
    // Beams: the root, the bending stiffness and the damping always; the length and mass per
    // length of a beam without a tip body (with one, its modes were solved for them), the
    // tip's axial inertia.
    (beams, $spec:ident, $params:ident, $factor:ident) => {
        for (sb, pb) in $spec.beams.iter_mut().zip($params.beams.iter_mut()) {
            for a in 0..3 {
                sb.root[a] *= $factor();
            }
            for c in 0..2 {
                sb.bending_stiffness[c] *= $factor();
            }
            if !sb.has_tip_body() {
                sb.length *= $factor();
                sb.mass_per_length *= $factor();
            }
            sb.tip_axial_inertia *= $factor();
            sb.damping.scale *= $factor();
            pb.root = sb.root;
            pb.bending_stiffness = sb.bending_stiffness;
            pb.length = sb.length;
            pb.mass_per_length = sb.mass_per_length;
            pb.tip_axial_inertia = sb.tip_axial_inertia;
            pb.damping = sb.damping.scale;
        }
    };
    // Modal data: the interface point (a zero component is a structural zero) and the
    // damping scale; the data and the frame are constants.
    (modals, $spec:ident, $params:ident, $factor:ident) => {
        for (sm, pm) in $spec.modals.iter_mut().zip($params.modals.iter_mut()) {
            for a in 0..3 {
                sm.attach[a] *= $factor();
            }
            sm.damping.scale *= $factor();
            pm.attach = sm.attach;
            pm.damping = sm.damping.scale;
        }
    };
}

macro_rules! runtime_parameters {
    ($test:ident, $module:ident, $spec:expr, $seed:expr) => {
        runtime_parameters!($test, $module, $spec, $seed, PARAMETER_SETS);
    };
    ($test:ident, $module:ident, $spec:expr, $seed:expr, $sets:expr $(, $kind:ident)*) => {
        #[test]
        fn $test() {
            let sets: usize = $sets;
            use generated::$module as m;
            let base: Spec = $spec;
            let mut rng = Rng::new($seed);
            let mut worst = 0.0f64;
            for set in 0..sets {
                let mut factor = || rng.uniform(0.8, 1.25);
                let mut spec = base.clone();
                let mut params = m::Params::default();
                for i in 0..3 {
                    spec.body.inertia[i] *= factor();
                    params.inertia[i] = spec.body.inertia[i];
                    spec.control.alpha[i] *= factor();
                    params.alpha[i] = spec.control.alpha[i];
                }
                spec.control.k *= factor();
                params.k = spec.control.k;
                for (sp, pp) in spec.plates.iter_mut().zip(params.plates.iter_mut()) {
                    // The modes of other plates are solved for their size at generation.
                    if sp.is_simply_supported() {
                        for a in 0..2 {
                            sp.size[a] *= factor();
                        }
                    }
                    for a in 0..3 {
                        // Offsets that are zero in the spec are structural zeros.
                        sp.offset[a] *= factor();
                    }
                    sp.density *= factor();
                    sp.stiffness *= factor();
                    // A damping scale that is zero in the spec is a structural zero.
                    sp.damping.scale *= factor();
                    pp.size = sp.size;
                    pp.offset = sp.offset;
                    pp.density = sp.density;
                    pp.stiffness = sp.stiffness;
                    pp.damping = sp.damping.scale;
                }
                // The other kinds of appendage the model has (`beams`, `modals`).
                $( perturb!($kind, spec, params, factor); )*
                for (fi, formulation) in Formulation::ALL.into_iter().enumerate() {
                    params.formulation = to_generated!(m, formulation);
                    let model = m::Model::new(&params).expect("perturbed parameters are valid");
                    let oracle =
                        Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha)
                            .expect("the oracle accepts the perturbed spec");
                    let mut states = Rng::new($seed ^ ((set * 2 + fi) as u64) << 17);
                    for case in 0..STATES {
                        let x: [f64; m::DIM] = random::state(
                            &mut states,
                            Attitude::Rotation,
                            Amplitudes::Uniform,
                            ModalRates::Uniform,
                        );
                        let f = random::torque(&mut states);
                        let pairs = [
                            (
                                "rhs",
                                model.rhs(&x, &f).to_vec(),
                                oracle.rhs(&x, f).unwrap(),
                            ),
                            (
                                "closed_loop",
                                model.closed_loop(&x).to_vec(),
                                oracle.closed_loop(&x).unwrap(),
                            ),
                            (
                                "lyapunov",
                                vec![model.lyapunov(&x)],
                                vec![oracle.lyapunov(&x).unwrap()],
                            ),
                        ];
                        for (what, generated, reference) in pairs {
                            let err = relative_max_error(&generated, &reference);
                            worst = worst.max(err);
                            assert!(
                                approx::relative_eq!(
                                    MaxNorm(&generated),
                                    MaxNorm(&reference),
                                    epsilon = 0.0,
                                    max_relative = TOLERANCE
                                ),
                                "{} set {set} ({}) case {case}: {what} differs by {err:e}",
                                stringify!($module),
                                formulation.as_str()
                            );
                        }
                    }
                }
            }
            eprintln!(
                "{}: {sets} parameter sets x {STATES} states x 2 formulations, \
                 worst relative error {worst:.1e}",
                stringify!($module)
            );
        }
    };
}

runtime_parameters!(
    paper_10x10_follows_its_parameters,
    paper_10x10,
    specs::paper_10x10(),
    0x51ED_27E4_A3B1_0C77
);
runtime_parameters!(
    three_plates_6x6_follows_its_parameters,
    three_plates_6x6,
    specs::three_plates_6x6(),
    0x7F4A_7C15_9E37_79B9
);
runtime_parameters!(
    paper_follows_its_parameters,
    paper,
    specs::paper(),
    0x1B87_3593_0C2E_A1F5
);
runtime_parameters!(
    paper_3x3_follows_its_parameters,
    paper_3x3,
    specs::paper_3x3(),
    0x2C1B_3C6D_94D0_49BB
);
runtime_parameters!(
    three_plates_follows_its_parameters,
    three_plates,
    specs::three_plates(),
    0x3A8F_05C5_D6E8_FEB1
);
runtime_parameters!(
    four_plates_follows_its_parameters,
    four_plates,
    specs::four_plates(),
    0x4CF5_AD43_2745_937F,
    2
);
runtime_parameters!(
    cantilever_pair_follows_its_parameters,
    cantilever_pair,
    specs::cantilever_pair(),
    0x5DEE_CE66_D1CE_4E5B
);
runtime_parameters!(
    mixed_spacecraft_follows_its_parameters,
    mixed_spacecraft,
    specs::mixed_spacecraft(),
    0x6A09_E667_F3BC_C908
);
runtime_parameters!(
    cantilever_pair_8x8_follows_its_parameters,
    cantilever_pair_8x8,
    specs::cantilever_pair_8x8(),
    0xBB67_AE85_84CA_A73B,
    20
);

/// The side of a plate with clamped or free edges is fixed at its spec value (its modes were
/// solved for it): `Model::new` refuses another, in both forms, naming the parameter; the spec's
/// own value is accepted.
#[test]
fn ritz_plate_sizes_are_fixed() {
    use generated::cantilever_pair as s;
    use generated::cantilever_pair_8x8 as t;
    let mut p = s::Params::default();
    p.plates[1].size[0] *= 1.01;
    let e = s::Model::new(&p).expect_err("a changed size must be refused");
    assert!(matches!(e, s::Error::SpecValue { .. }), "{e:?}");
    let message = e.to_string();
    assert!(
        message.starts_with("the size l1 of array-2 is fixed at 1e0 in this model"),
        "{message}"
    );
    let mut p = t::Params::default();
    p.plates[0].size[1] = 2.5;
    assert!(matches!(t::Model::new(&p), Err(t::Error::SpecValue { .. })));
    assert!(t::Model::new(&t::Params::default()).is_ok());
}

runtime_parameters!(
    boom_craft_follows_its_parameters,
    boom_craft,
    specs::boom_craft(),
    0x2B99_2DDF_A232_49D6,
    PARAMETER_SETS,
    beams
);
runtime_parameters!(
    boom_array_follows_its_parameters,
    boom_array,
    specs::boom_array(),
    0x6A09_E667_F3BC_C908,
    50,
    beams
);
runtime_parameters!(
    fe_array_follows_its_parameters,
    fe_array,
    specs::fe_array(),
    0x3C6E_F372_FE94_F82B,
    PARAMETER_SETS,
    modals
);
runtime_parameters!(
    fe_mast_follows_its_parameters,
    fe_mast,
    specs::fe_mast(),
    0xBB67_AE85_84CA_A73B,
    PARAMETER_SETS,
    beams,
    modals
);
