//! The classification of the linearised closed loop: every eigenvalue of the reduced chart
//! with its status (damped, undamped, growing) and its participants (energy shares of the
//! body axes and modal coordinates), the modal motions the feedback cannot reach (from the
//! couplings alone), and the explanation of each undamped eigenvalue.

use super::linear::{self, Complex64, LinearModel};
use super::report::short;
use crate::Failure;
use dynamics::spectrum::{self, Spectrum};
use model_spec::{Formulation, Spec};
use nalgebra::DMatrix;
use oracle::{Evaluator, PlateConstants};
use std::fmt::Write as _;

pub use dynamics::study::{Status, TOLERANCE, status, tolerance};

/// Modal frequencies `kappa/mu` equal within this relative difference form one group.
pub const FREQUENCY_TOLERANCE: f64 = 1e-12;
/// A coupling `|b_k| <= COUPLING_TOLERANCE * max |b|` vanishes (quadrature leaves ~1e-16).
pub const COUPLING_TOLERANCE: f64 = 1e-9;
/// Step of the central differences of the full Jacobian (exact for the quadratic closed loop).
const STEP: f64 = 1e-6;
pub use dynamics::spectrum::DENSE_LIMIT;
/// Largest `6 + 2N` for which `analyze` falls back to the dense route, whose eigenvectors are
/// one inverse iteration (a complex LU of the whole matrix) each, `O(N^4)` in all: about 15 s
/// at 10x10 modes (412 states).
pub const DENSE_VECTOR_LIMIT: usize = 420;

/// One eigenvalue of the reduced linearisation.
#[derive(Clone, Debug)]
pub struct Eigenvalue {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Where it lies.
    pub status: Status,
    /// Every coordinate with at least [`PARTICIPATION_THRESHOLD`] of the mode's energy, with
    /// its share, largest first: `plate-1 (1,1) 35%, plate-2 (1,1) 35%, plate-3 (1,1) 21%`.
    pub mode: String,
    /// The participants of `mode` as numbers: shares of the mode's whole energy.
    pub participation: Vec<Participation>,
    /// Shares of the energy of the modal coordinates alone (the plates' part of the mode).
    pub elastic_participation: Vec<Participation>,
}

/// One coordinate's share of a mode's energy.
#[derive(Clone, Debug, PartialEq)]
pub struct Participation {
    /// `body axis e1` .. `body axis e3`, or a modal coordinate `plate-2 (1,3)`.
    pub coordinate: String,
    /// Its share in `[0, 1]`; the shares of all coordinates sum to 1.
    pub share: f64,
}

/// The elastic shares of a mode are listed only when the modal coordinates carry more than
/// this fraction of its energy. Below, they are rounding noise of the eigenvector: a rigid
/// mode that no coupling reaches has exactly none (the structured solver gives 0), while the
/// dense route's eigenvectors leave up to ~1e-12 of noise there at 10x10 modes.
pub const ELASTIC_FLOOR: f64 = 1e-9;
/// Coordinates below this share of a mode's energy are left out of its label.
pub const PARTICIPATION_THRESHOLD: f64 = 0.05;

impl Eigenvalue {
    /// Decay rate `-Re` (1/s); exactly 0 for an undamped eigenvalue, whose `Re` is zero to
    /// rounding (it may be `-1.8e-14` from the arithmetic).
    pub fn decay_rate(&self) -> f64 {
        if self.status == Status::Undamped {
            0.0
        } else {
            -self.re
        }
    }

    /// Angular frequency `|Im|` (rad/s).
    pub fn angular_frequency(&self) -> f64 {
        self.im.abs()
    }

    /// Frequency `|Im| / 2 pi` (Hz).
    pub fn frequency(&self) -> f64 {
        self.im.abs() / (2.0 * std::f64::consts::PI)
    }
}

