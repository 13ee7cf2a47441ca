//! Specialisation, the stage after lowering for `Baked`: a state-dependent program rewritten
//! for known constant values (the spec's defaults), so that exact zeros, ones and signs fold
//! away and instructions made equal by equal constants are computed once.

use crate::lower::{Instr, Operand, Program};
use crate::params::Param;
use std::collections::HashMap;

/// A value while specialising: exactly zero, or an operand with a pending sign.
#[derive(Clone, Copy)]
enum Known {
    Zero,
    Signed(bool, Operand),
}

/// An operand as a hash key: literals by their bits (so `0.0` and `-0.0` stay apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum OperandKey {
    Temp(u32),
    State(usize),
    Torque(usize),
    Constant(usize),
    Param(Param),
    InverseMass(usize, usize),
    Literal(u64),
    Modal(usize),
    Gram(usize, usize),
    ModeNumber(usize),
    ModeSign(usize),
    ModeData(usize),
}

impl From<Operand> for OperandKey {
    fn from(op: Operand) -> OperandKey {
        match op {
            Operand::Temp(i) => OperandKey::Temp(i),
            Operand::State(i) => OperandKey::State(i),
            Operand::Torque(i) => OperandKey::Torque(i),
            Operand::Constant(i) => OperandKey::Constant(i),
            Operand::Param(p) => OperandKey::Param(p),
            Operand::InverseMass(i, j) => OperandKey::InverseMass(i, j),
            Operand::Literal(v) => OperandKey::Literal(v.to_bits()),
            Operand::Modal(i) => OperandKey::Modal(i),
            Operand::Gram(p, e) => OperandKey::Gram(p, e),
            Operand::ModeNumber(a) => OperandKey::ModeNumber(a),
            Operand::ModeSign(a) => OperandKey::ModeSign(a),
            Operand::ModeData(c) => OperandKey::ModeData(c),
        }
    }
}

/// An instruction as a hash key: its operation and operands (the second is a copy of the
/// first for `Neg`, which the operation tells apart).
type InstrKey = (u8, OperandKey, OperandKey);

fn key(instr: Instr) -> InstrKey {
    match instr {
        Instr::Add(a, b) => (0, a.into(), b.into()),
        Instr::Sub(a, b) => (1, a.into(), b.into()),
        Instr::Mul(a, b) => (2, a.into(), b.into()),
        Instr::Div(a, b) => (3, a.into(), b.into()),
        Instr::Neg(a) => (4, a.into(), a.into()),
        Instr::Sqrt(a) => (5, a.into(), a.into()),
    }
}

/// The program being built by [`specialize`], with its instructions deduplicated: equal
/// constants (e.g. of two identical plates) make instructions equal, computed once.
#[derive(Default)]
struct Specialized {
    program: Program,
    seen: HashMap<InstrKey, Operand>,
}

impl Specialized {
    fn emit(&mut self, instr: Instr) -> Operand {
        let key = key(instr);
        if let Some(&op) = self.seen.get(&key) {
            return op;
        }
        self.program.instrs.push(instr);
        let op = Operand::Temp(self.program.instrs.len() as u32 - 1);
        self.seen.insert(key, op);
        op
    }

    fn sum(&mut self, a: Known, b: Known) -> Known {
        match (a, b) {
            (Known::Zero, x) | (x, Known::Zero) => x,
            (Known::Signed(na, a), Known::Signed(nb, b)) => match (na, nb) {
                (false, false) => Known::Signed(false, self.emit(Instr::Add(a, b))),
                (false, true) => Known::Signed(false, self.emit(Instr::Sub(a, b))),
                (true, false) => Known::Signed(false, self.emit(Instr::Sub(b, a))),
                (true, true) => Known::Signed(true, self.emit(Instr::Add(a, b))),
            },
        }
    }
}

fn negate(k: Known) -> Known {
    match k {
        Known::Zero => Known::Zero,
        Known::Signed(n, x) => Known::Signed(!n, x),
    }
}

