//! The declarative model spec: a rigid carrier with zero or more Kirchhoff plates and zero or
//! more Euler–Bernoulli beams.
//!
//! This crate is the only thing the two sides of the project share: the generator (`derive`)
//! and the runtime evaluator (`oracle`) both start from a validated [`Spec`]. [`load`] and
//! [`parse_str`] read and validate a spec; every problem is a [`Diagnostic`] that names the
//! file, the 1-based `line:column` of the offending value and the dotted key
//! (`plate[2].axes[1]`, indices 1-based). All independent errors of a file are reported
//! together; a TOML syntax error stops at the first one.
//!
//! The format (TOML):
//!
//! ```toml
//! name = "paper"                 # [a-z][a-z0-9_]*, at most 64 characters, not a Rust keyword
//! formulation = "paper"          # "paper" or "consistent"
//! [body]
//! inertia = [1.0, 1.0, 1.0]      # I1, I2, I3 > 0
//! [control]
//! k = 5.0                        # >= 0 (0 is a warning)
//! alpha = [1.0, 1.0, 1.0]        # >= 0 each (0 is a warning)
//! [[plate]]                      # zero or more
//! name = "plate-1"               # unique, non-empty
//! size = [1.0, 2.0]              # l1, l2 > 0
//! offset = [0.0, 1.0, 0.0]       # d in the plate frame
//! axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # columns of R_p
//! # or: orientation = "identity" | "inverted"
//! # or: axis_angle = { axis = [0.0, 0.0, 1.0], degrees = 30.0 }
//! density = 1.0                  # rho > 0
//! stiffness = 0.5                # a > 0, or youngs_modulus, thickness and poisson_ratio
//! modes = [1, 1]                 # 1..=32 each
//! edges = "SSSS"                 # optional: x0, y0, x1, y1 each C, S or F (default all S),
//! # or: edges = { x0 = "clamped", y0 = "free", x1 = "free", y1 = "free" }
//! # a plate needs a clamped edge or two simply supported ones; other than SSSS needs:
//! # poisson_ratio = 0.3          # -1 < nu < 0.5 (also allowed beside `stiffness`)
//! damping = 0.0                  # optional: modal damping ratio >= 0, or one per mode
//! [[beam]]                       # zero or more, cantilevered at the root, free at the tip
//! name = "boom-1"                # unique among all appendages (plates and beams), non-empty
//! root = [2.0, 0.0, 0.0]         # root point r_b, body coordinates
//! axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]  # e'_1 along the beam, e'_2, e'_3
//! # or: orientation = ... / axis_angle = { ... }, as for plates
//! length = 10.0                  # l > 0
//! mass_per_length = 1.2          # m' > 0, or density = rho and area = A (m' = rho A), both > 0
//! bending_stiffness = [14000.0, 14000.0]  # EI_2 (deflection along e'_2), EI_3, each > 0,
//! # or youngs_modulus = E and area_moments = [I_2, I_3] (EI_c = E I_c), each > 0
//! modes = [8, 8]                 # modes per bending plane e'_2, e'_3: 0..=64 each, not both 0
//! tip_mass = 6.0                 # optional, >= 0 (default 0): mass of a tip body
//! tip_inertia = 12.0             # optional, >= 0 (default 0): about the axes normal to the beam
//! tip_axial_inertia = 0.0        # optional, >= 0 (default 0): about the beam axis
//! damping = 0.005                # optional: one ratio >= 0, or one per mode (n2 + n3 of them,
//! #                                plane e'_2 first)
//! ```
//!
//! The two forms of a beam's mass and stiffness exclude each other, as do the three
//! orientation forms. The state order of the appendages is the plates in file order, then the
//! beams in file order, wherever the `[[beam]]` tables stand in the file (see
//! [`Spec::appendages`]); a beam's modes are those of plane `e'_2`, then those of `e'_3`.
//!
//! Integers are accepted wherever a number is expected (mode counts must be integers, at most
//! [`MAX_MODES_PER_AXIS`] per plate axis and [`MAX_BEAM_MODES`] per beam plane); numbers must
//! be finite. The axes must be orthonormal within [`ORTHONORMAL_TOLERANCE`] (det = -1 is
//! allowed). Files larger than [`MAX_SPEC_BYTES`] are refused unread.

mod appendage;
mod beam;
mod check;
pub mod geometry;
mod location;
pub mod modal;
mod parse;
mod plate;
pub mod suggest;
mod validate;