/// A modal motion that does not reach the body: `sum_k c_k q_k` with `sum_k c_k b_k = 0`
/// inside one group of equal modal frequencies.
#[derive(Clone, Debug, PartialEq)]
pub struct Unreachable {
    /// `kappa/mu` of the group: the motion oscillates at `omega = sqrt(kappa/mu)`.
    pub omega_squared: f64,
    /// The modes with a nonzero coefficient, as indices into the modal coordinates.
    pub modes: Vec<usize>,
    /// Their coefficients `c_k` (the largest in magnitude is 1 or leading entries are 1).
    pub coefficients: Vec<f64>,
    /// Human-readable reason.
    pub reason: String,
}

/// An undamped eigenvalue with its explanation.
#[derive(Clone, Debug)]
pub struct Undamped {
    /// Real part (at rounding level).
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
    /// Why the feedback does not reach it.
    pub reason: String,
    /// The modes involved (`plate-1 (1,1)`), empty when unexplained.
    pub modes: Vec<String>,
    /// The coefficients of the combination, one per entry of `modes`.
    pub coefficients: Vec<f64>,
}

/// An appendage on its own: its kind, its natural frequencies on a fixed body and its damping.
#[derive(Clone, Debug)]
pub struct AppendageSummary {
    /// The appendage's name.
    pub name: String,
    /// Its kind.
    pub kind: model_spec::AppendageKind,
    /// A plate's edge conditions, `x0 y0 x1 y1` as letters (`CFFF`); empty for a beam.
    pub edges: String,
    /// `omega_k` (rad/s) on a fixed body, ascending (the oracle's modes).
    pub frequencies: Vec<f64>,
    /// The modal damping ratio of each mode, in the order of `frequencies`.
    pub damping_ratios: Vec<f64>,
}

/// The result of the analysis.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// Per appendage (state order), its fixed-body frequencies and damping.
    pub appendages: Vec<AppendageSummary>,
    /// Number of modal coordinates with structural damping (`d_k > 0`).
    pub structurally_damped: usize,
    /// The spec's name.
    pub spec: String,
    /// Formulation analysed.
    pub formulation: Formulation,
    /// Damping gain.
    pub k: f64,
    /// Attitude weights.
    pub alpha: [f64; 3],
    /// Names of the modal coordinates, `plate-1 (1,1)`, in state order.
    pub mode_names: Vec<String>,
    /// The `6 + 2N` eigenvalues of the reduced linearisation, slowest decay first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// The undamped eigenvalues with their reasons (one entry per eigenvalue).
    pub undamped: Vec<Undamped>,
    /// The unreachable modal motions found from the couplings alone.
    pub unreachable: Vec<Unreachable>,
    /// How the spectrum was computed.
    pub solver: Solver,
    /// The dense checks of `--check`, when asked for.
    pub check: Option<Check>,
    /// Absolute tolerance on `Re` used for the classification.
    pub tolerance: f64,
}

/// How the spectrum was computed.
#[derive(Clone, Debug, PartialEq)]
pub enum Solver {
    /// The structured route of [`dynamics::spectrum`] (`O(N^2)`), with the largest backward
    /// error of its eigenpairs.
    Structured {
        /// Largest backward error of a coupled eigenpair.
        backward_error: f64,
    },
    /// The dense eigen-solver of the reduced Jacobian, because the structured route could not
    /// certify its result (the reason) or was not asked for.
    Dense {
        /// Why.
        reason: String,
    },
}

/// The dense checks of `analyze --check` (`O(N^3)` and more; for small models).
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Largest distance (relative to `max(1, |lambda|)`) between the eigenvalues reported and
    /// those of the dense solver of the reduced Jacobian (greedy nearest matching).
    pub dense_mismatch: f64,
    /// `12 + 2N`.
    pub full_dim: usize,
    /// Largest distance between the reduced eigenvalues and those of the full Jacobian (central
    /// differences of the oracle) after removing the six smallest in magnitude.
    pub full_mismatch: f64,
    /// Largest magnitude of the six removed eigenvalues (should be rounding level).
    pub removed_zeros: f64,
}

