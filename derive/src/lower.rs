//! Lowering: from expression DAGs to straight-line code over named slots, with
//! common-subexpression elimination (each interned node is computed once per program), and
//! the interpreter of that code. (The specialisation of a program to known constants, for
//! `Baked`, is the next stage: `specialize.rs`.)
//!
//! In a state-dependent program, every maximal subexpression that does not depend on the state
//! or the torque is *hoisted*: it becomes a slot of the model's constant table, evaluated once
//! by `Model::new`. Sums and products are split so that all their constant parts form one slot,
//! e.g. `-(kappa_k / mu_k) b_k1 q_k` costs one multiplication per call.

use crate::expr::{Arena, Id, Node, SymbolKind, q_to_f64};
use crate::params::Param;
use num_traits::{One, Signed};
use std::collections::HashMap;

/// An operand of an instruction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// The result of instruction `i` of the same program.
    Temp(u32),
    /// State component `X[i]`.
    State(usize),
    /// Torque component `f[i]`.
    Torque(usize),
    /// Slot `i` of the model's constant table.
    Constant(usize),
    /// A physical parameter (only in the constants program).
    Param(Param),
    /// Entry `(i, j)`, `i <= j`, of `inv(A)` (only in the constants program).
    InverseMass(usize, usize),
    /// A floating-point literal.
    Literal(f64),
    /// Modal sum `i` of the table form, computed by a loop before the program runs.
    Modal(usize),
    /// Entry `entry` of plate `plate`'s modal Gram matrix (only in the mass program).
    Gram(usize, usize),
    /// The mode number of `axis` (only in the table-filling programs of `Model::new`).
    ModeNumber(usize),
    /// `(-1)` to the mode number of `axis` (only in the table-filling programs).
    ModeSign(usize),
    /// Column `c` of the plate's per-mode data (only in the table-filling programs).
    ModeData(usize),
}

/// One instruction; instruction `i` defines `Temp(i)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Instr {
    /// `a + b`
    Add(Operand, Operand),
    /// `a - b`
    Sub(Operand, Operand),
    /// `a * b`
    Mul(Operand, Operand),
    /// `a / b`
    Div(Operand, Operand),
    /// `-a`
    Neg(Operand),
    /// `sqrt(a)`, correctly rounded (only in constant programs: `Model::new`).
    Sqrt(Operand),
}

/// Straight-line code computing `outputs`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Program {
    /// The instructions, in execution order.
    pub instrs: Vec<Instr>,
    /// The values of the program, in order.
    pub outputs: Vec<Operand>,
}

/// Floating-point operations of a program.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
}

impl Program {
    /// Counts the floating-point operations.
    pub fn op_count(&self) -> OpCount {
        let mut c = OpCount::default();
        for i in &self.instrs {
            match i {
                Instr::Add(..) | Instr::Sub(..) => c.add += 1,
                Instr::Mul(..) => c.mul += 1,
                Instr::Div(..) => c.div += 1,
                Instr::Neg(..) => c.neg += 1,
                Instr::Sqrt(..) => c.div += 1,
            }
        }
        c
    }
}

/// The state-independent subexpressions hoisted out of the state-dependent programs.
#[derive(Clone, Debug, Default)]
pub struct ConstantTable {
    /// The expression of each slot, in slot order.
    pub slots: Vec<Id>,
    index: HashMap<Id, usize>,
}

impl ConstantTable {
    fn slot(&mut self, id: Id) -> usize {
        if let Some(&s) = self.index.get(&id) {
            return s;
        }
        let s = self.slots.len();
        self.slots.push(id);
        self.index.insert(id, s);
        s
    }
}

/// Lowers expressions of one arena into one program.
struct Lowerer<'a> {
    arena: &'a mut Arena,
    hoist: Option<&'a mut ConstantTable>,
    memo: HashMap<Id, Operand>,
    numeric: HashMap<Id, Option<f64>>,
    /// Parents per node in the program's DAG (filled by `count_uses`).
    uses: HashMap<Id, usize>,
    program: Program,
}

