//! The elastic appendages, one module per kind: [`plate`] (Kirchhoff plates, sine and Ritz
//! modes), [`beam`] (cantilevered Euler–Bernoulli beams with a tip body) and [`modal`]
//! (finite-element modal data).
//!
//! Every kind enters the equations of motion only through the same quantities (README, "The
//! model"): its frozen inertia `J_a`, its complete coupling `C_a` (the rotational inertia of
//! the motion it can make elastically), and per retained mode `mu_k`, `kappa_k`, `d_k` and the
//! coupling `b_k`, all in body coordinates about the centre of mass. [`derive`] collects them
//! over every appendage in state order ([`model_spec::Spec::appendages`]: plates, then beams);
//! the mechanics above ([`crate::mechanics`]) and the table form ([`crate::modal`]) name no
//! kind. For the table form each kind also describes its modes as [`TableGroup`]s: rows of
//! closed forms whose couplings lie in the span of a few fixed body vectors (two for a plate
//! or a beam's bending plane, three for modal data).

// Index loops over 3x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

pub mod beam;
pub mod modal;
pub mod plate;

use crate::expr::{Arena, Id, SymbolKind};
use crate::mechanics::{Mat3, Vec3};
use crate::params::Param;
use model_spec::Spec;

/// The constants of one modal coordinate `q_k`.
#[derive(Clone, Debug)]
pub struct Mode {
    /// The appendage's number (0-based, state order over every kind).
    pub appendage: usize,
    /// Mode numbers `(m, n)` of a plate's sine mode; `None` otherwise.
    pub numbers: Option<(u32, u32)>,
    /// The mode's place among its appendage's modes (state order, from 0).
    pub rank: usize,
    /// `mu_k`, the modal mass.
    pub modal_mass: Id,
    /// `kappa_k = omega_k^2 mu_k`, the modal stiffness.
    pub modal_stiffness: Id,
    /// `b_k`, the angular momentum about O per unit `qdot_k`, body coordinates.
    pub coupling: Vec3,
    /// `d_k = 2 zeta_k sqrt(kappa_k mu_k)` (0 for an undamped mode).
    pub damping: Id,
}

/// What the appendages contribute before the equations of motion are written.
pub struct Derivation {
    /// `J = sum_a J_a`.
    pub frozen_inertia: Mat3,
    /// `C = sum_a C_a`.
    pub coupling_gram: Mat3,
    /// The first modes (all of them unless a limit was given), in state order.
    pub modes: Vec<Mode>,
    /// Per plate, its symbols.
    pub plates: Vec<plate::PlateSymbols>,
    /// Per beam, its symbols.
    pub beams: Vec<beam::BeamSymbols>,
    /// Per modal appendage, its symbols.
    pub modals: Vec<modal::ModalSymbols>,
}

impl Derivation {
    /// Per appendage (state order), its natural frequencies on a fixed body.
    pub fn frequencies(&self, spec: &Spec) -> Vec<Vec<f64>> {
        let plates = spec
            .plates
            .iter()
            .zip(&self.plates)
            .map(|(p, sym)| plate::frequencies(p, sym.basis.as_deref()));
        let beams = self.beams.iter().map(beam::BeamSymbols::frequencies);
        let modals = self.modals.iter().map(|m| m.frequencies.clone());
        plates.chain(beams).chain(modals).collect()
    }

    /// The groups of modes of the table form, in state order.
    pub fn table_groups(&self, arena: &mut Arena, spec: &Spec) -> Vec<TableGroup> {
        let mut out = Vec::new();
        for (p, sym) in self.plates.iter().enumerate() {
            out.push(plate::table_group(arena, spec, p, sym));
        }
        for (b, sym) in self.beams.iter().enumerate() {
            out.extend(beam::table_groups(arena, spec, b, sym));
        }
        for (n, sym) in self.modals.iter().enumerate() {
            out.push(modal::table_group(arena, spec, n, sym));
        }
        out
    }
}

