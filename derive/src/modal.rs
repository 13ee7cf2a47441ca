//! The table form: everything indexed by the modal coordinate `k` becomes loops over constant
//! tables, and only the small, irregular rest (body, `inv(A)`, Poisson, attitude torque) stays
//! straight-line code.
//!
//! The coupling of mode `k` of plate `p` is written in the plate frame: `r0 x n = det(R_p) R_p
//! ((d + x) x e3)`, so `b_k = R_p beta_k` with
//! `beta_k = det(R_p) rho ∫ (x2 + d2, -(x1 + d1), 0) phi_k dA`: two components per mode instead of
//! three. The state functions then need, per plate, the sums
//! `S_pc = sum_k (kappa_k / mu_k) beta_kc q_k` and `H_pc = sum_k beta_kc qdot_k` (one loop), the
//! equations of the body in terms of these sums (lowered as usual, see [`crate::mechanics`]),
//! and then `qddot_k = -(kappa_k / mu_k) q_k - (beta_k / mu_k) . v_p` with `v_p = R_p^T wdot`
//! (a second loop). `Model::new` fills the tables from closed forms that are functions of the
//! mode numbers `(m, n)`, in loops, and sums `S = I + J - sum_p R_p G_p R_p^T` with the plate
//! Gram matrices `G_p = sum_k beta_k beta_k^T / mu_k` the same way, so neither the state
//! functions nor the constructor grow with `N`.
//!
//! The layout follows the zeros of the couplings, and no loop branches on a value: a plate's
//! grid is split into blocks of whole rows (rows in arithmetic progression) by the components
//! that are nonzero in them. For simply supported edges, the odd rows (`m` odd) couple through
//! both components and the even rows through the second only, so the first component's tables
//! are never read there; rows without any coupling would form uncoupled blocks, which run only
//! the restoring term. Inside a coupled row the zero entries (`n` even) stay in the tables, in
//! the SIMD lane beside a nonzero one ([`row_blocks`]).

// Index loops over the two plate-frame components and the three body axes read like the
// formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use crate::expr::{Arena, Id, SymbolKind};
use crate::integrals::{self, SymbolicMode};
use crate::lower::{Program, constant_program, runtime_program};
use crate::mechanics::{ModalTerms, PlateSymbols, Vec3};
use crate::poly::PlatePoly;
use model_spec::Spec;

/// Models with Jacobians (committed models, exports) and more modal coordinates than this are
/// emitted in the table form. Measured with `cargo xtask bench --form both` (README,
/// "Performance"), `rustc -O` on the module alone: the straight-line module with its Jacobians
/// takes 7 s at N = 18, 10 s at 24, 21 s at 32 and 405 s at 64 (the Jacobians' dense q-block,
/// `N^2` entries with their constants); the table form 1.3-1.5 s at any of these. Per call the
/// straight-line form is 1.5x faster at N = 18, equal at 24, 1.16x at 32, equal at 64.
pub const STRAIGHT_LINE_LIMIT: usize = 18;

/// Models emitted without Jacobians (the runners of `simulate`, `eval`, `sweep`, `bench`) stay
/// straight-line up to this many modal coordinates: without the Jacobians the straight-line
/// module compiles in 2-3 s at any `N <= 64`; above, its speed advantage is gone (1.3x slower
/// at N = 128, 2x at N = 200) and its compile time grows (5 s at N = 128, 9 s at N = 200).
pub const RUNNER_STRAIGHT_LINE_LIMIT: usize = crate::jacobian::MAX_MODES;

/// Which shape the emitted state functions have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// Every mode written out: one instruction per operation.
    StraightLine,
    /// Loops over constant tables for the modal part.
    Tables,
}

impl Form {
    /// The form chosen for `n` modal coordinates when none is asked for, with Jacobians.
    pub fn for_modes(n: usize) -> Form {
        Form::for_emission(n, true)
    }

    /// The form chosen for `n` modal coordinates, with or without Jacobians
    /// ([`STRAIGHT_LINE_LIMIT`], [`RUNNER_STRAIGHT_LINE_LIMIT`]).
    pub fn for_emission(n: usize, jacobians: bool) -> Form {
        let limit = if jacobians {
            STRAIGHT_LINE_LIMIT
        } else {
            RUNNER_STRAIGHT_LINE_LIMIT
        };
        if n > limit {
            Form::Tables
        } else {
            Form::StraightLine
        }
    }

