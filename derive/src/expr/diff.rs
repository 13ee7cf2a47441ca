//! Symbolic differentiation over the arena: `d(expr)/d(symbol)`.
//!
//! The rules are the textbook ones on the canonical nodes — a number or another symbol gives
//! 0, the symbol itself 1, a sum the sum of the derivatives, a product the product rule over
//! its factors, an integer power `e b^(e-1) b'` — and every result is rebuilt with the arena's
//! canonical constructors, so derivatives are simplified, hash-consed and shared like any other
//! expression (an exactly zero derivative is the node `0`, which is how Jacobians find their
//! structural zeros). Each derivative is memoised per node, so a DAG is traversed once per
//! symbol however often its subexpressions are shared. Nodes that do not depend on the state
//! or the torque (`!is_runtime`) are constants for every state or torque symbol and are not
//! traversed.

use super::{Arena, Id, Node, Q, Symbol, SymbolKind};
use num_bigint::BigInt;
use std::collections::HashMap;

/// Derivatives with respect to one symbol, memoised.
pub struct Differentiator {
    var: Symbol,
    /// Whether `var` is a state or torque symbol: then non-runtime nodes are constants.
    runtime_var: bool,
    memo: HashMap<Id, Id>,
}

impl Differentiator {
    /// Prepares to differentiate with respect to the symbol node `var`.
    ///
    /// # Panics
    /// If `var` is not a symbol.
    pub fn new(arena: &Arena, var: Id) -> Differentiator {
        let Node::Sym(s) = *arena.node(var) else {
            panic!("can only differentiate with respect to a symbol");
        };
        let runtime_var = matches!(
            arena.symbol_info(s).kind,
            SymbolKind::State(_) | SymbolKind::Torque(_) | SymbolKind::ModalSum(_)
        );
        Differentiator {
            var: s,
            runtime_var,
            memo: HashMap::new(),
        }
    }

    /// `d(id)/d(var)`, canonical.
    pub fn derivative(&mut self, arena: &mut Arena, id: Id) -> Id {
        if let Some(&d) = self.memo.get(&id) {
            return d;
        }
        let d = if self.runtime_var && !arena.is_runtime(id) {
            arena.int(0)
        } else {
            match arena.node(id).clone() {
                Node::Num(_) => arena.int(0),
                Node::Sym(s) => arena.int(i64::from(s == self.var)),
                Node::Add(terms) => {
                    let parts: Vec<Id> = terms.iter().map(|&t| self.derivative(arena, t)).collect();
                    arena.add(&parts)
                }
                Node::Mul(factors) => {
                    // Product rule: sum_i f_i' prod_{j != i} f_j, skipping zero f_i'.
                    let mut terms = Vec::new();
                    for (i, &f) in factors.iter().enumerate() {
                        let df = self.derivative(arena, f);
                        if arena.is_zero(df) {
                            continue;
                        }
                        let mut rest: Vec<Id> = factors
                            .iter()
                            .enumerate()
                            .filter(|&(j, _)| j != i)
                            .map(|(_, &g)| g)
                            .collect();
                        rest.push(df);
                        terms.push(arena.mul(&rest));
                    }
                    arena.add(&terms)
                }
                Node::Sqrt(base) => {
                    // d sqrt(b) = b' / (2 sqrt(b))
                    let db = self.derivative(arena, base);
                    if arena.is_zero(db) {
                        arena.int(0)
                    } else {
                        let half = arena.rational(1, 2);
                        let inv = arena.pow(id, -1);
                        arena.mul(&[half, inv, db])
                    }
                }
                Node::Pow(base, e) => {
                    // d(b^e) = e b^(e-1) b'
                    let db = self.derivative(arena, base);
                    if arena.is_zero(db) {
                        arena.int(0)
                    } else {
                        let c = arena.num(Q::from_integer(BigInt::from(e)));
                        let p = arena.pow(base, e - 1);
                        arena.mul(&[c, p, db])
                    }
                }
            }
        };
        self.memo.insert(id, d);
        d
    }
}

