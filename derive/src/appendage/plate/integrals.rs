//! Closed-form integrals over a plate `[0, l1] x [0, l2]` of polynomial x sine products.
//!
//! Every plate constant of the model (README, "The model") (`mu_k`, `kappa_k`, `b_k`, `J`, `C`) is a sum of products
//! of the one-dimensional integrals below, which are exact expressions in `l`, `m` and `pi`.
//! There is no numeric quadrature here; the tests compare with quadrature.

use crate::appendage::plate::poly::PlatePoly;
use crate::expr::{Arena, Id};

/// `∫_0^l x^a dx = l^(a+1) / (a+1)`.
pub fn power(arena: &mut Arena, l: Id, a: u32) -> Id {
    let p = arena.pow(l, a as i32 + 1);
    arena.scale(crate::expr::q(1, a as i64 + 1), p)
}

/// `∫_0^l x^a sin(m pi x / l) dx`, by integrating by parts down to
/// `∫_0^l sin = l (1 - (-1)^m) / (m pi)` and `∫_0^l cos = 0`; e.g. `a = 1` gives
/// `(-1)^(m+1) l^2 / (m pi)`.
pub fn power_sine(arena: &mut Arena, l: Id, m: u32, a: u32) -> Id {
    sine_cosine(arena, l, m, a).0
}

/// `(∫ x^a sin(c x), ∫ x^a cos(c x))` over `[0, l]` with `c = m pi / l`.
fn sine_cosine(arena: &mut Arena, l: Id, m: u32, a: u32) -> (Id, Id) {
    let sign_m = if m.is_multiple_of(2) { 1 } else { -1 }; // cos(m pi) = (-1)^m
    // 1/c = l / (m pi)
    let pi = arena.pi();
    let m_pi = arena.scale(crate::expr::q(m as i64, 1), pi);
    let inv_c = arena.div(l, m_pi);
    if a == 0 {
        let s = arena.scale(crate::expr::q(1 - sign_m, 1), inv_c);
        return (s, arena.int(0));
    }
    let (s_prev, c_prev) = sine_cosine(arena, l, m, a - 1);
    // ∫ x^a sin = [-x^a cos(cx)/c]_0^l + (a/c) ∫ x^(a-1) cos
    let la = arena.pow(l, a as i32);
    let boundary = arena.mul(&[la, inv_c]);
    let boundary = arena.scale(crate::expr::q(-sign_m, 1), boundary);
    let a_c = arena.scale(crate::expr::q(a as i64, 1), inv_c);
    let from_cos = arena.mul2(a_c, c_prev);
    let s = arena.add2(boundary, from_cos);
    // ∫ x^a cos = [x^a sin(cx)/c]_0^l - (a/c) ∫ x^(a-1) sin, and sin(m pi) = 0
    let from_sin = arena.mul2(a_c, s_prev);
    let c = arena.neg(from_sin);
    (s, c)
}

/// A mode number left symbolic: `m` and `(-1)^m` as expressions, for closed forms that are
/// functions of the mode numbers (evaluated in loops by the table form's `Model::new`).
#[derive(Clone, Copy, Debug)]
pub struct SymbolicMode {
    /// `m`.
    pub number: Id,
    /// `(-1)^m`.
    pub sign: Id,
}

/// [`power_sine`] with a symbolic mode number: the same integration by parts, with
/// `cos(m pi) = (-1)^m` kept as a symbol.
pub fn power_sine_symbolic(arena: &mut Arena, l: Id, m: SymbolicMode, a: u32) -> Id {
    sine_cosine_symbolic(arena, l, m, a).0
}

fn sine_cosine_symbolic(arena: &mut Arena, l: Id, m: SymbolicMode, a: u32) -> (Id, Id) {
    let pi = arena.pi();
    let m_pi = arena.mul2(m.number, pi);
    let inv_c = arena.div(l, m_pi);
    let minus_sign = arena.neg(m.sign);
    if a == 0 {
        let one = arena.int(1);
        let one_minus = arena.add2(one, minus_sign);
        return (arena.mul2(one_minus, inv_c), arena.int(0));
    }
    let (s_prev, c_prev) = sine_cosine_symbolic(arena, l, m, a - 1);
    let la = arena.pow(l, a as i32);
    let boundary = arena.mul(&[minus_sign, la, inv_c]);
    let a_c = arena.scale(crate::expr::q(a as i64, 1), inv_c);
    let from_cos = arena.mul2(a_c, c_prev);
    let s = arena.add2(boundary, from_cos);
    let from_sin = arena.mul2(a_c, s_prev);
    (s, arena.neg(from_sin))
}

/// [`plate_polynomial_mode`] with symbolic mode numbers.
pub fn plate_polynomial_mode_symbolic(
    arena: &mut Arena,
    p: &PlatePoly,
    l: [Id; 2],
    mode: [SymbolicMode; 2],
) -> Id {
    let mut terms = Vec::with_capacity(p.terms.len());
    for (&(a, b), &c) in &p.terms {
        let ia = power_sine_symbolic(arena, l[0], mode[0], a);
        let ib = power_sine_symbolic(arena, l[1], mode[1], b);
        terms.push(arena.mul(&[c, ia, ib]));
    }
    arena.add(&terms)
}

