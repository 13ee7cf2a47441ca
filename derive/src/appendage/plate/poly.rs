//! Polynomials in the plate coordinates `(x1, x2)` with symbolic coefficients: the integrands
//! of the plate integrals before they are integrated term by term.

use crate::expr::{Arena, Id};
use std::collections::BTreeMap;

/// `sum c_ab x1^a x2^b`, with exact symbolic coefficients; zero coefficients are not stored.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlatePoly {
    /// Coefficient of `x1^a x2^b`, keyed by `(a, b)`.
    pub terms: BTreeMap<(u32, u32), Id>,
}

impl PlatePoly {
    /// The zero polynomial.
    pub fn zero() -> PlatePoly {
        PlatePoly::default()
    }

    /// The constant `c`.
    pub fn constant(arena: &Arena, c: Id) -> PlatePoly {
        PlatePoly::monomial(arena, c, 0, 0)
    }

    /// `c x1^a x2^b`.
    pub fn monomial(arena: &Arena, c: Id, a: u32, b: u32) -> PlatePoly {
        let mut p = PlatePoly::zero();
        if !arena.is_zero(c) {
            p.terms.insert((a, b), c);
        }
        p
    }

    /// `self + other`.
    pub fn add(&self, arena: &mut Arena, other: &PlatePoly) -> PlatePoly {
        let mut out = self.clone();
        for (&k, &c) in &other.terms {
            let sum = match out.terms.get(&k) {
                Some(&prev) => arena.add2(prev, c),
                None => c,
            };
            if arena.is_zero(sum) {
                out.terms.remove(&k);
            } else {
                out.terms.insert(k, sum);
            }
        }
        out
    }

    /// `self - other`.
    pub fn sub(&self, arena: &mut Arena, other: &PlatePoly) -> PlatePoly {
        let minus = arena.int(-1);
        let neg = other.scale(arena, minus);
        self.add(arena, &neg)
    }

    /// `c * self`.
    pub fn scale(&self, arena: &mut Arena, c: Id) -> PlatePoly {
        let mut out = PlatePoly::zero();
        for (&k, &t) in &self.terms {
            let v = arena.mul2(c, t);
            if !arena.is_zero(v) {
                out.terms.insert(k, v);
            }
        }
        out
    }

    /// `self * other`, expanded.
    pub fn mul(&self, arena: &mut Arena, other: &PlatePoly) -> PlatePoly {
        let mut out = PlatePoly::zero();
        for (&(a1, b1), &c1) in &self.terms {
            for (&(a2, b2), &c2) in &other.terms {
                let c = arena.mul2(c1, c2);
                let term = PlatePoly::monomial(arena, c, a1 + a2, b1 + b2);
                out = out.add(arena, &term);
            }
        }
        out
    }
}

/// A vector of three plate polynomials (body components).
pub type PolyVec = [PlatePoly; 3];

/// Cross product of two polynomial vectors.
pub fn cross(arena: &mut Arena, u: &PolyVec, v: &PolyVec) -> PolyVec {
    let comp = |arena: &mut Arena, i: usize, j: usize| {
        let a = u[i].mul(arena, &v[j]);
        let b = u[j].mul(arena, &v[i]);
        a.sub(arena, &b)
    };
    [comp(arena, 1, 2), comp(arena, 2, 0), comp(arena, 0, 1)]
}

/// Dot product of two polynomial vectors.
pub fn dot(arena: &mut Arena, u: &PolyVec, v: &PolyVec) -> PlatePoly {
    let mut out = PlatePoly::zero();
    for i in 0..3 {
        let t = u[i].mul(arena, &v[i]);
        out = out.add(arena, &t);
    }
    out
}
