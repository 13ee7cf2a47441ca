//! Jacobians of the derived right-hand sides, by symbolic differentiation ([`crate::expr::diff`]):
//! the closed loop `d Phi(X, G(X)) / dX`, and the open loop `d Phi(X, f) / dX` and
//! `d Phi(X, f) / df`.
//!
//! Only the entries that are not exactly zero as expressions are kept (e.g. row `12 + k`,
//! `qdot_k`'s derivative, is the unit vector of `qdot_k`; the Poisson rows do not depend on
//! `q`). The `q`-block is dense — every `qddot_k` depends on every `q_j` and `qdot_j` through
//! `wdot` — so the number of entries grows as `N^2`; Jacobians are derived and emitted only for
//! models with at most [`MAX_MODES`] modal coordinates.

use crate::expr::diff::Differentiator;
use crate::expr::{Arena, Id};
use crate::lower::{ConstantTable, Program, runtime_program};
use crate::mechanics::Mechanics;

/// Jacobians are emitted for models with at most this many modal coordinates `N`.
pub const MAX_MODES: usize = 64;

/// The structurally nonzero entries of one Jacobian, row-major.
#[derive(Clone, Debug, Default)]
pub struct Jacobian {
    /// Number of rows (outputs).
    pub rows: usize,
    /// Number of columns (variables).
    pub cols: usize,
    /// `(row, column, derivative)` for every derivative that is not exactly 0, row-major.
    pub entries: Vec<(usize, usize, Id)>,
}

/// The three Jacobians of a model.
#[derive(Clone, Debug, Default)]
pub struct Jacobians {
    /// `d closed_loop / dX`, `DIM x DIM`.
    pub closed_loop: Jacobian,
    /// `d rhs / dX`, `DIM x DIM`.
    pub rhs_state: Jacobian,
    /// `d rhs / df`, `DIM x 3`.
    pub rhs_torque: Jacobian,
}

/// A Jacobian lowered to straight-line code: output `i` of `program` is entry `entries[i]`.
#[derive(Clone, Debug, Default)]
pub struct LoweredJacobian {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `(row, column)` of each output, row-major.
    pub entries: Vec<(usize, usize)>,
    /// The code computing the nonzero entries.
    pub program: Program,
}

/// The three lowered Jacobians.
#[derive(Clone, Debug, Default)]
pub struct LoweredJacobians {
    /// `d closed_loop / dX`.
    pub closed_loop: LoweredJacobian,
    /// `d rhs / dX`.
    pub rhs_state: LoweredJacobian,
    /// `d rhs / df`.
    pub rhs_torque: LoweredJacobian,
}

/// The Jacobian of `outputs` with respect to the symbols `vars`.
pub fn jacobian(arena: &mut Arena, outputs: &[Id], vars: &[Id]) -> Jacobian {
    let mut columns: Vec<Vec<Id>> = Vec::with_capacity(vars.len());
    // One differentiator per variable: its memo is shared by all outputs.
    for &v in vars {
        let mut d = Differentiator::new(arena, v);
        columns.push(outputs.iter().map(|&o| d.derivative(arena, o)).collect());
    }
    let mut entries = Vec::new();
    for row in 0..outputs.len() {
        for (col, column) in columns.iter().enumerate() {
            let e = column[row];
            if !arena.is_zero(e) {
                entries.push((row, col, e));
            }
        }
    }
    Jacobian {
        rows: outputs.len(),
        cols: vars.len(),
        entries,
    }
}

/// The closed-loop and open-loop Jacobians of the mechanics.
pub fn derive(arena: &mut Arena, m: &Mechanics) -> Jacobians {
    Jacobians {
        closed_loop: jacobian(arena, &m.closed_loop, &m.state),
        rhs_state: jacobian(arena, &m.rhs, &m.state),
        rhs_torque: jacobian(arena, &m.rhs, &m.torque),
    }
}

/// Lowers one Jacobian with a runtime lowerer sharing the model's constant table.
pub fn lower_one(arena: &mut Arena, table: &mut ConstantTable, j: &Jacobian) -> LoweredJacobian {
    let roots: Vec<_> = j.entries.iter().map(|e| e.2).collect();
    let program = runtime_program(arena, table, &roots);
    LoweredJacobian {
        rows: j.rows,
        cols: j.cols,
        entries: j.entries.iter().map(|&(r, c, _)| (r, c)).collect(),
        program,
    }
}

/// Derives and lowers the three Jacobians, or `None` when the model has more than
/// [`MAX_MODES`] modal coordinates.
pub fn lower(
    arena: &mut Arena,
    table: &mut ConstantTable,
    m: &Mechanics,
) -> Option<LoweredJacobians> {
    if m.modes.len() > MAX_MODES {
        return None;
    }
    let j = derive(arena, m);
    Some(LoweredJacobians {
        closed_loop: lower_one(arena, table, &j.closed_loop),
        rhs_state: lower_one(arena, table, &j.rhs_state),
        rhs_torque: lower_one(arena, table, &j.rhs_torque),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> model_spec::Spec {
        model_spec::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model-spec/paper.toml"),
        )
        .expect("paper spec")
        .0
    }

    #[test]
    fn no_jacobians_above_the_mode_limit() {
        // 2 plates x 6x6 modes = 72 > 64: in the straight-line form the dense q-block would
        // have 72^2 entries per function.
        let spec = paper().with_modes([6, 6]).unwrap();
        let c = crate::compile::compile_as(&spec, crate::modal::Form::StraightLine);
        assert!(c.jacobians.is_none());
        let module = crate::emit::module(&c, " doc\n").expect("emits");
        assert!(module.contains("pub const JACOBIANS: bool = false;"));
        assert!(!module.contains("fn closed_loop_jacobian"));
        // The table form assembles them from loops, up to its own limit.
        let c = crate::compile::compile_as(&spec, crate::modal::Form::Tables);
        assert!(c.core_jacobians.is_some());
        let module = crate::emit::module(&c, " doc\n").expect("emits");
        assert!(module.contains("pub const JACOBIANS: bool = true;"));
        assert!(module.contains("fn closed_loop_jacobian"));
        // 2 plates x 23x23 = 1058 > 1024.
        let c = crate::compile::compile(&paper().with_modes([23, 23]).unwrap());
        assert!(c.core_jacobians.is_none());
        let module = crate::emit::module(&c, " doc\n").expect("emits");
        assert!(module.contains("pub const JACOBIANS: bool = false;"));
    }

    #[test]
    fn paper_jacobian_structure() {
        let spec = paper();
        let mut arena = Arena::new();
        let m = crate::mechanics::derive(&mut arena, &spec);
        let j = derive(&mut arena, &m);
        let n = m.modes.len();
        let one = arena.int(1);
        // Row 12 + k (d q_k / dt = qdot_k) has exactly one entry, 1 at qdot_k.
        for k in 0..n {
            let row: Vec<_> = j
                .closed_loop
                .entries
                .iter()
                .filter(|e| e.0 == 12 + k)
                .collect();
            assert_eq!(row.len(), 1);
            assert_eq!((row[0].1, row[0].2), (12 + n + k, one));
        }
        // The Poisson rows do not depend on q or qdot.
        assert!(j.closed_loop.entries.iter().all(|e| e.0 >= 9 || e.1 < 12));
        // The torque enters only wdot and qddot.
        assert!(
            j.rhs_torque
                .entries
                .iter()
                .all(|e| (9..12).contains(&e.0) || e.0 >= 12 + n)
        );
    }
}
