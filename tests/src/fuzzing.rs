//! What the fuzz targets (`tests/fuzz/`) run on one input, shared with the stable test that
//! replays their committed corpora (`tests/tests/fuzz_corpus.rs`): none of these may panic,
//! and [`derivation`] fails loudly when the derived model and the evaluator disagree.

use arbitrary::{Arbitrary, Unstructured};
use std::fmt::Write as _;

/// Spec bytes: parse and validate. Errors are fine; panics are not.
pub fn spec_bytes(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = model_spec::parse_str("fuzz.toml", text);
    }
}

/// Eval-state bytes: the JSON state reader of `cargo xtask eval`, against the paper spec.
pub fn eval_state_bytes(data: &[u8]) {
    static PAPER: std::sync::OnceLock<model_spec::Spec> = std::sync::OnceLock::new();
    let spec = PAPER.get_or_init(|| {
        model_spec::parse_str("paper.toml", include_str!("../../model-spec/paper.toml"))
            .expect("the paper spec parses")
            .0
    });
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = xtask::eval::parse_state(text, spec);
    }
}

/// A small plate, decoded from fuzz bytes.
#[derive(Arbitrary, Debug)]
struct FuzzPlate {
    size: [u8; 2],
    offset: [i8; 3],
    orientation: FuzzOrientation,
    density: u8,
    stiffness: u8,
    modes: [u8; 2],
    /// The four edges, base 3 digits (S, C, F); refused by the validator if not held.
    edges: u8,
    /// 0: undamped; otherwise the damping ratio `damping / 500`.
    damping: u8,
    /// Poisson's ratio `-0.9 + 1.35 poisson / 255`, inside (-1, 0.5).
    poisson: u8,
}

#[derive(Arbitrary, Debug)]
enum FuzzOrientation {
    Identity,
    Inverted,
    AxisAngle { axis: [i8; 3], degrees: i16 },
}

/// One beam of a [`FuzzSpec`]: every value inside the validator's ranges.
#[derive(Arbitrary, Debug)]
struct FuzzBeam {
    root: [i8; 3],
    orientation: FuzzOrientation,
    length: u8,
    mass: u8,
    stiffness: [u8; 2],
    /// Modes per plane `modes % 5`, one raised to 1 when both are 0.
    modes: [u8; 2],
    /// Tip mass and inertia; 0 is no tip body.
    tip: [u8; 2],
    damping: u8,
}

/// A small spec: 0..=3 plates, 1..=4 modes per direction, any edges, with or without
/// damping; 0..=2 beams with up to 4 modes per plane, with or without a tip body.
#[derive(Arbitrary, Debug)]
struct FuzzSpec {
    inertia: [u8; 3],
    k: u8,
    alpha: [u8; 3],
    consistent: bool,
    plates: Vec<FuzzPlate>,
    state: [i8; 16],
    beams: Vec<FuzzBeam>,
}

/// The TOML of an orientation.
fn orientation_toml(o: &FuzzOrientation) -> String {
    match o {
        FuzzOrientation::Identity => "orientation = \"identity\"".to_string(),
        FuzzOrientation::Inverted => "orientation = \"inverted\"".to_string(),
        FuzzOrientation::AxisAngle { axis, degrees } => format!(
            "axis_angle = {{ axis = [{:?}, {:?}, {:?}], degrees = {:?} }}",
            f64::from(axis[0]),
            f64::from(axis[1]),
            f64::from(axis[2]),
            f64::from(*degrees) / 4.0
        ),
    }
}

impl FuzzSpec {
    /// The spec as TOML text, every number inside the validator's ranges (it may still refuse
    /// a zero rotation axis).
    fn toml(&self) -> String {
        let positive = |v: u8, scale: f64| (f64::from(v) + 1.0) * scale;
        let mut s = format!(
            "name = \"fuzz\"\nformulation = \"{}\"\n[body]\ninertia = [{:?}, {:?}, {:?}]\n\
             [control]\nk = {:?}\nalpha = [{:?}, {:?}, {:?}]\n",
            if self.consistent {
                "consistent"
            } else {
                "paper"
            },
            positive(self.inertia[0], 0.05),
            positive(self.inertia[1], 0.05),
            positive(self.inertia[2], 0.05),
            f64::from(self.k) * 0.05,
            f64::from(self.alpha[0]) * 0.05,
            f64::from(self.alpha[1]) * 0.05,
            f64::from(self.alpha[2]) * 0.05,
        );
        for (i, p) in self.plates.iter().take(3).enumerate() {
            let orientation = orientation_toml(&p.orientation);
            let mut code = u32::from(p.edges);
            let edges: String = (0..4)
                .map(|_| {
                    let letter = ['S', 'C', 'F'][(code % 3) as usize];
                    code /= 3;
                    letter
                })
                .collect();
            let _ = write!(
                s,
                "[[plate]]\nname = \"p{i}\"\nsize = [{:?}, {:?}]\noffset = [{:?}, {:?}, {:?}]\n\
                 {orientation}\ndensity = {:?}\nstiffness = {:?}\nmodes = [{}, {}]\n\
                 edges = \"{edges}\"\npoisson_ratio = {:?}\ndamping = {:?}\n",
                positive(p.size[0], 0.02),
                positive(p.size[1], 0.02),
                f64::from(p.offset[0]) * 0.02,
                f64::from(p.offset[1]) * 0.02,
                f64::from(p.offset[2]) * 0.02,
                positive(p.density, 0.02),
                positive(p.stiffness, 0.02),
                1 + p.modes[0] % 4,
                1 + p.modes[1] % 4,
                -0.9 + 1.35 * f64::from(p.poisson) / 255.0,
                f64::from(p.damping) / 500.0,
            );
        }
        for (i, b) in self.beams.iter().take(2).enumerate() {
            let mut modes = [b.modes[0] % 5, b.modes[1] % 5];
            if modes == [0, 0] {
                modes[0] = 1;
            }
            let _ = write!(
                s,
                "[[beam]]\nname = \"b{i}\"\nroot = [{:?}, {:?}, {:?}]\n{}\nlength = {:?}\n\
                 mass_per_length = {:?}\nbending_stiffness = [{:?}, {:?}]\nmodes = [{}, {}]\n\
                 tip_mass = {:?}\ntip_inertia = {:?}\ndamping = {:?}\n",
                f64::from(b.root[0]) * 0.02,
                f64::from(b.root[1]) * 0.02,
                f64::from(b.root[2]) * 0.02,
                orientation_toml(&b.orientation),
                positive(b.length, 0.02),
                positive(b.mass, 0.01),
                positive(b.stiffness[0], 0.05),
                positive(b.stiffness[1], 0.05),
                modes[0],
                modes[1],
                f64::from(b.tip[0]) * 0.005,
                f64::from(b.tip[1]) * 0.0005,
                f64::from(b.damping) / 500.0,
            );
        }
        s
    }
}

