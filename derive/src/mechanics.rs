//! The mechanics of the model (README, "The model"), derived symbolically: plate geometry, the frozen inertia `J`,
//! the couplings `b_k`, `C`, the mass-matrix blocks `I + J`, `L` and the Schur complement `S`,
//! then the right-hand side `Phi(X)` (body, plates, Poisson), the feedback `G(X)` and the
//! Lyapunov functional `V`.
//!
//! The state-dependent expressions are written in terms of the parameter-level closed forms;
//! lowering later splits out every state-independent subexpression into a constant that
//! `Model::new` evaluates once.

// Index loops over 3x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use crate::expr::{Arena, Id, SymbolKind};
use crate::integrals;
use crate::params::Param;
use crate::poly::{self, PlatePoly, PolyVec};
use model_spec::Spec;

/// A 3x3 matrix of expressions, row-major.
pub type Mat3 = [[Id; 3]; 3];
/// A 3-vector of expressions.
pub type Vec3 = [Id; 3];

/// The constants of one modal coordinate `q_k`.
#[derive(Clone, Debug)]
pub struct Mode {
    /// Index of the plate in the spec.
    pub plate: usize,
    /// Mode numbers `(m, n)` of a sine mode; `None` for a mode of a Ritz basis.
    pub numbers: Option<(u32, u32)>,
    /// The mode's place among its plate's modes (state order, from 0).
    pub rank: usize,
    /// `mu_k = rho ∫ phi_k^2`.
    pub modal_mass: Id,
    /// `kappa_k = rho a^2 ∫ (Delta phi_k)^2`.
    pub modal_stiffness: Id,
    /// `b_k = rho ∫ (r0 x n) phi_k`, body coordinates.
    pub coupling: Vec3,
    /// `d_k = 2 zeta_k sqrt(kappa_k mu_k)` (0 for an undamped plate).
    pub damping: Id,
}

