//! The expression engine: a hash-consed arena of nodes with exact rational coefficients.
//!
//! Every expression is an [`Id`] into one [`Arena`]; children are interned before their
//! parents, so equal subexpressions are the same `Id` and common-subexpression elimination
//! is free. Nodes are kept in a canonical form by the constructors [`Arena::add`],
//! [`Arena::mul`] and [`Arena::pow`], which apply the simplification rules of [`rules`]:
//! constants fold, like terms and like factors collect, zeros and ones drop. Products are
//! never distributed over sums, so shared sums stay shared.
//!
//! `pi` and irrational orientation entries are symbols with a known value ([`SymbolKind::Literal`]),
//! so coefficients stay exact rationals and powers of `pi` collect like any other factor.

pub mod diff;
pub mod eval;
pub mod print;
pub mod rules;

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};
use rules::Rule;
use std::collections::{BTreeMap, HashMap};

/// An exact rational number.
pub type Q = BigRational;

/// Builds the rational `num / den`.
pub fn q(num: i64, den: i64) -> Q {
    Q::new(BigInt::from(num), BigInt::from(den))
}

/// Converts a rational to the nearest `f64` (exact for small numerators and denominators).
pub fn q_to_f64(value: &Q) -> f64 {
    value.to_f64().unwrap_or(f64::NAN)
}

/// Index of an interned node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// Index of a symbol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Symbol(pub u32);

/// What a symbol stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum SymbolKind {
    /// A physical parameter of the spec, a field of the generated `Params`.
    Param(crate::params::Param),
    /// A number known only in floating point (`pi`, an irrational orientation entry).
    Literal(f64),
    /// A component of the state vector `X`.
    State(usize),
    /// A component of the control torque `f`.
    Torque(usize),
    /// An entry `(i, j)` of `inv(A)`, computed numerically by `Model::new`.
    InverseMass(usize, usize),
    /// A placeholder for an entry of `A`, used only to find which entries of its adjugate
    /// vanish structurally; it never reaches lowering.
    MassPattern,
    /// A sum over modal coordinates computed by a loop over the model's tables at every call
    /// (the table form, [`crate::modal`]); its index is its slot among the model's modal sums.
    ModalSum(usize),
    /// Entry `entry` (0: 11, 1: 12, 2: 22) of a table group's modal Gram matrix
    /// `G_g = sum_k beta_k beta_k^T / mu_k` (on the group's directions; a plate's frame),
    /// summed by a loop in `Model::new`.
    GroupGram { group: usize, entry: usize },
    /// The mode number `m` (axis 0) or `n` (axis 1) in a closed form that is a function of them.
    ModeNumber(usize),
    /// `(-1)^m` (axis 0) or `(-1)^n` (axis 1) in such a closed form.
    ModeSign(usize),
    /// Column `c` of a plate's per-mode data (numbers of a Ritz basis, or per-mode damping
    /// ratios), read by the table-filling loops where a closed form in `m, n` does not exist.
    ModeData(usize),
}

/// A symbol's name (as printed in reports) and meaning.
#[derive(Clone, Debug, PartialEq)]
pub struct SymbolInfo {
    /// Name in reports and in the emitted code's comments.
    pub name: String,
    /// What the symbol stands for.
    pub kind: SymbolKind,
}

/// One canonical node.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// An exact rational.
    Num(Q),
    /// A symbol.
    Sym(Symbol),
    /// A sum of at least two terms, none of them a sum, sorted by id, like terms collected.
    Add(Vec<Id>),
    /// A product of at least two factors, none of them a product, at most one number,
    /// distinct bases, sorted by id.
    Mul(Vec<Id>),
    /// An integer power other than 0 and 1 of a base that is neither a number, a power nor a product.
    Pow(Id, i32),
    /// The square root of a positive, state-independent expression (a beam's
    /// `sqrt(EI / m')`); never of a number.
    Sqrt(Id),
}

/// The arena of interned nodes and the symbol table.
#[derive(Default)]
pub struct Arena {
    nodes: Vec<Node>,
    /// Whether a node depends on the state or the torque (and so cannot be precomputed).
    runtime: Vec<bool>,
    index: HashMap<Node, Id>,
    symbols: Vec<SymbolInfo>,
    symbol_index: HashMap<String, Symbol>,
    /// How often each simplification rule fired (tests read it).
    pub rule_counts: BTreeMap<Rule, u64>,
}

