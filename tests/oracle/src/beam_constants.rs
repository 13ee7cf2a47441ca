//! What one Euler–Bernoulli beam contributes to the model's constants, by Gauss–Legendre
//! quadrature along the beam (README, "Euler–Bernoulli beams").
//!
//! Modes of plane `c` (deflection along `e'_c`, stiffness `EI_c`) are the cantilever modes of
//! [`crate::cantilever`]; the roots do not depend on `EI_c`, so both planes share them. Per
//! mode, with `r0(s) = r_b + s e'_1`, `r_t = r0(l)` and the tip section's rotation axis
//! `a_c = e'_1 x e'_c` (the cross product, so mirrored frames come out right):
//!
//! - `mu_k = ∫ m' phi^2 ds + m_t phi(l)^2 + j_t phi'(l)^2`,
//! - `kappa_k = ∫ EI_c phi''^2 ds` (by quadrature: `kappa = omega^2 mu` is a check, not a
//!   definition),
//! - `b_k = ∫ m' (r0 x e'_c) phi ds + m_t (r_t x e'_c) phi(l) + j_t phi'(l) a_c`;
//!
//! and per beam the frozen inertia `J_b` and the complete coupling `C_b` (both planes, also a
//! plane without retained modes) from their definitions, not as modal sums.

use crate::Error;
use crate::beam::BEAM_PANELS;
use crate::cantilever::CantileverMode;
use crate::quadrature::GaussLegendre;
use model_spec::{Beam, MAX_BEAM_MODES};
use nalgebra::{Matrix3, Vector3};

/// The constants of one beam that are not modal vectors of the whole model.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamConstants {
    /// The beam's name.
    pub name: String,
    /// Index of the beam's first mode in the model's modal vectors (`mu`, `kappa`, `b`, ...);
    /// its modes are the next `lambda.len()`.
    pub first_mode: usize,
    /// The root `lambda_k = beta_k l` of every mode, in the beam's state order (plane `e'_2`
    /// modes `1..n2`, then plane `e'_3` modes `1..n3`).
    pub lambda: Vec<f64>,
    /// `sigma_k` of every mode, state order
    /// (`phi = cosh - cos - sigma (sinh - sin)`).
    pub sigma: Vec<f64>,
    /// Fixed-body frequencies `omega_k = lambda_k^2 sqrt(EI_c / (m' l^4))`, state order.
    pub frequencies: Vec<f64>,
    /// `J_b`, row-major, body coordinates about O.
    pub frozen_inertia: [[f64; 3]; 3],
    /// `C_b` (complete, both planes), row-major.
    pub c_matrix: [[f64; 3]; 3],
    /// Panels of the composite rule along the beam.
    pub panels: usize,
    /// Gauss–Legendre points per panel.
    pub points_per_panel: usize,
}

/// The modal vectors of one beam, state order, before they join the model's.
pub(crate) struct BeamIntegrals {
    pub constants: BeamConstants,
    pub mu: Vec<f64>,
    pub kappa: Vec<f64>,
    pub b: Vec<Vector3<f64>>,
    pub frozen_inertia: Matrix3<f64>,
    pub c_matrix: Matrix3<f64>,
}

/// Refuses a beam the integrals would be meaningless for (the spec crate checks parsed
/// files; a `Spec` built in code bypasses that). `index` is 0-based among the beams.
pub(crate) fn check_beam(beam: &Beam, index: usize) -> Result<(), Error> {
    let name = &beam.name;
    let invalid = |what: &str| {
        Err(Error::InvalidSpec {
            reason: format!("beam {} (`{name}`) {what}", index + 1),
        })
    };
    let finite = beam.root.iter().all(|v| v.is_finite())
        && beam.axes.iter().flatten().all(|v| v.is_finite())
        && beam.length.is_finite()
        && beam.mass_per_length.is_finite()
        && beam.bending_stiffness.iter().all(|v| v.is_finite())
        && beam.tip_mass.is_finite()
        && beam.tip_inertia.is_finite()
        && beam.tip_axial_inertia.is_finite();
    if !finite {
        return invalid("has a non-finite value");
    }
    if beam.length <= 0.0 {
        return invalid("needs a positive length");
    }
    // m' = 0 makes mu_k = 0 without a tip body and the frequencies infinite.
    if beam.mass_per_length <= 0.0 {
        return invalid("needs a positive mass per length");
    }
    if beam.bending_stiffness.iter().any(|&ei| ei <= 0.0) {
        return invalid("needs positive bending stiffnesses");
    }
    if beam.tip_mass < 0.0 || beam.tip_inertia < 0.0 || beam.tip_axial_inertia < 0.0 {
        return invalid("needs a tip mass and tip inertias >= 0");
    }
    if beam.modes.iter().any(|&n| n > MAX_BEAM_MODES) {
        return invalid(&format!(
            "has more than {MAX_BEAM_MODES} modes in a bending plane"
        ));
    }
    if beam.modes == [0, 0] {
        return invalid("retains no modes (both planes 0)");
    }
    let ratio_ok = |z: &f64| z.is_finite() && *z >= 0.0;
    if !ratio_ok(&beam.damping.scale) {
        return invalid("needs a finite damping scale >= 0");
    }
    if let Some(profile) = &beam.damping.profile {
        if profile.len() != beam.mode_count() {
            return invalid(&format!(
                "has {} damping ratios for {} modes",
                profile.len(),
                beam.mode_count()
            ));
        }
        if !profile.iter().all(ratio_ok) {
            return invalid("needs finite damping ratios >= 0");
        }
    }
    Ok(())
}

