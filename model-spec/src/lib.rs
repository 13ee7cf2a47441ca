//! The declarative model spec: a rigid carrier with zero or more Kirchhoff plates.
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
//! ```
//!
//! Integers are accepted wherever a number is expected; numbers must be finite. The axes must
//! be orthonormal within [`ORTHONORMAL_TOLERANCE`] (det = -1 is allowed). Files larger than
//! [`MAX_SPEC_BYTES`] are refused unread.

mod check;
pub mod geometry;
mod location;
mod parse;
pub mod suggest;
mod validate;

pub use geometry::ORTHONORMAL_TOLERANCE;
pub use parse::{Diagnostic, Diagnostics, MAX_SPEC_BYTES, Severity, load, parse_str};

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

/// One simply supported rectangular Kirchhoff plate attached to the body.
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
    /// Mode grid `m1 x m2` of sine modes.
    pub modes: [u32; 2],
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

    /// Number of modal coordinates `m1 * m2` of this plate.
    pub fn mode_count(&self) -> usize {
        self.modes[0] as usize * self.modes[1] as usize
    }

    /// The mode numbers `(m, n)` in state order: `m` outer, `n` inner, both from 1.
    pub fn mode_numbers(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (1..=self.modes[0]).flat_map(move |m| (1..=self.modes[1]).map(move |n| (m, n)))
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
    /// Number of modal coordinates `N` over all plates.
    pub fn modal_count(&self) -> usize {
        self.plates.iter().map(Plate::mode_count).sum()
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
    /// the grid (`paper` becomes `paper_3x3`).
    pub fn with_modes(&self, modes: [u32; 2]) -> Spec {
        let mut spec = self.clone();
        spec.name = format!("{}_{}x{}", self.name, modes[0], modes[1]);
        for plate in &mut spec.plates {
            plate.modes = modes;
        }
        spec
    }

    /// Names of the state coordinates in order: `g11 .. g33`, `w1 .. w3`, then `q_<plate>_<m>_<n>`
    /// and `qdot_<plate>_<m>_<n>` with the plate's index from 1.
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
            for (p, plate) in self.plates.iter().enumerate() {
                for (m, n) in plate.mode_numbers() {
                    names.push(format!("{prefix}_{}_{m}_{n}", p + 1));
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
