//! The simplification rules, as data: each rule has a name and a one-line statement.
//!
//! The rules are applied by the canonicalising constructors of the arena ([`super::Arena`]);
//! the arena counts how often each fired, which the tests (one per rule) check.

/// A simplification rule applied while building canonical nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Rule {
    /// `2 + 3 -> 5`, `2 * 3 -> 6`, `(1/2)^2 -> 1/4`: arithmetic on exact rationals.
    FoldConstants,
    /// `(a + b) + c -> a + b + c`.
    FlattenSum,
    /// `(a * b) * c -> a * b * c`.
    FlattenProduct,
    /// `2 a + 3 a -> 5 a`.
    CollectLikeTerms,
    /// `a - a -> 0`: a term whose collected coefficient is zero disappears.
    DropZeroTerms,
    /// `a * 1 -> a`.
    DropUnitFactor,
    /// `a * 0 -> 0`.
    ZeroFactor,
    /// `a^2 * a^-1 -> a`: powers of the same base add their exponents.
    CombinePowers,
    /// `a^0 -> 1` (and factors whose exponents cancel disappear).
    TrivialExponent,
    /// `(a^2)^3 -> a^6` (integer exponents only).
    PowerOfPower,
    /// `(2 a b)^2 -> 4 a^2 b^2` (integer exponents only).
    PowerOfProduct,
    /// A sum left with one term is that term.
    SingleTermSum,
    /// `-(a - b) -> b - a`, `2 (a + b) -> 2 a + 2 b`: a number times a single sum scales its
    /// terms (products with symbols are never distributed, so shared sums stay shared).
    DistributeCoefficient,
}

impl Rule {
    /// Every rule, in a fixed order.
    pub const ALL: [Rule; 13] = [
        Rule::FoldConstants,
        Rule::FlattenSum,
        Rule::FlattenProduct,
        Rule::CollectLikeTerms,
        Rule::DropZeroTerms,
        Rule::DropUnitFactor,
        Rule::ZeroFactor,
        Rule::CombinePowers,
        Rule::TrivialExponent,
        Rule::PowerOfPower,
        Rule::PowerOfProduct,
        Rule::SingleTermSum,
        Rule::DistributeCoefficient,
    ];
}

#[cfg(test)]
mod tests {
    use super::Rule;
    use crate::expr::{Arena, Node, SymbolKind, q};

    fn fired(arena: &Arena, rule: Rule) -> bool {
        arena.rule_counts.get(&rule).copied().unwrap_or(0) > 0
    }

    fn setup() -> (Arena, crate::expr::Id, crate::expr::Id) {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        a.rule_counts.clear();
        (a, x, y)
    }

    #[test]
    fn fold_constants() {
        let (mut a, _, _) = setup();
        let two = a.int(2);
        let three = a.int(3);
        let s = a.add2(two, three);
        assert_eq!(a.as_num(s), Some(&q(5, 1)));
        let p = a.mul2(two, three);
        assert_eq!(a.as_num(p), Some(&q(6, 1)));
        let half = a.rational(1, 2);
        let sq = a.pow(half, 2);
        assert_eq!(a.as_num(sq), Some(&q(1, 4)));
        assert!(fired(&a, Rule::FoldConstants));
    }

    #[test]
    fn flatten_sum() {
        let (mut a, x, y) = setup();
        let z = a.pi();
        let xy = a.add2(x, y);
        let s = a.add2(xy, z);
        assert!(matches!(a.node(s), Node::Add(ts) if ts.len() == 3));
        assert!(fired(&a, Rule::FlattenSum));
    }

    #[test]
    fn flatten_product() {
        let (mut a, x, y) = setup();
        let z = a.pi();
        let xy = a.mul2(x, y);
        let p = a.mul2(xy, z);
        assert!(matches!(a.node(p), Node::Mul(fs) if fs.len() == 3));
        assert!(fired(&a, Rule::FlattenProduct));
    }

    #[test]
    fn collect_like_terms() {
        let (mut a, x, _) = setup();
        let x2 = a.scale(q(2, 1), x);
        let x3 = a.scale(q(3, 1), x);
        let s = a.add2(x2, x3);
        let expected = a.scale(q(5, 1), x);
        assert_eq!(s, expected);
        assert!(fired(&a, Rule::CollectLikeTerms));
    }

    #[test]
    fn drop_zero_terms() {
        let (mut a, x, y) = setup();
        let s = a.add2(x, y);
        let d = a.sub(s, x);
        assert_eq!(d, y);
        assert!(fired(&a, Rule::DropZeroTerms));
        let z = a.sub(x, x);
        assert!(a.is_zero(z));
    }

    #[test]
    fn drop_unit_factor() {
        let (mut a, x, _) = setup();
        let one = a.int(1);
        assert_eq!(a.mul2(x, one), x);
        assert!(fired(&a, Rule::DropUnitFactor));
    }

    #[test]
    fn zero_factor() {
        let (mut a, x, y) = setup();
        let zero = a.int(0);
        let p = a.mul(&[x, zero, y]);
        assert!(a.is_zero(p));
        assert!(fired(&a, Rule::ZeroFactor));
    }

    #[test]
    fn combine_powers() {
        let (mut a, x, _) = setup();
        let x2 = a.pow(x, 2);
        let xinv = a.pow(x, -1);
        assert_eq!(a.mul2(x2, xinv), x);
        assert!(fired(&a, Rule::CombinePowers));
    }

    #[test]
    fn trivial_exponent() {
        let (mut a, x, y) = setup();
        let x0 = a.pow(x, 0);
        assert_eq!(a.as_num(x0), Some(&q(1, 1)));
        let xinv = a.pow(x, -1);
        let p = a.mul(&[x, y, xinv]);
        assert_eq!(p, y);
        assert!(fired(&a, Rule::TrivialExponent));
    }

    #[test]
    fn power_of_power() {
        let (mut a, x, _) = setup();
        let x2 = a.pow(x, 2);
        let x6 = a.pow(x2, 3);
        assert!(matches!(a.node(x6), Node::Pow(b, 6) if *b == x));
        assert!(fired(&a, Rule::PowerOfPower));
    }

    #[test]
    fn power_of_product() {
        let (mut a, x, y) = setup();
        let two = a.int(2);
        let p = a.mul(&[two, x, y]);
        let sq = a.pow(p, 2);
        let x2 = a.pow(x, 2);
        let y2 = a.pow(y, 2);
        let four = a.int(4);
        let expected = a.mul(&[four, x2, y2]);
        assert_eq!(sq, expected);
        assert!(fired(&a, Rule::PowerOfProduct));
    }

    #[test]
    fn single_term_sum() {
        let (mut a, x, y) = setup();
        let zero = a.int(0);
        let z = a.sub(y, y);
        let s = a.add(&[x, zero, z]);
        assert_eq!(s, x);
        assert!(fired(&a, Rule::SingleTermSum));
    }

    #[test]
    fn distribute_coefficient() {
        let (mut a, x, y) = setup();
        let s = a.add2(x, y);
        let d = a.sub(x, s);
        let ny = a.neg(y);
        assert_eq!(d, ny);
        assert!(fired(&a, Rule::DistributeCoefficient));
        // A symbol times a sum stays a product.
        let p = a.mul2(x, s);
        assert!(matches!(a.node(p), Node::Mul(_)));
    }

    #[test]
    fn every_rule_has_a_test() {
        // Keeps the table and the tests above in step: a new rule needs a new test.
        assert_eq!(Rule::ALL.len(), 13);
    }
}