pub use appendage::{Appendage, AppendageKind};
pub use beam::{Beam, MAX_BEAM_MODES};
pub use geometry::ORTHONORMAL_TOLERANCE;
pub use modal::{Modal, ModalData, ModalMode, load_modal, parse_modal_str};
pub use parse::{Diagnostic, Diagnostics, MAX_SPEC_BYTES, Severity, load, parse_str, parse_str_in};
pub use plate::{Damping, EDGE_NAMES, Edge, MAX_MODES_PER_AXIS, Plate, stiffness_from_material};

/// How the 3x3 matrix `A` in `A wdot = ...` is formed (see the README's model section).
///
/// The one spelling of the formulation for every command, spec and protocol: `paper` or
/// `consistent`, through [`FromStr`](std::str::FromStr), serde and (feature `cli`) clap's
/// `ValueEnum`; anything else is refused.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Formulation {
    /// `A = L = I + J - C`: the plate accelerations eliminated before truncation (the paper).
    Paper,
    /// `A = S = I + J - sum_k b_k b_k^T / mu_k`: the Lagrange equations of the truncated model.
    Consistent,
}

impl Formulation {
    /// The spelling used in specs and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Consistent => "consistent",
        }
    }

    /// Parses the spelling used in specs and on the command line.
    pub fn from_name(name: &str) -> Option<Formulation> {
        Formulation::ALL.into_iter().find(|f| f.as_str() == name)
    }

    /// Both formulations, in a fixed order.
    pub const ALL: [Formulation; 2] = [Formulation::Paper, Formulation::Consistent];
}

/// A name that is not a formulation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownFormulation(pub String);

impl std::fmt::Display for UnknownFormulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "unknown formulation `{}` (expected `paper` or `consistent`)",
            self.0
        )
    }
}

impl std::error::Error for UnknownFormulation {}

impl std::str::FromStr for Formulation {
    type Err = UnknownFormulation;

    fn from_str(text: &str) -> Result<Formulation, UnknownFormulation> {
        Formulation::from_name(text).ok_or_else(|| UnknownFormulation(text.to_string()))
    }
}

impl std::fmt::Display for Formulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The rigid carrier.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Principal moments of inertia `I1, I2, I3` about the body axes `e1, e2, e3`.
    pub inertia: [f64; 3],
}

/// Gains of the feedback law `f = -k w + w x K + tau`.
#[derive(Clone, Debug, PartialEq)]
pub struct Control {
    /// Damping gain `k`.
    pub k: f64,
    /// Attitude weights `alpha_1..3`.
    pub alpha: [f64; 3],
}

/// A validated model spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// A Rust-identifier-friendly model name (lower case, digits, `_`).
    pub name: String,
    /// The default formulation of the model.
    pub formulation: Formulation,
    /// The rigid carrier.
    pub body: Body,
    /// Default feedback gains.
    pub control: Control,
    /// The plates, in state order.
    pub plates: Vec<Plate>,
    /// The beams, in state order after every plate.
    pub beams: Vec<Beam>,
    /// The appendages from modal data, in state order after every beam.
    pub modals: Vec<Modal>,
}

/// Where each group of coordinates sits in the state vector `X` (the state order of the README).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateLayout {
    /// Total dimension `12 + 2 N`.
    pub dim: usize,
    /// Number of modal coordinates `N` over all plates.
    pub modal: usize,
    /// `g~11 .. g~33` start here (always 0).
    pub attitude: usize,
    /// `w1, w2, w3` start here (always 9).
    pub rate: usize,
    /// `q_1 .. q_N` start here (always 12).
    pub deflection: usize,
    /// `qdot_1 .. qdot_N` start here (`12 + N`).
    pub deflection_rate: usize,
}

impl StateLayout {
    /// The layout of a state with `modal` modal coordinates (the same for every spec with
    /// that many).
    pub const fn with_modal(modal: usize) -> StateLayout {
        StateLayout {
            dim: 12 + 2 * modal,
            modal,
            attitude: 0,
            rate: 9,
            deflection: 12,
            deflection_rate: 12 + modal,
        }
    }

    /// Where `g~11 .. g~33` are: `0..9`.
    pub fn attitude_range(&self) -> std::ops::Range<usize> {
        self.attitude..self.rate
    }

    /// Where `w1, w2, w3` are: `9..12`.
    pub fn rate_range(&self) -> std::ops::Range<usize> {
        self.rate..self.deflection
    }

    /// Where `q_1 .. q_N` are: `12..12 + N`.
    pub fn deflection_range(&self) -> std::ops::Range<usize> {
        self.deflection..self.deflection_rate
    }

