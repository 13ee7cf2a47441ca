//! The cantilevered Euler–Bernoulli beam (a boom, mast or antenna) with an optional rigid tip
//! body: its exact modes and every constant of the model in closed form (README, "Beams").
//!
//! The beam runs from its root `r` along `e'_1` for a length `l` and bends in two planes,
//! deflection along `e'_c` (c = 2, 3) with stiffness `EI_c`. Each plane's modes are the exact
//! eigenfunctions of `EI phi'''' = m' omega^2 phi`, clamped at the root, loaded at the tip by
//! the tip body (mass `m_t`, rotary inertia `j_t`), normalised so that
//! `phi(s) = cosh(beta s) - cos(beta s) - sigma (sinh(beta s) - sin(beta s))`, `beta = lambda / l`.
//! The eigenvalues `lambda_k` depend only on `m = m_t / (m' l)` and `j = j_t / (m' l^3)`, so
//! both planes share them; they are found here, when the model is generated, by bisection on
//! the frequency equation to full precision.
//!
//! Every integral then has a closed form in `lambda`, `sigma` and the tip values, because the
//! mode satisfies its own differential equation (`phi = phi'''' / beta^4`, integrated by parts):
//! - `mu = ∫ m' phi^2 + m_t phi(l)^2 + j_t phi'(l)^2 = m' l + m_t phi(l)^2 / 4 + 3 j_t phi'(l)^2 / 4`
//!   (from the identity `4 beta^4 ∫ phi^2 = [s E + 3 phi phi''' - phi' phi'']_0^l`, `E` the
//!   conserved `beta^4 phi^2 - 2 phi' phi''' + phi''^2 = 4 beta^4`);
//! - `kappa = ∫ EI phi''^2 = omega^2 mu`, `omega^2 = lambda^4 EI / (m' l^4)`;
//! - the linear and angular momentum of the mode about the root, tip body included, are the
//!   root shear and moment over `omega^2`: `P = 2 sigma m' l / lambda`, `Q = 2 m' l^2 / lambda^2`,
//!   so `b = P (r x e'_c) + Q (e'_1 x e'_c)`;
//! - `J_b` and `C_b` are integrals of polynomials of degree 2 in `s`.

// Index loops over 3x3 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use super::{ClosedForms, Derivation, Mode, ModeColumns, TableGroup, add_outer, cross};
use crate::expr::{Arena, Id, SymbolKind};
use crate::mechanics::{Mat3, Vec3};
use crate::params::{Param, symbol};
use model_spec::{Beam, Spec};

/// The numbers of one mode shape, shared by both bending planes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamMode {
    /// `lambda = beta l`, a root of the frequency equation.
    pub lambda: f64,
    /// `sigma`, the coefficient of `sinh - sin`.
    pub sigma: f64,
    /// `phi(l)`, the tip deflection.
    pub tip_deflection: f64,
    /// `l phi'(l)`, the tip slope times the length (`d phi / d xi` at `xi = s / l = 1`).
    pub tip_slope: f64,
}

/// `e^(-lambda)` times the frequency equation of a clamped beam with tip mass ratio `m` and
/// tip inertia ratio `j`, halved: `1 + cos cosh = 0` without a tip body. Written so that no
/// term cancels for large `lambda` (every term is of order `e^(-lambda)` times a polynomial).
pub fn frequency_function(lambda: f64, m: f64, j: f64) -> f64 {
    let e = (-lambda).exp();
    let (s, c) = lambda.sin_cos();
    // cosh and sinh times e^(-lambda).
    let ch = 0.5 * (1.0 + e * e);
    let sh = 0.5 * (1.0 - e * e);
    let l = lambda;
    e + ch * c + l * m * (sh * c - ch * s) - l.powi(3) * j * (sh * c + ch * s)
        + l.powi(4) * m * j * (e - ch * c)
}