/// `∫_0^l sin^2(m pi x / l) dx = l / 2`.
pub fn sine_squared(arena: &mut Arena, l: Id) -> Id {
    arena.scale(crate::expr::q(1, 2), l)
}

/// `∫∫ p(x1, x2) dA` over the plate.
pub fn plate_polynomial(arena: &mut Arena, p: &PlatePoly, l: [Id; 2]) -> Id {
    let mut terms = Vec::with_capacity(p.terms.len());
    for (&(a, b), &c) in &p.terms {
        let ia = power(arena, l[0], a);
        let ib = power(arena, l[1], b);
        terms.push(arena.mul(&[c, ia, ib]));
    }
    arena.add(&terms)
}

/// `∫∫ p(x1, x2) phi dA` for a polynomial of degree at most one, given the moments
/// `(∫ phi, ∫ x1 phi, ∫ x2 phi)` of a mode of a Ritz basis (numbers from
/// [`crate::appendage::plate::ritz`]).
pub fn plate_polynomial_moments(arena: &mut Arena, p: &PlatePoly, moments: [Id; 3]) -> Id {
    let mut terms = Vec::with_capacity(p.terms.len());
    for (&(a, b), &c) in &p.terms {
        let moment = match (a, b) {
            (0, 0) => moments[0],
            (1, 0) => moments[1],
            (0, 1) => moments[2],
            _ => unreachable!("the coupling arm r0 x n is linear in (x1, x2)"),
        };
        terms.push(arena.mul2(c, moment));
    }
    arena.add(&terms)
}

/// `∫∫ p(x1, x2) sin(m pi x1 / l1) sin(n pi x2 / l2) dA` over the plate.
pub fn plate_polynomial_mode(arena: &mut Arena, p: &PlatePoly, l: [Id; 2], mode: (u32, u32)) -> Id {
    let mut terms = Vec::with_capacity(p.terms.len());
    for (&(a, b), &c) in &p.terms {
        let ia = power_sine(arena, l[0], mode.0, a);
        let ib = power_sine(arena, l[1], mode.1, b);
        terms.push(arena.mul(&[c, ia, ib]));
    }
    arena.add(&terms)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::eval::Evaluation;
    use crate::expr::{SymbolKind, q};

    /// Composite Gauss–Legendre (5 points per panel) on [0, l], for checking only.
    fn quad(f: impl Fn(f64) -> f64, l: f64) -> f64 {
        let nodes = [
            (0.0, 128.0 / 225.0),
            (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
            (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
            (0.906_179_845_938_664, 0.236_926_885_056_189_1),
        ];
        let panels = 400;
        let h = l / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            let mid = (p as f64 + 0.5) * h;
            for (x, w) in nodes {
                sum += w * f(mid + 0.5 * h * x) * 0.5 * h;
            }
        }
        sum
    }

    fn value(arena: &Arena, id: Id, l: f64) -> f64 {
        Evaluation::new(arena, |s| match arena.symbol_info(s).kind {
            SymbolKind::Literal(v) => v,
            _ => l,
        })
        .value(id)
    }

    #[test]
    fn power_rule_matches_quadrature() {
        let mut a = Arena::new();
        let l = a.symbol("l", SymbolKind::Param(crate::params::Param::Gain));
        for k in 0..5 {
            let e = power(&mut a, l, k);
            let exact = quad(|x| x.powi(k as i32), 1.7);
            assert!((value(&a, e, 1.7) - exact).abs() < 1e-12 * exact.abs().max(1.0));
        }
    }

    #[test]
    fn sine_rules_match_quadrature() {
        let mut a = Arena::new();
        let l = a.symbol("l", SymbolKind::Param(crate::params::Param::Gain));
        let lv = 1.3;
        for m in 1..=7 {
            for k in 0..4 {
                let e = power_sine(&mut a, l, m, k);
                let c = m as f64 * std::f64::consts::PI / lv;
                let exact = quad(|x| x.powi(k as i32) * (c * x).sin(), lv);
                let got = value(&a, e, lv);
                assert!((got - exact).abs() < 1e-12, "m={m} a={k}: {got} vs {exact}");
            }
        }
        let e = sine_squared(&mut a, l);
        let exact = quad(|x| (3.0 * std::f64::consts::PI * x / lv).sin().powi(2), lv);
        assert!((value(&a, e, lv) - exact).abs() < 1e-12);
    }

    #[test]
    fn sine_rules_have_the_printed_closed_forms() {
        let mut a = Arena::new();
        let l = a.symbol("l", SymbolKind::Param(crate::params::Param::Gain));
        let pi = a.pi();
        // ∫ sin = l (1 - (-1)^m) / (m pi): 2 l / (3 pi) for m = 3, exactly zero for even m.
        let s3 = power_sine(&mut a, l, 3, 0);
        let lpi = a.div(l, pi);
        assert_eq!(s3, a.scale(q(2, 3), lpi));
        let s4 = power_sine(&mut a, l, 4, 0);
        assert!(a.is_zero(s4));
        // ∫ x sin = (-1)^(m+1) l^2 / (m pi).
        let x2 = power_sine(&mut a, l, 2, 1);
        let l2 = a.pow(l, 2);
        let l2pi = a.div(l2, pi);
        assert_eq!(x2, a.scale(q(-1, 2), l2pi));
    }
}