impl Arena {
    /// An empty arena.
    pub fn new() -> Arena {
        Arena::default()
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// Number of interned nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Whether `id` depends on the state or the torque.
    pub fn is_runtime(&self, id: Id) -> bool {
        self.runtime[id.0 as usize]
    }

    /// The symbol table entry.
    pub fn symbol_info(&self, s: Symbol) -> &SymbolInfo {
        &self.symbols[s.0 as usize]
    }

    /// Interns a symbol (by name) and returns its expression.
    pub fn symbol(&mut self, name: &str, kind: SymbolKind) -> Id {
        let s = match self.symbol_index.get(name) {
            Some(&s) => s,
            None => {
                let s = Symbol(self.symbols.len() as u32);
                self.symbols.push(SymbolInfo {
                    name: name.to_string(),
                    kind,
                });
                self.symbol_index.insert(name.to_string(), s);
                s
            }
        };
        self.intern(Node::Sym(s))
    }

    /// The constant `pi`.
    pub fn pi(&mut self) -> Id {
        self.symbol("pi", SymbolKind::Literal(std::f64::consts::PI))
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let runtime = match &node {
            Node::Num(_) => false,
            Node::Sym(s) => matches!(
                self.symbols[s.0 as usize].kind,
                SymbolKind::State(_) | SymbolKind::Torque(_) | SymbolKind::ModalSum(_)
            ),
            Node::Add(xs) | Node::Mul(xs) => xs.iter().any(|&x| self.is_runtime(x)),
            Node::Pow(b, _) | Node::Sqrt(b) => self.is_runtime(*b),
        };
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.runtime.push(runtime);
        self.index.insert(node, id);
        id
    }

    fn fire(&mut self, rule: Rule) {
        *self.rule_counts.entry(rule).or_insert(0) += 1;
    }

    /// An exact rational constant.
    pub fn num(&mut self, value: Q) -> Id {
        self.intern(Node::Num(value))
    }

    /// The integer `n`.
    pub fn int(&mut self, n: i64) -> Id {
        self.num(Q::from_integer(BigInt::from(n)))
    }

    /// The rational `num / den`.
    pub fn rational(&mut self, num: i64, den: i64) -> Id {
        self.num(q(num, den))
    }

    /// The exact value of a constant node, if it is one.
    pub fn as_num(&self, id: Id) -> Option<&Q> {
        match self.node(id) {
            Node::Num(v) => Some(v),
            _ => None,
        }
    }

    /// Whether `id` is exactly zero.
    pub fn is_zero(&self, id: Id) -> bool {
        self.as_num(id).is_some_and(Zero::is_zero)
    }

    /// Splits a term into its rational coefficient and the rest (`1` for a pure number).
    pub fn split_coefficient(&mut self, id: Id) -> (Q, Id) {
        match self.node(id).clone() {
            Node::Num(v) => (v, self.int(1)),
            Node::Mul(fs) => match self.node(fs[0]).clone() {
                Node::Num(c) => {
                    let rest = fs[1..].to_vec();
                    let rest = if rest.len() == 1 {
                        rest[0]
                    } else {
                        self.intern(Node::Mul(rest))
                    };
                    (c, rest)
                }
                _ => (Q::one(), id),
            },
            _ => (Q::one(), id),
        }
    }

    fn split_power(&self, id: Id) -> (Id, i32) {
        match self.node(id) {
            Node::Pow(b, e) => (*b, *e),
            _ => (id, 1),
        }
    }

    /// The canonical sum of `terms`.
    pub fn add(&mut self, terms: &[Id]) -> Id {
        let mut constant = Q::zero();
        let mut collected: BTreeMap<Id, Q> = BTreeMap::new();
        let mut stack: Vec<Id> = terms.iter().rev().copied().collect();
        while let Some(t) = stack.pop() {
            match self.node(t).clone() {
                Node::Add(inner) => {
                    self.fire(Rule::FlattenSum);
                    stack.extend(inner.iter().rev());
                }
                Node::Num(v) => {
                    if !constant.is_zero() || !v.is_zero() {
                        self.fire(Rule::FoldConstants);
                    }
                    constant += v;
                }
                _ => {
                    let (c, rest) = self.split_coefficient(t);
                    match collected.get_mut(&rest) {
                        Some(sum) => {
                            self.fire(Rule::CollectLikeTerms);
                            *sum += c;
                        }
                        None => {
                            collected.insert(rest, c);
                        }
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(collected.len() + 1);
        for (rest, c) in collected {
            if c.is_zero() {
                self.fire(Rule::DropZeroTerms);
                continue;
            }
            if c.is_one() {
                out.push(rest);
            } else {
                let c = self.num(c);
                out.push(self.mul(&[c, rest]));
            }
        }
        if !constant.is_zero() {
            out.push(self.num(constant));
        }
        match out.len() {
            0 => self.int(0),
            1 => {
                if terms.len() > 1 {
                    self.fire(Rule::SingleTermSum);
                }
                out[0]
            }
            _ => {
                out.sort();
                self.intern(Node::Add(out))
            }
        }
    }

    /// The canonical product of `factors`.
    pub fn mul(&mut self, factors: &[Id]) -> Id {
        let mut coefficient = Q::one();
        let mut powers: BTreeMap<Id, i32> = BTreeMap::new();
        let mut stack: Vec<Id> = factors.iter().rev().copied().collect();
        while let Some(f) = stack.pop() {
            match self.node(f).clone() {
                Node::Mul(inner) => {
                    self.fire(Rule::FlattenProduct);
                    stack.extend(inner.iter().rev());
                }
                Node::Num(v) => {
                    if v.is_zero() {
                        self.fire(Rule::ZeroFactor);
                        return self.int(0);
                    }
                    if v.is_one() {
                        if factors.len() > 1 {
                            self.fire(Rule::DropUnitFactor);
                        }
                    } else if !coefficient.is_one() {
                        self.fire(Rule::FoldConstants);
                    }
                    coefficient *= v;
                }
                _ => {
                    let (base, e) = self.split_power(f);
                    match powers.get_mut(&base) {
                        Some(sum) => {
                            self.fire(Rule::CombinePowers);
                            *sum += e;
                        }
                        None => {
                            powers.insert(base, e);
                        }
                    }
                }
            }
        }
        let mut out = Vec::with_capacity(powers.len() + 1);
        for (base, e) in powers {
            if e == 0 {
                self.fire(Rule::TrivialExponent);
                continue;
            }
            out.push(self.pow(base, e));
        }
        out.sort();
        if out.is_empty() {
            return self.num(coefficient);
        }
        if coefficient.is_one() {
            if out.len() == 1 {
                return out[0];
            }
        } else if out.len() == 1 && matches!(self.node(out[0]), Node::Add(_)) {
            // A number times a sum: scale the terms, so that `x - (x + y)` collects to `-y`.
            self.fire(Rule::DistributeCoefficient);
            let terms = match self.node(out[0]).clone() {
                Node::Add(ts) => ts,
                _ => unreachable!(),
            };
            let scaled: Vec<Id> = terms
                .iter()
                .map(|&t| {
                    let c = self.num(coefficient.clone());
                    self.mul(&[c, t])
                })
                .collect();
            return self.add(&scaled);
        } else {
            let c = self.num(coefficient);
            out.insert(0, c);
        }
        self.intern(Node::Mul(out))
    }

    /// The canonical integer power `base^e`.
    pub fn pow(&mut self, base: Id, e: i32) -> Id {
        if e == 0 {
            self.fire(Rule::TrivialExponent);
            return self.int(1);
        }
        if e == 1 {
            return base;
        }
        match self.node(base).clone() {
            Node::Num(v) => {
                self.fire(Rule::FoldConstants);
                assert!(
                    !(v.is_zero() && e < 0),
                    "division by an exact zero in a closed form"
                );
                let magnitude = num_traits::pow(v, e.unsigned_abs() as usize);
                self.num(if e < 0 { magnitude.recip() } else { magnitude })
            }
            Node::Pow(b, e2) => {
                self.fire(Rule::PowerOfPower);
                self.pow(b, e * e2)
            }
            Node::Mul(fs) => {
                self.fire(Rule::PowerOfProduct);
                let parts: Vec<Id> = fs.iter().map(|&f| self.pow(f, e)).collect();
                self.mul(&parts)
            }
            _ => self.intern(Node::Pow(base, e)),
        }
    }

    /// `sqrt(x)` of a positive `x`; a number is folded when its root is exact.
    pub fn sqrt(&mut self, x: Id) -> Id {
        if let Node::Num(v) = self.node(x).clone() {
            let (n, d) = (v.numer().clone(), v.denom().clone());
            let (rn, rd) = (n.sqrt(), d.sqrt());
            if &rn * &rn == n && &rd * &rd == d {
                self.fire(Rule::FoldConstants);
                return self.num(Q::new(rn, rd));
            }
        }
        self.intern(Node::Sqrt(x))
    }

    /// `a + b`.
    pub fn add2(&mut self, a: Id, b: Id) -> Id {
        self.add(&[a, b])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        let m = self.int(-1);
        self.mul(&[m, a])
    }

    /// `a * b`.
    pub fn mul2(&mut self, a: Id, b: Id) -> Id {
        self.mul(&[a, b])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let r = self.pow(b, -1);
        self.mul(&[a, r])
    }

    /// `c * a` for a rational `c`.
    pub fn scale(&mut self, c: Q, a: Id) -> Id {
        let c = self.num(c);
        self.mul(&[c, a])
    }

    /// Whether the coefficient of a term is negative (used by printers and lowering).
    pub fn is_negative_term(&mut self, id: Id) -> bool {
        let (c, _) = self.split_coefficient(id);
        c.is_negative()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xy(a: &mut Arena) -> (Id, Id) {
        (
            a.symbol("x", SymbolKind::State(0)),
            a.symbol("y", SymbolKind::State(1)),
        )
    }

    #[test]
    fn hash_consing_shares_equal_expressions() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let s1 = a.add2(x, y);
        let s2 = a.add2(y, x);
        assert_eq!(s1, s2);
        let p1 = a.mul2(s1, x);
        let p2 = a.mul2(x, s2);
        assert_eq!(p1, p2);
    }

    #[test]
    fn products_are_not_distributed() {
        let mut a = Arena::new();
        let (x, y) = xy(&mut a);
        let s = a.add2(x, y);
        let p = a.mul2(s, x);
        assert!(matches!(a.node(p), Node::Mul(fs) if fs.contains(&s)));
    }

    #[test]
    fn runtime_flag_propagates() {
        let mut a = Arena::new();
        let (x, _) = xy(&mut a);
        let pi = a.pi();
        let c = a.mul2(pi, pi);
        assert!(!a.is_runtime(c));
        let t = a.mul2(c, x);
        assert!(a.is_runtime(t));
    }
}
