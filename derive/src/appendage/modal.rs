//! An appendage from finite-element modal data (README, "Appendages from finite-element modal
//! data"): fixed-interface normal modes about the interface point A, in the FE model's basic
//! frame, mapped to the body by the 6x3 matrix
//! `T = [R^T (-[r_A]x) ; det(R) R^T]` (body rate -> the rigid velocity of A and the rotation,
//! in the FE frame; a rotation is a pseudo-vector, hence `det R` for a mirrored model):
//! `mu_k = m_k`, `kappa_k = omega_k^2 m_k`, `b_k = T^T L_k` with `L_k = m_k MPF_k`,
//! `J_a = T^T M_A^all T`, `C_a = T^T M_A^free T`.
//!
//! The data's numbers are literals of the model (named after the appendage and the mode); the
//! interface point `r_A` and the damping scale are runtime parameters, the frame is fixed.

// Index loops over 3x3 and 6x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use super::{Derivation, Mode};
use crate::expr::{Arena, Id, SymbolKind};
use crate::mechanics::{Mat3, Vec3};
use crate::params::{Param, symbol};
use model_spec::Spec;

/// The symbols of one modal appendage.
#[derive(Clone, Debug)]
pub struct ModalSymbols {
    /// Its appendage number (state order).
    pub appendage: usize,
    /// `T` (6 rows of 3).
    pub transform: [Vec3; 6],
    /// The damping scale.
    pub damping: Id,
    /// The retained modes' frequencies (rad/s).
    pub frequencies: Vec<f64>,
}

/// A literal of the data, an exact 0 where the data has one (so that it vanishes).
fn literal(arena: &mut Arena, name: String, v: f64) -> Id {
    if v == 0.0 {
        arena.int(0)
    } else {
        arena.symbol(&name, SymbolKind::Literal(v))
    }
}

/// `T^T M T` of a 6x6 literal matrix `m` named `name`.
fn congruence(arena: &mut Arena, t: &[Vec3; 6], m: &[[f64; 6]; 6], name: &str) -> Mat3 {
    let zero = arena.int(0);
    let mut entries = [[zero; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            // One literal per pair of the symmetric matrix.
            let (a, b) = (i.min(j), i.max(j));
            entries[i][j] = literal(arena, format!("{name}_{}{}", a + 1, b + 1), m[a][b]);
        }
    }
    let mut out = [[zero; 3]; 3];
    for p in 0..3 {
        for q in 0..3 {
            let mut terms = Vec::new();
            for i in 0..6 {
                for j in 0..6 {
                    terms.push(arena.mul(&[t[i][p], entries[i][j], t[j][q]]));
                }
            }
            out[p][q] = arena.add(&terms);
        }
    }
    out
}

/// Derives modal appendage `n`: adds `J_a`, `C_a` to `out` and its modes, until `out` holds
/// `mode_limit` of them.
pub(super) fn derive(
    arena: &mut Arena,
    spec: &Spec,
    n: usize,
    zeros: &mut Vec<Param>,
    mode_limit: usize,
    out: &mut Derivation,
) -> ModalSymbols {
    let modal = &spec.modals[n];
    let a = spec.modal_number(n);
    let r = super::frame(arena, &modal.rotation(), a);
    let det = arena.int(if modal.determinant() < 0.0 { -1 } else { 1 });
    let attach: Vec3 =
        [0, 1, 2].map(|axis| symbol(arena, spec, Param::ModalAttach { modal: n, axis }, zeros));
    let damping = symbol(arena, spec, Param::ModalDamping { modal: n }, zeros);
    // Row i of R^T (-[r_A]x): the FE component i of w x r_A = -(r_A x w), as a row in w.
    let zero = arena.int(0);
    let mut transform = [[zero; 3]; 6];
    for i in 0..3 {
        let column: Vec3 = [r[0][i], r[1][i], r[2][i]];
        // (w x r_A) . e_i = w . (r_A x e_i)
        let row = super::cross(arena, &attach, &column);
        transform[i] = row;
        transform[3 + i] = column.map(|x| arena.mul2(det, x));
    }
    let j = congruence(
        arena,
        &transform,
        &modal.data.mass_all,
        &format!("Mall{}", a + 1),
    );
    let c = congruence(
        arena,
        &transform,
        &modal.data.mass_free,
        &format!("Mfree{}", a + 1),
    );
    for p in 0..3 {
        for q in 0..3 {
            out.frozen_inertia[p][q] = arena.add2(out.frozen_inertia[p][q], j[p][q]);
            out.coupling_gram[p][q] = arena.add2(out.coupling_gram[p][q], c[p][q]);
        }
    }
    for (rank, mode) in modal.retained().iter().enumerate() {
        if out.modes.len() >= mode_limit {
            break;
        }
        let name = |what: &str| format!("{what}_{}_{}", a + 1, rank + 1);
        let mu = literal(arena, name("m"), mode.generalized_mass);
        let omega = literal(arena, name("omega"), mode.frequency);
        let omega2 = arena.pow(omega, 2);
        let kappa = arena.mul2(omega2, mu);
        let moments = mode.participation_moments();
        let l: Vec<Id> = (0..6)
            .map(|i| {
                literal(
                    arena,
                    format!("L_{}_{}_{}", a + 1, rank + 1, i + 1),
                    moments[i],
                )
            })
            .collect();
        // b = T^T L
        let coupling = [0, 1, 2].map(|p| {
            let terms: Vec<Id> = (0..6).map(|i| arena.mul2(transform[i][p], l[i])).collect();
            arena.add(&terms)
        });
        let zeta = super::damping_ratio(arena, &modal.damping, damping, a, rank);
        let two = arena.int(2);
        let d = arena.mul(&[two, zeta, mu, omega]);
        out.modes.push(Mode {
            appendage: a,
            numbers: None,
            rank,
            modal_mass: mu,
            modal_stiffness: kappa,
            coupling,
            damping: d,
        });
    }
    ModalSymbols {
        appendage: a,
        transform,
        damping,
        frequencies: modal.retained().iter().map(|m| m.frequency).collect(),
    }
}

/// The fixed-interface frequencies of a modal appendage's retained modes (rad/s).
pub fn fixed_body_frequencies(modal: &model_spec::Modal) -> Vec<f64> {
    modal.retained().iter().map(|m| m.frequency).collect()
}
