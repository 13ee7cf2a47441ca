//! The physical parameters that stay symbolic in the derivation and become fields of the
//! generated `Params`: body inertia, gains, and per plate its size, offset, density and stiffness.
//!
//! A parameter whose spec value is exactly zero is not a symbol but a structural zero, so
//! that it vanishes from the emitted code; the generated `Model::new` refuses a nonzero value
//! for it with a clear error instead of silently ignoring it.

use model_spec::Spec;

/// What a parameter's value must be for `Model::new` to accept it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// Any finite number.
    Finite,
    /// Finite and `>= 0`.
    NonNegative,
    /// Finite and `> 0`.
    Positive,
    /// Exactly zero: the spec's zero made it vanish from the model.
    StructuralZero,
    /// Exactly the spec's value (its bits): the side of a plate with clamped or free edges,
    /// whose modal basis is computed for that size when the model is generated.
    SpecValue(u64),
}

impl Requirement {
    /// Whether `v` meets the requirement: what the emitted check of `Model::new` tests.
    pub fn admits(self, v: f64) -> bool {
        match self {
            Requirement::Finite => v.is_finite(),
            Requirement::NonNegative => v.is_finite() && v >= 0.0,
            Requirement::Positive => v.is_finite() && v > 0.0,
            Requirement::StructuralZero => v == 0.0,
            Requirement::SpecValue(bits) => v == f64::from_bits(bits),
        }
    }

    /// The requirement as the error message words it: "the gain k must be {phrase}".
    pub fn phrase(self) -> &'static str {
        match self {
            Requirement::Finite => "finite",
            Requirement::NonNegative => "finite and >= 0",
            Requirement::Positive => "finite and positive",
            Requirement::StructuralZero => "zero (a structural zero of this model)",
            Requirement::SpecValue(_) => {
                "its value in the spec (the plate's modes were computed for it)"
            }
        }
    }
}

/// One scalar parameter of the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    /// Body inertia `I_{i+1}`.
    Inertia(usize),
    /// Feedback gain `k`.
    Gain,
    /// Attitude weight `alpha_{i+1}`.
    Alpha(usize),
    /// Side `l_{axis+1}` of a plate.
    Size { plate: usize, axis: usize },
    /// Offset component `d_{axis+1}` of a plate (plate frame).
    Offset { plate: usize, axis: usize },
    /// Area density `rho` of a plate.
    Density { plate: usize },
    /// Stiffness `a` of a plate.
    Stiffness { plate: usize },
    /// Damping scale of a plate: its modal damping ratio, or the factor on its per-mode
    /// ratios ([`model_spec::Damping`]).
    Damping { plate: usize },
}

impl Param {
    /// The symbol's name, as printed in reports and used for locals in the emitted code.
    pub fn name(self) -> String {
        match self {
            Param::Inertia(i) => format!("I{}", i + 1),
            Param::Gain => "k".to_string(),
            Param::Alpha(i) => format!("alpha{}", i + 1),
            Param::Size { plate, axis } => format!("l{}_{}", axis + 1, plate + 1),
            Param::Offset { plate, axis } => format!("d{}_{}", axis + 1, plate + 1),
            Param::Density { plate } => format!("rho_{}", plate + 1),
            Param::Stiffness { plate } => format!("a_{}", plate + 1),
            Param::Damping { plate } => format!("zeta_{}", plate + 1),
        }
    }

    /// A description for error messages of the generated code, e.g. `offset d1 of plate-1`.
    pub fn describe(self, spec: &Spec) -> String {
        let plate_name = |p: usize| spec.plates[p].name.clone();
        match self {
            Param::Inertia(i) => format!("body inertia I{}", i + 1),
            Param::Gain => "gain k".to_string(),
            Param::Alpha(i) => format!("attitude weight alpha{}", i + 1),
            Param::Size { plate, axis } => format!("size l{} of {}", axis + 1, plate_name(plate)),
            Param::Offset { plate, axis } => {
                format!("offset d{} of {}", axis + 1, plate_name(plate))
            }
            Param::Density { plate } => format!("density rho of {}", plate_name(plate)),
            Param::Stiffness { plate } => format!("stiffness a of {}", plate_name(plate)),
            Param::Damping { plate } => format!("damping of {}", plate_name(plate)),
        }
    }

    /// The parameter's value in the spec (the generated `Params::default()`).
    pub fn value(self, spec: &Spec) -> f64 {
        match self {
            Param::Inertia(i) => spec.body.inertia[i],
            Param::Gain => spec.control.k,
            Param::Alpha(i) => spec.control.alpha[i],
            Param::Size { plate, axis } => spec.plates[plate].size[axis],
            Param::Offset { plate, axis } => spec.plates[plate].offset[axis],
            Param::Density { plate } => spec.plates[plate].density,
            Param::Stiffness { plate } => spec.plates[plate].stiffness,
            Param::Damping { plate } => spec.plates[plate].damping.scale,
        }
    }