/// Lowers the state-dependent expressions `roots` into one program (its outputs, in order),
/// hoisting their constant parts into `table`.
pub fn runtime_program(arena: &mut Arena, table: &mut ConstantTable, roots: &[Id]) -> Program {
    Lowerer::new(arena, Some(table), roots).finish()
}

/// Lowers expressions of the parameters only (the body of `Model::new`) into one program.
pub fn constant_program(arena: &mut Arena, roots: &[Id]) -> Program {
    Lowerer::new(arena, None, roots).finish()
}

impl<'a> Lowerer<'a> {
    /// A lowerer of `roots`: the uses of every node are counted first (so that no caller can
    /// lower without them and miss the distribution of factors), then each root becomes the
    /// next output.
    fn new(arena: &'a mut Arena, hoist: Option<&'a mut ConstantTable>, roots: &[Id]) -> Self {
        let mut l = Lowerer {
            arena,
            hoist,
            memo: HashMap::new(),
            numeric: HashMap::new(),
            uses: HashMap::new(),
            program: Program::default(),
        };
        l.count_uses(roots);
        for &r in roots {
            let op = l.lower(r);
            l.program.outputs.push(op);
        }
        l
    }

    fn finish(self) -> Program {
        self.program
    }

    fn emit(&mut self, instr: Instr) -> Operand {
        // Fold the trivial cases so the emitted code never multiplies by one.
        match instr {
            Instr::Mul(Operand::Literal(v), x) | Instr::Mul(x, Operand::Literal(v)) if v == 1.0 => {
                return x;
            }
            _ => {}
        }
        let t = Operand::Temp(self.program.instrs.len() as u32);
        self.program.instrs.push(instr);
        t
    }

    /// The value of a node built from numbers and literal symbols only.
    fn numeric_value(&mut self, id: Id) -> Option<f64> {
        if let Some(v) = self.numeric.get(&id) {
            return *v;
        }
        let v = match self.arena.node(id).clone() {
            Node::Num(v) => Some(q_to_f64(&v)),
            Node::Sym(s) => match self.arena.symbol_info(s).kind {
                SymbolKind::Literal(v) => Some(v),
                _ => None,
            },
            Node::Add(ts) => ts
                .iter()
                .try_fold(0.0, |acc, &t| Some(acc + self.numeric_value(t)?)),
            Node::Mul(fs) => fs
                .iter()
                .try_fold(1.0, |acc, &f| Some(acc * self.numeric_value(f)?)),
            Node::Pow(b, e) => self.numeric_value(b).map(|v| v.powi(e)),
            Node::Sqrt(b) => self.numeric_value(b).map(f64::sqrt),
        };
        self.numeric.insert(id, v);
        v
    }

    /// Counts, for every node reachable from `roots`, how many distinct parents use it; a
    /// constant factor may then be distributed over a sum that has a single user.
    fn count_uses(&mut self, roots: &[Id]) {
        let mut seen = std::collections::HashSet::new();
        let mut stack: Vec<Id> = Vec::new();
        for &r in roots {
            *self.uses.entry(r).or_insert(0) += 1;
            if seen.insert(r) {
                stack.push(r);
            }
        }
        while let Some(id) = stack.pop() {
            let children: Vec<Id> = match self.arena.node(id) {
                Node::Add(xs) | Node::Mul(xs) => xs.clone(),
                Node::Pow(b, _) | Node::Sqrt(b) => vec![*b],
                _ => Vec::new(),
            };
            for c in children {
                *self.uses.entry(c).or_insert(0) += 1;
                if seen.insert(c) {
                    stack.push(c);
                }
            }
        }
    }

    /// Whether `sum` is a state-dependent sum with one user whose state-dependent terms all
    /// carry a symbolic constant factor (so that a multiplier folds into their slots for free).
    fn distributes_into(&self, sum: Id) -> bool {
        let Node::Add(terms) = self.arena.node(sum) else {
            return false;
        };
        if self.uses.get(&sum).copied() != Some(1) || self.memo.contains_key(&sum) {
            return false;
        }
        terms.iter().all(|&t| {
            if !self.arena.is_runtime(t) {
                return true;
            }
            match self.arena.node(t) {
                Node::Mul(fs) => fs.iter().any(|&f| {
                    !self.arena.is_runtime(f) && !matches!(self.arena.node(f), Node::Num(_))
                }),
                _ => false,
            }
        })
    }