    /// The spelling on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Form::StraightLine => "straight",
            Form::Tables => "tables",
        }
    }

    /// Parses the spelling of the command line.
    pub fn parse(s: &str) -> Result<Form, String> {
        match s {
            "straight" => Ok(Form::StraightLine),
            "tables" => Ok(Form::Tables),
            other => Err(format!(
                "unknown form `{other}`: expected `straight` or `tables`"
            )),
        }
    }
}

/// Lanes of one accumulator register of a modal sum in the emitted loops (SSE2: two `f64`).
/// Each accumulator is a separate array of two: one array of four lanes made the vectoriser
/// split the chains into scalar ones and shuffles (README, "Performance").
pub const SUM_LANES: usize = 2;

/// Number of such registers per modal sum and block whose rows have `cols` entries: one per
/// pair of columns, at most four. Each row adds `cols / (2 groups)` terms to each chain, so
/// the chains stay short enough for their latency to hide behind the loads.
pub fn sum_groups(cols: usize) -> usize {
    cols.div_ceil(SUM_LANES).clamp(1, 4)
}

/// The outputs of a table-filling program ([`PlateTables::fill_modes`], `fill_coupled`) of
/// plate table `t` at the spec's parameter values and mode numbers `(m, n)` (1-based grid
/// position), computed as `Model::new` computes them.
pub fn fill_values(
    program: &Program,
    spec: &Spec,
    t: &PlateTables,
    m: usize,
    n: usize,
) -> Vec<f64> {
    let sign = |k: usize| if k.is_multiple_of(2) { 1.0 } else { -1.0 };
    let row = (m - 1) * t.grid[1] + (n - 1);
    crate::lower::interpret(program, |op| match op {
        crate::lower::Operand::Param(p) => p.value(spec),
        crate::lower::Operand::ModeNumber(0) => m as f64,
        crate::lower::Operand::ModeNumber(_) => n as f64,
        crate::lower::Operand::ModeSign(0) => sign(m),
        crate::lower::Operand::ModeSign(_) => sign(n),
        crate::lower::Operand::ModeData(c) => t.mode_data[row][c],
        _ => f64::NAN,
    })
}

/// `start, start + step, ..., start + (count - 1) step` (0-based indices).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Progression {
    /// First index.
    pub start: usize,
    /// Distance between indices (1 when `count == 1`).
    pub step: usize,
    /// Number of indices.
    pub count: usize,
}

impl Progression {
    /// The `i`-th index.
    pub fn at(&self, i: usize) -> usize {
        self.start + i * self.step
    }

    /// The indices, in order.
    pub fn indices(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.count).map(|i| self.at(i))
    }
}

/// Splits sorted indices into maximal arithmetic progressions, greedily from the front.
pub fn progressions(sorted: &[usize]) -> Vec<Progression> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let start = sorted[i];
        if i + 1 == sorted.len() {
            out.push(Progression {
                start,
                step: 1,
                count: 1,
            });
            break;
        }
        let step = sorted[i + 1] - start;
        let mut count = 2;
        while i + count < sorted.len() && sorted[i + count] - sorted[i + count - 1] == step {
            count += 1;
        }
        out.push(Progression { start, step, count });
        i += count;
    }
    out
}

/// A rectangle of a plate's mode grid: rows `m - 1` in `rows`, columns `n - 1` in `cols`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Block {
    /// Row indices `m - 1`.
    pub rows: Progression,
    /// Column indices `n - 1`.
    pub cols: Progression,
    /// Where the block's entries start in the coupling tables (row-major inside the block);
    /// unused for uncoupled blocks.
    pub table_offset: usize,
    /// Whether plate-frame component `c` of the coupling is nonzero somewhere in the block
    /// (a component that vanishes on the whole block is left out of its loops).
    pub components: [bool; 2],
}

impl Block {
    /// Number of modes in the block.
    pub fn len(&self) -> usize {
        self.rows.count * self.cols.count
    }

    /// Its entries in the coupling tables: its modes, padded to an even number so that the
    /// next block starts at an even entry.
    pub fn table_len(&self) -> usize {
        self.len().next_multiple_of(2)
    }