impl Analysis {
    /// The eigenvalues as complex numbers, in the order of [`Analysis::eigenvalues`].
    pub fn values(&self) -> Vec<Complex64> {
        self.eigenvalues
            .iter()
            .map(|e| Complex64::new(e.re, e.im))
            .collect()
    }

    /// The slowest damped eigenvalue (smallest decay rate), if any eigenvalue is damped.
    pub fn slowest_damped(&self) -> Option<&Eigenvalue> {
        self.eigenvalues
            .iter()
            .filter(|e| e.status == Status::Damped)
            .min_by(|a, b| a.decay_rate().total_cmp(&b.decay_rate()))
    }

    /// Number of undamped modes: conjugate pairs count once, real eigenvalues once each.
    pub fn undamped_mode_count(&self) -> usize {
        self.undamped.iter().filter(|u| u.im >= 0.0).count()
    }

    /// Number of growing eigenvalues.
    pub fn growing_count(&self) -> usize {
        self.eigenvalues
            .iter()
            .filter(|e| e.status == Status::Growing)
            .count()
    }
}

/// Names of the modal coordinates: `plate-1 (1,1)` for sine modes, `array #2` for the second
/// Ritz mode (by frequency) of a plate with clamped or free edges, `boom-1 (e2) 3` for the
/// third mode of a beam's bending plane `e'_2`.
pub fn mode_names(spec: &Spec) -> Vec<String> {
    let plates = spec.plates.iter().flat_map(|p| {
        let names: Vec<String> = if p.is_simply_supported() {
            p.mode_numbers()
                .map(|(m, n)| format!("{} ({m},{n})", p.name))
                .collect()
        } else {
            (1..=p.mode_count())
                .map(|k| format!("{} #{k}", p.name))
                .collect()
        };
        names
    });
    let beams = spec.beams.iter().flat_map(|b| {
        b.mode_planes()
            .map(|(c, k)| format!("{} (e{}) {k}", b.name, c + 2))
            .collect::<Vec<_>>()
    });
    let modals = spec.modals.iter().flat_map(|m| {
        (1..=m.modes)
            .map(|k| format!("{} mode {k}", m.name))
            .collect::<Vec<_>>()
    });
    plates.chain(beams).chain(modals).collect()
}

/// Each appendage's fixed-body frequencies `sqrt(kappa_k / mu_k)` (from the oracle) and
/// damping ratios, ascending in frequency (state order among equal ones).
fn appendage_summaries(spec: &Spec, c: &PlateConstants) -> Vec<AppendageSummary> {
    let omega = c.modal_frequencies();
    spec.appendages()
        .enumerate()
        .map(|(p, appendage)| {
            let mut modes: Vec<(f64, f64)> = (0..c.modal_count())
                .filter(|&k| c.mode_plate[k] == p)
                .zip(0..)
                .map(|(k, rank)| (omega[k], appendage.damping().ratio(rank)))
                .collect();
            modes.sort_by(|a, b| a.0.total_cmp(&b.0));
            AppendageSummary {
                name: appendage.name().to_string(),
                kind: appendage.kind(),
                edges: match appendage {
                    model_spec::Appendage::Plate(plate) => plate.edge_letters(),
                    model_spec::Appendage::Beam(_) | model_spec::Appendage::Modal(_) => {
                        String::new()
                    }
                },
                frequencies: modes.iter().map(|m| m.0).collect(),
                damping_ratios: modes.iter().map(|m| m.1).collect(),
            }
        })
        .collect()
}

/// Linearises the closed loop of `spec` in `formulation` with gain `k` (the spec's alpha) and
/// classifies every eigenvalue, by the structured solver.
pub fn analyze(spec: &Spec, formulation: Formulation, k: f64) -> Result<Analysis, Failure> {
    analyze_with(spec, formulation, k, &Options::default())
}

/// What `analyze` computes beyond the default.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// Use the dense solver instead of the structured one.
    pub dense: bool,
    /// Compare with the dense solver and the full Jacobian ([`Check`]).
    pub check: bool,
}

