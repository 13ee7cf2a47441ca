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

mod check;
pub mod geometry;
mod location;
pub mod modal;
mod parse;
pub mod suggest;
mod validate;

pub use geometry::ORTHONORMAL_TOLERANCE;
pub use modal::{ModalData, ModalMode, load_modal, parse_modal_str};
pub use parse::{Diagnostic, Diagnostics, MAX_SPEC_BYTES, Severity, load, parse_str, parse_str_in};

/// The largest mode count accepted on either axis of a plate's mode grid.
///
/// The generated code grows linearly with the number of modal coordinates; 32 x 32 modes on
/// one plate already give 2048 states. Larger grids are refused before anything is allocated.
pub const MAX_MODES_PER_AXIS: u32 = 32;

/// The plate stiffness `a = sqrt(E h^3 / (12 rho (1 - nu^2)))` from Young's modulus `E`, the
/// thickness `h`, the Poisson ratio `nu` and the area density `rho` (README, "The model").
pub fn stiffness_from_material(
    youngs_modulus: f64,
    thickness: f64,
    poisson_ratio: f64,
    density: f64,
) -> f64 {
    let h = thickness;
    (youngs_modulus * h * h * h / (12.0 * density * (1.0 - poisson_ratio * poisson_ratio))).sqrt()
}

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

/// The condition of one edge of a plate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Edge {
    /// `w = 0` and `dw/dn = 0`.
    Clamped,
    /// `w = 0`, no bending moment.
    SimplySupported,
    /// No geometric condition.
    Free,
}

impl Edge {
    /// The letter of the four-letter form (`"CFFF"`).
    pub fn letter(self) -> char {
        match self {
            Edge::Clamped => 'C',
            Edge::SimplySupported => 'S',
            Edge::Free => 'F',
        }
    }

    /// The spelling of the table form (`x0 = "clamped"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Edge::Clamped => "clamped",
            Edge::SimplySupported => "simply-supported",
            Edge::Free => "free",
        }
    }

    /// Reads a letter of the four-letter form (either case).
    pub fn from_letter(c: char) -> Option<Edge> {
        match c.to_ascii_uppercase() {
            'C' => Some(Edge::Clamped),
            'S' => Some(Edge::SimplySupported),
            'F' => Some(Edge::Free),
            _ => None,
        }
    }

    /// Reads the spelling of the table form.
    pub fn from_name(name: &str) -> Option<Edge> {
        [Edge::Clamped, Edge::SimplySupported, Edge::Free]
            .into_iter()
            .find(|e| e.as_str() == name)
    }
}

/// The names of the four edges in the order of [`Plate::edges`]: `x0` is the edge `x1 = 0`,
/// `y0` the edge `x2 = 0`, `x1` the edge `x1 = l1`, `y1` the edge `x2 = l2` (plate frame).
pub const EDGE_NAMES: [&str; 4] = ["x0", "y0", "x1", "y1"];

/// Modal damping ratios of a plate: `zeta_k = scale * profile_k`.
///
/// `damping = zeta` in a spec is `scale = zeta` without a profile (every mode the same);
/// `damping = [z1, z2, ...]` is `scale = 1` with the list as the profile. The scale is the
/// plate's damping parameter at run time (the generated `Params`, design studies).
#[derive(Clone, Debug, PartialEq)]
pub struct Damping {
    /// The factor on the profile; the ratio itself without one.
    pub scale: f64,
    /// One factor per retained mode, in the plate's state order; `None`: all 1.
    pub profile: Option<Vec<f64>>,
}

impl Damping {
    /// The same ratio `zeta` for every mode.
    pub fn uniform(zeta: f64) -> Damping {
        Damping {
            scale: zeta,
            profile: None,
        }
    }

    /// One ratio per mode; all zero is no damping (so that the scale, a structural zero then,
    /// cannot be set to no effect).
    pub fn per_mode(ratios: Vec<f64>) -> Damping {
        if ratios.iter().all(|z| *z == 0.0) {
            return Damping::none();
        }
        Damping {
            scale: 1.0,
            profile: Some(ratios),
        }
    }