    fn is_hoistable(&self, id: Id) -> bool {
        self.hoist.is_some() && !self.arena.is_runtime(id)
    }

    /// Lowers one node.
    pub fn lower(&mut self, id: Id) -> Operand {
        if let Some(&op) = self.memo.get(&id) {
            return op;
        }
        let op = if let Some(v) = self.numeric_value(id) {
            Operand::Literal(v)
        } else if self.is_hoistable(id) {
            let table = self.hoist.as_mut().expect("hoisting lowerer");
            Operand::Constant(table.slot(id))
        } else {
            match self.arena.node(id).clone() {
                Node::Num(_) => unreachable!("numbers are literals"),
                Node::Sym(s) => match self.arena.symbol_info(s).kind.clone() {
                    SymbolKind::State(i) => Operand::State(i),
                    SymbolKind::Torque(i) => Operand::Torque(i),
                    SymbolKind::Param(p) => Operand::Param(p),
                    SymbolKind::InverseMass(i, j) => Operand::InverseMass(i, j),
                    SymbolKind::Literal(v) => Operand::Literal(v),
                    SymbolKind::ModalSum(i) => Operand::Modal(i),
                    SymbolKind::GroupGram { group, entry } => Operand::Gram(group, entry),
                    SymbolKind::ModeNumber(axis) => Operand::ModeNumber(axis),
                    SymbolKind::ModeSign(axis) => Operand::ModeSign(axis),
                    SymbolKind::ModeData(c) => Operand::ModeData(c),
                    SymbolKind::MassPattern => {
                        unreachable!("placeholders of A only shape the adjugate of A")
                    }
                },
                Node::Add(terms) => self.lower_sum(&terms),
                Node::Mul(_) => {
                    let (negative, op) = self.lower_signed(id);
                    if negative {
                        self.emit(Instr::Neg(op))
                    } else {
                        op
                    }
                }
                Node::Sqrt(b) => {
                    let b = self.lower(b);
                    self.emit(Instr::Sqrt(b))
                }
                Node::Pow(b, e) => {
                    let p = self.power(b, e.unsigned_abs());
                    if e < 0 {
                        self.emit(Instr::Div(Operand::Literal(1.0), p))
                    } else {
                        p
                    }
                }
            }
        };
        self.memo.insert(id, op);
        op
    }

    /// `base^e` for `e >= 1`, by squaring; every intermediate power is an interned node, so
    /// `l^2` is shared by `l^3` and `l^4`.
    fn power(&mut self, base: Id, e: u32) -> Operand {
        if e == 1 {
            return self.lower(base);
        }
        let node = self.arena.pow(base, e as i32);
        if let Some(&op) = self.memo.get(&node) {
            return op;
        }
        let op = if e.is_multiple_of(2) {
            let half = self.power(base, e / 2);
            self.emit(Instr::Mul(half, half))
        } else {
            let rest = self.power(base, e - 1);
            let b = self.lower(base);
            self.emit(Instr::Mul(rest, b))
        };
        self.memo.insert(node, op);
        op
    }

    fn lower_sum(&mut self, terms: &[Id]) -> Operand {
        let mut parts: Vec<(bool, Operand)> = Vec::with_capacity(terms.len());
        let mut rest: &[Id] = terms;
        let constant_terms: Vec<Id>;
        if self.hoist.is_some() {
            // All state-independent terms together form one constant slot.
            constant_terms = terms
                .iter()
                .copied()
                .filter(|&t| !self.arena.is_runtime(t))
                .collect();
            if !constant_terms.is_empty() {
                let c = self.arena.add(&constant_terms);
                parts.push((false, self.lower(c)));
            }
            let runtime: Vec<Id> = terms
                .iter()
                .copied()
                .filter(|&t| self.arena.is_runtime(t))
                .collect();
            for t in runtime {
                parts.push(self.lower_signed(t));
            }
            rest = &[];
        }
        for &t in rest {
            parts.push(self.lower_signed(t));
        }
        let (negative, op) = self.balanced_sum(&parts);
        if negative {
            self.emit(Instr::Neg(op))
        } else {
            op
        }
    }

