//! Human-readable printing of expressions, for the per-model report.

use super::{Arena, Id, Node, Q};
use num_traits::{One, Signed};

impl Arena {
    /// Prints `id` in conventional infix notation, e.g. `rho_1 * l1_1^2 * l2_1 / pi^2`.
    pub fn print(&self, id: Id) -> String {
        self.print_prec(id, 0)
    }

    // Precedence: 0 = sum context, 1 = product context, 2 = power base.
    fn print_prec(&self, id: Id, prec: u8) -> String {
        match self.node(id) {
            Node::Num(v) => {
                let s = print_rational(v);
                if (prec >= 1 && (v.is_negative() || !v.denom().is_one())) || (prec >= 2) {
                    format!("({s})")
                } else {
                    s
                }
            }
            Node::Sym(s) => self.symbol_info(*s).name.clone(),
            Node::Add(ts) => {
                let mut out = String::new();
                for (i, &t) in ts.iter().enumerate() {
                    let (neg, body) = self.print_term(t);
                    match (i, neg) {
                        (0, true) => out.push('-'),
                        (0, false) => {}
                        (_, true) => out.push_str(" - "),
                        (_, false) => out.push_str(" + "),
                    }
                    out.push_str(&body);
                }
                if prec >= 1 { format!("({out})") } else { out }
            }
            Node::Mul(_) => {
                let (neg, body) = self.print_term(id);
                let s = if neg { format!("-{body}") } else { body };
                if prec >= 1 { format!("({s})") } else { s }
            }
            Node::Sqrt(b) => format!("sqrt({})", self.print_prec(*b, 0)),
            Node::Pow(b, e) => {
                if *e < 0 {
                    let inner = if *e == -1 {
                        self.print_prec(*b, 2)
                    } else {
                        format!("{}^{}", self.print_prec(*b, 2), -e)
                    };
                    let s = format!("1/{inner}");
                    if prec >= 1 { format!("({s})") } else { s }
                } else {
                    format!("{}^{}", self.print_prec(*b, 2), e)
                }
            }
        }
    }

    /// Prints a term without its sign; returns whether it is negative.
    fn print_term(&self, id: Id) -> (bool, String) {
        let factors: Vec<Id> = match self.node(id) {
            Node::Mul(fs) => fs.clone(),
            Node::Num(v) => return (v.is_negative(), print_rational(&v.abs())),
            _ => return (false, self.print_prec(id, 1)),
        };
        let mut coefficient = Q::one();
        let mut numerator = Vec::new();
        let mut denominator = Vec::new();
        for f in factors {
            match self.node(f) {
                Node::Num(v) => coefficient = v.clone(),
                Node::Pow(b, e) if *e < 0 => {
                    let base = self.print_prec(*b, 2);
                    denominator.push(if *e == -1 {
                        base
                    } else {
                        format!("{base}^{}", -e)
                    });
                }
                _ => numerator.push(self.print_prec(f, 1)),
            }
        }
        let neg = coefficient.is_negative();
        let c = coefficient.abs();
        if !c.numer().is_one() || numerator.is_empty() {
            numerator.insert(0, c.numer().to_string());
        }
        if !c.denom().is_one() {
            denominator.insert(0, c.denom().to_string());
        }
        let mut s = numerator.join(" * ");
        match denominator.len() {
            0 => {}
            1 => s = format!("{s} / {}", denominator[0]),
            _ => s = format!("{s} / ({})", denominator.join(" * ")),
        }
        (neg, s)
    }
}

fn print_rational(v: &Q) -> String {
    if v.denom().is_one() {
        v.numer().to_string()
    } else {
        format!("{}/{}", v.numer(), v.denom())
    }
}

#[cfg(test)]
mod tests {
    use crate::expr::{Arena, SymbolKind};

    #[test]
    fn prints_fractions_and_signs() {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        let pi = a.pi();
        let t = a.div(x, pi);
        let t = a.scale(crate::expr::q(-3, 2), t);
        let s = a.add2(t, y);
        assert_eq!(a.print(s), "y - 3 * x / (2 * pi)");
    }
}