/// The first `count` modes of a clamped beam with tip ratios `m = m_t / (m' l)` and
/// `j = j_t / (m' l^3)`: the roots by a scan in steps of 0.01 and bisection to the last bit,
/// then `sigma` and the tip values from the shear condition at the tip.
pub fn modes(m: f64, j: f64, count: usize) -> Vec<BeamMode> {
    let mut out = Vec::with_capacity(count);
    let step = 0.01;
    let mut a = 1e-6;
    let mut fa = frequency_function(a, m, j);
    while out.len() < count {
        let b = a + step;
        let fb = frequency_function(b, m, j);
        if fa == 0.0 || fa.signum() != fb.signum() {
            let lambda = if fa == 0.0 { a } else { bisect(a, b, fa, m, j) };
            out.push(shape(lambda, m));
        }
        a = b;
        fa = fb;
    }
    out
}

fn bisect(mut a: f64, mut b: f64, mut fa: f64, m: f64, j: f64) -> f64 {
    loop {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            return mid;
        }
        let fm = frequency_function(mid, m, j);
        if fm == 0.0 {
            return mid;
        }
        if fm.signum() == fa.signum() {
            a = mid;
            fa = fm;
        } else {
            b = mid;
        }
    }
}

/// `sigma`, `phi(l)` and `l phi'(l)` at the root `lambda`, from the tip's shear condition
/// `EI phi''' = -omega^2 m_t phi`, whose denominator never vanishes. With
/// `rho = (1 - sigma) e^lambda` computed without cancellation, `cosh x - sigma sinh x` becomes
/// `(rho e^(x - lambda) + (2 - rho e^(-lambda)) e^(-x)) / 2`.
fn shape(lambda: f64, m: f64) -> BeamMode {
    let e = (-lambda).exp();
    let (s, c) = lambda.sin_cos();
    let lm = lambda * m;
    let rho = (e + c + s + lm * (c - s - e))
        / (0.5 * (1.0 + e * e) + c * e + lm * (0.5 * (1.0 - e * e) - s * e));
    let sigma = 1.0 - rho * e;
    let tail = (2.0 - rho * e) * e;
    BeamMode {
        lambda,
        sigma,
        tip_deflection: 0.5 * (rho + tail) - c + sigma * s,
        tip_slope: lambda * (0.5 * (rho - tail) + s + sigma * c),
    }
}

/// The modes of `beam` (as many as its larger plane retains).
pub fn beam_modes(beam: &Beam) -> Vec<BeamMode> {
    let (mpl, l) = (beam.mass_per_length, beam.length);
    let m = beam.tip_mass / (mpl * l);
    let j = beam.tip_inertia / (mpl * l * l * l);
    modes(m, j, beam.modes.iter().copied().max().unwrap_or(0) as usize)
}

/// The natural frequencies `omega = lambda^2 sqrt(EI_c / (m' l^4))` of a beam on a fixed
/// body, in its state order (plane `e'_2`, then `e'_3`).
pub fn fixed_body_frequencies(beam: &Beam) -> Vec<f64> {
    frequencies_of(beam, &beam_modes(beam))
}

fn frequencies_of(beam: &Beam, modes: &[BeamMode]) -> Vec<f64> {
    let l2 = beam.length * beam.length;
    beam.mode_planes()
        .map(|(c, k)| {
            let lambda = modes[k as usize - 1].lambda;
            lambda * lambda * (beam.bending_stiffness[c] / beam.mass_per_length).sqrt() / l2
        })
        .collect()
}

/// The symbols of one beam.
#[derive(Clone, Debug)]
pub struct BeamSymbols {
    /// The beam's index among the beams.
    pub beam: usize,
    /// Its appendage number (state order).
    pub appendage: usize,
    /// The spec's beam (for frequencies and labels).
    pub spec: Beam,
    /// `R_b`, columns the beam axes in body coordinates.
    pub rotation: Mat3,
    /// The root `r` (0 where a structural zero).
    pub root: Vec3,
    /// `l`.
    pub length: Id,
    /// `m'`.
    pub mass_per_length: Id,
    /// `EI_2`, `EI_3`.
    pub bending_stiffness: [Id; 2],
    /// `m_t`, `j_t`, `j_1` (0 where structural zeros).
    pub tip: [Id; 3],
    /// The damping scale.
    pub damping: Id,
    /// The mode shapes, shared by both planes.
    pub modes: Vec<BeamMode>,
}