    /// Whether the block is empty (never, for blocks made by [`row_blocks`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Covers a plate's `m1 x m2` grid by blocks of whole rows: rows are grouped by the set of
/// plate-frame components that are nonzero somewhere in the row, and each group's rows are
/// split into progressions. Rows with some nonzero component are the coupled blocks, the
/// others the uncoupled ones; both are ordered by their first row. `table_offset` counts the
/// table entries of the coupled blocks before, each block padded to an even length, so that
/// every table row starts on a 16-byte boundary when `m2` is even.
///
/// Whole rows, not the nonzero cells alone: a coupled row of a simply supported plate has
/// zeros at every other column, and leaving them out would make the loops read `q` with a
/// stride of 2. In SIMD registers of two lanes a zero multiplies in the lane beside a nonzero
/// entry at no extra instruction, while gathering strided lanes costs a shuffle per pair (README,
/// "Performance").
pub fn row_blocks(row_components: &[[bool; 2]], m2: usize) -> (Vec<Block>, Vec<Block>) {
    let mut groups: std::collections::BTreeMap<[bool; 2], Vec<usize>> = Default::default();
    for (r, comps) in row_components.iter().enumerate() {
        groups.entry(*comps).or_default().push(r);
    }
    let (mut coupled, mut uncoupled) = (Vec::new(), Vec::new());
    for (components, rows) in &groups {
        for rows in progressions(rows) {
            let b = Block {
                rows,
                cols: Progression {
                    start: 0,
                    step: 1,
                    count: m2,
                },
                table_offset: 0,
                components: *components,
            };
            if components.iter().any(|&c| c) {
                coupled.push(b);
            } else {
                uncoupled.push(b);
            }
        }
    }
    coupled.sort_by_key(|b| b.rows.start);
    uncoupled.sort_by_key(|b| b.rows.start);
    let mut offset = 0;
    for b in &mut coupled {
        b.table_offset = offset;
        offset += b.table_len();
    }
    (coupled, uncoupled)
}

/// The tables of one plate and the programs that fill them.
#[derive(Clone, Debug)]
pub struct PlateTables {
    /// Index of the plate in the spec.
    pub plate: usize,
    /// `M1, M2` (`1, M1 M2` for a Ritz basis: its modes in one row, by frequency).
    pub grid: [usize; 2],
    /// Index of the plate's first modal coordinate among all `N`.
    pub first_mode: usize,
    /// Index of the plate's first entry in the coupling tables.
    pub first_coupled: usize,
    /// Number of the plate's entries in the coupling tables (its coupled blocks, each padded to
    /// an even length).
    pub coupled_count: usize,
    /// Number of the plate's modes whose coupling is not exactly zero.
    pub nonzero_count: usize,
    /// Blocks of whole rows with a nonzero coupling; `table_offset` is global.
    pub coupled: Vec<Block>,
    /// Blocks of whole rows whose coupling is exactly zero.
    pub uncoupled: Vec<Block>,
    /// Whether plate-frame component `c` of the coupling is nonzero for some mode.
    pub components: [bool; 2],
    /// Modal sum index of `S_pc = sum_k (kappa_k / mu_k) beta_kc q_k`.
    pub elastic_sum: [Option<usize>; 2],
    /// Modal sum index of `H_pc = sum_k beta_kc qdot_k`.
    pub momentum_sum: [Option<usize>; 2],
    /// Per mode (state order), outputs `kappa_k / mu_k`, `mu_k` (and `d_k / mu_k` in a damped
    /// model), in `m`, `n`, the mode data and the parameters.
    pub fill_modes: Program,
    /// Per entry of a coupled row, outputs `beta_k1, beta_k2, (kappa/mu) beta_k1, (kappa/mu) beta_k2,
    /// beta_k1 / mu_k, beta_k2 / mu_k` (and `(d/mu) beta_k1, (d/mu) beta_k2` in a damped
    /// model; 0 for an absent component).
    pub fill_coupled: Program,
    /// Per mode of the plate (state order), the columns of [`SymbolKind::ModeData`]: for a
    /// Ritz basis `lambda, omega, ∫ phi, ∫ x1 phi, ∫ x2 phi` (`omega = sqrt(lambda)`), then
    /// the damping profile if the plate has one; empty rows for sine modes without one.
    pub mode_data: Vec<Vec<f64>>,
}

impl PlateTables {
    /// Number of the plate's modes in uncoupled blocks.
    pub fn uncoupled_count(&self) -> usize {
        self.uncoupled.iter().map(Block::len).sum()
    }
}

/// The closed forms of one plate as functions of the mode numbers, before lowering.
#[derive(Clone, Debug)]
pub struct ClosedForms {
    /// `kappa / mu = a^2 pi^4 (m^2 / l1^2 + n^2 / l2^2)^2` (`a^2 lambda_k` for a Ritz basis).
    pub frequency_squared: Id,
    /// `mu = rho l1 l2 / 4`.
    pub modal_mass: Id,
    /// `beta_1, beta_2` (plate frame).
    pub coupling: [Id; 2],
    /// `d / mu = 2 zeta a omega_hat` (0 for an undamped plate).
    pub damping_rate: Id,
}

/// The layout of the table form and where its pieces are.
#[derive(Clone, Debug)]
pub struct Tables {
    /// Per plate.
    pub plates: Vec<PlateTables>,
    /// The closed forms per plate, functions of `m`, `n` (for the report).
    pub closed_forms: Vec<ClosedForms>,
    /// Entries of each coupling table (the coupled blocks of all plates, padded).
    pub coupled: usize,
    /// Number of modal sums.
    pub sums: usize,
    /// Modal sum index of `E = sum_k mu_k (qdot_k^2 + (kappa_k / mu_k) q_k^2)`.
    pub energy_sum: usize,
    /// The plate-frame projections `v_pc = (R_p^T wdot)_c` that follow `wdot` in the outputs of
    /// the core `rhs` and `closed_loop` programs, as `(plate, component)`.
    pub projections: Vec<(usize, usize)>,
    /// The symbol of each modal sum, by index (filled by [`SummedModes::new`]).
    pub sum_symbols: Vec<Id>,
    /// Whether some plate is damped: then the model has the tables `damper` (`-d_k / mu_k`)
    /// and `damped` (`(d_k / mu_k) beta_k`), and the elastic sums read `qdot` as well.
    pub damped: bool,
}

/// Table-form Jacobians are emitted up to this many modal coordinates: their output is the
/// dense `(12 + 2N)^2` matrix (34 MB at the limit), written in full by every call; the code
/// itself does not grow with `N`.
pub const JACOBIAN_LIMIT: usize = 1024;

/// A column of a core Jacobian: what the core output is differentiated by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoreColumn {
    /// State component `X[j]`, `j < 12` (attitude and rate).
    State(usize),
    /// Torque component `f[j]`.
    Torque(usize),
    /// Modal sum `i`.
    Sum(usize),
}

