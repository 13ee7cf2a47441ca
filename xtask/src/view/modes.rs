//! The modes the page animates: the eigenvalues of `analyze` with their participation shares,
//! and for each the shape of its eigenvector, the body's rotation `theta`, every plate's
//! deflection `w_p = sum_k q_k phi_k` at the mesh nodes and every beam's `(w_2, w_3)` at its
//! nodes.
//!
//! The list and its order are [`crate::analyze::analyze`]'s (slowest decay first). The
//! eigenvectors come from the very solve that `analyze` classified
//! ([`crate::analyze::analyze_with_spectrum`]), whose pairs are put in `analyze`'s order by
//! the same sort; each value is checked to be the one `analyze` reports. A model with more than [`MAX_SHOWN`] eigenvalues shows the [`MAX_SHOWN`] of
//! smallest `|lambda|` (the slowest motions; `analyze` lists them all), so that the page stays
//! small at `N = 4096`.
//!
//! A shape is scaled so that its largest entry, among `reach |theta_i|` and the deflections
//! (the plates' and each bending plane's of the beams), is 1 and real (`reach` the vehicle's size, [`super::scene::Scene::reach`]): at phase 0 the
//! page shows the mode's largest displacement, and the amplitude slider is in units of the
//! vehicle's size.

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
        let (theta, deflections, beam_deflections) =
            normalised(theta, deflections, beam_deflections, scene.reach);
        list.push(Mode {
            number: i + 1,
            eigenvalue,
            theta,
            deflections,
            beam_deflections,
        });
    }
    Ok(Modes { total, shown: list })
}

/// A mode's shape: `theta`, the plates' deflections, the beams'.
type Shape = ([Complex64; 3], Vec<Vec<Complex64>>, Vec<Vec<Complex64>>);

/// The shape divided by its largest entry among `reach theta_i` and the deflections (plates'
/// and beams'), so that that entry is 1 and every other at most 1 in magnitude.
fn normalised(
    theta: [Complex64; 3],
    deflections: Vec<Vec<Complex64>>,
    beam_deflections: Vec<Vec<Complex64>>,
    reach: f64,
) -> Shape {
    let largest = theta
        .iter()
        .map(|t| t * reach)
        .chain(deflections.iter().flatten().copied())
        .chain(beam_deflections.iter().flatten().copied())
        .fold(Complex64::new(0.0, 0.0), |a, b| {
            if b.norm() > a.norm() { b } else { a }
        });
    if largest.norm() == 0.0 {
        return (theta, deflections, beam_deflections);
    }
    let scale = Complex64::new(1.0, 0.0) / largest;
    let scaled = |list: Vec<Vec<Complex64>>| -> Vec<Vec<Complex64>> {
        list.into_iter()
            .map(|d| d.into_iter().map(|w| w * scale).collect())
            .collect()
    };
    (
        theta.map(|t| t * scale),
        scaled(deflections),
        scaled(beam_deflections),
    )
}
