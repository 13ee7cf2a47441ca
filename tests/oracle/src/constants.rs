//! The constant coefficients of the model, by quadrature on each plate and (in
//! `beam_constants`) along each beam.
//!
//! Everything the README's model section lists as closed form is recomputed here numerically, independently of
//! the symbolic generator: `mu_k`, `kappa_k`, the couplings `b_k`, the frozen-plate inertia
//! `J`, the matrix `C`, and from them `L = I + J - C` (the paper's matrix) and the Schur
//! complement `S = I + J - sum_k b_k b_k^T / mu_k` (the consistent one).
//!
//! A plate with every edge simply supported has the sine modes, integrated on a tensor-product
//! Gauss–Legendre grid. Any other plate takes its modes from the Ritz problem of
//! [`crate::ritz`] (ascending frequency, `∫ phi_k^2 = l1 l2 / 4`); its `J` and `C` come from
//! the same grid as for sines (they do not involve the modes). The damping coefficients are
//! `d_k = 2 zeta_k sqrt(kappa_k mu_k)` for every plate.

use crate::Error;
use crate::beam_constants::{
    BeamConstants, beam_modes, check_beam, frequencies_of, integrate_beam,
};
use crate::quadrature::{GaussLegendre, plate_points};
use crate::ritz::{RitzModes, is_held};
use model_spec::{Beam, Formulation, MAX_MODES_PER_AXIS, Plate, Spec};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// The model's constants for one spec and one formulation.
///
/// Modal vectors are in state order: plate by plate; inside a simply supported plate `m`
/// outer, `n` inner; inside any other plate ascending frequency; then beam by beam, inside a
/// beam plane `e'_2` modes `1..n2`, then plane `e'_3` modes `1..n3`. `J`, `C`, `L`, `S` and
/// the modal sums run over all appendages.
#[derive(Clone, Debug, PartialEq)]
pub struct PlateConstants {
    /// The formulation `a_matrix` belongs to.
    pub formulation: Formulation,
    /// Body principal inertia `I1, I2, I3`.
    pub body_inertia: [f64; 3],
    /// Modal masses `mu_k = rho ∫ phi_k^2`.
    pub mu: Vec<f64>,
    /// Modal stiffnesses `kappa_k = rho a^2 ∫ (Delta phi_k)^2` (sines), `a^2 lambda_k mu_k`
    /// (Ritz modes, `lambda_k = omega_k^2 / a^2`).
    pub kappa: Vec<f64>,
    /// Modal damping coefficients `d_k = 2 zeta_k sqrt(kappa_k mu_k)`, `zeta_k` the plate's
    /// damping ratio of the mode.
    pub damping: Vec<f64>,
    /// Couplings `b_k = rho ∫ (r0 x n_p) phi_k`, body coordinates.
    pub b: Vec<[f64; 3]>,
    /// Index (from 0) of the appendage each mode belongs to, in [`Spec::appendages`] order
    /// (all plates, then all beams): for a plate mode its plate's index, for a mode of beam
    /// `i` the index `plates.len() + i` (the name predates beams; its meaning for plates is
    /// unchanged).
    pub mode_plate: Vec<usize>,
    /// `(m, n)` of each mode; for a plate that is not simply supported the label of the
    /// state slot (the `k`-th pair of [`Plate::mode_numbers`]), not a wave number; for a beam
    /// mode `(c, k)`: bending plane `e'_c` (`c` = 2 or 3) and mode number `k` from 1.
    pub mode_numbers: Vec<(u32, u32)>,
    /// Frozen inertia of all appendages `J = sum_a J_a` (plates: `rho ∫ (|r0|^2 Id - r0 r0^T)`;
    /// beams: [`BeamConstants::frozen_inertia`]), row-major.
    pub frozen_inertia: [[f64; 3]; 3],
    /// The complete coupling `C = sum_a C_a` (plates: `rho ∫ (r0 x n)(r0 x n)^T`; beams:
    /// [`BeamConstants::c_matrix`]), row-major.
    pub c_matrix: [[f64; 3]; 3],
    /// The paper's `L = I + J - C`.
    pub paper_l: [[f64; 3]; 3],
    /// The Schur complement `S = I + J - sum_k b_k b_k^T / mu_k`.
    pub schur: [[f64; 3]; 3],
    /// The `A` of the formulation: `paper_l` for paper, `schur` for consistent.
    pub a_matrix: [[f64; 3]; 3],
    /// Gauss–Legendre points per axis used on each plate (for a plate that is not simply
    /// supported, the grid of `J` and `C`; its modal integrals use the composite rule of
    /// [`crate::beam::beam_rule`] with the same number of extra points).
    pub quadrature_points: Vec<usize>,
    /// Per beam (spec order): roots, frequencies, `J_b`, `C_b` and its quadrature; its modal
    /// vectors are the slice `first_mode..` of `mu`, `kappa`, `b`.
    pub beams: Vec<BeamConstants>,
}

