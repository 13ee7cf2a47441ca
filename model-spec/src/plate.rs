//! The Kirchhoff plate in the spec: its edges, damping ratios and the [`Plate`] itself.

use crate::geometry;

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
        geometry::frame_matrix(&self.axes)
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
