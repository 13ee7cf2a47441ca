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
//!
//! In the table form ([`table_group`]) the appendage is one group of all its modes whose
//! couplings are on the three body axes: `beta_kp = (T^T L_k)_p`, closed forms in the data's
//! columns (`omega`, `m`, the participation factors, the damping ratios) and in `r_A`, so the
//! interface point stays a parameter that `Model::new` reads.

// Index loops over 3x3 and 6x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use super::{ClosedForms, Derivation, Mode, ModeColumns, TableGroup};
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

/// Modal appendage `n`'s retained modes as one group of the table form: one row of them in the
/// file's order, coupling on the body axes `e_1, e_2, e_3` (`b_k = T^T L_k` spans all three,
/// and unit directions keep `T`, with the parameter `r_A`, inside the closed forms of the
/// tables), `beta_k = T^T (m_k MPF_k)`. The data's numbers are the columns `omega, m`, the
/// participation factors `MPF_1 .. MPF_6` that are not zero in every retained mode (the others
/// are exact zeros, so they leave the closed forms) and the damping profile.
pub(super) fn table_group(
    arena: &mut Arena,
    spec: &Spec,
    n: usize,
    sym: &ModalSymbols,
) -> TableGroup {
    let modal = &spec.modals[n];
    let a = sym.appendage;
    let modes = modal.retained();
    let count = modes.len();
    let tag = format!("{}", a + 1);
    let mut columns = ModeColumns::new(tag.clone());
    let mut data =
        |arena: &mut Arena, name: &str, values: Vec<f64>| columns.column(arena, name, values);
    let omega = data(arena, "omega", modes.iter().map(|m| m.frequency).collect());
    let mass = data(
        arena,
        "m",
        modes.iter().map(|m| m.generalized_mass).collect(),
    );
    let participation: Vec<Id> = (0..6)
        .map(|i| {
            let values: Vec<f64> = modes.iter().map(|m| m.participation[i]).collect();
            if values.iter().all(|&v| v == 0.0) {
                arena.int(0)
            } else {
                data(arena, &format!("MPF{}", i + 1), values)
            }
        })
        .collect();
    let zeta = match &modal.damping.profile {
        Some(profile) if !arena.is_zero(sym.damping) => {
            let profile = &profile[..count];
            if profile.iter().all(|&z| z == 0.0) {
                arena.int(0)
            } else {
                let shape = data(arena, "zeta", profile.to_vec());
                arena.mul2(sym.damping, shape)
            }
        }
        _ => sym.damping,
    };
    // L_k = m_k MPF_k, b_k = T^T L_k
    let moments: Vec<Id> = participation.iter().map(|&p| arena.mul2(p, mass)).collect();
    let coupling: Vec<Id> = (0..3)
        .map(|p| {
            let terms: Vec<Id> = (0..6)
                .map(|i| arena.mul2(sym.transform[i][p], moments[i]))
                .collect();
            arena.add(&terms)
        })
        .collect();
    // d / mu = 2 zeta omega
    let damping_rate = if arena.is_zero(zeta) {
        arena.int(0)
    } else {
        let two = arena.int(2);
        arena.mul(&[two, zeta, omega])
    };
    let forms = ClosedForms {
        frequency_squared: arena.pow(omega, 2),
        modal_mass: mass,
        coupling,
        damping_rate,
    };
    // Component p of b_k vanishes exactly when every term T_ip L_ki does.
    let nonzero: Vec<Vec<bool>> = (0..3)
        .map(|p| {
            modes
                .iter()
                .map(|m| {
                    (0..6).any(|i| !arena.is_zero(sym.transform[i][p]) && m.participation[i] != 0.0)
                })
                .collect()
        })
        .collect();
    let coupled_modes = (0..count)
        .filter(|&k| nonzero.iter().any(|nz| nz[k]))
        .count();
    let (zero, one) = (arena.int(0), arena.int(1));
    let directions = (0..3)
        .map(|p| {
            let mut e = [zero; 3];
            e[p] = one;
            e
        })
        .collect();
    TableGroup {
        appendage: a,
        tag,
        data_name: format!("MODAL{}_MODE_DATA", a + 1),
        grid: [1, count],
        directions,
        nonzero,
        coupled_modes,
        forms,
        mode_data: columns.rows(count),
    }
}