/// Specialises a state-dependent program to known constant values (the spec's defaults):
/// constant slots become literals, products with an exact 0 vanish, factors of ±1 and
/// additions of 0 disappear, signs fold into subtractions, and equal instructions are
/// computed once. Negation and ±1 are exact, so the result equals the original for finite
/// inputs, bit for bit (up to the sign of a zero result); a product `0 * x` with a non-finite
/// `x` is where the two may differ.
pub fn specialize(program: &Program, constants: &[f64]) -> Program {
    let mut out = Specialized::default();
    let mut temps: Vec<Known> = Vec::with_capacity(program.instrs.len());
    let known = |temps: &Vec<Known>, op: Operand| -> Known {
        let literal = |v: f64| {
            if v == 0.0 {
                Known::Zero
            } else {
                Known::Signed(v < 0.0, Operand::Literal(v.abs()))
            }
        };
        match op {
            Operand::Temp(t) => temps[t as usize],
            Operand::Constant(i) => literal(constants[i]),
            Operand::Literal(v) => literal(v),
            other => Known::Signed(false, other),
        }
    };
    for instr in &program.instrs {
        let value = match *instr {
            Instr::Add(a, b) => {
                let (a, b) = (known(&temps, a), known(&temps, b));
                out.sum(a, b)
            }
            Instr::Sub(a, b) => {
                let (a, b) = (known(&temps, a), negate(known(&temps, b)));
                out.sum(a, b)
            }
            Instr::Neg(a) => negate(known(&temps, a)),
            Instr::Sqrt(a) => match known(&temps, a) {
                Known::Zero => Known::Zero,
                Known::Signed(false, a) => Known::Signed(false, out.emit(Instr::Sqrt(a))),
                Known::Signed(true, a) => {
                    let negated = out.emit(Instr::Neg(a));
                    Known::Signed(false, out.emit(Instr::Sqrt(negated)))
                }
            },
            Instr::Mul(a, b) => match (known(&temps, a), known(&temps, b)) {
                (Known::Zero, _) | (_, Known::Zero) => Known::Zero,
                (Known::Signed(na, Operand::Literal(one)), Known::Signed(nb, x))
                | (Known::Signed(nb, x), Known::Signed(na, Operand::Literal(one)))
                    if one == 1.0 =>
                {
                    Known::Signed(na != nb, x)
                }
                (Known::Signed(na, a), Known::Signed(nb, b)) => {
                    Known::Signed(na != nb, out.emit(Instr::Mul(a, b)))
                }
            },
            Instr::Div(a, b) => match (known(&temps, a), known(&temps, b)) {
                (Known::Zero, _) => Known::Zero,
                (Known::Signed(na, a), Known::Signed(nb, b)) => {
                    Known::Signed(na != nb, out.emit(Instr::Div(a, b)))
                }
                // A division by an exact zero is kept as it is (it cannot occur in a model
                // whose A is positive definite).
                (Known::Signed(na, a), Known::Zero) => {
                    Known::Signed(na, out.emit(Instr::Div(a, Operand::Literal(0.0))))
                }
            },
        };
        temps.push(value);
    }
    for &op in &program.outputs {
        let result = match known(&temps, op) {
            Known::Zero => Operand::Literal(0.0),
            Known::Signed(false, x) => x,
            Known::Signed(true, x) => out.emit(Instr::Neg(x)),
        };
        out.program.outputs.push(result);
    }
    without_dead_code(out.program)
}