/// The eigenvalues and eigenvectors of the linearisation, from either solver.
enum Solution {
    Structured(Spectrum),
    Dense {
        jacobian: DMatrix<f64>,
        values: Vec<Complex64>,
    },
}

impl Solution {
    fn values(&self) -> Vec<Complex64> {
        match self {
            Solution::Structured(s) => s.values(),
            Solution::Dense { values, .. } => values.clone(),
        }
    }

    /// The eigenvector of eigenvalue `i`, `(theta, w, q, qdot)`.
    fn vector(&self, model: &LinearModel, i: usize) -> Vec<Complex64> {
        match self {
            Solution::Structured(s) => s.vector(model, i),
            Solution::Dense { jacobian, values } => linear::eigenvector(jacobian, values[i])
                .iter()
                .copied()
                .collect(),
        }
    }
}

/// [`analyze`] with [`Options`].
pub fn analyze_with(
    spec: &Spec,
    formulation: Formulation,
    k: f64,
    options: &Options,
) -> Result<Analysis, Failure> {
    analyze_with_spectrum(spec, formulation, k, options).map(|(analysis, _, _)| analysis)
}

/// [`analyze_with`], also returning the linearisation and, when the structured solver computed
/// it, its spectrum (whose pairs, sorted as [`Analysis::eigenvalues`], carry the eigenvectors),
/// so that a caller needing the eigenvectors does not solve again.
pub fn analyze_with_spectrum(
    spec: &Spec,
    formulation: Formulation,
    k: f64,
    options: &Options,
) -> Result<(Analysis, LinearModel, Option<Spectrum>), Failure> {
    if !k.is_finite() || k < 0.0 {
        return Err(Failure::input(format!(
            "the gain k must be finite and >= 0, found {k}"
        )));
    }
    let alpha = spec.control.alpha;
    let invalid = |e: oracle::Error| Failure::input(format!("spec `{}`: {e}", spec.name));
    // The constants alone: the evaluator's (3 + N)-square mass matrix is not needed here.
    let constants = PlateConstants::new(spec, formulation).map_err(invalid)?;
    constants.check_positive_definite().map_err(invalid)?;
    let names = mode_names(spec);
    let model = linear::linear_model(&constants, k, alpha);

    let dense = |reason: String| {
        let jacobian = model.jacobian();
        let values = model.dense_eigenvalues();
        (
            Solution::Dense { jacobian, values },
            Solver::Dense { reason },
        )
    };
    let (solution, solver) = if options.dense {
        dense("asked for (--dense)".into())
    } else {
        match spectrum::solve(&model) {
            Ok(s) => {
                let backward_error = s.backward_error;
                (
                    Solution::Structured(s),
                    Solver::Structured { backward_error },
                )
            }
            Err(e) if model.dim() <= DENSE_VECTOR_LIMIT => dense(format!("structured solver: {e}")),
            Err(e) => {
                return Err(Failure::other(format!(
                    "spec `{}`: the structured eigen-solver could not certify the spectrum \
                     ({e}), and {} states are too many for the dense one",
                    spec.name,
                    model.dim()
                )));
            }
        }
    };
    let values = solution.values();
    let tolerance = tolerance(&values);

    let mut eigenvalues: Vec<Eigenvalue> = values
        .iter()
        .enumerate()
        .map(|(i, &z)| {
            let vector = solution.vector(&model, i);
            let (participation, elastic_participation) =
                participation(&vector, &constants, alpha, &names);
            Eigenvalue {
                re: z.re,
                im: z.im,
                status: status(z.re, tolerance),
                mode: participation_label(&participation, &elastic_participation),
                participation,
                elastic_participation,
            }
        })
        .collect();
    // Slowest decay first: descending real part, then descending imaginary part.
    eigenvalues.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));

    let unreachable = unreachable_modes(&constants, &names);
    let structurally_damped = constants.damping.iter().filter(|&&d| d > 0.0).count();
    let mut undamped = explain_undamped(
        &eigenvalues,
        &unreachable,
        &names,
        k,
        alpha,
        structurally_damped > 0,
    );
    // Lowest frequency first, +i before -i.
    undamped.sort_by(|a, b| {
        a.im.abs()
            .total_cmp(&b.im.abs())
            .then(b.im.total_cmp(&a.im))
    });

    let check = if options.check {
        let dense_values = model.dense_eigenvalues();
        let evaluator = Evaluator::new(spec, formulation, k, alpha).map_err(invalid)?;
        let full = linear::full_jacobian(&evaluator, STEP)
            .map_err(|e| Failure::other(format!("full Jacobian: {e}")))?;
        let full_eigenvalues = linear::eigenvalues(&full);
        let (full_mismatch, removed_zeros) = compare_spectra(&values, &full_eigenvalues);
        Some(Check {
            dense_mismatch: relative_mismatch(&values, &dense_values),
            full_dim: full_eigenvalues.len(),
            full_mismatch,
            removed_zeros,
        })
    } else {
        None
    };

    let analysis = Analysis {
        appendages: appendage_summaries(spec, &constants),
        structurally_damped,
        spec: spec.name.clone(),
        formulation,
        k,
        alpha,
        mode_names: names,
        eigenvalues,
        undamped,
        unreachable,
        solver,
        check,
        tolerance,
    };
    let spectrum = match solution {
        Solution::Structured(s) => Some(s),
        Solution::Dense { .. } => None,
    };
    Ok((analysis, model, spectrum))
}