    /// No damping.
    pub fn none() -> Damping {
        Damping::uniform(0.0)
    }

    /// The ratio of the plate's mode `k` (0-based, state order).
    pub fn ratio(&self, k: usize) -> f64 {
        match &self.profile {
            None => self.scale,
            Some(z) => self.scale * z[k],
        }
    }

    /// Whether every ratio is exactly zero.
    pub fn is_zero(&self) -> bool {
        self.scale == 0.0
            || self
                .profile
                .as_ref()
                .is_some_and(|z| z.iter().all(|z| *z == 0.0))
    }
}

/// One rectangular Kirchhoff plate attached to the body.
#[derive(Clone, Debug, PartialEq)]
pub struct Plate {
    /// A unique name, used in reports and error messages.
    pub name: String,
    /// Side lengths `l1, l2` of the domain `[0, l1] x [0, l2]`.
    pub size: [f64; 2],
    /// Offset `d` of the plate's corner from the body's centre of mass, in the plate frame.
    pub offset: [f64; 3],
    /// The plate axes `e'_1, e'_2, e'_3`, each in body coordinates: `axes[j]` is the column
    /// `j` of the orthogonal matrix `R_p` (det = -1 allowed).
    pub axes: [[f64; 3]; 3],
    /// Area density `rho`.
    pub density: f64,
    /// Stiffness `a`, with `a^2 = E h^3 / (12 rho (1 - nu^2))`.
    pub stiffness: f64,
    /// Mode grid `m1 x m2`: sine modes when every edge is simply supported, otherwise the
    /// beam functions of the Ritz basis (`m1` along `x1`, `m2` along `x2`).
    pub modes: [u32; 2],
    /// Edge conditions in the order of [`EDGE_NAMES`] (`x0, y0, x1, y1`).
    pub edges: [Edge; 4],
    /// Poisson's ratio `nu`; required unless every edge is simply supported.
    pub poisson_ratio: Option<f64>,
    /// Modal damping ratios.
    pub damping: Damping,
}

impl Plate {
    /// The orientation matrix `R_p` in row-major order: `rotation()[i][j]` is the body
    /// component `i` of the plate axis `e'_{j+1}`.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let a = &self.axes;
        [
            [a[0][0], a[1][0], a[2][0]],
            [a[0][1], a[1][1], a[2][1]],
            [a[0][2], a[1][2], a[2][2]],
        ]
    }

    /// `det R_p`: +1 for a rotation, -1 for a reflection such as the paper's plate 2.
    pub fn determinant(&self) -> f64 {
        geometry::determinant(&self.axes)
    }

    /// Whether every edge is simply supported: the exact sine modes of the first round, in
    /// the order of the mode numbers `(m, n)`. Otherwise the modes come from the Ritz basis,
    /// ordered by ascending frequency.
    pub fn is_simply_supported(&self) -> bool {
        self.edges.iter().all(|e| *e == Edge::SimplySupported)
    }

    /// The edges in the four-letter form, e.g. `CFFF`.
    pub fn edge_letters(&self) -> String {
        self.edges.iter().map(|e| e.letter()).collect()
    }

    /// Number of modal coordinates `m1 * m2` of this plate.
    pub fn mode_count(&self) -> usize {
        self.modes[0] as usize * self.modes[1] as usize
    }

    /// The labels of the plate's modes in state order, as in the state names: `m_n` for sine
    /// modes, the 1-based rank by frequency `k` for the modes of a Ritz basis.
    pub fn mode_labels(&self) -> Vec<String> {
        if self.is_simply_supported() {
            self.mode_numbers()
                .map(|(m, n)| format!("{m}_{n}"))
                .collect()
        } else {
            (1..=self.mode_count()).map(|k| k.to_string()).collect()
        }
    }

    /// The mode numbers `(m, n)` in state order: `m` outer, `n` inner, both from 1.
    pub fn mode_numbers(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (1..=self.modes[0]).flat_map(move |m| (1..=self.modes[1]).map(move |n| (m, n)))
    }
}