impl BeamSymbols {
    /// Its fixed-body frequencies in state order.
    pub fn frequencies(&self) -> Vec<f64> {
        frequencies_of(&self.spec, &self.modes)
    }

    /// `e'_{c+2}` (c = 0, 1) and `e'_1`.
    fn axis(&self, j: usize) -> Vec3 {
        [0, 1, 2].map(|i| self.rotation[i][j])
    }

    /// The directions of plane `c`'s couplings: `r x e'_c` and `e'_1 x e'_c`, the rotation axis
    /// of the beam's sections when they deflect along `e'_c`.
    fn directions(&self, arena: &mut Arena, c: usize) -> [Vec3; 2] {
        let ec = self.axis(c + 1);
        let e1 = self.axis(0);
        [cross(arena, &self.root, &ec), cross(arena, &e1, &ec)]
    }

    /// The per-mode literals of mode `k` (0-based): `lambda`, `sigma`, `phi(l)`, `l phi'(l)`.
    fn mode_literals(&self, arena: &mut Arena, k: usize) -> [Id; 4] {
        let md = self.modes[k];
        let a = self.appendage + 1;
        let name = |what: &str| format!("{what}_{a}_{}", k + 1);
        [
            ("lambda", md.lambda),
            ("sigma", md.sigma),
            ("phil", md.tip_deflection),
            ("dphil", md.tip_slope),
        ]
        .map(|(what, v)| arena.symbol(&name(what), SymbolKind::Literal(v)))
    }

    /// The closed forms of a mode of plane `c` in its numbers `[lambda, sigma, phi(l), l phi'(l)]`
    /// and the damping ratio `zeta`: `(omega^2, mu, [P, Q], d / mu)`.
    fn closed_forms(&self, arena: &mut Arena, c: usize, numbers: [Id; 4], zeta: Id) -> ClosedForms {
        let [lambda, sigma, phil, dphil] = numbers;
        let (l, mpl, ei) = (self.length, self.mass_per_length, self.bending_stiffness[c]);
        let [mt, jt, _] = self.tip;
        // mu = m' l + m_t phi(l)^2 / 4 + 3 j_t (l phi'(l))^2 / (4 l^2)
        let mpl_l = arena.mul2(mpl, l);
        let quarter = arena.rational(1, 4);
        let phil2 = arena.pow(phil, 2);
        let tip_m = arena.mul(&[quarter, mt, phil2]);
        let three_quarters = arena.rational(3, 4);
        let dphil2 = arena.pow(dphil, 2);
        let inv_l2 = arena.pow(l, -2);
        let tip_j = arena.mul(&[three_quarters, jt, dphil2, inv_l2]);
        let modal_mass = arena.add(&[mpl_l, tip_m, tip_j]);
        // omega^2 = lambda^4 EI / (m' l^4)
        let lambda4 = arena.pow(lambda, 4);
        let inv_mpl = arena.pow(mpl, -1);
        let inv_l4 = arena.pow(l, -4);
        let frequency_squared = arena.mul(&[lambda4, ei, inv_mpl, inv_l4]);
        // P = 2 sigma m' l / lambda, Q = 2 m' l^2 / lambda^2
        let two = arena.int(2);
        let inv_lambda = arena.pow(lambda, -1);
        let p = arena.mul(&[two, sigma, mpl, l, inv_lambda]);
        let l2 = arena.pow(l, 2);
        let inv_lambda2 = arena.pow(lambda, -2);
        let q = arena.mul(&[two, mpl, l2, inv_lambda2]);
        // d / mu = 2 zeta omega, omega = lambda^2 sqrt(EI / m') / l^2
        let damping_rate = if arena.is_zero(zeta) {
            arena.int(0)
        } else {
            let ratio = arena.mul2(ei, inv_mpl);
            let wave = arena.sqrt(ratio);
            let lambda2 = arena.pow(lambda, 2);
            arena.mul(&[two, zeta, lambda2, wave, inv_l2])
        };
        ClosedForms {
            frequency_squared,
            modal_mass,
            coupling: vec![p, q],
            damping_rate,
        }
    }
}

