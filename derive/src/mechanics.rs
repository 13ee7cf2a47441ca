//! The mechanics of the model (README, "The model"), written once over appendages of every
//! kind: from the appendages' frozen inertia `J`, couplings `b_k` and `C` ([`crate::appendage`])
//! the mass-matrix blocks `I + J`, `L` and the Schur complement `S`, then the right-hand side
//! `Phi(X)` (body, modes, Poisson), the feedback `G(X)` and the Lyapunov functional `V`.
//!
//! The state-dependent expressions are written in terms of the parameter-level closed forms;
//! lowering later splits out every state-independent subexpression into a constant that
//! `Model::new` evaluates once.

// Index loops over 3x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

pub use crate::appendage::Mode;
use crate::appendage::cross;
use crate::expr::{Arena, Id, SymbolKind};
use crate::params::{Param, symbol as param};
use model_spec::Spec;

/// A 3x3 matrix of expressions, row-major.
pub type Mat3 = [[Id; 3]; 3];
/// A 3-vector of expressions.
pub type Vec3 = [Id; 3];

/// Everything derived from a spec.
pub struct Mechanics {
    /// `J`, the inertia of the frozen appendages.
    pub frozen_inertia: Mat3,
    /// `I + J`.
    pub total_inertia: Mat3,
    /// `C = sum_a C_a`, the complete coupling.
    pub coupling_gram: Mat3,
    /// `L = I + J - C` (formulation "paper").
    pub paper_mass: Mat3,
    /// `S = I + J - sum_k b_k b_k^T / mu_k` (formulation "consistent").
    pub schur_complement: Mat3,
    /// `inv(A)`, as symbols evaluated numerically by `Model::new`; structural zeros are 0.
    pub inverse_mass: Mat3,
    /// One entry per modal coordinate, in state order.
    pub modes: Vec<Mode>,
    /// Offsets that are zero in the spec and therefore structural zeros.
    pub structural_zeros: Vec<Param>,
    /// Per appendage (state order), its natural frequencies on a fixed body.
    pub appendage_frequencies: Vec<Vec<f64>>,
    /// `Phi(X)` in open loop, under the torque symbols `f`.
    pub rhs: Vec<Id>,
    /// The feedback `G(X)`.
    pub control: Vec3,
    /// `Phi(X)` with `f = G(X)`.
    pub closed_loop: Vec<Id>,
    /// The Lyapunov functional `V(X)`.
    pub lyapunov: Id,
    /// The state symbols, in state order.
    pub state: Vec<Id>,
    /// The torque symbols.
    pub torque: Vec3,
}

pub fn mat_add(arena: &mut Arena, a: &Mat3, b: &Mat3, sign: i64) -> Mat3 {
    let mut out = *a;
    for i in 0..3 {
        for j in 0..3 {
            let t = arena.scale(crate::expr::q(sign, 1), b[i][j]);
            out[i][j] = arena.add2(a[i][j], t);
        }
    }
    out
}

pub fn mat_vec(arena: &mut Arena, m: &Mat3, v: &Vec3) -> Vec3 {
    let mut out = [v[0]; 3];
    for i in 0..3 {
        let terms: Vec<Id> = (0..3).map(|j| arena.mul2(m[i][j], v[j])).collect();
        out[i] = arena.add(&terms);
    }
    out
}

/// How the modal coordinates enter the equations of motion: as explicit per-mode terms (the
/// straight-line form, [`derive()`]) or as sums computed by loops (the table form,
/// [`crate::modal`]). The equations around them are written once, in [`equations`].
pub trait ModalTerms {
    /// The terms of `sum_k b_k qdot_k`, component `i`, added to `(I + J) w` in `K`.
    fn momentum(&mut self, arena: &mut Arena, i: usize) -> Vec<Id>;
    /// Component `i` of the elastic and damping torque
    /// `sum_k b_k (kappa_k q_k + d_k qdot_k) / mu_k`.
    fn elastic(&mut self, arena: &mut Arena, i: usize) -> Id;
    /// The outputs after `wdot`, given `wdot`.
    fn accelerations(&mut self, arena: &mut Arena, wdot: &Vec3) -> Vec<Id>;
    /// The modal terms of `V`: `w . sum_k b_k qdot_k + 1/2 sum_k (mu_k qdot_k^2 + kappa_k q_k^2)`.
    fn energy(&mut self, arena: &mut Arena, w: &Vec3) -> Vec<Id>;
}