/// The program without the instructions no output depends on (a product computed before a
/// factor turned out to be an exact zero), temporaries renumbered in order.
fn without_dead_code(program: Program) -> Program {
    let operands = |i: &Instr| -> [Option<Operand>; 2] {
        match *i {
            Instr::Add(a, b) | Instr::Sub(a, b) | Instr::Mul(a, b) | Instr::Div(a, b) => {
                [Some(a), Some(b)]
            }
            Instr::Neg(a) | Instr::Sqrt(a) => [Some(a), None],
        }
    };
    let mut live = vec![false; program.instrs.len()];
    for op in &program.outputs {
        if let Operand::Temp(t) = *op {
            live[t as usize] = true;
        }
    }
    // Operands come before their users, so one backward pass marks everything needed.
    for i in (0..program.instrs.len()).rev() {
        if live[i] {
            for op in operands(&program.instrs[i]).into_iter().flatten() {
                if let Operand::Temp(t) = op {
                    live[t as usize] = true;
                }
            }
        }
    }
    if live.iter().all(|&l| l) {
        return program;
    }
    let mut renumbered = vec![0u32; program.instrs.len()];
    let mut next = 0u32;
    for (i, &l) in live.iter().enumerate() {
        if l {
            renumbered[i] = next;
            next += 1;
        }
    }
    let map = |op: Operand| match op {
        Operand::Temp(t) => Operand::Temp(renumbered[t as usize]),
        other => other,
    };
    let instrs = program
        .instrs
        .iter()
        .zip(&live)
        .filter(|(_, l)| **l)
        .map(|(i, _)| match *i {
            Instr::Add(a, b) => Instr::Add(map(a), map(b)),
            Instr::Sub(a, b) => Instr::Sub(map(a), map(b)),
            Instr::Mul(a, b) => Instr::Mul(map(a), map(b)),
            Instr::Div(a, b) => Instr::Div(map(a), map(b)),
            Instr::Neg(a) => Instr::Neg(map(a)),
            Instr::Sqrt(a) => Instr::Sqrt(map(a)),
        })
        .collect();
    Program {
        instrs,
        outputs: program.outputs.into_iter().map(map).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lower::{OpCount, interpret};

    #[test]
    fn specialisation_drops_exact_operations() {
        // dx = c0 * x + c1 * y + c2 * x with c0 = 0, c1 = -1, c2 = 2: becomes 2 x - y.
        let program = Program {
            instrs: vec![
                Instr::Mul(Operand::Constant(0), Operand::State(0)),
                Instr::Mul(Operand::Constant(1), Operand::State(1)),
                Instr::Mul(Operand::Constant(2), Operand::State(0)),
                Instr::Add(Operand::Temp(0), Operand::Temp(1)),
                Instr::Add(Operand::Temp(3), Operand::Temp(2)),
            ],
            outputs: vec![Operand::Temp(4)],
        };
        let s = specialize(&program, &[0.0, -1.0, 2.0]);
        assert_eq!(
            s.op_count(),
            OpCount {
                add: 1,
                mul: 1,
                div: 0,
                neg: 0
            }
        );
        let input = |op| match op {
            Operand::State(0) => 3.0,
            Operand::State(1) => 5.0,
            _ => f64::NAN,
        };
        assert_eq!(interpret(&s, input), vec![1.0]);
    }

    /// A product whose only user is multiplied by an exact zero is not emitted.
    #[test]
    fn products_made_dead_by_a_zero_are_dropped() {
        let program = Program {
            instrs: vec![
                Instr::Mul(Operand::State(0), Operand::State(1)),
                Instr::Mul(Operand::Constant(0), Operand::Temp(0)),
                Instr::Mul(Operand::Constant(1), Operand::State(1)),
                Instr::Add(Operand::Temp(1), Operand::Temp(2)),
            ],
            outputs: vec![Operand::Temp(3)],
        };
        let s = specialize(&program, &[0.0, 3.0]);
        assert_eq!(s.instrs.len(), 1, "{:?}", s.instrs);
        let input = |op| match op {
            Operand::State(1) => 2.0,
            _ => 7.0,
        };
        assert_eq!(interpret(&s, input), vec![6.0]);
    }

    /// Literals are told apart by their bits: `x * 0.5` and `x * -0.5` (whose sign folds) and
    /// equal literals written twice are deduplicated correctly.
    #[test]
    fn equal_instructions_are_computed_once() {
        let program = Program {
            instrs: vec![
                Instr::Mul(Operand::Constant(0), Operand::State(0)),
                Instr::Mul(Operand::Constant(1), Operand::State(0)),
                Instr::Mul(Operand::Constant(2), Operand::State(0)),
                Instr::Add(Operand::Temp(0), Operand::Temp(1)),
                Instr::Add(Operand::Temp(3), Operand::Temp(2)),
            ],
            outputs: vec![Operand::Temp(4)],
        };
        // c0 = c1 = 0.5: one product, reused; c2 = 0.25 its own.
        let s = specialize(&program, &[0.5, 0.5, 0.25]);
        assert_eq!(s.op_count().mul, 2);
        let input = |op| match op {
            Operand::State(0) => 4.0,
            _ => f64::NAN,
        };
        assert_eq!(interpret(&s, input), vec![5.0]);
    }
}