/// The symbols of beam `b`.
fn symbols(arena: &mut Arena, spec: &Spec, b: usize, zeros: &mut Vec<Param>) -> BeamSymbols {
    let beam = &spec.beams[b];
    let appendage = spec.beam_number(b);
    let rotation = super::frame(arena, &beam.rotation(), appendage);
    let mut sym = |p: Param| symbol(arena, spec, p, zeros);
    BeamSymbols {
        beam: b,
        appendage,
        spec: beam.clone(),
        rotation,
        root: [0, 1, 2].map(|axis| sym(Param::BeamRoot { beam: b, axis })),
        length: sym(Param::BeamLength { beam: b }),
        mass_per_length: sym(Param::BeamMass { beam: b }),
        bending_stiffness: [0, 1].map(|plane| sym(Param::BeamStiffness { beam: b, plane })),
        tip: [
            sym(Param::TipMass { beam: b }),
            sym(Param::TipInertia { beam: b }),
            sym(Param::TipAxialInertia { beam: b }),
        ],
        damping: sym(Param::BeamDamping { beam: b }),
        modes: beam_modes(beam),
    }
}

/// Derives beam `b`: adds its `J_b` and `C_b` to `out` and its modes, until `out` holds
/// `mode_limit` of them.
pub(super) fn derive(
    arena: &mut Arena,
    spec: &Spec,
    b: usize,
    zeros: &mut Vec<Param>,
    mode_limit: usize,
    out: &mut Derivation,
) -> BeamSymbols {
    let sym = symbols(arena, spec, b, zeros);
    add_frozen_inertia(arena, &sym, &mut out.frozen_inertia);
    add_complete_coupling(arena, &sym, &mut out.coupling_gram);
    let beam = &spec.beams[b];
    for (rank, (c, k)) in beam.mode_planes().enumerate() {
        if out.modes.len() >= mode_limit {
            break;
        }
        let numbers = sym.mode_literals(arena, k as usize - 1);
        let zeta = super::damping_ratio(arena, &beam.damping, sym.damping, sym.appendage, rank);
        let cf = sym.closed_forms(arena, c, numbers, zeta);
        let [u, a] = sym.directions(arena, c);
        let coupling = [0, 1, 2].map(|i| {
            let pu = arena.mul2(cf.coupling[0], u[i]);
            let qa = arena.mul2(cf.coupling[1], a[i]);
            arena.add2(pu, qa)
        });
        let modal_stiffness = arena.mul2(cf.frequency_squared, cf.modal_mass);
        let damping = arena.mul2(cf.damping_rate, cf.modal_mass);
        out.modes.push(Mode {
            appendage: sym.appendage,
            numbers: None,
            rank,
            modal_mass: cf.modal_mass,
            modal_stiffness,
            coupling,
            damping,
        });
    }
    sym
}

/// The moments `∫ m' s^n ds` (n = 0, 1, 2) of the distributed mass along the beam:
/// `m' l`, `m' l^2 / 2`, `m' l^3 / 3`.
fn mass_moments(arena: &mut Arena, l: Id, mpl: Id) -> [Id; 3] {
    let l2 = arena.pow(l, 2);
    let l3 = arena.pow(l, 3);
    let third = arena.rational(1, 3);
    let half = arena.rational(1, 2);
    [
        arena.mul2(mpl, l),
        arena.mul(&[half, mpl, l2]),
        arena.mul(&[third, mpl, l3]),
    ]
}