/// The derivatives of a core program (outputs `dg~`, `wdot`, the projections) by the
/// attitude, rate, torque and the modal sums; the chain rule through the tables is emitted as
/// loops.
#[derive(Clone, Debug)]
pub struct CoreJacobian {
    /// `(core output, column)` of each output of `program`.
    pub entries: Vec<(usize, CoreColumn)>,
    /// The lowered derivatives.
    pub program: Program,
}

/// The three Jacobians of a table-form model.
#[derive(Clone, Debug)]
pub struct CoreJacobians {
    /// Of the closed loop, by `X`.
    pub closed_loop: CoreJacobian,
    /// Of the open loop, by `X`.
    pub rhs_state: CoreJacobian,
    /// Of the open loop, by `f`.
    pub rhs_torque: CoreJacobian,
}

/// Differentiates the core outputs and lowers the derivatives into `table`'s constants.
pub fn core_jacobians(
    arena: &mut Arena,
    table: &mut crate::lower::ConstantTable,
    tables: &Tables,
    m: &crate::mechanics::Mechanics,
) -> CoreJacobians {
    let mut one = |arena: &mut Arena, outputs: &[Id], columns: Vec<(CoreColumn, Id)>| {
        let vars: Vec<Id> = columns.iter().map(|c| c.1).collect();
        let j = crate::jacobian::jacobian(arena, outputs, &vars);
        let roots: Vec<Id> = j.entries.iter().map(|e| e.2).collect();
        let program = runtime_program(arena, table, &roots);
        CoreJacobian {
            entries: j
                .entries
                .iter()
                .map(|&(r, c, _)| (r, columns[c].0))
                .collect(),
            program,
        }
    };
    let state_and_sums: Vec<(CoreColumn, Id)> = (0..12)
        .map(|j| (CoreColumn::State(j), m.state[j]))
        .chain(
            tables
                .sum_symbols
                .iter()
                .enumerate()
                .filter(|&(i, _)| i != tables.energy_sum)
                .map(|(i, &id)| (CoreColumn::Sum(i), id)),
        )
        .collect();
    let torque: Vec<(CoreColumn, Id)> = (0..3)
        .map(|j| (CoreColumn::Torque(j), m.torque[j]))
        .collect();
    CoreJacobians {
        closed_loop: one(arena, &m.closed_loop, state_and_sums.clone()),
        rhs_state: one(arena, &m.rhs, state_and_sums),
        rhs_torque: one(arena, &m.rhs, torque),
    }
}