/// The state-dependent expressions of a model.
pub struct Equations {
    /// Open loop under the torque symbols.
    pub rhs: Vec<Id>,
    /// `G(X)`.
    pub control: Vec3,
    /// Closed loop.
    pub closed_loop: Vec<Id>,
    /// `V(X)`.
    pub lyapunov: Id,
    /// Torque symbols.
    pub torque: Vec3,
}

/// The body, feedback, Poisson and Lyapunov expressions around the modal terms.
pub fn equations(
    arena: &mut Arena,
    spec: &Spec,
    state: &[Id],
    total_inertia: &Mat3,
    inverse_mass: &Mat3,
    modal: &mut dyn ModalTerms,
    structural_zeros: &mut Vec<Param>,
) -> Equations {
    let torque = [0, 1, 2].map(|i| arena.symbol(&format!("f{}", i + 1), SymbolKind::Torque(i)));
    let w: Vec3 = rate_of(state);

    // K = (I + J) w + sum_k b_k qdot_k
    let iw = mat_vec(arena, total_inertia, &w);
    let momentum: Vec3 = [0, 1, 2].map(|i| {
        let mut terms = vec![iw[i]];
        terms.extend(modal.momentum(arena, i));
        arena.add(&terms)
    });
    let gyroscopic = cross(arena, &w, &momentum); // w x K
    // Elastic restoring and damping torque: sum_k b_k (kappa_k q_k + d_k qdot_k) / mu_k
    let elastic: Vec3 = [0, 1, 2].map(|i| modal.elastic(arena, i));
    // Attitude torque tau from g~ (row-major g~_ij = X[3(i-1) + (j-1)]).
    let g = |i: usize, j: usize| state[3 * (i - 1) + (j - 1)];
    let (alpha, tau) = attitude_torque(arena, spec, state, structural_zeros);
    let k = param(arena, spec, Param::Gain, structural_zeros);
    // G(X): f = -k w + w x K + tau
    let control: Vec3 = [0, 1, 2].map(|i| {
        let kw = arena.mul2(k, w[i]);
        let nkw = arena.neg(kw);
        arena.add(&[nkw, gyroscopic[i], tau[i]])
    });

    let mut phi = |arena: &mut Arena, f: &Vec3| -> Vec<Id> {
        // A wdot = f - w x K + elastic
        let net: Vec3 = [0, 1, 2].map(|i| {
            let gy = arena.neg(gyroscopic[i]);
            arena.add(&[f[i], gy, elastic[i]])
        });
        let wdot = mat_vec(arena, inverse_mass, &net);
        let mut out = Vec::with_capacity(state.len());
        // Poisson: d/dt g~_i = -w x (g~_i + e_i)
        for i in 0..3 {
            let mut row = [g(i + 1, 1), g(i + 1, 2), g(i + 1, 3)];
            let one = arena.int(1);
            row[i] = arena.add2(row[i], one);
            let c = cross(arena, &w, &row);
            out.extend(c.iter().map(|&t| arena.neg(t)));
        }
        out.extend(wdot);
        out.extend(modal.accelerations(arena, &wdot));
        out
    };
    let rhs = phi(arena, &torque);
    let closed_loop = phi(arena, &control);

    let lyapunov = lyapunov(arena, state, &iw, &alpha, modal);
    Equations {
        rhs,
        control,
        closed_loop,
        lyapunov,
        torque,
    }
}

/// `alpha` and the attitude torque
/// `tau = (alpha2 g~23 - alpha3 g~32, alpha3 g~31 - alpha1 g~13, alpha1 g~12 - alpha2 g~21)`.
fn attitude_torque(
    arena: &mut Arena,
    spec: &Spec,
    state: &[Id],
    structural_zeros: &mut Vec<Param>,
) -> (Vec3, Vec3) {
    let g = |i: usize, j: usize| state[3 * (i - 1) + (j - 1)];
    let alpha = [0, 1, 2].map(|i| param(arena, spec, Param::Alpha(i), structural_zeros));
    let tau_pair = |arena: &mut Arena, a: Id, x: Id, b: Id, y: Id| {
        let s = arena.mul2(a, x);
        let t = arena.mul2(b, y);
        arena.sub(s, t)
    };
    let tau: Vec3 = [
        tau_pair(arena, alpha[1], g(2, 3), alpha[2], g(3, 2)),
        tau_pair(arena, alpha[2], g(3, 1), alpha[0], g(1, 3)),
        tau_pair(arena, alpha[0], g(1, 2), alpha[1], g(2, 1)),
    ];
    (alpha, tau)
}