    /// Where `qdot_1 .. qdot_N` are: `12 + N..12 + 2N`.
    pub fn deflection_rate_range(&self) -> std::ops::Range<usize> {
        self.deflection_rate..self.dim
    }
}

impl Spec {
    /// Every appendage in state order: the plates in file order, then the beams in file
    /// order. Its position in this list (from 1) is the appendage's number in the state
    /// names, the parameters and the generated code.
    pub fn appendages(&self) -> impl Iterator<Item = Appendage<'_>> + '_ {
        self.plates
            .iter()
            .map(Appendage::Plate)
            .chain(self.beams.iter().map(Appendage::Beam))
            .chain(self.modals.iter().map(Appendage::Modal))
    }

    /// The number of appendages of every kind.
    pub fn appendage_count(&self) -> usize {
        self.plates.len() + self.beams.len() + self.modals.len()
    }

    /// The appendage number (0-based, state order) of modal appendage `m`.
    pub fn modal_number(&self, m: usize) -> usize {
        self.plates.len() + self.beams.len() + m
    }

    /// The appendage number (0-based, state order) of beam `b`.
    pub fn beam_number(&self, b: usize) -> usize {
        self.plates.len() + b
    }

    /// Number of modal coordinates `N` over all appendages.
    pub fn modal_count(&self) -> usize {
        self.appendages().map(Appendage::mode_count).sum()
    }

    /// The state dimension `12 + 2 N`.
    pub fn dim(&self) -> usize {
        self.layout().dim
    }

    /// The index layout of the state vector.
    pub fn layout(&self) -> StateLayout {
        StateLayout::with_modal(self.modal_count())
    }

    /// The same spec with every plate's mode grid replaced by `modes`; the name then carries
    /// the grid (`paper` becomes `paper_3x3`). Refused for a plate with one damping ratio per
    /// mode when the grid changes its mode count (the list would no longer match).
    pub fn with_modes(&self, modes: [u32; 2]) -> Result<Spec, String> {
        let mut spec = self.clone();
        spec.name = format!("{}_{}x{}", self.name, modes[0], modes[1]);
        for plate in &mut spec.plates {
            let count = modes[0] as usize * modes[1] as usize;
            // Even a grid with as many modes would pair the list with other modes.
            if let Some(profile) = plate
                .damping
                .profile
                .as_ref()
                .filter(|_| plate.modes != modes)
            {
                return Err(format!(
                    "plate `{}` has one damping ratio per mode ({} of them, for its {}x{} \
                     grid), so its mode grid cannot become {}x{} ({count} modes): give one \
                     `damping` ratio for every mode, or edit its list and `modes` in the spec",
                    plate.name,
                    profile.len(),
                    plate.modes[0],
                    plate.modes[1],
                    modes[0],
                    modes[1]
                ));
            }
            plate.modes = modes;
        }
        Ok(spec)
    }

    /// Names of the state coordinates in order: `g11 .. g33`, `w1 .. w3`, then `q_<a>_<m>_<n>`
    /// and `qdot_<a>_<m>_<n>` with the appendage's number `a` from 1 ([`Spec::appendages`]):
    /// `q_<a>_<k>` for the modes of a plate that is not simply supported all round (`k` from 1
    /// by frequency), `q_<a>_e2_<k>` and `q_<a>_e3_<k>` for a beam's two bending planes.
    pub fn state_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.dim());
        for i in 1..=3 {
            for j in 1..=3 {
                names.push(format!("g{i}{j}"));
            }
        }
        for i in 1..=3 {
            names.push(format!("w{i}"));
        }
        for prefix in ["q", "qdot"] {
            for (a, appendage) in self.appendages().enumerate() {
                for label in appendage.mode_labels() {
                    names.push(format!("{prefix}_{}_{label}", a + 1));
                }
            }
        }
        names
    }
}

/// Parses a mode grid written `MxN` (as in `--modes 3x3`), checking the documented limits.
pub fn parse_modes(text: &str) -> Result<[u32; 2], String> {
    let (a, b) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected a mode grid like `3x3`, found `{text}`"))?;
    let parse_one = |s: &str| -> Result<u32, String> {
        let v: u32 = s
            .trim()
            .parse()
            .map_err(|_| format!("expected a mode grid like `3x3`, found `{text}`"))?;
        if v == 0 || v > MAX_MODES_PER_AXIS {
            return Err(format!(
                "mode counts must be between 1 and {MAX_MODES_PER_AXIS}, found `{text}`"
            ));
        }
        Ok(v)
    };
    Ok([parse_one(a)?, parse_one(b)?])
}