/// The dimensionless tip parameters `m = m_t / (m' l)`, `j = j_t / (m' l^3)`.
pub fn tip_parameters(beam: &Beam) -> (f64, f64) {
    let (l, mp) = (beam.length, beam.mass_per_length);
    (
        beam.tip_mass / (mp * l),
        beam.tip_inertia / (mp * l * l * l),
    )
}

/// The modes of every retained slot, state order: `(plane index 0 or 1, mode)`.
pub(crate) fn beam_modes(beam: &Beam) -> Vec<(usize, CantileverMode)> {
    let (m, j) = tip_parameters(beam);
    let count = beam.modes[0].max(beam.modes[1]) as usize;
    let modes = crate::cantilever::modes(m, j, count);
    beam.mode_planes()
        .map(|(c, k)| (c, modes[k as usize - 1]))
        .collect()
}

/// Fixed-body frequencies of the beam's modes in its state order (no validation).
pub(crate) fn frequencies_of(beam: &Beam, modes: &[(usize, CantileverMode)]) -> Vec<f64> {
    let l4 = beam.length.powi(4);
    modes
        .iter()
        .map(|&(c, mode)| {
            let scale = (beam.bending_stiffness[c] / (beam.mass_per_length * l4)).sqrt();
            mode.lambda * mode.lambda * scale
        })
        .collect()
}

/// Panels along the beam: at least [`BEAM_PANELS`], and one per 4 of the largest `lambda`,
/// so that a panel never holds more than ~8 rad of `phi''^2` (angular frequency `2 lambda`)
/// nor more than 8 e-folds of its boundary layers: 20 points integrate that to rounding.
fn panels_for(lambda_max: f64) -> usize {
    BEAM_PANELS.max((lambda_max / 4.0).ceil() as usize)
}

/// The integrals of one beam; `extra` more Gauss points per panel than
/// [`crate::beam::BEAM_POINTS_PER_PANEL`]. `first_mode` is where its modes start in the model.
pub(crate) fn integrate_beam(beam: &Beam, extra: usize, first_mode: usize) -> BeamIntegrals {
    let modes = beam_modes(beam);
    let lambda_max = modes.iter().map(|m| m.1.lambda).fold(0.0, f64::max);
    let panels = panels_for(lambda_max);
    let points_per_panel = crate::beam::BEAM_POINTS_PER_PANEL + extra;
    let (xis, ws) = GaussLegendre::new(points_per_panel).on_panels(0.0, 1.0, panels);

    let l = beam.length;
    let mp = beam.mass_per_length;
    let (mt, jt) = (beam.tip_mass, beam.tip_inertia);
    let axis = |i: usize| Vector3::from(beam.axes[i]);
    let e1 = axis(0);
    let root = Vector3::from(beam.root);
    let r0 = |s: f64| root + e1 * s;
    let rt = r0(l);
    // Tip rotation axes a_c = e'_1 x e'_c, the physical cross product.
    let dirs = [axis(1), axis(2)];
    let tip_axes = dirs.map(|d| e1.cross(&d));

    // J_b and C_b from their definitions (degree-2 polynomials along the beam).
    let mut frozen = Matrix3::zeros();
    let mut coupling = Matrix3::zeros();
    for (&xi, &w) in xis.iter().zip(&ws) {
        let r = r0(l * xi);
        frozen += (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * w;
        for d in &dirs {
            let lever = r.cross(d);
            coupling += (lever * lever.transpose()) * w;
        }
    }
    frozen *= mp * l;
    coupling *= mp * l;
    frozen += (Matrix3::identity() * rt.norm_squared() - rt * rt.transpose()) * mt;
    let [e2, e3] = dirs;
    frozen += (e2 * e2.transpose() + e3 * e3.transpose()) * jt;
    frozen += (e1 * e1.transpose()) * beam.tip_axial_inertia;
    for (d, a) in dirs.iter().zip(&tip_axes) {
        let lever = rt.cross(d);
        coupling += (lever * lever.transpose()) * mt + (a * a.transpose()) * jt;
    }

    let mut mu = Vec::with_capacity(modes.len());
    let mut kappa = Vec::with_capacity(modes.len());
    let mut b = Vec::with_capacity(modes.len());
    for &(c, mode) in &modes {
        let dir = dirs[c];
        let ei = beam.bending_stiffness[c];
        let (mut m_int, mut k_int) = (0.0, 0.0);
        let mut b_int = Vector3::zeros();
        for (&xi, &w) in xis.iter().zip(&ws) {
            let [phi, _, phi_xx, _] = mode.shape(xi);
            m_int += w * phi * phi;
            k_int += w * phi_xx * phi_xx;
            b_int += r0(l * xi).cross(&dir) * (w * phi);
        }
        let [phi_l, phi_xi_l, _, _] = mode.shape(1.0);
        let slope_l = phi_xi_l / l;
        // ds = l dxi; phi'' = phi_xixi / l^2.
        mu.push(mp * l * m_int + mt * phi_l * phi_l + jt * slope_l * slope_l);
        kappa.push(ei * k_int / (l * l * l));
        b.push(b_int * (mp * l) + rt.cross(&dir) * (mt * phi_l) + tip_axes[c] * (jt * slope_l));
    }

    let constants = BeamConstants {
        name: beam.name.clone(),
        first_mode,
        lambda: modes.iter().map(|m| m.1.lambda).collect(),
        sigma: modes.iter().map(|m| m.1.sigma).collect(),
        frequencies: frequencies_of(beam, &modes),
        frozen_inertia: crate::constants::from_matrix3(&frozen),
        c_matrix: crate::constants::from_matrix3(&coupling),
        panels,
        points_per_panel,
    };
    BeamIntegrals {
        constants,
        mu,
        kappa,
        b,
        frozen_inertia: frozen,
        c_matrix: coupling,
    }
}
