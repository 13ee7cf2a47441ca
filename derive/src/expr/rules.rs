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
    use crate::expr::{Arena, Id, Node, SymbolKind, q};

    /// One row of the rule table: `input(x, y)` built from scratch must fire `rule` and give
    /// the same (hash-consed) node as `expected(x, y)`.
    struct Case {
        rule: Rule,
        input: fn(&mut Arena, Id, Id) -> Id,
        expected: fn(&mut Arena, Id, Id) -> Id,
    }

    /// The rules as data: at least one row per rule.
    const CASES: &[Case] = &[
        Case {
            rule: Rule::FoldConstants,
            input: |a, _, _| {
                let (two, three) = (a.int(2), a.int(3));
                a.add2(two, three)
            },
            expected: |a, _, _| a.int(5),
        },
        Case {
            rule: Rule::FoldConstants,
            input: |a, _, _| {
                let (two, three) = (a.int(2), a.int(3));
                a.mul2(two, three)
            },
            expected: |a, _, _| a.int(6),
        },
        Case {
            rule: Rule::FoldConstants,
            input: |a, _, _| {
                let half = a.rational(1, 2);
                a.pow(half, 2)
            },
            expected: |a, _, _| a.rational(1, 4),
        },
        Case {
            rule: Rule::FlattenSum,
            input: |a, x, y| {
                let (xy, pi) = (a.add2(x, y), a.pi());
                a.add2(xy, pi)
            },
            expected: |a, x, y| {
                let pi = a.pi();
                a.add(&[x, y, pi])
            },
        },
        Case {
            rule: Rule::FlattenProduct,
            input: |a, x, y| {
                let (xy, pi) = (a.mul2(x, y), a.pi());
                a.mul2(xy, pi)
            },
            expected: |a, x, y| {
                let pi = a.pi();
                a.mul(&[x, y, pi])
            },
        },
        Case {
            rule: Rule::CollectLikeTerms,
            input: |a, x, _| {
                let (x2, x3) = (a.scale(q(2, 1), x), a.scale(q(3, 1), x));
                a.add2(x2, x3)
            },
            expected: |a, x, _| a.scale(q(5, 1), x),
        },
        Case {
            rule: Rule::DropZeroTerms,
            input: |a, x, y| {
                let s = a.add2(x, y);
                a.sub(s, x)
            },
            expected: |_, _, y| y,
        },
        Case {
            rule: Rule::DropZeroTerms,
            input: |a, x, _| a.sub(x, x),
            expected: |a, _, _| a.int(0),
        },
        Case {
            rule: Rule::DropUnitFactor,
            input: |a, x, _| {
                let one = a.int(1);
                a.mul2(x, one)
            },
            expected: |_, x, _| x,
        },
        Case {
            rule: Rule::ZeroFactor,
            input: |a, x, y| {
                let zero = a.int(0);
                a.mul(&[x, zero, y])
            },
            expected: |a, _, _| a.int(0),
        },
        Case {
            rule: Rule::CombinePowers,
            input: |a, x, _| {
                let (x2, xinv) = (a.pow(x, 2), a.pow(x, -1));
                a.mul2(x2, xinv)
            },
            expected: |_, x, _| x,
        },
        Case {
            rule: Rule::TrivialExponent,
            input: |a, x, _| a.pow(x, 0),
            expected: |a, _, _| a.int(1),
        },
        Case {
            rule: Rule::TrivialExponent,
            input: |a, x, y| {
                let xinv = a.pow(x, -1);
                a.mul(&[x, y, xinv])
            },
            expected: |_, _, y| y,
        },
        Case {
            rule: Rule::PowerOfPower,
            input: |a, x, _| {
                let x2 = a.pow(x, 2);
                a.pow(x2, 3)
            },
            expected: |a, x, _| a.pow(x, 6),
        },
        Case {
            rule: Rule::PowerOfProduct,
            input: |a, x, y| {
                let two = a.int(2);
                let p = a.mul(&[two, x, y]);
                a.pow(p, 2)
            },
            expected: |a, x, y| {
                let (four, x2, y2) = (a.int(4), a.pow(x, 2), a.pow(y, 2));
                a.mul(&[four, x2, y2])
            },
        },
        Case {
            rule: Rule::SingleTermSum,
            input: |a, x, y| {
                let zero = a.int(0);
                let z = a.sub(y, y);
                a.add(&[x, zero, z])
            },
            expected: |_, x, _| x,
        },
        Case {
            rule: Rule::DistributeCoefficient,
            input: |a, x, y| {
                let s = a.add2(x, y);
                a.sub(x, s)
            },
            expected: |a, _, y| a.neg(y),
        },
        Case {
            rule: Rule::DistributeCoefficient,
            input: |a, x, y| {
                let s = a.add2(x, y);
                a.scale(q(2, 1), s)
            },
            expected: |a, x, y| {
                let (x2, y2) = (a.scale(q(2, 1), x), a.scale(q(2, 1), y));
                a.add2(x2, y2)
            },
        },
    ];

    /// Every rule has a row, and every row's input fires its rule and simplifies to the
    /// expected node. The expected node is built first, in the same arena, and the rule
    /// counts are cleared before the input is built, so the count is the input's alone.
    #[test]
    fn every_rule_fires_on_its_rows() {
        for rule in Rule::ALL {
            assert!(
                CASES.iter().any(|c| c.rule == rule),
                "rule {rule:?} has no row in the table"
            );
        }
        for (i, case) in CASES.iter().enumerate() {
            let mut a = Arena::new();
            let x = a.symbol("x", SymbolKind::State(0));
            let y = a.symbol("y", SymbolKind::State(1));
            let expected = (case.expected)(&mut a, x, y);
            a.rule_counts.clear();
            let got = (case.input)(&mut a, x, y);
            let fired = a.rule_counts.get(&case.rule).copied().unwrap_or(0);
            assert!(fired > 0, "row {i}: {:?} did not fire", case.rule);
            assert_eq!(got, expected, "row {i} ({:?}): wrong result", case.rule);
        }
    }

    /// What the rules leave alone: a symbol times a shared sum stays a product (only numbers
    /// distribute), so the sum is computed once.
    #[test]
    fn symbols_do_not_distribute() {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        let s = a.add2(x, y);
        let p = a.mul2(x, s);
        assert!(matches!(a.node(p), Node::Mul(_)));
        assert!(!a.rule_counts.contains_key(&Rule::DistributeCoefficient));
    }
}