/// The largest number of modes accepted in one bending plane of a beam.
pub const MAX_BEAM_MODES: u32 = 64;

/// A cantilevered Euler–Bernoulli beam (a boom, mast or antenna), clamped to the body at its
/// root and free at its tip, where it may carry a rigid tip body.
///
/// The beam runs along its first axis `e'_1` from `root` for `length`; it bends in the two
/// planes spanned by `e'_1` and `e'_2` (deflection along `e'_2`) and by `e'_1` and `e'_3`.
/// Torsion and axial stretching are not modelled (they are stiff and barely couple).
#[derive(Clone, Debug, PartialEq)]
pub struct Beam {
    /// A unique name among all appendages, used in reports and error messages.
    pub name: String,
    /// The root point `r_b`, body coordinates.
    pub root: [f64; 3],
    /// The beam axes `e'_1` (along the beam), `e'_2`, `e'_3`, each in body coordinates:
    /// `axes[j]` is column `j` of the orthogonal matrix `R_b` (det = -1 allowed).
    pub axes: [[f64; 3]; 3],
    /// Length `l`.
    pub length: f64,
    /// Mass per unit length `m'`.
    pub mass_per_length: f64,
    /// Bending stiffness `EI_2` (deflection along `e'_2`) and `EI_3`.
    pub bending_stiffness: [f64; 2],
    /// Modes retained per bending plane (`e'_2`, `e'_3`); one of them may be 0.
    pub modes: [u32; 2],
    /// Mass `m_t` of the tip body at `s = l` (0: none).
    pub tip_mass: f64,
    /// Rotary inertia `j_t` of the tip body about the axes normal to the beam.
    pub tip_inertia: f64,
    /// Rotary inertia `j_1` of the tip body about the beam axis (frozen inertia only).
    pub tip_axial_inertia: f64,
    /// Modal damping ratios, in the beam's state order.
    pub damping: Damping,
}

impl Beam {
    /// The orientation matrix `R_b` in row-major order: `rotation()[i][j]` is the body
    /// component `i` of the beam axis `e'_{j+1}`.
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let a = &self.axes;
        [
            [a[0][0], a[1][0], a[2][0]],
            [a[0][1], a[1][1], a[2][1]],
            [a[0][2], a[1][2], a[2][2]],
        ]
    }

    /// `det R_b`.
    pub fn determinant(&self) -> f64 {
        geometry::determinant(&self.axes)
    }

    /// Whether the beam carries a tip body that changes its modes (`m_t > 0` or `j_t > 0`):
    /// then its eigenvalues are roots of a transcendental equation in `m_t / (m' l)` and
    /// `j_t / (m' l^3)`, solved when the model is generated.
    pub fn has_tip_body(&self) -> bool {
        self.tip_mass > 0.0 || self.tip_inertia > 0.0
    }

    /// Number of modal coordinates, both planes.
    pub fn mode_count(&self) -> usize {
        self.modes[0] as usize + self.modes[1] as usize
    }

    /// The bending plane (0: deflection along `e'_2`, 1: along `e'_3`) and the 1-based mode
    /// number in it of each of the beam's modes, in state order: plane `e'_2` first.
    pub fn mode_planes(&self) -> impl Iterator<Item = (usize, u32)> + '_ {
        (0..2).flat_map(move |c| (1..=self.modes[c]).map(move |k| (c, k)))
    }

    /// The labels of the beam's modes in state order, as in the state names: `e2_1`, `e2_2`,
    /// ..., `e3_1`, ...
    pub fn mode_labels(&self) -> Vec<String> {
        self.mode_planes()
            .map(|(c, k)| format!("e{}_{k}", c + 2))
            .collect()
    }
}

