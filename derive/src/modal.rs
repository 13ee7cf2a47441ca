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
//!
//! Every other kind of appendage is a group of the same shape ([`TableGroup`]) with its own
//! directions: a beam's bending plane couples on two body vectors (`r x e'_c`, `e'_1 x e'_c`),
//! an appendage from modal data on the three body axes (its couplings `b_k = T^T L_k` span
//! them all). A group with `n` directions has up to `n` elastic and `n` momentum sums, `n`
//! projections of `wdot` and the `n (n + 1) / 2` entries of its Gram matrix; the coupling
//! tables are as wide as the widest group.

// Index loops over a group's components and the three body axes read like the formulas they
// transcribe.
#![allow(clippy::needless_range_loop)]

pub use crate::appendage::{ClosedForms, TableGroup};
use crate::expr::{Arena, Id, SymbolKind};
use crate::lower::{Program, constant_program, runtime_program};
use crate::mechanics::{ModalTerms, Vec3};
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
    t: &GroupTables,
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
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Block {
    /// Row indices `m - 1`.
    pub rows: Progression,
    /// Column indices `n - 1`.
    pub cols: Progression,
    /// Where the block's entries start in the coupling tables (row-major inside the block);
    /// unused for uncoupled blocks.
    pub table_offset: usize,
    /// Whether component `c` of the coupling (on the group's direction `c`) is nonzero
    /// somewhere in the block (a component that vanishes on the whole block is left out of
    /// its loops).
    pub components: Vec<bool>,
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
pub fn row_blocks(row_components: &[Vec<bool>], m2: usize) -> (Vec<Block>, Vec<Block>) {
    let mut groups: std::collections::BTreeMap<&[bool], Vec<usize>> = Default::default();
    for (r, comps) in row_components.iter().enumerate() {
        groups.entry(comps).or_default().push(r);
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
                components: components.to_vec(),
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

/// The tables of one group of modes ([`TableGroup`]: a plate, a beam's bending plane, an
/// appendage from modal data) and the programs that fill them.
#[derive(Clone, Debug)]
pub struct GroupTables {
    /// Index of the group (state order).
    pub group: usize,
    /// The appendage the group belongs to (state order).
    pub appendage: usize,
    /// The group's part of the emitted names ([`TableGroup::tag`]).
    pub tag: String,
    /// The name of its mode-data table in `Model::new`.
    pub data_name: String,
    /// Rows and columns: `M1, M2` of a sine plate, `1, n` otherwise (modes by frequency).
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
    /// Whether component `c` of the coupling (on the group's direction `c`: two for a plate
    /// or a beam plane, three for modal data) is nonzero for some mode.
    pub components: Vec<bool>,
    /// Modal sum index of `S_pc = sum_k (kappa_k / mu_k) beta_kc q_k`, per component.
    pub elastic_sum: Vec<Option<usize>>,
    /// Modal sum index of `H_pc = sum_k beta_kc qdot_k`, per component.
    pub momentum_sum: Vec<Option<usize>>,
    /// Per mode (state order), outputs `kappa_k / mu_k`, `mu_k` (and `d_k / mu_k` in a damped
    /// model), in `m`, `n`, the mode data and the parameters.
    pub fill_modes: Program,
    /// Per entry of a coupled row, outputs `beta_kc` for every component `c`, then
    /// `(kappa/mu) beta_kc`, then `beta_kc / mu_k` (and `(d/mu) beta_kc` in a damped model; 0
    /// for an absent component): `4 n` or `3 n` outputs for `n` components.
    pub fill_coupled: Program,
    /// Per mode of the group (state order), the columns of [`SymbolKind::ModeData`]: for a
    /// Ritz basis `lambda, omega, ∫ phi, ∫ x1 phi, ∫ x2 phi` (`omega = sqrt(lambda)`), for a
    /// beam plane `lambda, sigma, phi(l), l phi'(l)`, for modal data `omega, m` and the
    /// participation factors that are not zero for every mode, then the damping profile if
    /// there is one; empty rows for sine modes without one.
    pub mode_data: Vec<Vec<f64>>,
}

impl GroupTables {
    /// Number of the plate's modes in uncoupled blocks.
    pub fn uncoupled_count(&self) -> usize {
        self.uncoupled.iter().map(Block::len).sum()
    }

    /// Number of components of its couplings (its directions).
    pub fn width(&self) -> usize {
        self.components.len()
    }

    /// The pairs `(a, b)`, `a <= b`, of components whose Gram entry `G_ab` is not exactly
    /// zero, with the entry's index in the upper triangle (row by row: `11, 12, 22` for two
    /// components, `11, 12, 13, 22, 23, 33` for three).
    pub fn gram_entries(&self) -> Vec<(usize, usize, usize)> {
        let n = self.width();
        let pairs = (0..n).flat_map(|a| (a..n).map(move |b| (a, b)));
        pairs
            .enumerate()
            .filter(|&(_, (a, b))| self.components[a] && self.components[b])
            .map(|(entry, (a, b))| (entry, a, b))
            .collect()
    }
}

/// The layout of the table form and where its pieces are.
#[derive(Clone, Debug)]
pub struct Tables {
    /// Per group of modes, in state order.
    pub groups: Vec<GroupTables>,
    /// The closed forms per group, functions of `m`, `n` or the mode data (for the report).
    pub closed_forms: Vec<ClosedForms>,
    /// Entries of each coupling table (the coupled blocks of all plates, padded).
    pub coupled: usize,
    /// Number of coupling tables of each kind: the most components of any group (2 unless an
    /// appendage from modal data has 3); a group with fewer leaves the rest of its entries 0.
    pub width: usize,
    /// Number of modal sums.
    pub sums: usize,
    /// Modal sum index of `E = sum_k mu_k (qdot_k^2 + (kappa_k / mu_k) q_k^2)`.
    pub energy_sum: usize,
    /// The projections `v_gc = e_gc . wdot` on the groups' directions (for a plate the
    /// plate-frame components of `wdot`) that follow `wdot` in the outputs of the core `rhs`
    /// and `closed_loop` programs, as `(group, component)`.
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

/// Lays out the tables of every group of modes (in state order), allocates the modal sums
/// and lowers the programs that fill the tables. Which components couple in which rows comes
/// from the group's exact zeros, so an absent component or an uncoupled row means "exactly
/// zero". Every row of a simply supported plate couples (`beta_2` is nonzero at `n = 1`), and
/// other groups are one row, so no spec so far gives uncoupled blocks; their loops are kept for
/// a basis that would.
pub fn layout(arena: &mut Arena, groups: &[TableGroup]) -> Tables {
    let damped = groups.iter().any(|g| !arena.is_zero(g.forms.damping_rate));
    let mut out = Vec::new();
    let mut forms = Vec::new();
    let mut first_mode = 0;
    let mut first_coupled = 0;
    let mut sums = 0;
    let mut projections = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        let grid = g.grid;
        let nonzero = &g.nonzero;
        let row_components: Vec<Vec<bool>> = (0..grid[0])
            .map(|r| {
                nonzero
                    .iter()
                    .map(|nz| nz[r * grid[1]..][..grid[1]].iter().any(|&v| v))
                    .collect()
            })
            .collect();
        let components: Vec<bool> = nonzero.iter().map(|nz| nz.iter().any(|&v| v)).collect();
        let width = components.len();
        let (mut coupled, uncoupled) = row_blocks(&row_components, grid[1]);
        for b in &mut coupled {
            b.table_offset += first_coupled;
        }
        let coupled_count: usize = coupled.iter().map(Block::table_len).sum();
        let mut elastic_sum = vec![None; width];
        let mut momentum_sum = vec![None; width];
        for c in 0..width {
            if components[c] {
                elastic_sum[c] = Some(sums);
                momentum_sum[c] = Some(sums + 1);
                sums += 2;
                projections.push((gi, c));
            }
        }
        let cf = g.forms.clone();
        let mut per_mode = vec![cf.frequency_squared, cf.modal_mass];
        if damped {
            per_mode.push(cf.damping_rate);
        }
        let fill_modes = constant_program(arena, &per_mode);
        let fill_coupled = {
            let zero = arena.int(0);
            let beta: Vec<Id> = (0..width)
                .map(|c| if components[c] { cf.coupling[c] } else { zero })
                .collect();
            let elastic: Vec<Id> = beta
                .iter()
                .map(|&b| arena.mul2(cf.frequency_squared, b))
                .collect();
            let inv_mu = arena.pow(cf.modal_mass, -1);
            let inertial: Vec<Id> = beta.iter().map(|&b| arena.mul2(b, inv_mu)).collect();
            let mut roots: Vec<Id> = beta
                .iter()
                .chain(&elastic)
                .chain(&inertial)
                .copied()
                .collect();
            if damped {
                roots.extend(beta.iter().map(|&b| arena.mul2(cf.damping_rate, b)));
            }
            constant_program(arena, &roots)
        };
        out.push(GroupTables {
            group: gi,
            appendage: g.appendage,
            tag: g.tag.clone(),
            data_name: g.data_name.clone(),
            grid,
            first_mode,
            first_coupled,
            coupled_count,
            nonzero_count: g.coupled_modes,
            coupled,
            uncoupled,
            components,
            elastic_sum,
            momentum_sum,
            fill_modes,
            fill_coupled,
            mode_data: g.mode_data.clone(),
        });
        forms.push(cf);
        first_mode += grid[0] * grid[1];
        first_coupled += coupled_count;
    }
    Tables {
        width: out.iter().map(GroupTables::width).max().unwrap_or(2).max(2),
        groups: out,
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
    /// Per group, its directions (body vectors).
    directions: Vec<Vec<Vec3>>,
    elastic: Vec<Vec<Option<Id>>>,
    momentum: Vec<Vec<Option<Id>>>,
    energy: Id,
}

impl<'a> SummedModes<'a> {
    /// The symbol of every modal sum, by index.
    pub fn symbols(&self) -> Vec<Id> {
        let mut out = vec![self.energy; self.tables.sums];
        for (t, (e, h)) in self
            .tables
            .groups
            .iter()
            .zip(self.elastic.iter().zip(&self.momentum))
        {
            for c in 0..t.width() {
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
    pub fn new(arena: &mut Arena, tables: &'a Tables, groups: &[TableGroup]) -> Self {
        let mut elastic = Vec::new();
        let mut momentum = Vec::new();
        for t in &tables.groups {
            let tag = &t.tag;
            let sum = |arena: &mut Arena, what: &str, index: &[Option<usize>]| -> Vec<Option<Id>> {
                index
                    .iter()
                    .enumerate()
                    .map(|(c, i)| {
                        i.map(|i| {
                            arena.symbol(&format!("{what}{tag}_{}", c + 1), SymbolKind::ModalSum(i))
                        })
                    })
                    .collect()
            };
            elastic.push(sum(arena, "S", &t.elastic_sum));
            momentum.push(sum(arena, "H", &t.momentum_sum));
        }
        let energy = arena.symbol("E", SymbolKind::ModalSum(tables.energy_sum));
        SummedModes {
            tables,
            directions: groups.iter().map(|g| g.directions.clone()).collect(),
            elastic,
            momentum,
            energy,
        }
    }

    /// `sum_g sum_c e_gc[i] sums[g][c]`: body component `i` of the groups' sums.
    fn to_body(&self, arena: &mut Arena, sums: &[Vec<Option<Id>>], i: usize) -> Vec<Id> {
        let mut terms = Vec::new();
        for (g, s) in sums.iter().enumerate() {
            for (c, sum) in s.iter().enumerate() {
                if let Some(v) = *sum {
                    terms.push(arena.mul2(self.directions[g][c][i], v));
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
            .map(|&(g, c)| {
                let terms: Vec<Id> = (0..3)
                    .map(|i| arena.mul2(self.directions[g][c][i], wdot[i]))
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

/// `sum_g D_g G_g D_g^T` with the entries of the group Gram matrices
/// `G_g = sum_k beta_k beta_k^T / mu_k` as symbols (zero for absent components) and `D_g` the
/// group's directions as columns: the modal part of the Schur complement, summed numerically
/// by `Model::new`. Entry `(a, b)`, `a <= b`, of `G_g` is [`GroupTables::gram_entries`]'s.
pub fn modal_gram(
    arena: &mut Arena,
    tables: &Tables,
    groups: &[TableGroup],
) -> crate::mechanics::Mat3 {
    let zero = arena.int(0);
    let mut out = [[zero; 3]; 3];
    for t in &tables.groups {
        let d = &groups[t.group].directions;
        let entries = t.gram_entries();
        let g = |arena: &mut Arena, a: usize, b: usize| {
            let (lo, hi) = (a.min(b), a.max(b));
            let Some(&(entry, _, _)) = entries.iter().find(|e| (e.1, e.2) == (lo, hi)) else {
                return arena.int(0);
            };
            arena.symbol(
                &format!("G{}_{}{}", t.tag, a.min(b) + 1, a.max(b) + 1),
                SymbolKind::GroupGram {
                    group: t.group,
                    entry,
                },
            )
        };
        for i in 0..3 {
            for j in 0..3 {
                let mut terms = vec![out[i][j]];
                for a in 0..t.width() {
                    for b in 0..t.width() {
                        let gab = g(arena, a, b);
                        terms.push(arena.mul(&[d[a][i], gab, d[b][j]]));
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
        ]
        .map(|r| r.to_vec());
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