/// `J += ∫ m' (|r0|^2 Id - r0 r0^T) ds + m_t (|r_t|^2 Id - r_t r_t^T)
/// + j_t (e'_2 e'_2^T + e'_3 e'_3^T) + j_1 e'_1 e'_1^T`, `r0 = r + s e'_1`, `r_t = r + l e'_1`.
fn add_frozen_inertia(arena: &mut Arena, sym: &BeamSymbols, j: &mut Mat3) {
    let (r, l, mpl) = (sym.root, sym.length, sym.mass_per_length);
    let [mt, jt, j1] = sym.tip;
    let e1 = sym.axis(0);
    let zero = arena.int(0);
    // Second moments of the distributed mass about O: ∫ m' r0 r0^T ds and its trace.
    let [m0, m1, m2] = mass_moments(arena, l, mpl);
    let mut second = [[zero; 3]; 3];
    add_outer(arena, &mut second, m0, &r, &r, false);
    add_outer(arena, &mut second, m1, &r, &e1, true);
    add_outer(arena, &mut second, m2, &e1, &e1, false);
    // The tip body's mass at r_t = r + l e'_1.
    let le1 = e1.map(|x| arena.mul2(l, x));
    let rt: Vec3 = [0, 1, 2].map(|i| arena.add2(r[i], le1[i]));
    add_outer(arena, &mut second, mt, &rt, &rt, false);
    let trace = arena.add(&[second[0][0], second[1][1], second[2][2]]);
    for a in 0..3 {
        for b in 0..3 {
            let minus = arena.neg(second[a][b]);
            let t = if a == b {
                arena.add2(trace, minus)
            } else {
                minus
            };
            j[a][b] = arena.add2(j[a][b], t);
        }
    }
    // The tip body's own rotary inertia.
    for axis in 1..3 {
        let e = sym.axis(axis);
        add_outer(arena, j, jt, &e, &e, false);
    }
    add_outer(arena, j, j1, &e1, &e1, false);
}

/// `C += sum_c [∫ m' (r0 x e'_c)(r0 x e'_c)^T ds + m_t (r_t x e'_c)(r_t x e'_c)^T + j_t a_c a_c^T]`
/// with `r0 x e'_c = u_c + s a_c`, `u_c = r x e'_c`, `a_c = e'_1 x e'_c`: both planes, whatever
/// they retain (it is the complete coupling).
fn add_complete_coupling(arena: &mut Arena, sym: &BeamSymbols, cg: &mut Mat3) {
    let (l, mpl) = (sym.length, sym.mass_per_length);
    let [mt, jt, _] = sym.tip;
    let [m0, m1, m2] = mass_moments(arena, l, mpl);
    for c in 0..2 {
        let [u, a] = sym.directions(arena, c);
        add_outer(arena, cg, m0, &u, &u, false);
        add_outer(arena, cg, m1, &u, &a, true);
        add_outer(arena, cg, m2, &a, &a, false);
        let la = a.map(|x| arena.mul2(l, x));
        let tip: Vec3 = [0, 1, 2].map(|i| arena.add2(u[i], la[i]));
        add_outer(arena, cg, mt, &tip, &tip, false);
        add_outer(arena, cg, jt, &a, &a, false);
    }
}

