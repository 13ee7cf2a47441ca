//! Floating-point evaluation of expressions, for reports and for the tests of the closed forms.

use super::{Arena, Id, Node, Symbol, q_to_f64};

/// Evaluates many expressions of one arena, memoising shared subexpressions.
pub struct Evaluation<'a, F: Fn(Symbol) -> f64> {
    arena: &'a Arena,
    value_of: F,
    cache: Vec<Option<f64>>,
}

impl<'a, F: Fn(Symbol) -> f64> Evaluation<'a, F> {
    /// Prepares to evaluate with the given symbol values.
    pub fn new(arena: &'a Arena, value_of: F) -> Self {
        Evaluation {
            arena,
            value_of,
            cache: vec![None; arena.len()],
        }
    }

    /// The value of `id`.
    pub fn value(&mut self, id: Id) -> f64 {
        if let Some(v) = self.cache[id.0 as usize] {
            return v;
        }
        let v = match self.arena.node(id) {
            Node::Num(v) => q_to_f64(v),
            Node::Sym(s) => (self.value_of)(*s),
            Node::Add(ts) => ts.clone().iter().map(|&t| self.value(t)).sum(),
            Node::Mul(fs) => fs.clone().iter().map(|&f| self.value(f)).product(),
            Node::Pow(b, e) => {
                let (b, e) = (*b, *e);
                self.value(b).powi(e)
            }
            Node::Sqrt(b) => {
                let b = *b;
                self.value(b).sqrt()
            }
        };
        self.cache[id.0 as usize] = Some(v);
        v
    }
}