/// A small valid spec from structured bytes: derive, lower, interpret the lowered programs and
/// compare `rhs`, `closed_loop`, `lyapunov` with the evaluator at a state from the same bytes.
/// A spec the validator refuses, or whose `A` either side refuses, is skipped; a disagreement
/// beyond 1e-9 (relative, max norm) panics.
pub fn derivation(data: &[u8]) {
    let Ok(fuzz) = FuzzSpec::arbitrary(&mut Unstructured::new(data)) else {
        return;
    };
    let Ok((spec, _)) = model_spec::parse_str("fuzz.toml", &fuzz.toml()) else {
        return;
    };
    // Two equal frequencies of one plate (a square plate with symmetric edges) leave the
    // modes inside the pair a free choice, which the two sides need not make alike.
    for plate in spec.plates.iter().filter(|p| !p.is_simply_supported()) {
        let Ok(omega) = oracle::PlateConstants::frequencies(plate) else {
            return;
        };
        if omega.windows(2).any(|w| w[1] - w[0] <= 1e-6 * w[1]) {
            return;
        }
    }
    // The straight-line programs are what the interpreter runs (the fuzzed specs have at most
    // 48 modal coordinates, within the straight-line form's reach).
    let compiled = derive::compile::compile_as(&spec, derive::modal::Form::StraightLine);
    let formulation = spec.formulation;
    let Some((_, constants)) = derive::compile::model_constants(
        &spec,
        &compiled.mass,
        &compiled.constant_program,
        formulation,
    ) else {
        return;
    };
    let Ok(oracle) = oracle::Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha)
    else {
        return;
    };
    let dim = spec.dim();
    let x: Vec<f64> = (0..dim)
        .map(|i| f64::from(fuzz.state[i % fuzz.state.len()]) / 64.0)
        .collect();
    let f = [0.5, -0.25, 0.125];
    let run = |p: &derive::lower::Program| crate::interpreter::run(p, &x, &f, &constants);
    let pairs = [
        (
            "rhs",
            run(&compiled.rhs),
            oracle.rhs(&x, f).expect("dimension"),
        ),
        (
            "closed_loop",
            run(&compiled.closed_loop),
            oracle.closed_loop(&x).expect("dimension"),
        ),
        (
            "lyapunov",
            run(&compiled.lyapunov),
            vec![oracle.lyapunov(&x).expect("dimension")],
        ),
    ];
    for (what, derived, reference) in pairs {
        use crate::compare::{MaxNorm, max_abs, relative_max_error};
        // Near-zero outputs (a state at rest) carry no relative information.
        let agrees = max_abs(&reference) < 1e-12
            || approx::relative_eq!(
                MaxNorm(&derived),
                MaxNorm(&reference),
                epsilon = 0.0,
                max_relative = 1e-9
            );
        assert!(
            agrees,
            "{what}: derived and evaluator differ by {:e} (relative)\nspec:\n{}\nX = {x:?}",
            relative_max_error(&derived, &reference),
            fuzz.toml()
        );
    }
}

/// f06 bytes: the whole `cargo xtask import nastran` path short of the file system (parse,
/// checks, the move to A, the TOML text). Errors are fine; panics are not.
pub fn nastran(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let options = xtask::import::nastran::Options::default();
    if let Ok(imported) = xtask::import::nastran::import_str("fuzz.f06", &text, &options) {
        // Whatever the import accepts, the modal-data reader must accept too.
        let written = imported.modal.to_toml();
        if let Err(e) = model_spec::parse_modal_str("imported.modal.toml", &written) {
            panic!("the import wrote a modal-data file the reader refuses:\n{e}\n{written}");
        }
    }
}

/// Modal-data bytes: the reader of `[[modal]]` data files (`model_spec::modal`), which must
/// never panic.
pub fn modal_data_bytes(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = model_spec::parse_modal_str("fuzz.modal.toml", text);
    }
}