/// Beam `b`'s planes with retained modes as groups of the table form: one row of the plane's
/// modes, coupling on `r x e'_c` (coefficient `P`) and `e'_1 x e'_c` (coefficient `Q`), the
/// mode numbers as data columns `lambda, sigma, phi(l), l phi'(l)` (then the damping profile).
pub(super) fn table_groups(
    arena: &mut Arena,
    spec: &Spec,
    b: usize,
    sym: &BeamSymbols,
) -> Vec<TableGroup> {
    let beam = &spec.beams[b];
    let a = sym.appendage;
    let mut out = Vec::new();
    let mut first_rank = 0;
    for c in 0..2 {
        let count = beam.modes[c] as usize;
        if count == 0 {
            continue;
        }
        let tag = format!("{}e{}", a + 1, c + 2);
        let mut columns = ModeColumns::new(tag.clone());
        let mut data =
            |arena: &mut Arena, name: &str, values: Vec<f64>| columns.column(arena, name, values);
        let modes = &sym.modes[..count];
        let numbers = [
            data(arena, "lambda", modes.iter().map(|m| m.lambda).collect()),
            data(arena, "sigma", modes.iter().map(|m| m.sigma).collect()),
            data(
                arena,
                "phil",
                modes.iter().map(|m| m.tip_deflection).collect(),
            ),
            data(arena, "dphil", modes.iter().map(|m| m.tip_slope).collect()),
        ];
        let zeta = match &beam.damping.profile {
            Some(profile) if !arena.is_zero(sym.damping) => {
                let shape = data(arena, "zeta", profile[first_rank..][..count].to_vec());
                arena.mul2(sym.damping, shape)
            }
            _ => sym.damping,
        };
        let forms = sym.closed_forms(arena, c, numbers, zeta);
        let directions = sym.directions(arena, c);
        let arm = directions[0].iter().any(|&x| !arena.is_zero(x));
        let mode_data = columns.rows(count);
        out.push(TableGroup {
            appendage: a,
            tag: tag.clone(),
            data_name: format!("BEAM{}_E{}_MODE_DATA", a + 1, c + 2),
            grid: [1, count],
            directions: directions.to_vec(),
            nonzero: vec![vec![arm; count], vec![true; count]],
            coupled_modes: count,
            forms,
            mode_data,
        });
        first_rank += count;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_free_roots_and_tip_values() {
        let modes = modes(0.0, 0.0, 40);
        let known = [
            1.875_104_068_711_961,
            4.694_091_132_974_175,
            7.854_757_438_237_613,
        ];
        for (m, k) in modes.iter().zip(known) {
            assert!((m.lambda - k).abs() < 1e-13, "{} vs {k}", m.lambda);
        }
        for (i, m) in modes.iter().enumerate() {
            // 1 + cos cosh = 0 and, with this normalisation, |phi(l)| = 2 (alternating).
            assert!((m.tip_deflection.abs() - 2.0).abs() < 1e-9, "{i}: {m:?}");
            assert!((m.sigma - 1.0).abs() < 0.4, "{m:?}");
        }
        // Asymptotically lambda_k = (k - 1/2) pi.
        let last = modes[39].lambda;
        assert!((last - 39.5 * std::f64::consts::PI).abs() < 1e-9);
    }

    /// Closed forms against quadrature of the mode shape (a direct, cancellation-prone
    /// evaluation is fine at small lambda).
    #[test]
    fn closed_forms_match_quadrature_with_a_tip_body() {
        let (m, j) = (0.7, 0.05);
        for md in modes(m, j, 4) {
            let (lam, sig) = (md.lambda, md.sigma);
            let phi = |x: f64| x.cosh() - x.cos() - sig * (x.sinh() - x.sin());
            let dphi = |x: f64| x.sinh() + x.sin() - sig * (x.cosh() - x.cos());
            let ddphi = |x: f64| x.cosh() + x.cos() - sig * (x.sinh() + x.sin());
            assert!((phi(lam) - md.tip_deflection).abs() < 1e-9);
            assert!((lam * dphi(lam) - md.tip_slope).abs() < 1e-9);
            // Simpson on xi in [0, 1], l = m' = EI = 1: mu, the moments and kappa.
            let n = 20_000;
            let (mut sq, mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0, 0.0);
            for i in 0..=n {
                let xi = i as f64 / n as f64;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let w = w / (3.0 * n as f64);
                let p = phi(lam * xi);
                sq += w * p * p;
                s0 += w * p;
                s1 += w * xi * p;
                s2 += w * (lam * lam * ddphi(lam * xi)).powi(2);
            }
            let (tip, slope) = (md.tip_deflection, md.tip_slope);
            let mu = sq + m * tip * tip + j * slope * slope;
            let mu_closed = 1.0 + m * tip * tip / 4.0 + 0.75 * j * slope * slope;
            assert!((mu - mu_closed).abs() < 1e-8 * mu, "{mu} {mu_closed}");
            let p = s0 + m * tip;
            assert!((p - 2.0 * sig / lam).abs() < 1e-8, "P {p}");
            let q = s1 + m * tip + j * slope;
            assert!((q - 2.0 / (lam * lam)).abs() < 1e-8, "Q {q}");
            assert!((s2 - lam.powi(4) * mu).abs() < 1e-7 * s2, "kappa {s2}");
        }
    }
}