/// Everything derived from a spec.
pub struct Mechanics {
    /// `J`, the inertia of the frozen plates.
    pub frozen_inertia: Mat3,
    /// `I + J`.
    pub total_inertia: Mat3,
    /// `C = sum_p rho ∫ (r0 x n)(r0 x n)^T`.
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
    /// Per plate, its natural frequencies on a fixed body ([`frequencies`], state order).
    pub plate_frequencies: Vec<Vec<f64>>,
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

/// Reads an orientation entry as an exact rational when it is one with a small denominator
/// (0, ±1, 3/5, ...), so that zeros vanish and products stay exact; otherwise as a named
/// floating-point literal.
fn orientation_entry(arena: &mut Arena, value: f64, name: &str) -> Id {
    for den in 1..=10_000i64 {
        let num = (value * den as f64).round();
        if num.abs() < 1e15 && num / den as f64 == value {
            return arena.rational(num as i64, den);
        }
    }
    arena.symbol(name, SymbolKind::Literal(value))
}

fn param(arena: &mut Arena, spec: &Spec, p: Param, zeros: &mut Vec<Param>) -> Id {
    if p.zero_is_structural() && p.value(spec) == 0.0 {
        zeros.push(p);
        return arena.int(0);
    }
    arena.symbol(&p.name(), SymbolKind::Param(p))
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

fn cross(arena: &mut Arena, u: &Vec3, v: &Vec3) -> Vec3 {
    let mut out = [u[0]; 3];
    for i in 0..3 {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let a = arena.mul2(u[j], v[k]);
        let b = arena.mul2(u[k], v[j]);
        out[i] = arena.sub(a, b);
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

/// The symbols of one plate and the polynomials of its geometry.
#[derive(Clone, Debug)]
pub struct PlateSymbols {
    /// `R_p`, columns the plate axes in body coordinates (exact where rational).
    pub rotation: Mat3,
    /// `det R_p`, +1 or -1.
    pub orientation_sign: i64,
    /// `l1, l2`.
    pub size: [Id; 2],
    /// `d` in the plate frame (0 where it is a structural zero).
    pub offset: [Id; 3],
    /// `rho`.
    pub density: Id,
    /// `a`.
    pub stiffness: Id,
    /// The damping scale (0 where it is a structural zero).
    pub damping: Id,
    /// `r0 x n` in body coordinates, as polynomials in `(x1, x2)`.
    pub arm: PolyVec,
    /// The modes of a plate that is not simply supported all round, computed from its Ritz
    /// basis for the spec's size and Poisson ratio; `None` for sine modes.
    pub basis: Option<std::sync::Arc<crate::ritz::PlateBasis>>,
}

/// What the plates contribute before the equations of motion are written.
pub struct PlateDerivation {
    /// `J`.
    pub frozen_inertia: Mat3,
    /// `C`.
    pub coupling_gram: Mat3,
    /// The first modes (all of them unless a limit was given), in state order.
    pub modes: Vec<Mode>,
    /// Per plate, its symbols.
    pub plates: Vec<PlateSymbols>,
}

impl PlateDerivation {
    /// Per plate, its natural frequencies on a fixed body, from the basis solved for it.
    pub fn frequencies(&self, spec: &Spec) -> Vec<Vec<f64>> {
        spec.plates
            .iter()
            .zip(&self.plates)
            .map(|(plate, sym)| frequencies(plate, sym.basis.as_deref()))
            .collect()
    }
}

/// The symbols of plate `p` and the polynomials of its geometry: `r0(x) = R (d + (x1, x2, 0))`,
/// `n = R e3`, the arm `r0 x n` and `|r0|^2`.
fn plate_geometry(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    structural_zeros: &mut Vec<Param>,
) -> (PlateSymbols, PolyVec, PlatePoly) {
    let plate = &spec.plates[p];
    let zero = arena.int(0);
    let rot = plate.rotation();
    let mut r = [[zero; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] =
                orientation_entry(arena, rot[i][j], &format!("R{}_{}{}", p + 1, i + 1, j + 1));
        }
    }
    let size = [0, 1].map(|axis| {
        param(
            arena,
            spec,
            Param::Size { plate: p, axis },
            structural_zeros,
        )
    });
    let offset = [0, 1, 2].map(|axis| {
        param(
            arena,
            spec,
            Param::Offset { plate: p, axis },
            structural_zeros,
        )
    });
    let rho = param(arena, spec, Param::Density { plate: p }, structural_zeros);
    let a = param(arena, spec, Param::Stiffness { plate: p }, structural_zeros);
    let damping = param(arena, spec, Param::Damping { plate: p }, structural_zeros);
    let basis = plate_basis(plate).map(std::sync::Arc::new);

    // r0(x) = R (d + (x1, x2, 0)) and n = R e3, as polynomials in (x1, x2).
    let one = arena.int(1);
    let local: PolyVec = [
        PlatePoly::constant(arena, offset[0]).add(arena, &PlatePoly::monomial(arena, one, 1, 0)),
        PlatePoly::constant(arena, offset[1]).add(arena, &PlatePoly::monomial(arena, one, 0, 1)),
        PlatePoly::constant(arena, offset[2]),
    ];
    let mut r0: PolyVec = Default::default();
    let mut normal: PolyVec = Default::default();
    for i in 0..3 {
        for j in 0..3 {
            let t = local[j].scale(arena, r[i][j]);
            r0[i] = r0[i].add(arena, &t);
        }
        normal[i] = PlatePoly::constant(arena, r[i][2]);
    }
    let arm = poly::cross(arena, &r0, &normal); // r0 x n
    let r0_sq = poly::dot(arena, &r0, &r0);
    let det = rot[0][0] * (rot[1][1] * rot[2][2] - rot[1][2] * rot[2][1])
        - rot[0][1] * (rot[1][0] * rot[2][2] - rot[1][2] * rot[2][0])
        + rot[0][2] * (rot[1][0] * rot[2][1] - rot[1][1] * rot[2][0]);
    let symbols = PlateSymbols {
        rotation: r,
        orientation_sign: if det < 0.0 { -1 } else { 1 },
        size,
        offset,
        density: rho,
        stiffness: a,
        damping,
        arm,
        basis,
    };
    (symbols, r0, r0_sq)
}

/// Adds a plate's `rho ∫ (|r0|^2 Id - r0 r0^T)` to `J` and `rho ∫ (r0 x n)(r0 x n)^T` to `C`.
fn add_frozen_inertia_and_coupling(
    arena: &mut Arena,
    sym: &PlateSymbols,
    r0: &PolyVec,
    r0_sq: &PlatePoly,
    frozen_inertia: &mut Mat3,
    coupling_gram: &mut Mat3,
) {
    let (l, rho, arm) = (sym.size, sym.density, &sym.arm);
    for i in 0..3 {
        for j in 0..3 {
            // J += rho ∫ (|r0|^2 delta_ij - r0_i r0_j)
            let minus = arena.int(-1);
            let mut integrand = r0[i].mul(arena, &r0[j]).scale(arena, minus);
            if i == j {
                integrand = integrand.add(arena, r0_sq);
            }
            let v = integrals::plate_polynomial(arena, &integrand, l);
            let v = arena.mul2(rho, v);
            frozen_inertia[i][j] = arena.add2(frozen_inertia[i][j], v);
            // C += rho ∫ (r0 x n)_i (r0 x n)_j
            let cc = arm[i].mul(arena, &arm[j]);
            let v = integrals::plate_polynomial(arena, &cc, l);
            let v = arena.mul2(rho, v);
            coupling_gram[i][j] = arena.add2(coupling_gram[i][j], v);
        }
    }
}

/// `d_k = 2 zeta_k sqrt(kappa_k mu_k) = 2 zeta_k mu_k a omega_hat_k` of mode `rank` of plate
/// `p`, with `omega_hat_k = sqrt(kappa_k / mu_k) / a` given; 0 for an undamped plate.
fn damping_coefficient(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    rank: usize,
    sym: &PlateSymbols,
    modal_mass: Id,
    omega_hat: Id,
) -> Id {
    let zeta = match &spec.plates[p].damping.profile {
        None => sym.damping,
        Some(profile) if profile[rank] == 0.0 => arena.int(0),
        Some(profile) => {
            let shape = arena.symbol(
                &format!("zeta_{}_{}", p + 1, rank + 1),
                SymbolKind::Literal(profile[rank]),
            );
            arena.mul2(sym.damping, shape)
        }
    };
    let two = arena.int(2);
    arena.mul(&[two, zeta, modal_mass, sym.stiffness, omega_hat])
}

/// `mu_k`, `kappa_k`, `b_k` and `d_k` of plate `p`'s modes, appended to `modes` until it holds
/// `mode_limit` entries.
fn plate_modes(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    sym: &PlateSymbols,
    mode_limit: usize,
    modes: &mut Vec<Mode>,
) {
    let (l, rho, a) = (sym.size, sym.density, sym.stiffness);
    // mu_k = rho l1 l2 / 4, the same for every mode of the plate (the Ritz modes are
    // normalised to the sines' norm).
    let area = arena.mul2(l[0], l[1]);
    let quarter = arena.rational(1, 4);
    let modal_mass = arena.mul(&[quarter, rho, area]);
    if let Some(basis) = &sym.basis {
        // kappa_k = rho a^2 lambda_k l1 l2 / 4 and b_k from the moments of phi_k, numbers of
        // the basis solved at generation time.
        for (rank, mode) in basis.modes.iter().enumerate() {
            if modes.len() >= mode_limit {
                break;
            }
            let name = |what: &str| format!("{what}_{}_{}", p + 1, rank + 1);
            let lambda = arena.symbol(&name("lambda"), SymbolKind::Literal(mode.stiffness_ratio));
            let a2 = arena.pow(a, 2);
            let modal_stiffness = arena.mul(&[modal_mass, a2, lambda]);
            // Moments that vanish by symmetry are exact zeros of the basis: keep them so.
            let mut number = |what: &str, v: f64| {
                if v == 0.0 {
                    arena.int(0)
                } else {
                    arena.symbol(&name(what), SymbolKind::Literal(v))
                }
            };
            let moments = [
                number("int", mode.integral),
                number("int_x1", mode.first_moment[0]),
                number("int_x2", mode.first_moment[1]),
            ];
            let coupling = [0, 1, 2].map(|i| {
                let v = integrals::plate_polynomial_moments(arena, &sym.arm[i], moments);
                arena.mul2(rho, v)
            });
            let omega_hat = arena.symbol(
                &name("omega"),
                SymbolKind::Literal(mode.stiffness_ratio.sqrt()),
            );
            let damping = damping_coefficient(arena, spec, p, rank, sym, modal_mass, omega_hat);
            modes.push(Mode {
                plate: p,
                numbers: None,
                rank,
                modal_mass,
                modal_stiffness,
                coupling,
                damping,
            });
        }
        return;
    }
    let pi = arena.pi();
    for (rank, (m, n)) in spec.plates[p].mode_numbers().enumerate() {
        if modes.len() >= mode_limit {
            break;
        }
        // beta_k = pi^2 (m^2 / l1^2 + n^2 / l2^2), kappa_k = rho a^2 beta_k^2 l1 l2 / 4.
        let pi2 = arena.pow(pi, 2);
        let t1 = arena.pow(l[0], -2);
        let t1 = arena.scale(crate::expr::q((m * m) as i64, 1), t1);
        let t2 = arena.pow(l[1], -2);
        let t2 = arena.scale(crate::expr::q((n * n) as i64, 1), t2);
        let sum = arena.add2(t1, t2);
        let beta = arena.mul2(pi2, sum);
        let beta2 = arena.pow(beta, 2);
        let a2 = arena.pow(a, 2);
        let modal_stiffness = arena.mul(&[modal_mass, a2, beta2]);
        let coupling = [0, 1, 2].map(|i| {
            let v = integrals::plate_polynomial_mode(arena, &sym.arm[i], l, (m, n));
            arena.mul2(rho, v)
        });
        // sqrt(kappa_k / mu_k) / a = beta_k
        let damping = damping_coefficient(arena, spec, p, rank, sym, modal_mass, beta);
        modes.push(Mode {
            plate: p,
            numbers: Some((m, n)),
            rank,
            modal_mass,
            modal_stiffness,
            coupling,
            damping,
        });
    }
}

/// The modes of a plate that is not simply supported all round, solved from its Ritz basis
/// for the spec's size and Poisson ratio; `None` for sine modes.
pub fn plate_basis(plate: &model_spec::Plate) -> Option<crate::ritz::PlateBasis> {
    (!plate.is_simply_supported()).then(|| {
        let nu = plate
            .poisson_ratio
            .expect("a validated spec has a Poisson ratio for edges other than SSSS");
        crate::ritz::plate_modes(plate.edges, nu, plate.size, plate.modes)
    })
}

/// The natural frequencies `omega_k` (rad/s) of a plate on a fixed body, in state order:
/// `a pi^2 (m^2 / l1^2 + n^2 / l2^2)` for sine modes, `a sqrt(lambda_k)` (ascending) for its
/// Ritz basis `basis` (from [`plate_basis`]).
pub fn frequencies(plate: &model_spec::Plate, basis: Option<&crate::ritz::PlateBasis>) -> Vec<f64> {
    let a = plate.stiffness;
    match basis {
        Some(basis) => basis
            .modes
            .iter()
            .map(|m| a * m.stiffness_ratio.sqrt())
            .collect(),
        None => {
            let pi2 = std::f64::consts::PI * std::f64::consts::PI;
            let [l1, l2] = plate.size;
            plate
                .mode_numbers()
                .map(|(m, n)| a * pi2 * ((m * m) as f64 / (l1 * l1) + (n * n) as f64 / (l2 * l2)))
                .collect()
        }
    }
}

/// [`frequencies`] of plate `p` of `spec`, its basis solved here.
pub fn fixed_body_frequencies(spec: &Spec, p: usize) -> Vec<f64> {
    let plate = &spec.plates[p];
    frequencies(plate, plate_basis(plate).as_ref())
}

/// Derives `J`, `C` and the per-mode constants of the first `mode_limit` modes, plate by plate.
pub fn derive_plates(
    arena: &mut Arena,
    spec: &Spec,
    structural_zeros: &mut Vec<Param>,
    mode_limit: usize,
) -> PlateDerivation {
    let zero = arena.int(0);
    let mut frozen_inertia = [[zero; 3]; 3];
    let mut coupling_gram = [[zero; 3]; 3];
    let mut modes = Vec::new();
    let mut plates = Vec::new();
    for p in 0..spec.plates.len() {
        let (sym, r0, r0_sq) = plate_geometry(arena, spec, p, structural_zeros);
        add_frozen_inertia_and_coupling(
            arena,
            &sym,
            &r0,
            &r0_sq,
            &mut frozen_inertia,
            &mut coupling_gram,
        );
        plate_modes(arena, spec, p, &sym, mode_limit, &mut modes);
        plates.push(sym);
    }
    PlateDerivation {
        frozen_inertia,
        coupling_gram,
        modes,
        plates,
    }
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
        // Plates: qddot_k = -(kappa_k q_k + d_k qdot_k) / mu_k - (b_k . wdot) / mu_k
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
    let plates = derive_plates(arena, spec, &mut structural_zeros, usize::MAX);
    let plate_frequencies = plates.frequencies(spec);
    let PlateDerivation {
        frozen_inertia,
        coupling_gram,
        modes,
        ..
    } = plates;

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
        plate_frequencies,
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
