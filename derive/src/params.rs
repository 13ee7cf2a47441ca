//! The physical parameters that stay symbolic in the derivation and become fields of the
//! generated `Params`: body inertia, gains, per plate its size, offset, density, stiffness and
//! damping, per beam its root, length, mass per length, bending stiffness, tip body and damping.
//!
//! A parameter whose spec value is exactly zero is not a symbol but a structural zero, so
//! that it vanishes from the emitted code; the generated `Model::new` refuses a nonzero value
//! for it with a clear error instead of silently ignoring it.

use crate::expr::{Arena, Id, SymbolKind};
use model_spec::Spec;

/// The expression of parameter `p`: its symbol, or 0 when its spec value makes it a structural
/// zero (recorded in `zeros`).
pub fn symbol(arena: &mut Arena, spec: &Spec, p: Param, zeros: &mut Vec<Param>) -> Id {
    if p.zero_is_structural() && p.value(spec) == 0.0 {
        zeros.push(p);
        return arena.int(0);
    }
    arena.symbol(&p.name(), SymbolKind::Param(p))
}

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
                "its value in the spec (the appendage's modes were computed for it)"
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
    /// Component `axis + 1` of a beam's root point (body coordinates).
    BeamRoot { beam: usize, axis: usize },
    /// A beam's length `l`.
    BeamLength { beam: usize },
    /// A beam's mass per unit length `m'`.
    BeamMass { beam: usize },
    /// A beam's bending stiffness `EI` of plane `e'_{plane+2}`.
    BeamStiffness { beam: usize, plane: usize },
    /// The mass `m_t` of a beam's tip body.
    TipMass { beam: usize },
    /// The rotary inertia `j_t` of a beam's tip body about the axes normal to the beam.
    TipInertia { beam: usize },
    /// The rotary inertia `j_1` of a beam's tip body about the beam axis.
    TipAxialInertia { beam: usize },
    /// Damping scale of a beam (as for a plate).
    BeamDamping { beam: usize },
    /// Component `axis + 1` of a modal appendage's interface point (body coordinates).
    ModalAttach { modal: usize, axis: usize },
    /// Damping scale of a modal appendage (as for a plate).
    ModalDamping { modal: usize },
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
            // Beams are named by their appendage number, which follows every plate's.
            Param::BeamRoot { beam, axis } => format!("r{}_{}", axis + 1, beam_tag(beam)),
            Param::BeamLength { beam } => format!("len_{}", beam_tag(beam)),
            Param::BeamMass { beam } => format!("mpl_{}", beam_tag(beam)),
            Param::BeamStiffness { beam, plane } => format!("EI{}_{}", plane + 2, beam_tag(beam)),
            Param::TipMass { beam } => format!("mt_{}", beam_tag(beam)),
            Param::TipInertia { beam } => format!("jt_{}", beam_tag(beam)),
            Param::TipAxialInertia { beam } => format!("j1_{}", beam_tag(beam)),
            Param::BeamDamping { beam } => format!("zetab_{}", beam_tag(beam)),
            Param::ModalAttach { modal, axis } => format!("rA{}_f{}", axis + 1, modal + 1),
            Param::ModalDamping { modal } => format!("zetaf_{}", modal + 1),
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
            Param::BeamRoot { beam, axis } => {
                format!("root r{} of {}", axis + 1, spec.beams[beam].name)
            }
            Param::BeamLength { beam } => format!("length of {}", spec.beams[beam].name),
            Param::BeamMass { beam } => format!("mass per length of {}", spec.beams[beam].name),
            Param::BeamStiffness { beam, plane } => {
                format!(
                    "bending stiffness EI{} of {}",
                    plane + 2,
                    spec.beams[beam].name
                )
            }
            Param::TipMass { beam } => format!("tip mass of {}", spec.beams[beam].name),
            Param::TipInertia { beam } => format!("tip inertia of {}", spec.beams[beam].name),
            Param::TipAxialInertia { beam } => {
                format!("tip axial inertia of {}", spec.beams[beam].name)
            }
            Param::BeamDamping { beam } => format!("damping of {}", spec.beams[beam].name),
            Param::ModalAttach { modal, axis } => {
                format!(
                    "interface point r{} of {}",
                    axis + 1,
                    spec.modals[modal].name
                )
            }
            Param::ModalDamping { modal } => format!("damping of {}", spec.modals[modal].name),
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
            Param::BeamRoot { beam, axis } => spec.beams[beam].root[axis],
            Param::BeamLength { beam } => spec.beams[beam].length,
            Param::BeamMass { beam } => spec.beams[beam].mass_per_length,
            Param::BeamStiffness { beam, plane } => spec.beams[beam].bending_stiffness[plane],
            Param::TipMass { beam } => spec.beams[beam].tip_mass,
            Param::TipInertia { beam } => spec.beams[beam].tip_inertia,
            Param::TipAxialInertia { beam } => spec.beams[beam].tip_axial_inertia,
            Param::BeamDamping { beam } => spec.beams[beam].damping.scale,
            Param::ModalAttach { modal, axis } => spec.modals[modal].attach[axis],
            Param::ModalDamping { modal } => spec.modals[modal].damping.scale,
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
            Param::BeamRoot { beam, axis } => spec.beams[beam].root[axis] = v,
            Param::BeamLength { beam } => spec.beams[beam].length = v,
            Param::BeamMass { beam } => spec.beams[beam].mass_per_length = v,
            Param::BeamStiffness { beam, plane } => {
                spec.beams[beam].bending_stiffness[plane] = v;
            }
            Param::TipMass { beam } => spec.beams[beam].tip_mass = v,
            Param::TipInertia { beam } => spec.beams[beam].tip_inertia = v,
            Param::TipAxialInertia { beam } => spec.beams[beam].tip_axial_inertia = v,
            Param::BeamDamping { beam } => spec.beams[beam].damping.scale = v,
            Param::ModalAttach { modal, axis } => spec.modals[modal].attach[axis] = v,
            Param::ModalDamping { modal } => spec.modals[modal].damping.scale = v,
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
            Param::BeamRoot { beam, axis } => format!("beams[{beam}].root[{axis}]"),
            Param::BeamLength { beam } => format!("beams[{beam}].length"),
            Param::BeamMass { beam } => format!("beams[{beam}].mass_per_length"),
            Param::BeamStiffness { beam, plane } => {
                format!("beams[{beam}].bending_stiffness[{plane}]")
            }
            Param::TipMass { beam } => format!("beams[{beam}].tip_mass"),
            Param::TipInertia { beam } => format!("beams[{beam}].tip_inertia"),
            Param::TipAxialInertia { beam } => format!("beams[{beam}].tip_axial_inertia"),
            Param::BeamDamping { beam } => format!("beams[{beam}].damping"),
            Param::ModalAttach { modal, axis } => format!("modals[{modal}].attach[{axis}]"),
            Param::ModalDamping { modal } => format!("modals[{modal}].damping"),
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
            Param::BeamRoot { beam, axis } => {
                format!("{}.root.{}", spec.beams[beam].name, axis + 1)
            }
            Param::BeamLength { beam } => format!("{}.length", spec.beams[beam].name),
            Param::BeamMass { beam } => format!("{}.mass_per_length", spec.beams[beam].name),
            Param::BeamStiffness { beam, plane } => {
                format!("{}.bending_stiffness.{}", spec.beams[beam].name, plane + 1)
            }
            Param::TipMass { beam } => format!("{}.tip_mass", spec.beams[beam].name),
            Param::TipInertia { beam } => format!("{}.tip_inertia", spec.beams[beam].name),
            Param::TipAxialInertia { beam } => {
                format!("{}.tip_axial_inertia", spec.beams[beam].name)
            }
            Param::BeamDamping { beam } => format!("{}.damping", spec.beams[beam].name),
            Param::ModalAttach { modal, axis } => {
                format!("{}.attach.{}", spec.modals[modal].name, axis + 1)
            }
            Param::ModalDamping { modal } => format!("{}.damping", spec.modals[modal].name),
        }
    }

    /// Whether a zero value in the spec makes this parameter a structural zero. Offsets and
    /// damping scales are (an undamped plate has no damping terms at all); every other
    /// parameter is positive or a gain that may be tuned at run time.
    pub fn zero_is_structural(self) -> bool {
        matches!(
            self,
            Param::Offset { .. }
                | Param::Damping { .. }
                | Param::BeamRoot { .. }
                | Param::TipMass { .. }
                | Param::TipInertia { .. }
                | Param::TipAxialInertia { .. }
                | Param::BeamDamping { .. }
                | Param::ModalAttach { .. }
                | Param::ModalDamping { .. }
        )
    }

    /// What the generated `Model::new` requires of this parameter's value; `structural` says
    /// whether the model made it a structural zero. The one table behind both the checks and
    /// their error messages.
    pub fn requirement(self, spec: &Spec, structural: bool) -> Requirement {
        match self {
            p if structural && p.zero_is_structural() => Requirement::StructuralZero,
            // A tip body changes the beam's modes: their eigenvalues are roots of a
            // transcendental equation in m_t / (m' l) and j_t / (m' l^3), solved when the
            // model is generated, so these four stay at their spec values.
            Param::BeamLength { beam }
            | Param::BeamMass { beam }
            | Param::TipMass { beam }
            | Param::TipInertia { beam }
                if spec.beams[beam].has_tip_body() =>
            {
                Requirement::SpecValue(self.value(spec).to_bits())
            }
            // The Ritz basis of a plate that is not simply supported all round is solved for
            // its aspect ratio when the model is generated; emitting an eigen-solver for
            // `Model::new` would trade a one-off cost for every constructor call.
            Param::Size { plate, axis } if !spec.plates[plate].is_simply_supported() => {
                Requirement::SpecValue(spec.plates[plate].size[axis].to_bits())
            }
            // Offsets take any sign; body inertia is left to the positive-definiteness check
            // of `A`, which names the failing minor.
            Param::Offset { .. }
            | Param::Inertia(_)
            | Param::BeamRoot { .. }
            | Param::ModalAttach { .. } => Requirement::Finite,
            // Gains may be switched off.
            Param::Gain
            | Param::Alpha(_)
            | Param::Damping { .. }
            | Param::BeamDamping { .. }
            | Param::ModalDamping { .. }
            | Param::TipMass { .. }
            | Param::TipInertia { .. }
            | Param::TipAxialInertia { .. } => Requirement::NonNegative,
            Param::Size { .. }
            | Param::Density { .. }
            | Param::Stiffness { .. }
            | Param::BeamLength { .. }
            | Param::BeamMass { .. }
            | Param::BeamStiffness { .. } => Requirement::Positive,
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
        for beam in 0..spec.beams.len() {
            out.extend((0..3).map(|axis| Param::BeamRoot { beam, axis }));
            out.push(Param::BeamLength { beam });
            out.push(Param::BeamMass { beam });
            out.extend((0..2).map(|plane| Param::BeamStiffness { beam, plane }));
            out.push(Param::TipMass { beam });
            out.push(Param::TipInertia { beam });
            out.push(Param::TipAxialInertia { beam });
            out.push(Param::BeamDamping { beam });
        }
        for modal in 0..spec.modals.len() {
            out.extend((0..3).map(|axis| Param::ModalAttach { modal, axis }));
            out.push(Param::ModalDamping { modal });
        }
        out
    }
}

/// The tag of beam `beam` in parameter names: `b<n>` with `n` from 1 among the beams.
fn beam_tag(beam: usize) -> String {
    format!("b{}", beam + 1)
}