    /// Sums signed terms as a balanced tree: the dependency chain of an N-term sum is
    /// `log2 N` deep instead of `N`, at the same operation count. Signs become subtractions;
    /// the result is negative only when every term is.
    fn balanced_sum(&mut self, parts: &[(bool, Operand)]) -> (bool, Operand) {
        match parts {
            [] => (false, Operand::Literal(0.0)),
            [single] => *single,
            _ => {
                let (left, right) = parts.split_at(parts.len() / 2);
                let (ln, l) = self.balanced_sum(left);
                let (rn, r) = self.balanced_sum(right);
                match (ln, rn) {
                    (false, false) => (false, self.emit(Instr::Add(l, r))),
                    (false, true) => (false, self.emit(Instr::Sub(l, r))),
                    (true, false) => (false, self.emit(Instr::Sub(r, l))),
                    (true, true) => (true, self.emit(Instr::Add(l, r))),
                }
            }
        }
    }

    /// Lowers a term as `(is_negative, magnitude)`.
    fn lower_signed(&mut self, t: Id) -> (bool, Operand) {
        if let Some(v) = self.numeric_value(t) {
            return (v < 0.0, Operand::Literal(v.abs()));
        }
        if self.is_hoistable(t) {
            return (false, self.lower(t));
        }
        let (c, rest) = self.arena.split_coefficient(t);
        let negative = c.is_negative();
        let magnitude = c.abs();
        let factors: Vec<Id> = match self.arena.node(rest) {
            Node::Mul(fs) => fs.clone(),
            _ => vec![rest],
        };
        if self.hoist.is_some() {
            // One constant slot for the coefficient and all state-independent factors; when
            // there are such factors the slot also carries the sign, which saves negations.
            let symbolic: Vec<Id> = factors
                .iter()
                .copied()
                .filter(|&f| !self.arena.is_runtime(f))
                .collect();
            let absorb_sign = !symbolic.is_empty();
            let coefficient = if absorb_sign { c.clone() } else { magnitude };
            let mut constant: Vec<Id> = vec![self.arena.num(coefficient)];
            constant.extend(symbolic);
            let runtime: Vec<Id> = factors
                .iter()
                .copied()
                .filter(|&f| self.arena.is_runtime(f))
                .collect();
            let c = self.arena.mul(&constant);
            if absorb_sign
                && let [sum] = runtime[..]
                && self.distributes_into(sum)
            {
                // `c * (a x + b y)` with `a`, `b` constant and the sum used nowhere else:
                // `(c a) x + (c b) y` folds `c` into the terms' slots and saves a multiplication.
                let terms = match self.arena.node(sum).clone() {
                    Node::Add(ts) => ts,
                    _ => unreachable!("distributes_into checks for a sum"),
                };
                let scaled: Vec<Id> = terms.iter().map(|&t| self.arena.mul(&[c, t])).collect();
                let scaled = self.arena.add(&scaled);
                return (false, self.lower(scaled));
            }
            let c_op = self.lower(c);
            let r_op = self.lower_factors(&runtime);
            return (negative && !absorb_sign, self.emit(Instr::Mul(c_op, r_op)));
        }
        let op = if factors.len() == 1
            && factors[0] == rest
            && !matches!(self.arena.node(rest), Node::Mul(_))
        {
            self.lower(rest)
        } else {
            self.lower_factors(&factors)
        };
        if magnitude.is_one() {
            (negative, op)
        } else {
            let lit = Operand::Literal(q_to_f64(&magnitude));
            (negative, self.emit(Instr::Mul(lit, op)))
        }
    }