/// Derives `J`, `C` and the per-mode constants of the first `mode_limit` modes, appendage by
/// appendage in state order.
pub fn derive(
    arena: &mut Arena,
    spec: &Spec,
    structural_zeros: &mut Vec<Param>,
    mode_limit: usize,
) -> Derivation {
    let zero = arena.int(0);
    let mut out = Derivation {
        frozen_inertia: [[zero; 3]; 3],
        coupling_gram: [[zero; 3]; 3],
        modes: Vec::new(),
        plates: Vec::new(),
        beams: Vec::new(),
        modals: Vec::new(),
    };
    for p in 0..spec.plates.len() {
        let sym = plate::derive(arena, spec, p, structural_zeros, mode_limit, &mut out);
        out.plates.push(sym);
    }
    for b in 0..spec.beams.len() {
        let sym = beam::derive(arena, spec, b, structural_zeros, mode_limit, &mut out);
        out.beams.push(sym);
    }
    for n in 0..spec.modals.len() {
        let sym = modal::derive(arena, spec, n, structural_zeros, mode_limit, &mut out);
        out.modals.push(sym);
    }
    out
}

/// The natural frequencies `omega_k` (rad/s) of appendage `a` (state order) on a fixed body,
/// in its state order.
pub fn fixed_body_frequencies(spec: &Spec, a: usize) -> Vec<f64> {
    match spec.appendages().nth(a) {
        Some(model_spec::Appendage::Plate(p)) => plate::frequencies(p, plate::basis(p).as_ref()),
        Some(model_spec::Appendage::Beam(b)) => beam::fixed_body_frequencies(b),
        Some(model_spec::Appendage::Modal(m)) => modal::fixed_body_frequencies(m),
        None => Vec::new(),
    }
}

/// The closed forms of one group of modes, functions of the mode numbers or the mode data,
/// before lowering.
#[derive(Clone, Debug)]
pub struct ClosedForms {
    /// `kappa / mu = omega^2`.
    pub frequency_squared: Id,
    /// `mu`.
    pub modal_mass: Id,
    /// The coefficients `beta_c` of the coupling `b = sum_c beta_c e_c` on the group's
    /// directions `e_c` (two for a plate or a beam plane, three for modal data).
    pub coupling: Vec<Id>,
    /// `d / mu = 2 zeta omega` (0 for an undamped group).
    pub damping_rate: Id,
}

/// Modes of one appendage whose couplings lie in the span of a few fixed body vectors, laid
/// out as a grid of rows (a plate: all its modes, coupling in its plane; a beam: one bending
/// plane; modal data: all its modes, coupling on the body axes).
#[derive(Clone, Debug)]
pub struct TableGroup {
    /// The appendage's number (state order).
    pub appendage: usize,
    /// The group's part of the names of the emitted sums and Gram entries (`1` for plate 1,
    /// `3e2` for plane `e'_2` of appendage 3).
    pub tag: String,
    /// The name of the table of its mode data in `Model::new`.
    pub data_name: String,
    /// Rows and columns: `M1, M2` of a sine plate, `1, n` otherwise (modes by frequency).
    pub grid: [usize; 2],
    /// The body vectors the couplings are combinations of (two or three).
    pub directions: Vec<Vec3>,
    /// Per direction and mode (state order), whether its coefficient is not exactly zero.
    pub nonzero: Vec<Vec<bool>>,
    /// The number of modes whose coupling is not exactly zero.
    pub coupled_modes: usize,
    /// The closed forms, in the mode numbers (`m`, `n`) or the mode data columns.
    pub forms: ClosedForms,
    /// Per mode, the numbers the closed forms read as [`SymbolKind::ModeData`] columns.
    pub mode_data: Vec<Vec<f64>>,
}

/// The mode data of one table group as its closed forms read them: per mode a row of numbers,
/// built column by column, each column a [`SymbolKind::ModeData`] symbol named
/// `<name>_<tag>[k]`. Symbols are found by name: the group's tag keeps one group's column from
/// standing for another's.
pub(crate) struct ModeColumns {
    tag: String,
    columns: Vec<Vec<f64>>,
}