/// `V = 1/2 [w^T (I+J) w + 2 w . sum b_k qdot_k + sum mu qdot^2 + sum kappa q^2]
/// + 1/2 sum alpha_i g~_ij^2`, given `(I + J) w`.
fn lyapunov(
    arena: &mut Arena,
    state: &[Id],
    iw: &Vec3,
    alpha: &Vec3,
    modal: &mut dyn ModalTerms,
) -> Id {
    let g = |i: usize, j: usize| state[3 * (i - 1) + (j - 1)];
    let w: Vec3 = rate_of(state);
    let mut v_terms = Vec::new();
    let half = arena.rational(1, 2);
    for i in 0..3 {
        v_terms.push(arena.mul(&[half, w[i], iw[i]]));
    }
    v_terms.extend(modal.energy(arena, &w));
    for i in 1..=3 {
        for j in 1..=3 {
            let g2 = arena.pow(g(i, j), 2);
            v_terms.push(arena.mul(&[half, alpha[i - 1], g2]));
        }
    }
    arena.add(&v_terms)
}

/// The modal terms written out mode by mode.
struct ExplicitModes<'a> {
    modes: &'a [Mode],
    q: Vec<Id>,
    qdot: Vec<Id>,
}

impl ModalTerms for ExplicitModes<'_> {
    fn momentum(&mut self, arena: &mut Arena, i: usize) -> Vec<Id> {
        self.modes
            .iter()
            .zip(&self.qdot)
            .map(|(md, &qd)| arena.mul2(md.coupling[i], qd))
            .collect()
    }

    fn elastic(&mut self, arena: &mut Arena, i: usize) -> Id {
        let terms: Vec<Id> = self
            .modes
            .iter()
            .zip(&self.q)
            .zip(&self.qdot)
            .flat_map(|((md, &qk), &qd)| {
                let inv = arena.pow(md.modal_mass, -1);
                let elastic = arena.mul(&[md.modal_stiffness, inv, md.coupling[i], qk]);
                // The structural damping force d_k qdot_k, projected like the elastic one.
                let damped = (!arena.is_zero(md.damping))
                    .then(|| arena.mul(&[md.damping, inv, md.coupling[i], qd]));
                std::iter::once(elastic).chain(damped)
            })
            .collect();
        arena.add(&terms)
    }

    fn accelerations(&mut self, arena: &mut Arena, wdot: &Vec3) -> Vec<Id> {
        let mut out = self.qdot.clone();
        // Modes: qddot_k = -(kappa_k q_k + d_k qdot_k) / mu_k - (b_k . wdot) / mu_k
        for (md, (&qk, &qd)) in self.modes.iter().zip(self.q.iter().zip(&self.qdot)) {
            let inv = arena.pow(md.modal_mass, -1);
            let mut restoring = arena.mul(&[md.modal_stiffness, inv, qk]);
            if !arena.is_zero(md.damping) {
                let damped = arena.mul(&[md.damping, inv, qd]);
                restoring = arena.add2(restoring, damped);
            }
            let dot: Vec<Id> = (0..3)
                .map(|i| arena.mul2(md.coupling[i], wdot[i]))
                .collect();
            let dot = arena.add(&dot);
            let inertial = arena.mul2(inv, dot);
            let s = arena.add2(restoring, inertial);
            out.push(arena.neg(s));
        }
        out
    }

    fn energy(&mut self, arena: &mut Arena, w: &Vec3) -> Vec<Id> {
        let half = arena.rational(1, 2);
        let mut v_terms = Vec::new();
        for (md, (&qk, &qd)) in self.modes.iter().zip(self.q.iter().zip(&self.qdot)) {
            for i in 0..3 {
                v_terms.push(arena.mul(&[w[i], md.coupling[i], qd]));
            }
            let qd2 = arena.pow(qd, 2);
            v_terms.push(arena.mul(&[half, md.modal_mass, qd2]));
            let q2 = arena.pow(qk, 2);
            v_terms.push(arena.mul(&[half, md.modal_stiffness, q2]));
        }
        v_terms
    }
}

/// The body inertia `I` as a diagonal matrix of symbols.
pub fn body_inertia(arena: &mut Arena, spec: &Spec, structural_zeros: &mut Vec<Param>) -> Mat3 {
    let zero = arena.int(0);
    let mut body_inertia = [[zero; 3]; 3];
    for (i, row) in body_inertia.iter_mut().enumerate() {
        row[i] = param(arena, spec, Param::Inertia(i), structural_zeros);
    }
    body_inertia
}