pub use dynamics::spectrum::relative_mismatch;

/// Removes the `full.len() - reduced.len()` eigenvalues of `full` smallest in magnitude and
/// matches the rest to `reduced` greedily by distance; returns the largest matched distance and
/// the largest magnitude removed.
pub fn compare_spectra(reduced: &[Complex64], full: &[Complex64]) -> (f64, f64) {
    let mut full: Vec<Complex64> = full.to_vec();
    full.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let extra = full.len().saturating_sub(reduced.len());
    let removed = full[..extra].iter().map(|z| z.norm()).fold(0.0, f64::max);
    let worst = dynamics::spectrum::greedy_mismatch(reduced, &full[extra..], |_| 1.0);
    (worst, removed)
}

/// The energies of the coordinates in an eigenvector `(theta, w, q, qdot)`, from the diagonal
/// of the linearised energy: body axis `i` weighs `P_ii |theta_i|^2 + A_ii |w_i|^2` (attitude
/// spring and kinetic energy, `P = diag(alpha2 + alpha3, ...)`), modal coordinate `k` weighs
/// `kappa_k |q_k|^2 + mu_k |qdot_k|^2`. The coupling terms of the energy are left out, so
/// the `3 + N` energies add up to the total that the shares are taken of.
fn coordinate_energies(v: &[Complex64], c: &PlateConstants, alpha: [f64; 3]) -> Vec<f64> {
    let n = c.modal_count();
    let spring = linear::attitude_spring(alpha);
    let body = (0..3).map(|i| spring[i] * v[i].norm_sqr() + c.a_matrix[i][i] * v[3 + i].norm_sqr());
    let modal =
        (0..n).map(|k| c.kappa[k] * v[6 + k].norm_sqr() + c.mu[k] * v[6 + n + k].norm_sqr());
    body.chain(modal).collect()
}

/// The coordinates among `indices` whose share of those coordinates' energy is at least
/// [`PARTICIPATION_THRESHOLD`], largest first. Shares are compared to 1e-6, then in state
/// order, so that an eigenvalue and its conjugate list equal shares alike.
fn shares_of(
    energies: &[f64],
    indices: std::ops::Range<usize>,
    names: &[String],
) -> Vec<Participation> {
    let total: f64 = energies[indices.clone()].iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return Vec::new();
    }
    let mut shares: Vec<(i64, usize, f64)> = indices
        .map(|i| (energies[i] / total, i))
        .filter(|&(share, _)| share >= PARTICIPATION_THRESHOLD)
        .map(|(share, i)| (-(share * 1e6).round() as i64, i, share))
        .collect();
    shares.sort_by_key(|&(key, i, _)| (key, i));
    shares
        .into_iter()
        .map(|(_, i, share)| Participation {
            coordinate: names[i].clone(),
            share,
        })
        .collect()
}