/// What one plate contributes (before summing over plates).
struct PlateIntegrals {
    frozen_inertia: Matrix3<f64>,
    c_matrix: Matrix3<f64>,
    mu: Vec<f64>,
    kappa: Vec<f64>,
    b: Vec<Vector3<f64>>,
}

/// `[[f64; 3]; 3]` (row-major) to nalgebra.
pub(crate) fn to_matrix3(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

/// nalgebra to `[[f64; 3]; 3]` (row-major).
pub(crate) fn from_matrix3(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// The three leading principal minors of a 3x3 matrix.
pub fn leading_minors(a: &[[f64; 3]; 3]) -> [f64; 3] {
    let m1 = a[0][0];
    let m2 = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let m3 = to_matrix3(a).determinant();
    [m1, m2, m3]
}

/// Sylvester's criterion on a symmetric 3x3 matrix: the first leading minor (1-based) that is
/// not strictly positive (NaN counts as not positive), with its value.
pub fn first_non_positive_minor(a: &[[f64; 3]; 3]) -> Option<(usize, f64)> {
    leading_minors(a)
        .into_iter()
        .enumerate()
        .find(|&(_, v)| v.is_nan() || v <= 0.0)
        .map(|(i, v)| (i + 1, v))
}

/// Refuses specs that would make the quadrature meaningless or unbounded in cost.
///
/// The spec crate validates parsed files; a `Spec` built in code bypasses that, and the oracle
/// must not panic or divide by zero on it.
fn check_spec(spec: &Spec) -> Result<(), Error> {
    let invalid = |reason: String| Err(Error::InvalidSpec { reason });
    if spec.body.inertia.iter().any(|v| !v.is_finite()) {
        return invalid("body inertia must be finite".into());
    }
    for (p, plate) in spec.plates.iter().enumerate() {
        let name = &plate.name;
        let finite = plate.size.iter().all(|v| v.is_finite())
            && plate.offset.iter().all(|v| v.is_finite())
            && plate.axes.iter().flatten().all(|v| v.is_finite())
            && plate.density.is_finite()
            && plate.stiffness.is_finite();
        if !finite {
            return invalid(format!("plate {} (`{name}`) has a non-finite value", p + 1));
        }
        if plate.size.iter().any(|&l| l <= 0.0) {
            return invalid(format!("plate {} (`{name}`) needs positive sides", p + 1));
        }
        // A zero density gives mu_k = 0: no modal mass to divide by.
        if plate.density <= 0.0 {
            return invalid(format!(
                "plate {} (`{name}`) needs a positive density",
                p + 1
            ));
        }
        if plate.modes.iter().any(|&m| m > MAX_MODES_PER_AXIS) {
            return invalid(format!(
                "plate {} (`{name}`) has more than {MAX_MODES_PER_AXIS} modes on an axis",
                p + 1
            ));
        }
        let ratio_ok = |z: &f64| z.is_finite() && *z >= 0.0;
        if !ratio_ok(&plate.damping.scale) {
            return invalid(format!(
                "plate {} (`{name}`) needs a finite damping scale >= 0",
                p + 1
            ));
        }
        if let Some(profile) = &plate.damping.profile {
            if profile.len() != plate.mode_count() {
                return invalid(format!(
                    "plate {} (`{name}`) has {} damping ratios for {} modes",
                    p + 1,
                    profile.len(),
                    plate.mode_count()
                ));
            }
            if !profile.iter().all(ratio_ok) {
                return invalid(format!(
                    "plate {} (`{name}`) needs finite damping ratios >= 0",
                    p + 1
                ));
            }
        }
        if !plate.is_simply_supported() {
            if !is_held(&plate.edges) {
                return invalid(format!(
                    "plate {} (`{name}`) with edges `{}` is not held (needs a clamped edge or \
                     two simply supported ones)",
                    p + 1,
                    plate.edge_letters()
                ));
            }
            match plate.poisson_ratio {
                Some(nu) if nu.is_finite() && nu > -1.0 && nu < 0.5 => {}
                _ => {
                    return invalid(format!(
                        "plate {} (`{name}`) with edges `{}` needs a Poisson ratio -1 < nu < 0.5",
                        p + 1,
                        plate.edge_letters()
                    ));
                }
            }
        }
    }
    for (i, beam) in spec.beams.iter().enumerate() {
        check_beam(beam, i)?;
    }
    Ok(())
}

/// Tensor-product Gauss–Legendre integrals over one plate; the modal ones only when
/// `sine_modes` (a plate whose modes are not the sines gets `J` and `C` alone).
fn integrate_plate(plate: &Plate, points: usize, sine_modes: bool) -> PlateIntegrals {
    let [l1, l2] = plate.size;
    let rule = GaussLegendre::new(points);
    let (x1s, w1s) = rule.on_interval(0.0, l1);
    let (x2s, w2s) = rule.on_interval(0.0, l2);
    let rotation = to_matrix3(&plate.rotation());
    let offset = Vector3::from(plate.offset);
    // The deflection moves points along the plate's third axis.
    let normal = rotation * Vector3::z();
    let modes: Vec<(u32, u32)> = if sine_modes {
        plate.mode_numbers().collect()
    } else {
        Vec::new()
    };
    let [m1, m2] = if sine_modes {
        plate.modes.map(|m| m as usize)
    } else {
        [0, 0]
    };

    // Sine tables: sin(m pi x / l) at every node, for each mode number on each axis.
    let sine_table = |count: usize, l: f64, xs: &[f64]| -> Vec<Vec<f64>> {
        (1..=count)
            .map(|m| xs.iter().map(|&x| (m as f64 * PI * x / l).sin()).collect())
            .collect()
    };
    let s1 = sine_table(m1, l1, &x1s);
    let s2 = sine_table(m2, l2, &x2s);

    let mut frozen_inertia = Matrix3::zeros();
    let mut c_matrix = Matrix3::zeros();
    let mut mu = vec![0.0; modes.len()];
    let mut kappa = vec![0.0; modes.len()];
    let mut b = vec![Vector3::zeros(); modes.len()];

    // Sum the inner (x2) direction per row first, then weight rows by w1: the natural
    // tensor-product order, and shorter partial sums than one flat loop.
    let mut row_mu = vec![0.0; modes.len()];
    let mut row_kappa = vec![0.0; modes.len()];
    let mut row_b = vec![Vector3::zeros(); modes.len()];
    for (i, (&x1, &w1)) in x1s.iter().zip(&w1s).enumerate() {
        let mut row_j = Matrix3::zeros();
        let mut row_c = Matrix3::zeros();
        row_mu.iter_mut().for_each(|v| *v = 0.0);
        row_kappa.iter_mut().for_each(|v| *v = 0.0);
        row_b.iter_mut().for_each(|v| *v = Vector3::zeros());
        for (j, (&x2, &w2)) in x2s.iter().zip(&w2s).enumerate() {
            // Undeformed point and the moment arm of its normal about O.
            let r0 = rotation * (offset + Vector3::new(x1, x2, 0.0));
            let lever = r0.cross(&normal);
            row_j += (Matrix3::identity() * r0.norm_squared() - r0 * r0.transpose()) * w2;
            row_c += (lever * lever.transpose()) * w2;
            for (k, &(m, n)) in modes.iter().enumerate() {
                let phi = s1[m as usize - 1][i] * s2[n as usize - 1][j];
                let laplacian = laplacian_of_mode(m, n, l1, l2, phi);
                row_mu[k] += w2 * phi * phi;
                row_kappa[k] += w2 * laplacian * laplacian;
                row_b[k] += lever * (w2 * phi);
            }
        }
        frozen_inertia += row_j * w1;
        c_matrix += row_c * w1;
        for k in 0..modes.len() {
            mu[k] += w1 * row_mu[k];
            kappa[k] += w1 * row_kappa[k];
            b[k] += row_b[k] * w1;
        }
    }

    let rho = plate.density;
    let a2 = plate.stiffness * plate.stiffness;
    PlateIntegrals {
        frozen_inertia: frozen_inertia * rho,
        c_matrix: c_matrix * rho,
        mu: mu.into_iter().map(|v| rho * v).collect(),
        kappa: kappa.into_iter().map(|v| rho * a2 * v).collect(),
        b: b.into_iter().map(|v| v * rho).collect(),
    }
}

/// The modal constants of a plate that is not simply supported, from its Ritz modes:
/// `mu_k = rho ∫ phi_k^2`, `kappa_k = a^2 lambda_k mu_k` (so `kappa_k / mu_k = omega_k^2`),
/// `b_k = rho ∫ (r0 x n) phi_k` with the lever `r0 x n` linear in `(x1, x2)`.
fn ritz_integrals(plate: &Plate, extra: usize, out: &mut PlateIntegrals) -> Result<(), Error> {
    let modes = RitzModes::new(plate, extra)?;
    let rotation = to_matrix3(&plate.rotation());
    let normal = rotation * Vector3::z();
    let lever0 = (rotation * Vector3::from(plate.offset)).cross(&normal);
    let lever1 = (rotation * Vector3::x()).cross(&normal);
    let lever2 = (rotation * Vector3::y()).cross(&normal);
    let rho = plate.density;
    let a2 = plate.stiffness * plate.stiffness;
    for k in 0..modes.len() {
        let mu = rho * modes.mean_square()[k];
        let [m0, m1, m2] = modes.moments()[k];
        out.mu.push(mu);
        out.kappa.push(a2 * modes.eigenvalues()[k] * mu);
        out.b.push((lever0 * m0 + lever1 * m1 + lever2 * m2) * rho);
    }
    Ok(())
}

/// `Delta phi` of `phi = sin(m pi x1 / l1) sin(n pi x2 / l2)`, given the value `phi`:
/// each second derivative of a sine brings down minus its squared wave number.
fn laplacian_of_mode(m: u32, n: u32, l1: f64, l2: f64, phi: f64) -> f64 {
    let k1 = m as f64 * PI / l1;
    let k2 = n as f64 * PI / l2;
    -(k1 * k1) * phi - (k2 * k2) * phi
}

impl PlateConstants {
    /// Computes the constants with the default quadrature order of each plate
    /// ([`plate_points`]). Does not check that `A` is positive definite (the evaluator does).
    pub fn new(spec: &Spec, formulation: Formulation) -> Result<PlateConstants, Error> {
        PlateConstants::with_extra_points(spec, formulation, 0)
    }

    /// As [`PlateConstants::new`] with `extra` more Gauss points per axis on every plate
    /// (used to show the default order has converged).
    pub fn with_extra_points(
        spec: &Spec,
        formulation: Formulation,
        extra: usize,
    ) -> Result<PlateConstants, Error> {
        check_spec(spec)?;
        let mut frozen_inertia = Matrix3::zeros();
        let mut c_matrix = Matrix3::zeros();
        let mut mu = Vec::new();
        let mut kappa = Vec::new();
        let mut b = Vec::new();
        let mut mode_plate = Vec::new();
        let mut mode_numbers = Vec::new();
        let mut quadrature_points = Vec::new();
        let mut damping = Vec::new();
        for (p, plate) in spec.plates.iter().enumerate() {
            let points = plate_points(plate.modes) + extra;
            let sines = plate.is_simply_supported();
            let mut integrals = integrate_plate(plate, points, sines);
            if !sines {
                ritz_integrals(plate, extra, &mut integrals)?;
            }
            frozen_inertia += integrals.frozen_inertia;
            c_matrix += integrals.c_matrix;
            for (k, (&kappa_k, &mu_k)) in integrals.kappa.iter().zip(&integrals.mu).enumerate() {
                damping.push(2.0 * plate.damping.ratio(k) * (kappa_k * mu_k).sqrt());
            }
            mu.extend(integrals.mu);
            kappa.extend(integrals.kappa);
            b.extend(integrals.b);
            mode_plate.extend(std::iter::repeat_n(p, plate.mode_count()));
            mode_numbers.extend(plate.mode_numbers());
            quadrature_points.push(points);
        }
        let mut beams = Vec::with_capacity(spec.beams.len());
        for (i, beam) in spec.beams.iter().enumerate() {
            let integrals = integrate_beam(beam, extra, mu.len());
            frozen_inertia += integrals.frozen_inertia;
            c_matrix += integrals.c_matrix;
            for (k, (&kappa_k, &mu_k)) in integrals.kappa.iter().zip(&integrals.mu).enumerate() {
                damping.push(2.0 * beam.damping.ratio(k) * (kappa_k * mu_k).sqrt());
            }
            mu.extend(integrals.mu);
            kappa.extend(integrals.kappa);
            b.extend(integrals.b);
            mode_plate.extend(std::iter::repeat_n(
                spec.plates.len() + i,
                beam.mode_count(),
            ));
            mode_numbers.extend(beam.mode_planes().map(|(c, k)| (c as u32 + 2, k)));
            beams.push(integrals.constants);
        }
        for (i, modal) in spec.modals.iter().enumerate() {
            let integrals = crate::fe_modal::integrate_modal(modal);
            frozen_inertia += integrals.frozen_inertia;
            c_matrix += integrals.c_matrix;
            mu.extend(integrals.mu);
            kappa.extend(integrals.kappa);
            damping.extend(integrals.damping);
            b.extend(integrals.b);
            mode_plate.extend(std::iter::repeat_n(
                spec.plates.len() + spec.beams.len() + i,
                modal.modes,
            ));
            mode_numbers.extend((1..=modal.modes as u32).map(|k| (0, k)));
        }
        let body = Matrix3::from_diagonal(&Vector3::from(spec.body.inertia));
        let paper_l = body + frozen_inertia - c_matrix;
        let mut schur = body + frozen_inertia;
        for (bk, &muk) in b.iter().zip(&mu) {
            schur -= (bk * bk.transpose()) / muk;
        }
        let a_matrix = match formulation {
            Formulation::Paper => paper_l,
            Formulation::Consistent => schur,
        };
        Ok(PlateConstants {
            formulation,
            body_inertia: spec.body.inertia,
            mu,
            kappa,
            damping,
            b: b.iter().map(|v| [v.x, v.y, v.z]).collect(),
            mode_plate,
            mode_numbers,
            frozen_inertia: from_matrix3(&frozen_inertia),
            c_matrix: from_matrix3(&c_matrix),
            paper_l: from_matrix3(&paper_l),
            schur: from_matrix3(&schur),
            a_matrix: from_matrix3(&a_matrix),
            quadrature_points,
            beams,
        })
    }

    /// Number of modal coordinates `N`.
    pub fn modal_count(&self) -> usize {
        self.mu.len()
    }

    /// The natural frequencies `omega_k` of one plate on a fixed body, ascending: for a
    /// simply supported plate `a ((m pi / l1)^2 + (n pi / l2)^2)` sorted, otherwise
    /// `a sqrt(lambda_k)` of the Ritz problem. Refuses a plate the constants would refuse.
    pub fn frequencies(plate: &Plate) -> Result<Vec<f64>, Error> {
        let spec = Spec {
            name: "plate".into(),
            formulation: Formulation::Consistent,
            body: model_spec::Body { inertia: [1.0; 3] },
            control: model_spec::Control {
                k: 0.0,
                alpha: [0.0; 3],
            },
            plates: vec![plate.clone()],
            beams: Vec::new(),
            modals: Vec::new(),
        };
        check_spec(&spec)?;
        if plate.is_simply_supported() {
            let [l1, l2] = plate.size;
            let mut omega: Vec<f64> = plate
                .mode_numbers()
                .map(|(m, n)| {
                    let k1 = m as f64 * PI / l1;
                    let k2 = n as f64 * PI / l2;
                    plate.stiffness * (k1 * k1 + k2 * k2)
                })
                .collect();
            omega.sort_by(f64::total_cmp);
            Ok(omega)
        } else {
            Ok(RitzModes::new(plate, 0)?.frequencies())
        }
    }

    /// The natural frequencies of one beam on a fixed body, in the beam's state order (plane
    /// `e'_2` modes `k = 1..n2`, then plane `e'_3`): `omega_k = lambda_k^2 sqrt(EI_c / (m'
    /// l^4))`, `lambda_k` the `k`-th root of the cantilever with the beam's tip body.
    /// Refuses a beam the constants would refuse.
    pub fn beam_frequencies(beam: &Beam) -> Result<Vec<f64>, Error> {
        check_beam(beam, 0)?;
        Ok(frequencies_of(beam, &beam_modes(beam)))
    }

    /// `omega_k = sqrt(kappa_k / mu_k)` of every mode, state order.
    pub fn modal_frequencies(&self) -> Vec<f64> {
        self.kappa
            .iter()
            .zip(&self.mu)
            .map(|(kappa, mu)| (kappa / mu).sqrt())
            .collect()
    }

    /// `I + J`, the inertia of the body with frozen plates.
    pub fn total_inertia(&self) -> [[f64; 3]; 3] {
        let mut m = self.frozen_inertia;
        for (i, row) in m.iter_mut().enumerate() {
            row[i] += self.body_inertia[i];
        }
        m
    }

    /// Checks Sylvester's criterion on `a_matrix`.
    pub fn check_positive_definite(&self) -> Result<(), Error> {
        match first_non_positive_minor(&self.a_matrix) {
            None => Ok(()),
            Some((minor, value)) => Err(Error::NotPositiveDefinite {
                formulation: self.formulation,
                minor,
                value,
            }),
        }
    }
}