impl ModeColumns {
    /// No columns yet, for the group tagged `tag` ([`TableGroup::tag`]).
    pub(crate) fn new(tag: String) -> ModeColumns {
        ModeColumns {
            tag,
            columns: Vec::new(),
        }
    }

    /// Adds the column `values` (one per mode, state order) and returns its symbol.
    pub(crate) fn column(&mut self, arena: &mut Arena, name: &str, values: Vec<f64>) -> Id {
        let id = arena.symbol(
            &format!("{name}_{}[k]", self.tag),
            SymbolKind::ModeData(self.columns.len()),
        );
        self.columns.push(values);
        id
    }

    /// The rows of the first `count` modes ([`TableGroup::mode_data`]).
    pub(crate) fn rows(&self, count: usize) -> Vec<Vec<f64>> {
        (0..count)
            .map(|k| self.columns.iter().map(|col| col[k]).collect())
            .collect()
    }
}

/// Reads a frame entry as an exact rational when it is one with a small denominator
/// (0, ±1, 3/5, ...), so that zeros vanish and products stay exact; otherwise as a named
/// floating-point literal.
pub(crate) fn frame_entry(arena: &mut Arena, value: f64, name: &str) -> Id {
    for den in 1..=10_000i64 {
        let num = (value * den as f64).round();
        if num.abs() < 1e15 && num / den as f64 == value {
            return arena.rational(num as i64, den);
        }
    }
    arena.symbol(name, SymbolKind::Literal(value))
}

/// The frame of appendage `a` (0-based) as expressions: `R[i][j]` is body component `i` of
/// axis `j`, named `R<a>_<i><j>` where it is not a small rational.
pub(crate) fn frame(arena: &mut Arena, rotation: &[[f64; 3]; 3], a: usize) -> Mat3 {
    let zero = arena.int(0);
    let mut r = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = frame_entry(
                arena,
                rotation[i][j],
                &format!("R{}_{}{}", a + 1, i + 1, j + 1),
            );
        }
    }
    r
}

/// `u x v` of expression vectors.
pub(crate) fn cross(arena: &mut Arena, u: &Vec3, v: &Vec3) -> Vec3 {
    let mut out = [u[0]; 3];
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let a = arena.mul2(u[j], v[k]);
        let b = arena.mul2(u[k], v[j]);
        out[i] = arena.sub(a, b);
    }
    out
}

/// `M += c u v^T` (with `v^T u` mirrored when `symmetric`: `c (u v^T + v u^T)`).
pub(crate) fn add_outer(
    arena: &mut Arena,
    m: &mut Mat3,
    c: Id,
    u: &Vec3,
    v: &Vec3,
    symmetric: bool,
) {
    for i in 0..3 {
        for j in 0..3 {
            let mut t = arena.mul(&[c, u[i], v[j]]);
            if symmetric {
                let s = arena.mul(&[c, v[i], u[j]]);
                t = arena.add2(t, s);
            }
            m[i][j] = arena.add2(m[i][j], t);
        }
    }
}

/// The damping ratio `zeta_k` of mode `rank` of an appendage as an expression: its damping
/// scale `scale` (a symbol, or 0 when structurally undamped) times its profile entry
/// (a literal named `zeta_<a>_<rank>`).
pub(crate) fn damping_ratio(
    arena: &mut Arena,
    damping: &model_spec::Damping,
    scale: Id,
    a: usize,
    rank: usize,
) -> Id {
    match &damping.profile {
        None => scale,
        Some(profile) if profile[rank] == 0.0 => arena.int(0),
        Some(profile) => {
            let shape = arena.symbol(
                &format!("zeta_{}_{}", a + 1, rank + 1),
                SymbolKind::Literal(profile[rank]),
            );
            arena.mul2(scale, shape)
        }
    }
}