/// The names of the `3 + N` coordinates of [`coordinate_energies`].
fn coordinate_names(modes: &[String]) -> Vec<String> {
    (1..=3)
        .map(|i| format!("body axis e{i}"))
        .chain(modes.iter().cloned())
        .collect()
}

/// A mode's participants: `participation` in its whole energy, `elastic` in the energy of the
/// modal coordinates alone (which shows the plates of a mode that is mostly rigid rotation).
pub fn participation(
    vector: &[Complex64],
    c: &PlateConstants,
    alpha: [f64; 3],
    modes: &[String],
) -> (Vec<Participation>, Vec<Participation>) {
    let energies = coordinate_energies(vector, c, alpha);
    let names = coordinate_names(modes);
    let total: f64 = energies.iter().sum();
    let elastic: f64 = energies[3..].iter().sum();
    let whole = shares_of(&energies, 0..energies.len(), &names);
    // A rigid mode that does not move the plates (an axis no coupling reaches) has an elastic
    // part at rounding level: its shares would be noise.
    if elastic <= ELASTIC_FLOOR * total {
        return (whole, Vec::new());
    }
    (whole, shares_of(&energies, 3..energies.len(), &names))
}

/// `plate-1 (1,1) 35%, plate-2 (1,1) 35%, plate-3 (1,1) 21%`; when a plate mode takes a share
/// of the elastic energy but not of the whole, the elastic shares follow:
/// `body axis e3 100%; elastic energy: plate-3 (1,1) 91%, plate-1 (1,1) 5%`.
fn participation_label(whole: &[Participation], elastic: &[Participation]) -> String {
    let list = |shares: &[Participation]| {
        shares
            .iter()
            .map(|p| format!("{} {:.0}%", p.coordinate, 100.0 * p.share))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let hidden = elastic
        .iter()
        .any(|e| !whole.iter().any(|w| w.coordinate == e.coordinate));
    if hidden {
        format!("{}; elastic energy: {}", list(whole), list(elastic))
    } else {
        list(whole)
    }
}

/// The modal motions that do not reach the body, from the couplings: per group of equal
/// frequency `kappa/mu`, first every mode whose `b_k` vanishes, then the null space of the
/// `3 x r` matrix of the remaining couplings (in reduced row echelon form, so that mirror-image
/// plates give `(1, -1)`).
pub fn unreachable_modes(c: &PlateConstants, names: &[String]) -> Vec<Unreachable> {
    let n = c.modal_count();
    let omega2: Vec<f64> = c.kappa.iter().zip(&c.mu).map(|(k, m)| k / m).collect();
    let norm = |b: &[f64; 3]| b.iter().map(|x| x * x).sum::<f64>().sqrt();
    let b_max = c.b.iter().map(norm).fold(0.0, f64::max);
    let vanishing = |k: usize| norm(&c.b[k]) <= COUPLING_TOLERANCE * b_max;

    // Groups of equal frequency, in order of first appearance.
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for k in 0..n {
        match groups.iter_mut().find(|g| {
            let w = omega2[g[0]];
            (omega2[k] - w).abs() <= FREQUENCY_TOLERANCE * w.abs().max(omega2[k].abs())
        }) {
            Some(g) => g.push(k),
            None => groups.push(vec![k]),
        }
    }

    let mut out = Vec::new();
    for group in &groups {
        let w2 = omega2[group[0]];
        // A structurally damped mode dissipates on its own (dV/dt has -d_k qdot_k^2): on an
        // undamped motion its qdot and hence q vanish, so only undamped modes can be left.
        let group: Vec<usize> = group
            .iter()
            .copied()
            .filter(|&k| c.damping[k] == 0.0)
            .collect();
        if group.is_empty() {
            continue;
        }
        for &k in group.iter().filter(|&&k| vanishing(k)) {
            out.push(Unreachable {
                omega_squared: w2,
                modes: vec![k],
                coefficients: vec![1.0],
                reason: format!(
                    "coupling b_k of {} vanishes: the mode exerts no torque on the body",
                    names[k]
                ),
            });
        }
        let coupled: Vec<usize> = group.iter().copied().filter(|&k| !vanishing(k)).collect();
        if coupled.len() < 2 {
            continue;
        }
        for c_vec in null_space(&coupled.iter().map(|&k| c.b[k]).collect::<Vec<_>>(), b_max) {
            let (modes, coefficients): (Vec<usize>, Vec<f64>) = coupled
                .iter()
                .zip(&c_vec)
                .filter(|(_, c)| c.abs() > 1e-9)
                .map(|(&k, &c)| (k, c))
                .unzip();
            let members: Vec<&str> = group.iter().map(|&k| names[k].as_str()).collect();
            let reason = format!(
                "equal modal frequencies ({}) whose couplings are linearly dependent: \
                 the combination {} does not reach the body (sum c_k b_k = 0)",
                members.join(", "),
                combination(&modes, &coefficients, names)
            );
            out.push(Unreachable {
                omega_squared: w2,
                modes,
                coefficients,
                reason,
            });
        }
    }
    out
}

/// The null space of the `3 x r` matrix with columns `b`, one vector per row, in reduced row
/// echelon form. Singular values below `COUPLING_TOLERANCE * scale` count as zero.
fn null_space(b: &[[f64; 3]], scale: f64) -> Vec<Vec<f64>> {
    let r = b.len();
    // Pad to at least r rows so that the SVD returns the full r x r V^T.
    let rows = r.max(3);
    let m = DMatrix::from_fn(rows, r, |i, j| if i < 3 { b[j][i] } else { 0.0 });
    let svd = m.svd(false, true);
    let Some(v_t) = svd.v_t else {
        return Vec::new();
    };
    let mut basis: Vec<Vec<f64>> = svd
        .singular_values
        .iter()
        .enumerate()
        .filter(|&(_, &s)| s <= COUPLING_TOLERANCE * scale)
        .map(|(i, _)| v_t.row(i).iter().copied().collect())
        .collect();
    rref(&mut basis);
    basis
}

/// Reduced row echelon form of the rows of a basis (linearly independent rows): the pivot
/// columns are the leftmost ones that raise the rank (nalgebra's SVD rank), and the rows become
/// `P^-1 B` with `P` the basis' pivot columns (nalgebra's LU), so that `P` becomes the
/// identity. Entries below 1e-12 become 0.
fn rref(rows: &mut [Vec<f64>]) {
    let Some(width) = rows.first().map(Vec::len) else {
        return;
    };
    let basis = DMatrix::from_fn(rows.len(), width, |i, j| rows[i][j]);
    let mut pivots: Vec<usize> = Vec::new();
    for j in 0..width {
        if pivots.len() == rows.len() {
            break;
        }
        let mut candidate = pivots.clone();
        candidate.push(j);
        if basis.select_columns(&candidate).rank(1e-9) == candidate.len() {
            pivots = candidate;
        }
    }
    let Some(reduced) = basis.select_columns(&pivots).lu().solve(&basis) else {
        return;
    };
    for (i, row) in rows.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            let v = reduced[(i, j)];
            *x = if v.abs() < 1e-12 { 0.0 } else { v };
        }
    }
}