    /// Sets the parameter's value in `spec` (the inverse of [`Param::value`]): how a design
    /// study evaluates a point with the evaluator.
    pub fn set(self, spec: &mut Spec, v: f64) {
        match self {
            Param::Inertia(i) => spec.body.inertia[i] = v,
            Param::Gain => spec.control.k = v,
            Param::Alpha(i) => spec.control.alpha[i] = v,
            Param::Size { plate, axis } => spec.plates[plate].size[axis] = v,
            Param::Offset { plate, axis } => spec.plates[plate].offset[axis] = v,
            Param::Density { plate } => spec.plates[plate].density = v,
            Param::Stiffness { plate } => spec.plates[plate].stiffness = v,
            Param::Damping { plate } => spec.plates[plate].damping.scale = v,
        }
    }

    /// The parameter's place in the generated `Params`: `inertia[0]`, `k`, `alpha[2]`,
    /// `plates[1].size[0]`, `plates[0].offset[2]`, `plates[0].density`, `plates[0].stiffness`.
    pub fn field(self) -> String {
        match self {
            Param::Inertia(i) => format!("inertia[{i}]"),
            Param::Gain => "k".to_string(),
            Param::Alpha(i) => format!("alpha[{i}]"),
            Param::Size { plate, axis } => format!("plates[{plate}].size[{axis}]"),
            Param::Offset { plate, axis } => format!("plates[{plate}].offset[{axis}]"),
            Param::Density { plate } => format!("plates[{plate}].density"),
            Param::Stiffness { plate } => format!("plates[{plate}].stiffness"),
            Param::Damping { plate } => format!("plates[{plate}].damping"),
        }
    }

    /// The parameter's name on the command line of `cargo xtask sweep`: `k`, `alpha.2`,
    /// `inertia.1`, `plate-2.size.1`, `plate-1.offset.3`, `plate-1.density`,
    /// `plate-1.stiffness` (indices from 1).
    pub fn path(self, spec: &Spec) -> String {
        let plate_name = |p: usize| spec.plates[p].name.clone();
        match self {
            Param::Inertia(i) => format!("inertia.{}", i + 1),
            Param::Gain => "k".to_string(),
            Param::Alpha(i) => format!("alpha.{}", i + 1),
            Param::Size { plate, axis } => format!("{}.size.{}", plate_name(plate), axis + 1),
            Param::Offset { plate, axis } => format!("{}.offset.{}", plate_name(plate), axis + 1),
            Param::Density { plate } => format!("{}.density", plate_name(plate)),
            Param::Stiffness { plate } => format!("{}.stiffness", plate_name(plate)),
            Param::Damping { plate } => format!("{}.damping", plate_name(plate)),
        }
    }

    /// Whether a zero value in the spec makes this parameter a structural zero. Offsets and
    /// damping scales are (an undamped plate has no damping terms at all); every other
    /// parameter is positive or a gain that may be tuned at run time.
    pub fn zero_is_structural(self) -> bool {
        matches!(self, Param::Offset { .. } | Param::Damping { .. })
    }

    /// What the generated `Model::new` requires of this parameter's value; `structural` says
    /// whether the model made it a structural zero. The one table behind both the checks and
    /// their error messages.
    pub fn requirement(self, spec: &Spec, structural: bool) -> Requirement {
        match self {
            Param::Offset { .. } | Param::Damping { .. } if structural => {
                Requirement::StructuralZero
            }
            // The Ritz basis of a plate that is not simply supported all round is solved for
            // its aspect ratio when the model is generated; emitting an eigen-solver for
            // `Model::new` would trade a one-off cost for every constructor call.
            Param::Size { plate, axis } if !spec.plates[plate].is_simply_supported() => {
                Requirement::SpecValue(spec.plates[plate].size[axis].to_bits())
            }
            // Offsets take any sign; body inertia is left to the positive-definiteness check
            // of `A`, which names the failing minor.
            Param::Offset { .. } | Param::Inertia(_) => Requirement::Finite,
            // Gains may be switched off.
            Param::Gain | Param::Alpha(_) | Param::Damping { .. } => Requirement::NonNegative,
            Param::Size { .. } | Param::Density { .. } | Param::Stiffness { .. } => {
                Requirement::Positive
            }
        }
    }

    /// Every parameter of a spec, in the order of the generated `Params`.
    pub fn all(spec: &Spec) -> Vec<Param> {
        let mut out: Vec<Param> = (0..3).map(Param::Inertia).collect();
        out.push(Param::Gain);
        out.extend((0..3).map(Param::Alpha));
        for plate in 0..spec.plates.len() {
            out.extend((0..2).map(|axis| Param::Size { plate, axis }));
            out.extend((0..3).map(|axis| Param::Offset { plate, axis }));
            out.push(Param::Density { plate });
            out.push(Param::Stiffness { plate });
            out.push(Param::Damping { plate });
        }
        out
    }
}