/// The coupling integrand in the plate frame, `det(R) ((d + x) x e3)`, components 1 and 2.
fn plate_frame_arm(arena: &mut Arena, p: &PlateSymbols) -> [PlatePoly; 2] {
    let one = arena.int(1);
    let det = arena.int(p.orientation_sign);
    let minus_det = arena.int(-p.orientation_sign);
    let x2_d2 =
        PlatePoly::constant(arena, p.offset[1]).add(arena, &PlatePoly::monomial(arena, one, 0, 1));
    let x1_d1 =
        PlatePoly::constant(arena, p.offset[0]).add(arena, &PlatePoly::monomial(arena, one, 1, 0));
    [x2_d2.scale(arena, det), x1_d1.scale(arena, minus_det)]
}

/// The closed forms of a plate with symbolic mode numbers, and the per-mode data they read
/// (one row per mode of the plate): for a Ritz basis its numbers, for a damping profile its
/// ratios.
fn closed_forms(
    arena: &mut Arena,
    spec: &Spec,
    p: usize,
    sym: &PlateSymbols,
    arm: &[PlatePoly; 2],
) -> (ClosedForms, Vec<Vec<f64>>) {
    let l = sym.size;
    let a2 = arena.pow(sym.stiffness, 2);
    let area = arena.mul2(l[0], l[1]);
    let quarter = arena.rational(1, 4);
    let modal_mass = arena.mul(&[quarter, sym.density, area]);
    let mut columns: Vec<Vec<f64>> = Vec::new();
    // Symbols are found by name: the plate in the name keeps one plate's column from
    // standing for another's.
    let mut data = |arena: &mut Arena, name: &str, values: Vec<f64>| {
        let name = format!("{name}_{}[k]", p + 1);
        let id = arena.symbol(&name, SymbolKind::ModeData(columns.len()));
        columns.push(values);
        id
    };
    let (frequency_squared, coupling, omega_hat) = if let Some(basis) = &sym.basis {
        let column = |f: &dyn Fn(&crate::ritz::RitzMode) -> f64| -> Vec<f64> {
            basis.modes.iter().map(f).collect()
        };
        let lambda = data(arena, "lambda", column(&|m| m.stiffness_ratio));
        let omega = data(arena, "omega", column(&|m| m.stiffness_ratio.sqrt()));
        let moments = [
            data(arena, "int", column(&|m| m.integral)),
            data(arena, "int_x1", column(&|m| m.first_moment[0])),
            data(arena, "int_x2", column(&|m| m.first_moment[1])),
        ];
        let coupling = [0, 1].map(|c| {
            let v = integrals::plate_polynomial_moments(arena, &arm[c], moments);
            arena.mul2(sym.density, v)
        });
        (arena.mul2(a2, lambda), coupling, omega)
    } else {
        let mode = [0, 1].map(|axis| SymbolicMode {
            number: arena.symbol(["m", "n"][axis], SymbolKind::ModeNumber(axis)),
            sign: arena.symbol(["(-1)^m", "(-1)^n"][axis], SymbolKind::ModeSign(axis)),
        });
        let pi = arena.pi();
        let pi2 = arena.pow(pi, 2);
        let t: Vec<Id> = (0..2)
            .map(|axis| {
                let m2 = arena.pow(mode[axis].number, 2);
                let inv = arena.pow(l[axis], -2);
                arena.mul2(m2, inv)
            })
            .collect();
        let sum = arena.add(&t);
        let beta = arena.mul2(pi2, sum);
        let beta2 = arena.pow(beta, 2);
        let coupling = [0, 1].map(|c| {
            let v = integrals::plate_polynomial_mode_symbolic(arena, &arm[c], l, mode);
            arena.mul2(sym.density, v)
        });
        (arena.mul2(a2, beta2), coupling, beta)
    };
    // d / mu = 2 zeta sqrt(kappa / mu) = 2 zeta a omega_hat
    let zeta = match &spec.plates[p].damping.profile {
        Some(profile) if !arena.is_zero(sym.damping) => {
            let shape = data(arena, "zeta", profile.clone());
            arena.mul2(sym.damping, shape)
        }
        _ => sym.damping,
    };
    let two = arena.int(2);
    let damping_rate = arena.mul(&[two, zeta, sym.stiffness, omega_hat]);
    let count = spec.plates[p].mode_count();
    let rows = (0..count)
        .map(|k| columns.iter().map(|c| c[k]).collect())
        .collect();
    (
        ClosedForms {
            frequency_squared,
            modal_mass,
            coupling,
            damping_rate,
        },
        rows,
    )
}