/// `plate-1 (1,1) minus plate-2 (1,1)`, `plate-1 (1,1) - 0.5 plate-3 (1,1)`.
fn combination(modes: &[usize], coefficients: &[f64], names: &[String]) -> String {
    let mut out = String::new();
    for (i, (&k, &c)) in modes.iter().zip(coefficients).enumerate() {
        let unit = (c.abs() - 1.0).abs() < 1e-9;
        let magnitude = if unit {
            String::new()
        } else {
            format!("{} ", short(c.abs()))
        };
        let _ = match (i, c < 0.0) {
            (0, false) => write!(out, "{magnitude}{}", names[k]),
            (0, true) => write!(out, "-{magnitude}{}", names[k]),
            (_, false) if unit => write!(out, " plus {}", names[k]),
            (_, true) if unit => write!(out, " minus {}", names[k]),
            (_, false) => write!(out, " + {magnitude}{}", names[k]),
            (_, true) => write!(out, " - {magnitude}{}", names[k]),
        };
    }
    out
}

/// Matches each undamped eigenvalue to an unreachable motion of the same frequency (each
/// motion accounts for one eigenvalue with `Im > 0` and one with `Im < 0`).
fn explain_undamped(
    eigenvalues: &[Eigenvalue],
    unreachable: &[Unreachable],
    names: &[String],
    k: f64,
    alpha: [f64; 3],
    structurally_damped: bool,
) -> Vec<Undamped> {
    // used[i] = (positive slot taken, negative slot taken)
    let mut used = vec![(false, false); unreachable.len()];
    let mut out = Vec::new();
    for e in eigenvalues.iter().filter(|e| e.status == Status::Undamped) {
        let omega = e.im.abs();
        let positive = e.im >= 0.0;
        let found = unreachable.iter().enumerate().position(|(i, u)| {
            let w = u.omega_squared.sqrt();
            let slot = if positive { used[i].0 } else { used[i].1 };
            !slot && (w - omega).abs() <= 1e-6 * w.max(1e-300)
        });
        match found {
            Some(i) => {
                if positive {
                    used[i].0 = true;
                } else {
                    used[i].1 = true;
                }
                let u = &unreachable[i];
                out.push(Undamped {
                    re: e.re,
                    im: e.im,
                    reason: u.reason.clone(),
                    modes: u.modes.iter().map(|&k| names[k].clone()).collect(),
                    coefficients: u.coefficients.clone(),
                });
            }
            None => {
                let reason = if k == 0.0 {
                    "no damping: the gain k is 0".to_string()
                } else if omega == 0.0 || alpha.contains(&0.0) {
                    "rigid-body motion not restored: an attitude weight alpha_i is 0".to_string()
                } else if structurally_damped {
                    // Damped modes are left out of the unreachable ones; this one decays, but
                    // more slowly than the tolerance on Re can tell.
                    "within the tolerance of the imaginary axis, though the plates' structural \
                     damping dissipates it: its decay is too slow for the tolerance on Re"
                        .to_string()
                } else {
                    "undamped, but not explained by a vanishing coupling or an equal-frequency \
                     group"
                        .to_string()
                };
                out.push(Undamped {
                    re: e.re,
                    im: e.im,
                    reason,
                    modes: Vec::new(),
                    coefficients: Vec::new(),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combinations_read_naturally() {
        let names: Vec<String> = ["a (1,1)", "b (1,1)", "c (1,1)"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            combination(&[0, 1], &[1.0, -1.0], &names),
            "a (1,1) minus b (1,1)"
        );
        assert_eq!(
            combination(&[0, 2], &[1.0, -0.5], &names),
            "a (1,1) - 0.5 c (1,1)"
        );
    }

    #[test]
    fn null_space_of_mirror_couplings() {
        // Two equal couplings: the null space is spanned by (1, -1).
        let b = [[0.3, -0.2, 0.0], [0.3, -0.2, 0.0]];
        let n = null_space(&b, 0.36);
        assert_eq!(n.len(), 1);
        assert!((n[0][0] - 1.0).abs() < 1e-12 && (n[0][1] + 1.0).abs() < 1e-12);
    }
}