/// `d(expr)/d(var)` for one expression (use a [`Differentiator`] for many).
pub fn derivative(arena: &mut Arena, expr: Id, var: Id) -> Id {
    Differentiator::new(arena, var).derivative(arena, expr)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::eval::Evaluation;

    fn setup() -> (Arena, Id, Id, Id) {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        let p = a.symbol("p", SymbolKind::Literal(1.5));
        (a, x, y, p)
    }

    #[test]
    fn constant_rule() {
        let (mut a, x, _, p) = setup();
        let c = a.rational(3, 7);
        let dc = derivative(&mut a, c, x);
        assert!(a.is_zero(dc));
        // A non-runtime symbol is a constant for a state symbol.
        let dp = derivative(&mut a, p, x);
        assert!(a.is_zero(dp));
    }

    #[test]
    fn symbol_rule() {
        let (mut a, x, y, _) = setup();
        let one = a.int(1);
        assert_eq!(derivative(&mut a, x, x), one);
        let dy = derivative(&mut a, y, x);
        assert!(a.is_zero(dy));
    }

    #[test]
    fn sum_rule() {
        // d(2x + y + 5)/dx = 2
        let (mut a, x, y, _) = setup();
        let two_x = a.scale(crate::expr::q(2, 1), x);
        let five = a.int(5);
        let s = a.add(&[two_x, y, five]);
        let two = a.int(2);
        assert_eq!(derivative(&mut a, s, x), two);
    }

    #[test]
    fn product_rule() {
        // d(p x y)/dx = p y; d(x y)/dy = x
        let (mut a, x, y, p) = setup();
        let prod = a.mul(&[p, x, y]);
        let want = a.mul2(p, y);
        assert_eq!(derivative(&mut a, prod, x), want);
        let xy = a.mul2(x, y);
        assert_eq!(derivative(&mut a, xy, y), x);
    }

    #[test]
    fn power_rule() {
        // d(x^3)/dx = 3 x^2; d(x^-2)/dx = -2 x^-3
        let (mut a, x, _, _) = setup();
        let x3 = a.pow(x, 3);
        let x2 = a.pow(x, 2);
        let want = a.scale(crate::expr::q(3, 1), x2);
        assert_eq!(derivative(&mut a, x3, x), want);
        let xm2 = a.pow(x, -2);
        let xm3 = a.pow(x, -3);
        let want = a.scale(crate::expr::q(-2, 1), xm3);
        assert_eq!(derivative(&mut a, xm2, x), want);
    }

    #[test]
    fn chain_through_nested_nodes() {
        // f = p (x y + x^2)^2 + y / (x + 1): compare with central differences.
        let (mut a, x, y, p) = setup();
        let xy = a.mul2(x, y);
        let x2 = a.pow(x, 2);
        let inner = a.add2(xy, x2);
        let sq = a.pow(inner, 2);
        let t1 = a.mul2(p, sq);
        let one = a.int(1);
        let xp1 = a.add2(x, one);
        let t2 = a.div(y, xp1);
        let f = a.add2(t1, t2);
        let df = derivative(&mut a, f, x);
        let value = |a: &Arena, id: Id, xv: f64, yv: f64| {
            Evaluation::new(a, |s| match a.symbol_info(s).kind {
                SymbolKind::State(0) => xv,
                SymbolKind::State(_) => yv,
                SymbolKind::Literal(v) => v,
                _ => f64::NAN,
            })
            .value(id)
        };
        let (xv, yv, h) = (0.7, -0.3, 1e-6);
        let numeric = (value(&a, f, xv + h, yv) - value(&a, f, xv - h, yv)) / (2.0 * h);
        // Exact: 2 p (x y + x^2)(y + 2x) - y / (x + 1)^2
        let exact = 2.0 * 1.5 * (xv * yv + xv * xv) * (yv + 2.0 * xv) - yv / (xv + 1.0).powi(2);
        let symbolic = value(&a, df, xv, yv);
        assert!((symbolic - exact).abs() < 1e-12, "{symbolic} vs {exact}");
        assert!((numeric - exact).abs() < 1e-8);
    }
}