/// Lays out the tables of every plate, allocates the modal sums and lowers the programs that
/// fill the tables. Which components couple in which rows comes from the exact closed forms
/// at each concrete `(m, n)`, so an absent component or an uncoupled row means "exactly zero".
/// Every row of a simply supported plate couples (`beta_2` is nonzero at `n = 1`), and a Ritz
/// plate is one row, so no spec so far gives uncoupled blocks; their loops are kept for a
/// basis that would.
pub fn layout(arena: &mut Arena, spec: &Spec, plates: &[PlateSymbols]) -> Tables {
    let damped = plates.iter().any(|p| !arena.is_zero(p.damping));
    let mut out = Vec::new();
    let mut forms = Vec::new();
    let mut first_mode = 0;
    let mut first_coupled = 0;
    let mut sums = 0;
    let mut projections = Vec::new();
    for (p, (plate, sym)) in spec.plates.iter().zip(plates).enumerate() {
        // A Ritz plate's modes are ordered by frequency, not by a grid: one row of all of
        // them, so that its loops run over the plate in one stretch.
        let grid = if sym.basis.is_some() {
            [1, plate.mode_count()]
        } else {
            [plate.modes[0] as usize, plate.modes[1] as usize]
        };
        let arm = plate_frame_arm(arena, sym);
        let mut nonzero = [Vec::new(), Vec::new()];
        if sym.basis.is_some() {
            // The moments of a Ritz mode are numbers: no coupling is an exact zero.
            for (c, arm_c) in arm.iter().enumerate() {
                nonzero[c] = vec![!arm_c.terms.is_empty(); plate.mode_count()];
            }
        } else {
            for (m, n) in plate.mode_numbers() {
                for (c, arm_c) in arm.iter().enumerate() {
                    let v = integrals::plate_polynomial_mode(arena, arm_c, sym.size, (m, n));
                    nonzero[c].push(!arena.is_zero(v));
                }
            }
        }
        let row_components: Vec<[bool; 2]> = (0..grid[0])
            .map(|r| [0, 1].map(|c| nonzero[c][r * grid[1]..][..grid[1]].iter().any(|&v| v)))
            .collect();
        let components = [0, 1].map(|c| nonzero[c].iter().any(|&v| v));
        let (mut coupled, uncoupled) = row_blocks(&row_components, grid[1]);
        for b in &mut coupled {
            b.table_offset += first_coupled;
        }
        let coupled_count: usize = coupled.iter().map(Block::table_len).sum();
        let mut elastic_sum = [None; 2];
        let mut momentum_sum = [None; 2];
        for c in 0..2 {
            if components[c] {
                elastic_sum[c] = Some(sums);
                momentum_sum[c] = Some(sums + 1);
                sums += 2;
                projections.push((p, c));
            }
        }
        let (cf, mode_data) = closed_forms(arena, spec, p, sym, &arm);
        // A Ritz mode couples unless its moments are all zero (the basis rounds negligible
        // moments to exact zeros).
        let moments_vanish = |k: usize| {
            sym.basis.as_ref().is_some_and(|basis| {
                let mode = &basis.modes[k];
                mode.integral == 0.0 && mode.first_moment.iter().all(|&v| v == 0.0)
            })
        };
        let nonzero_count = (0..nonzero[0].len())
            .filter(|&k| (nonzero[0][k] || nonzero[1][k]) && !moments_vanish(k))
            .count();
        let mut per_mode = vec![cf.frequency_squared, cf.modal_mass];
        if damped {
            per_mode.push(cf.damping_rate);
        }
        let fill_modes = constant_program(arena, &per_mode);
        let fill_coupled = {
            let zero = arena.int(0);
            let beta = [0, 1].map(|c| if components[c] { cf.coupling[c] } else { zero });
            let elastic = beta.map(|b| arena.mul2(cf.frequency_squared, b));
            let inv_mu = arena.pow(cf.modal_mass, -1);
            let inertial = beta.map(|b| arena.mul2(b, inv_mu));
            let mut roots: Vec<Id> = beta
                .iter()
                .chain(&elastic)
                .chain(&inertial)
                .copied()
                .collect();
            if damped {
                roots.extend(beta.map(|b| arena.mul2(cf.damping_rate, b)));
            }
            constant_program(arena, &roots)
        };
        out.push(PlateTables {
            plate: p,
            grid,
            first_mode,
            first_coupled,
            coupled_count,
            nonzero_count,
            coupled,
            uncoupled,
            components,
            elastic_sum,
            momentum_sum,
            fill_modes,
            fill_coupled,
            mode_data,
        });
        forms.push(cf);
        first_mode += grid[0] * grid[1];
        first_coupled += coupled_count;
    }
    Tables {
        plates: out,
        closed_forms: forms,
        coupled: first_coupled,
        energy_sum: sums,
        sums: sums + 1,
        projections,
        sum_symbols: Vec::new(),
        damped,
    }
}

