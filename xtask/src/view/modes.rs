//! The modes the page animates: the eigenvalues of `analyze` with their participation shares,
//! and for each the shape of its eigenvector, the body's rotation `theta`, every plate's
//! deflection `w_p = sum_k q_k phi_k` at the mesh nodes, every beam's `(w_2, w_3)` at its
//! nodes and, for every appendage from modal data, `sqrt(m_k / m) q_k` per mode (the
//! root-mean-square displacement of its mass; the data give no shape to draw).
//!
//! The list and its order are [`crate::analyze::analyze`]'s (slowest decay first). The
//! eigenvectors come from the very solve that `analyze` classified
//! ([`crate::analyze::analyze_with_spectrum`]), whose pairs are put in `analyze`'s order by
//! the same sort; each value is checked to be the one `analyze` reports. A model with more than [`MAX_SHOWN`] eigenvalues shows the [`MAX_SHOWN`] of
//! smallest `|lambda|` (the slowest motions; `analyze` lists them all), so that the page stays
//! small at `N = 4096`.
//!
//! A shape is scaled so that its largest entry, among `reach |theta_i|`, the deflections (the
//! plates' and each bending plane's of the beams) and the modal appendages' displacements, is
//! 1 and real (`reach` the vehicle's size, [`super::scene::Scene::reach`]): at phase 0 the
//! page shows the mode's largest displacement, and the amplitude slider is in units of the
//! vehicle's size. The modal appendages' displacements count although they are not drawn:
//! otherwise a mode of a modal appendage alone would be scaled up until its small body
//! rotation filled the amplitude.

use super::scene::Scene;
use crate::Failure;
use crate::analyze::linear::Complex64;
use crate::analyze::{Eigenvalue, Options, analyze_with_spectrum};
use model_spec::{Formulation, Spec};

/// Most eigenvalues a page animates.
pub const MAX_SHOWN: usize = 48;

/// One animated eigenvalue.
pub struct Mode {
    /// Its number in `analyze`'s list, from 1.
    pub number: usize,
    /// The eigenvalue with its status and participation shares, as `analyze` reports it.
    pub eigenvalue: Eigenvalue,
    /// The body's rotation (scaled, see the module docs).
    pub theta: [Complex64; 3],
    /// Per plate, the deflection at its mesh nodes (scaled alike).
    pub deflections: Vec<Vec<Complex64>>,
    /// Per beam, `w_2` at its nodes then `w_3` ([`super::scene::BeamLine::deflection`],
    /// scaled alike).
    pub beam_deflections: Vec<Vec<Complex64>>,
    /// Per appendage from modal data, `sqrt(m_k / m) q_k` per mode
    /// ([`super::scene::ModalBody::displacements`], scaled alike).
    pub modal_displacements: Vec<Vec<Complex64>>,
}

/// The animated modes of a spec.
pub struct Modes {
    /// Number of eigenvalues of the linearisation, `6 + 2N`.
    pub total: usize,
    /// The shown ones, in `analyze`'s order.
    pub shown: Vec<Mode>,
}

/// The modes of `spec` in `formulation` with gain `k`.
pub fn modes(
    spec: &Spec,
    scene: &Scene,
    formulation: Formulation,
    k: f64,
) -> Result<Modes, Failure> {
    // One solve: the spectrum `analyze` classified, with its eigenvectors.
    let (analysis, model, spectrum) =
        analyze_with_spectrum(spec, formulation, k, &Options::default())?;
    let spectrum = spectrum.ok_or_else(|| {
        Failure::other(format!(
            "spec `{}`: the structured eigen-solver could not certify the spectrum ({}); the \
             view needs its eigenvectors",
            spec.name,
            match &analysis.solver {
                crate::analyze::Solver::Dense { reason } => reason.as_str(),
                crate::analyze::Solver::Structured { .. } => "",
            }
        ))
    })?;
    // `analyze`'s order: descending real part, then descending imaginary part (a stable sort
    // of the pairs in the solver's order, as `analyze` sorts them).
    let mut order: Vec<usize> = (0..spectrum.pairs.len()).collect();
    let value = |i: usize| spectrum.pairs[i].value;
    order.sort_by(|&a, &b| {
        value(b)
            .re
            .total_cmp(&value(a).re)
            .then(value(b).im.total_cmp(&value(a).im))
    });
    let total = analysis.eigenvalues.len();
    if order.len() != total {
        return Err(Failure::other(format!(
            "spec `{}`: the solver gave {} eigenvalues, analyze {total}",
            spec.name,
            order.len()
        )));
    }
    let mut shown: Vec<usize> = (0..total).collect();
    if total > MAX_SHOWN {
        let magnitude = |i: usize| value(order[i]).norm();
        shown.sort_by(|&a, &b| magnitude(a).total_cmp(&magnitude(b)).then(a.cmp(&b)));
        shown.truncate(MAX_SHOWN);
        shown.sort_unstable();
    }
    let n = model.modes.len();
    let mut list = Vec::with_capacity(shown.len());
    for i in shown {
        let eigenvalue = analysis.eigenvalues[i].clone();
        let z = value(order[i]);
        if z.re != eigenvalue.re || z.im != eigenvalue.im {
            return Err(Failure::other(format!(
                "spec `{}`: eigenvalue {} of the solver ({z}) is not analyze's ({} + {}i)",
                spec.name,
                i + 1,
                eigenvalue.re,
                eigenvalue.im
            )));
        }
        let vector = spectrum.vector(&model, order[i]);
        let theta = [vector[0], vector[1], vector[2]];
        let q = &vector[6..6 + n];
        let deflections: Vec<Vec<Complex64>> =
            scene.plates.iter().map(|p| p.deflection(q)).collect();
        let beam_deflections: Vec<Vec<Complex64>> =
            scene.beams.iter().map(|b| b.deflection(q)).collect();
        let modal_displacements: Vec<Vec<Complex64>> =
            scene.modals.iter().map(|m| m.displacements(q)).collect();
        let (theta, [deflections, beam_deflections, modal_displacements]) = normalised(
            theta,
            [deflections, beam_deflections, modal_displacements],
            scene.reach,
        );
        list.push(Mode {
            number: i + 1,
            eigenvalue,
            theta,
            deflections,
            beam_deflections,
            modal_displacements,
        });
    }
    Ok(Modes { total, shown: list })
}