/// The state symbols, in state order.
pub fn state_symbols(arena: &mut Arena, spec: &Spec) -> Vec<Id> {
    spec.state_names()
        .iter()
        .enumerate()
        .map(|(i, n)| arena.symbol(n, SymbolKind::State(i)))
        .collect()
}

/// Derives the whole model of a spec, every mode written out (the straight-line form).
pub fn derive(arena: &mut Arena, spec: &Spec) -> Mechanics {
    let mut structural_zeros = Vec::new();
    let zero = arena.int(0);
    let appendages = crate::appendage::derive(arena, spec, &mut structural_zeros, usize::MAX);
    let appendage_frequencies = appendages.frequencies(spec);
    let crate::appendage::Derivation {
        frozen_inertia,
        coupling_gram,
        modes,
        ..
    } = appendages;

    let body_inertia = body_inertia(arena, spec, &mut structural_zeros);
    let total_inertia = mat_add(arena, &body_inertia, &frozen_inertia, 1);
    let paper_mass = mat_add(arena, &total_inertia, &coupling_gram, -1);
    // Sum of b_k b_k^T / mu_k over the truncated modes.
    let mut modal_gram = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let terms: Vec<Id> = modes
                .iter()
                .map(|md| {
                    let inv = arena.pow(md.modal_mass, -1);
                    arena.mul(&[md.coupling[i], md.coupling[j], inv])
                })
                .collect();
            modal_gram[i][j] = arena.add(&terms);
        }
    }
    let schur_complement = mat_add(arena, &total_inertia, &modal_gram, -1);
    let inverse_mass = inverse_mass_symbols(arena, &paper_mass, &schur_complement);

    let state = state_symbols(arena, spec);
    let layout = spec.layout();
    let mut explicit = ExplicitModes {
        modes: &modes,
        q: state[layout.deflection_range()].to_vec(),
        qdot: state[layout.deflection_rate_range()].to_vec(),
    };
    let eq = equations(
        arena,
        spec,
        &state,
        &total_inertia,
        &inverse_mass,
        &mut explicit,
        &mut structural_zeros,
    );
    Mechanics {
        frozen_inertia,
        total_inertia,
        coupling_gram,
        paper_mass,
        schur_complement,
        inverse_mass,
        modes,
        structural_zeros,
        appendage_frequencies,
        rhs: eq.rhs,
        control: eq.control,
        closed_loop: eq.closed_loop,
        lyapunov: eq.lyapunov,
        state,
        torque: eq.torque,
    }
}

/// The entries of `inv(A)` as symbols, with the structural zeros of the adjugate of `A`
/// (zero where both `L` and `S` are zero) replaced by 0 so that they vanish downstream.
pub fn inverse_mass_symbols(arena: &mut Arena, l: &Mat3, s: &Mat3) -> Mat3 {
    let zero = arena.int(0);
    let mut pattern = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            if !(arena.is_zero(l[i][j]) && arena.is_zero(s[i][j])) {
                let (a, b) = (i.min(j), i.max(j));
                pattern[i][j] =
                    arena.symbol(&format!("A{}{}", a + 1, b + 1), SymbolKind::MassPattern);
            }
        }
    }
    let mut out = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            // adj(A)_ij = cofactor_ji
            let cof = cofactor(arena, &pattern, j, i);
            if !arena.is_zero(cof) {
                let (a, b) = (i.min(j), i.max(j));
                out[i][j] = arena.symbol(
                    &format!("Ainv{}{}", a + 1, b + 1),
                    SymbolKind::InverseMass(a, b),
                );
            }
        }
    }
    out
}

fn cofactor(arena: &mut Arena, m: &Mat3, i: usize, j: usize) -> Id {
    let rows: Vec<usize> = (0..3).filter(|&r| r != i).collect();
    let cols: Vec<usize> = (0..3).filter(|&c| c != j).collect();
    let a = arena.mul2(m[rows[0]][cols[0]], m[rows[1]][cols[1]]);
    let b = arena.mul2(m[rows[0]][cols[1]], m[rows[1]][cols[0]]);
    let minor = arena.sub(a, b);
    if (i + j) % 2 == 1 {
        arena.neg(minor)
    } else {
        minor
    }
}

/// The rate `w` of a state vector of symbols, through the layout.
fn rate_of(state: &[Id]) -> Vec3 {
    let r = model_spec::StateLayout::with_modal(0).rate_range();
    [state[r.start], state[r.start + 1], state[r.start + 2]]
}