/// The modal sums as symbols, for the equations of [`crate::mechanics::equations`].
pub struct SummedModes<'a> {
    tables: &'a Tables,
    rotations: Vec<crate::mechanics::Mat3>,
    elastic: Vec<[Option<Id>; 2]>,
    momentum: Vec<[Option<Id>; 2]>,
    energy: Id,
}

impl<'a> SummedModes<'a> {
    /// The symbol of every modal sum, by index.
    pub fn symbols(&self) -> Vec<Id> {
        let mut out = vec![self.energy; self.tables.sums];
        for (t, (e, h)) in self
            .tables
            .plates
            .iter()
            .zip(self.elastic.iter().zip(&self.momentum))
        {
            for c in 0..2 {
                if let (Some(i), Some(id)) = (t.elastic_sum[c], e[c]) {
                    out[i] = id;
                }
                if let (Some(i), Some(id)) = (t.momentum_sum[c], h[c]) {
                    out[i] = id;
                }
            }
        }
        out
    }

    /// Creates the symbols of the sums.
    pub fn new(arena: &mut Arena, tables: &'a Tables, plates: &[PlateSymbols]) -> Self {
        let mut elastic = Vec::new();
        let mut momentum = Vec::new();
        for t in &tables.plates {
            let p = t.plate + 1;
            elastic.push([0, 1].map(|c| {
                t.elastic_sum[c]
                    .map(|i| arena.symbol(&format!("S{p}_{}", c + 1), SymbolKind::ModalSum(i)))
            }));
            momentum.push([0, 1].map(|c| {
                t.momentum_sum[c]
                    .map(|i| arena.symbol(&format!("H{p}_{}", c + 1), SymbolKind::ModalSum(i)))
            }));
        }
        let energy = arena.symbol("E", SymbolKind::ModalSum(tables.energy_sum));
        SummedModes {
            tables,
            rotations: plates.iter().map(|p| p.rotation).collect(),
            elastic,
            momentum,
            energy,
        }
    }

    /// `sum_p sum_c R_p[i][c] sums[p][c]`: body component `i` of plate-frame sums.
    fn to_body(&self, arena: &mut Arena, sums: &[[Option<Id>; 2]], i: usize) -> Vec<Id> {
        let mut terms = Vec::new();
        for (p, s) in sums.iter().enumerate() {
            for c in 0..2 {
                if let Some(v) = s[c] {
                    terms.push(arena.mul2(self.rotations[p][i][c], v));
                }
            }
        }
        terms
    }
}