/// Per appendage, its list of displacements (lengths).
type Lists = Vec<Vec<Complex64>>;

/// The shape divided by its largest entry among `reach theta_i` and the displacements (the
/// plates' deflections, the beams', the modal appendages'), so that that entry is 1 and every
/// other at most 1 in magnitude.
fn normalised(
    theta: [Complex64; 3],
    lists: [Lists; 3],
    reach: f64,
) -> ([Complex64; 3], [Lists; 3]) {
    let largest = theta
        .iter()
        .map(|t| t * reach)
        .chain(lists.iter().flatten().flatten().copied())
        .fold(Complex64::new(0.0, 0.0), |a, b| {
            if b.norm() > a.norm() { b } else { a }
        });
    if largest.norm() == 0.0 {
        return (theta, lists);
    }
    let scale = Complex64::new(1.0, 0.0) / largest;
    let scaled = |list: Lists| -> Lists {
        list.into_iter()
            .map(|d| d.into_iter().map(|w| w * scale).collect())
            .collect()
    };
    (theta.map(|t| t * scale), lists.map(scaled))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In `fe-array`, every shape's largest entry is 1, the modal appendage's displacements
    /// included; a mode almost all in the mast's modal coordinates has its largest entry there,
    /// not in the small rotation of the body it drags along.
    #[test]
    fn modes_of_a_modal_appendage_are_scaled_by_its_displacement() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model-spec/fe-array.toml");
        let spec = model_spec::load(&path).unwrap().0;
        let scene = Scene::new(&spec).unwrap();
        let modes = modes(&spec, &scene, spec.formulation, spec.control.k).unwrap();
        let name = &spec.modals[0].name;
        let mut mast_modes = 0;
        for mode in &modes.shown {
            let drawn = mode
                .theta
                .iter()
                .map(|t| t.norm() * scene.reach)
                .chain(mode.deflections.iter().flatten().map(|w| w.norm()))
                .chain(mode.beam_deflections.iter().flatten().map(|w| w.norm()))
                .fold(0.0, f64::max);
            let modal = mode
                .modal_displacements
                .iter()
                .flatten()
                .map(|w| w.norm())
                .fold(0.0, f64::max);
            assert!(
                (drawn.max(modal) - 1.0).abs() <= 1e-12,
                "mode {}: largest entry {}",
                mode.number,
                drawn.max(modal)
            );
            let in_mast: f64 = mode
                .eigenvalue
                .participation
                .iter()
                .filter(|p| p.coordinate.starts_with(&format!("{name} mode ")))
                .map(|p| p.share)
                .sum();
            if in_mast >= 0.95 {
                mast_modes += 1;
                assert!(
                    (modal - 1.0).abs() <= 1e-12,
                    "mode {} ({in_mast} in the mast): largest displacement {modal}",
                    mode.number
                );
                assert!(
                    drawn < 0.5,
                    "mode {}: drawn entries up to {drawn}",
                    mode.number
                );
            }
        }
        assert!(mast_modes > 0, "no mode of fe-array lies in the mast");
    }
}
