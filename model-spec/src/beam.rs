//! The Euler–Bernoulli beam in the spec.

use crate::{Damping, geometry};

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
        geometry::frame_matrix(&self.axes)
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