impl ModalTerms for SummedModes<'_> {
    fn momentum(&mut self, arena: &mut Arena, i: usize) -> Vec<Id> {
        let sums = self.momentum.clone();
        self.to_body(arena, &sums, i)
    }

    fn elastic(&mut self, arena: &mut Arena, i: usize) -> Id {
        let sums = self.elastic.clone();
        let terms = self.to_body(arena, &sums, i);
        arena.add(&terms)
    }

    fn accelerations(&mut self, arena: &mut Arena, wdot: &Vec3) -> Vec<Id> {
        self.tables
            .projections
            .iter()
            .map(|&(p, c)| {
                let terms: Vec<Id> = (0..3)
                    .map(|i| arena.mul2(self.rotations[p][i][c], wdot[i]))
                    .collect();
                arena.add(&terms)
            })
            .collect()
    }

    fn energy(&mut self, arena: &mut Arena, w: &Vec3) -> Vec<Id> {
        let mut terms = Vec::new();
        for i in 0..3 {
            let h = self.momentum(arena, i);
            let h = arena.add(&h);
            terms.push(arena.mul2(w[i], h));
        }
        let half = arena.rational(1, 2);
        terms.push(arena.mul2(half, self.energy));
        terms
    }
}

/// `sum_p R_p G_p R_p^T` with the entries of `G_p` as symbols (zero for absent components):
/// the modal part of the Schur complement, summed numerically by `Model::new`.
pub fn modal_gram(
    arena: &mut Arena,
    tables: &Tables,
    plates: &[PlateSymbols],
) -> crate::mechanics::Mat3 {
    let zero = arena.int(0);
    let mut out = [[zero; 3]; 3];
    for t in &tables.plates {
        let r = plates[t.plate].rotation;
        let g = |arena: &mut Arena, a: usize, b: usize| {
            if !(t.components[a] && t.components[b]) {
                return arena.int(0);
            }
            let entry = match (a.min(b), a.max(b)) {
                (0, 0) => 0,
                (0, 1) => 1,
                _ => 2,
            };
            arena.symbol(
                &format!("G{}_{}{}", t.plate + 1, a.min(b) + 1, a.max(b) + 1),
                SymbolKind::PlateGram {
                    plate: t.plate,
                    entry,
                },
            )
        };
        for i in 0..3 {
            for j in 0..3 {
                let mut terms = vec![out[i][j]];
                for a in 0..2 {
                    for b in 0..2 {
                        let gab = g(arena, a, b);
                        terms.push(arena.mul(&[r[i][a], gab, r[j][b]]));
                    }
                }
                out[i][j] = arena.add(&terms);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progressions_are_maximal_from_the_front() {
        assert_eq!(
            progressions(&[0, 1, 2, 4, 6, 7]),
            vec![
                Progression {
                    start: 0,
                    step: 1,
                    count: 3
                },
                Progression {
                    start: 4,
                    step: 2,
                    count: 2
                },
                Progression {
                    start: 7,
                    step: 1,
                    count: 1
                },
            ]
        );
        assert!(progressions(&[]).is_empty());
    }

    #[test]
    fn simply_supported_parity_gives_row_blocks() {
        // 5 x 3 grid: odd rows (0-based 0, 2, 4) couple through both components, even rows
        // through the second one only; a row without coupling is uncoupled.
        let rows = [
            [true, true],
            [false, true],
            [true, true],
            [false, false],
            [true, true],
        ];
        let (coupled, uncoupled) = row_blocks(&rows, 3);
        assert_eq!(coupled.len(), 2);
        assert_eq!(
            coupled[0].rows,
            Progression {
                start: 0,
                step: 2,
                count: 3
            }
        );
        assert_eq!(coupled[0].components, [true, true]);
        assert_eq!(coupled[1].rows.start, 1);
        assert_eq!(coupled[1].components, [false, true]);
        // Whole rows, and table offsets even (9 entries padded to 10).
        assert!(
            coupled
                .iter()
                .all(|b| b.cols.start == 0 && b.cols.step == 1 && b.cols.count == 3)
        );
        assert_eq!(coupled[1].table_offset, 10);
        assert_eq!(uncoupled.len(), 1);
        assert_eq!(uncoupled[0].rows.start, 3);
        assert_eq!(uncoupled[0].components, [false, false]);
        // Every row is covered once.
        let mut seen = [0; 5];
        for b in coupled.iter().chain(&uncoupled) {
            for r in b.rows.indices() {
                seen[r] += 1;
            }
        }
        assert_eq!(seen, [1; 5]);
    }
}
