//! The Kirchhoff plate: its geometry, frozen inertia `J_p` and complete coupling `C_p` in
//! closed form ([`poly`], [`integrals`]), its modes (exact sines when simply supported all
//! round, otherwise the Rayleigh–Ritz basis of [`ritz`]) and their `mu_k`, `kappa_k`, `d_k`
//! and `b_k`; for the table form, its modes as one [`TableGroup`] of closed forms in the mode
//! numbers (README, "The model").

// Index loops over 3x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

pub mod integrals;
pub mod poly;
pub mod ritz;

use super::{ClosedForms, Derivation, Mode, ModeColumns, TableGroup};
use crate::expr::{Arena, Id, SymbolKind};
use crate::mechanics::Mat3;
use crate::params::{Param, symbol};
use integrals::SymbolicMode;
use model_spec::Spec;
use poly::{PlatePoly, PolyVec};

/// Derives plate `p`: adds its `J_p` and `C_p` to `out` and its modes, until `out` holds
/// `mode_limit` of them.
pub(super) fn derive(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    structural_zeros: &mut Vec<Param>,
    mode_limit: usize,
    out: &mut Derivation,
) -> PlateSymbols {
    let (sym, r0, r0_sq) = plate_geometry(arena, spec, p, structural_zeros);
    add_frozen_inertia_and_coupling(
        arena,
        &sym,
        &r0,
        &r0_sq,
        &mut out.frozen_inertia,
        &mut out.coupling_gram,
    );
    plate_modes(arena, spec, p, &sym, mode_limit, &mut out.modes);
    sym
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
    pub basis: Option<std::sync::Arc<ritz::PlateBasis>>,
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
    let rot = plate.rotation();
    let r = super::frame(arena, &rot, p);
    let size = [0, 1].map(|axis| {
        symbol(
            arena,
            spec,
            Param::Size { plate: p, axis },
            structural_zeros,
        )
    });
    let offset = [0, 1, 2].map(|axis| {
        symbol(
            arena,
            spec,
            Param::Offset { plate: p, axis },
            structural_zeros,
        )
    });
    let rho = symbol(arena, spec, Param::Density { plate: p }, structural_zeros);
    let a = symbol(arena, spec, Param::Stiffness { plate: p }, structural_zeros);
    let damping = symbol(arena, spec, Param::Damping { plate: p }, structural_zeros);
    let basis = basis(plate).map(std::sync::Arc::new);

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
    let zeta = super::damping_ratio(arena, &spec.plates[p].damping, sym.damping, p, rank);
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
                appendage: p,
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
            appendage: p,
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
pub fn basis(plate: &model_spec::Plate) -> Option<ritz::PlateBasis> {
    (!plate.is_simply_supported()).then(|| {
        let nu = plate
            .poisson_ratio
            .expect("a validated spec has a Poisson ratio for edges other than SSSS");
        ritz::plate_modes(plate.edges, nu, plate.size, plate.modes)
    })
}

/// The natural frequencies `omega_k` (rad/s) of a plate on a fixed body, in state order:
/// `a pi^2 (m^2 / l1^2 + n^2 / l2^2)` for sine modes, `a sqrt(lambda_k)` (ascending) for its
/// Ritz basis `basis` (from [`basis`]).
pub fn frequencies(plate: &model_spec::Plate, basis: Option<&ritz::PlateBasis>) -> Vec<f64> {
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

/// The coupling integrand in the plate frame, `det(R) ((d + x) x e3)`, components 1 and 2.
fn plate_frame_arm(arena: &mut Arena, p: &PlateSymbols) -> [PlatePoly; 2] {
    let one = arena.int(1);
    let det = arena.int(p.orientation_sign);
    let minus_det = arena.int(-p.orientation_sign);
    let x2_d2 =
        PlatePoly::constant(arena, p.offset[1]).add(arena, &PlatePoly::monomial(arena, one, 0, 1));
    let x1_d1 =
        PlatePoly::constant(arena, p.offset[0]).add(arena, &PlatePoly::monomial(arena, one, 1, 0));
    [x2_d2.scale(arena, det), x1_d1.scale(arena, minus_det)]
}

/// The closed forms of a plate with symbolic mode numbers, and the per-mode data they read
/// (one row per mode of the plate): for a Ritz basis its numbers, for a damping profile its
/// ratios.
fn closed_forms(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    sym: &PlateSymbols,
    arm: &[PlatePoly; 2],
) -> (ClosedForms, Vec<Vec<f64>>) {
    let l = sym.size;
    let a2 = arena.pow(sym.stiffness, 2);
    let area = arena.mul2(l[0], l[1]);
    let quarter = arena.rational(1, 4);
    let modal_mass = arena.mul(&[quarter, sym.density, area]);
    let mut columns = ModeColumns::new(format!("{}", p + 1));
    let mut data =
        |arena: &mut Arena, name: &str, values: Vec<f64>| columns.column(arena, name, values);
    let (frequency_squared, coupling, omega_hat) = if let Some(basis) = &sym.basis {
        let column = |f: &dyn Fn(&ritz::RitzMode) -> f64| -> Vec<f64> {
            basis.modes.iter().map(f).collect()
        };
        let lambda = data(arena, "lambda", column(&|m| m.stiffness_ratio));
        let omega = data(arena, "omega", column(&|m| m.stiffness_ratio.sqrt()));
        let moments = [
            data(arena, "int", column(&|m| m.integral)),
            data(arena, "int_x1", column(&|m| m.first_moment[0])),
            data(arena, "int_x2", column(&|m| m.first_moment[1])),
        ];
        let coupling = [0, 1].map(|c| {
            let v = integrals::plate_polynomial_moments(arena, &arm[c], moments);
            arena.mul2(sym.density, v)
        });
        (arena.mul2(a2, lambda), coupling, omega)
    } else {
        let mode = [0, 1].map(|axis| SymbolicMode {
            number: arena.symbol(["m", "n"][axis], SymbolKind::ModeNumber(axis)),
            sign: arena.symbol(["(-1)^m", "(-1)^n"][axis], SymbolKind::ModeSign(axis)),
        });
        let pi = arena.pi();
        let pi2 = arena.pow(pi, 2);
        let t: Vec<Id> = (0..2)
            .map(|axis| {
                let m2 = arena.pow(mode[axis].number, 2);
                let inv = arena.pow(l[axis], -2);
                arena.mul2(m2, inv)
            })
            .collect();
        let sum = arena.add(&t);
        let beta = arena.mul2(pi2, sum);
        let beta2 = arena.pow(beta, 2);
        let coupling = [0, 1].map(|c| {
            let v = integrals::plate_polynomial_mode_symbolic(arena, &arm[c], l, mode);
            arena.mul2(sym.density, v)
        });
        (arena.mul2(a2, beta2), coupling, beta)
    };
    // d / mu = 2 zeta sqrt(kappa / mu) = 2 zeta a omega_hat
    let zeta = match &spec.plates[p].damping.profile {
        Some(profile) if !arena.is_zero(sym.damping) => {
            let shape = data(arena, "zeta", profile.clone());
            arena.mul2(sym.damping, shape)
        }
        _ => sym.damping,
    };
    let two = arena.int(2);
    let damping_rate = arena.mul(&[two, zeta, sym.stiffness, omega_hat]);
    let count = spec.plates[p].mode_count();
    let rows = columns.rows(count);
    (
        ClosedForms {
            frequency_squared,
            modal_mass,
            coupling: coupling.to_vec(),
            damping_rate,
        },
        rows,
    )
}

/// Plate `p`'s modes as one group of the table form. Which components couple in which rows
/// comes from the exact closed forms at each concrete `(m, n)`, so an absent component means
/// "exactly zero"; a Ritz plate is one row of all its modes, by frequency.
pub(super) fn table_group(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    sym: &PlateSymbols,
) -> TableGroup {
    let plate = &spec.plates[p];
    let grid = if sym.basis.is_some() {
        [1, plate.mode_count()]
    } else {
        [plate.modes[0] as usize, plate.modes[1] as usize]
    };
    let arm = plate_frame_arm(arena, sym);
    let mut nonzero = vec![Vec::new(), Vec::new()];
    if sym.basis.is_some() {
        // The moments of a Ritz mode are numbers: no coupling is an exact zero.
        for (c, arm_c) in arm.iter().enumerate() {
            nonzero[c] = vec![!arm_c.terms.is_empty(); plate.mode_count()];
        }
    } else {
        for (m, n) in plate.mode_numbers() {
            for (c, arm_c) in arm.iter().enumerate() {
                let v = integrals::plate_polynomial_mode(arena, arm_c, sym.size, (m, n));
                nonzero[c].push(!arena.is_zero(v));
            }
        }
    }
    // A Ritz mode couples unless its moments are all zero (the basis rounds negligible
    // moments to exact zeros).
    let moments_vanish = |k: usize| {
        sym.basis.as_ref().is_some_and(|basis| {
            let mode = &basis.modes[k];
            mode.integral == 0.0 && mode.first_moment.iter().all(|&v| v == 0.0)
        })
    };
    let coupled_modes = (0..nonzero[0].len())
        .filter(|&k| (nonzero[0][k] || nonzero[1][k]) && !moments_vanish(k))
        .count();
    let (forms, mode_data) = closed_forms(arena, spec, p, sym, &arm);
    let r = sym.rotation;
    TableGroup {
        appendage: p,
        tag: format!("{}", p + 1),
        data_name: format!("PLATE{}_MODE_DATA", p + 1),
        grid,
        directions: (0..2).map(|c| [r[0][c], r[1][c], r[2][c]]).collect(),
        nonzero,
        coupled_modes,
        forms,
        mode_data,
    }
}