    /// Lowers a product of coefficient-free factors, negative powers as one division.
    fn lower_factors(&mut self, factors: &[Id]) -> Operand {
        let mut numerator: Option<Operand> = None;
        let mut denominator: Option<Operand> = None;
        for &f in factors {
            let (op, into_denominator) = match self.arena.node(f).clone() {
                Node::Pow(b, e) if e < 0 => (self.power(b, e.unsigned_abs()), true),
                _ => (self.lower(f), false),
            };
            let slot = if into_denominator {
                &mut denominator
            } else {
                &mut numerator
            };
            *slot = Some(match *slot {
                None => op,
                Some(acc) => {
                    let t = Operand::Temp(self.program.instrs.len() as u32);
                    self.program.instrs.push(Instr::Mul(acc, op));
                    t
                }
            });
        }
        let num = numerator.unwrap_or(Operand::Literal(1.0));
        match denominator {
            Some(d) => self.emit(Instr::Div(num, d)),
            None => num,
        }
    }
}

/// Runs a program on concrete inputs: the interpreter that tells a bug in emission apart from
/// a bug in derivation.
pub fn interpret(program: &Program, input: impl Fn(Operand) -> f64) -> Vec<f64> {
    let mut temps: Vec<f64> = Vec::with_capacity(program.instrs.len());
    let value = |temps: &Vec<f64>, op: Operand| match op {
        Operand::Temp(i) => temps[i as usize],
        Operand::Literal(v) => v,
        other => input(other),
    };
    for instr in &program.instrs {
        let v = match *instr {
            Instr::Add(a, b) => value(&temps, a) + value(&temps, b),
            Instr::Sub(a, b) => value(&temps, a) - value(&temps, b),
            Instr::Mul(a, b) => value(&temps, a) * value(&temps, b),
            Instr::Div(a, b) => value(&temps, a) / value(&temps, b),
            Instr::Neg(a) => -value(&temps, a),
            Instr::Sqrt(a) => value(&temps, a).sqrt(),
        };
        temps.push(v);
    }
    program
        .outputs
        .iter()
        .map(|&op| value(&temps, op))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::q;

    #[test]
    fn shared_subexpressions_are_computed_once() {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        let s = a.add2(x, y);
        let p = a.mul2(s, x);
        let r = a.mul2(s, y);
        let mut table = ConstantTable::default();
        let prog = runtime_program(&mut a, &mut table, &[p, r]);
        // x + y once, then two products.
        assert_eq!(
            prog.op_count(),
            OpCount {
                add: 1,
                mul: 2,
                div: 0,
                neg: 0
            }
        );
        let out = interpret(&prog, |op| match op {
            Operand::State(0) => 2.0,
            Operand::State(1) => 3.0,
            _ => f64::NAN,
        });
        assert_eq!(out, vec![10.0, 15.0]);
    }

    #[test]
    fn constants_are_hoisted_into_one_slot() {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let rho = a.symbol("rho_1", SymbolKind::Param(Param::Density { plate: 0 }));
        let l1 = a.symbol("l1_1", SymbolKind::Param(Param::Size { plate: 0, axis: 0 }));
        let pi = a.pi();
        let t = a.mul(&[rho, l1, pi, x]);
        let t = a.scale(q(-3, 4), t);
        let mut table = ConstantTable::default();
        let prog = runtime_program(&mut a, &mut table, &[t]);
        assert_eq!(table.slots.len(), 1);
        // The sign of -3/4 is carried by the constant slot: no negation at run time.
        assert_eq!(
            prog.op_count(),
            OpCount {
                add: 0,
                mul: 1,
                div: 0,
                neg: 0
            }
        );
    }

    #[test]
    fn negative_terms_become_subtractions() {
        let mut a = Arena::new();
        let x = a.symbol("x", SymbolKind::State(0));
        let y = a.symbol("y", SymbolKind::State(1));
        let d = a.sub(x, y);
        let mut table = ConstantTable::default();
        let prog = runtime_program(&mut a, &mut table, &[d]);
        assert_eq!(
            prog.instrs,
            vec![Instr::Sub(Operand::State(0), Operand::State(1))]
        );
    }
}