/// An appendage described by finite-element modal data (`[[modal]]`): fixed-interface normal
/// modes about its interface point A, read from a modal-data file ([`modal`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Modal {
    /// A unique name among all appendages.
    pub name: String,
    /// The data file as the spec names it (relative to the spec file).
    pub data_file: String,
    /// The interface point A, body coordinates.
    pub attach: [f64; 3],
    /// The FE model's basic axes in body coordinates: `axes[j]` is column `j` of `R`
    /// (det = -1 allowed: a mirrored FE model).
    pub axes: [[f64; 3]; 3],
    /// The number of modes retained: the first `modes` of the file.
    pub modes: usize,
    /// Modal damping ratios of the retained modes: the spec's `damping` for every mode, or the
    /// file's ratios (0 where it has none).
    pub damping: Damping,
    /// The file's contents, in SI units.
    pub data: ModalData,
}

impl Modal {
    /// The frame `R` row-major, as [`Plate::rotation`].
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        let a = &self.axes;
        [
            [a[0][0], a[1][0], a[2][0]],
            [a[0][1], a[1][1], a[2][1]],
            [a[0][2], a[1][2], a[2][2]],
        ]
    }

    /// `det R`.
    pub fn determinant(&self) -> f64 {
        geometry::determinant(&self.axes)
    }

    /// The retained modes.
    pub fn retained(&self) -> &[ModalMode] {
        &self.data.modes[..self.modes]
    }

    /// The labels of its modes in state order: `1`, `2`, ...
    pub fn mode_labels(&self) -> Vec<String> {
        (1..=self.modes).map(|k| k.to_string()).collect()
    }
}

/// What kind of elastic appendage a part of the model is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AppendageKind {
    /// A Kirchhoff plate (`[[plate]]`).
    Plate,
    /// An Euler–Bernoulli beam (`[[beam]]`).
    Beam,
    /// Finite-element modal data (`[[modal]]`).
    Modal,
}

impl AppendageKind {
    /// The word used in reports and JSON: `plate`, `beam`.
    pub fn as_str(self) -> &'static str {
        match self {
            AppendageKind::Plate => "plate",
            AppendageKind::Beam => "beam",
            AppendageKind::Modal => "modal",
        }
    }
}

/// One appendage of a spec, whatever its kind.
#[derive(Clone, Copy, Debug)]
pub enum Appendage<'a> {
    /// A plate.
    Plate(&'a Plate),
    /// A beam.
    Beam(&'a Beam),
    /// Modal data.
    Modal(&'a Modal),
}

impl<'a> Appendage<'a> {
    /// Its kind.
    pub fn kind(self) -> AppendageKind {
        match self {
            Appendage::Plate(_) => AppendageKind::Plate,
            Appendage::Beam(_) => AppendageKind::Beam,
            Appendage::Modal(_) => AppendageKind::Modal,
        }
    }

    /// Its name.
    pub fn name(self) -> &'a str {
        match self {
            Appendage::Plate(p) => &p.name,
            Appendage::Beam(b) => &b.name,
            Appendage::Modal(m) => &m.name,
        }
    }

    /// Its number of modal coordinates.
    pub fn mode_count(self) -> usize {
        match self {
            Appendage::Plate(p) => p.mode_count(),
            Appendage::Beam(b) => b.mode_count(),
            Appendage::Modal(m) => m.modes,
        }
    }

    /// The labels of its modes in state order.
    pub fn mode_labels(self) -> Vec<String> {
        match self {
            Appendage::Plate(p) => p.mode_labels(),
            Appendage::Beam(b) => b.mode_labels(),
            Appendage::Modal(m) => m.mode_labels(),
        }
    }

    /// Its damping ratios.
    pub fn damping(self) -> &'a Damping {
        match self {
            Appendage::Plate(p) => &p.damping,
            Appendage::Beam(b) => &b.damping,
            Appendage::Modal(m) => &m.damping,
        }
    }

    /// Its frame: columns are its axes in body coordinates, row-major as
    /// [`Plate::rotation`].
    pub fn rotation(self) -> [[f64; 3]; 3] {
        match self {
            Appendage::Plate(p) => p.rotation(),
            Appendage::Beam(b) => b.rotation(),
            Appendage::Modal(m) => m.rotation(),
        }
    }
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
