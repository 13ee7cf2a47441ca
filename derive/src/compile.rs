//! The chain, spelled out: spec -> mechanics -> lowered programs -> module text and report.

use crate::expr::Arena;
use crate::lower::{ConstantTable, Operand, Program, constant_program};
use crate::mechanics::{self, Mechanics};
use crate::modal::{self, Form, Tables};
use crate::params::Param;
use model_spec::Spec;
use std::collections::BTreeSet;

/// A spec derived and lowered, ready to emit.
pub struct Compiled {
    /// The spec (with any mode override applied).
    pub spec: Spec,
    /// All expressions.
    pub arena: Arena,
    /// The derived mechanics.
    pub mechanics: Mechanics,
    /// Offsets fixed at zero.
    pub structural_zeros: Vec<Param>,
    /// Parameters read by `Model::new`, sorted.
    pub used_params: Vec<Param>,
    /// Entries `(i, j)`, `i <= j`, of `inv(A)` that the constants use.
    pub used_inverse: Vec<(usize, usize)>,
    /// Outputs: the upper triangle of `L` (6), then of `S` (6).
    pub mass: Program,
    /// The constants hoisted out of the state functions.
    pub constants: ConstantTable,
    /// Outputs: the constant slots, from the parameters and `inv(A)`.
    pub constant_program: Program,
    /// Open loop `Phi(X)` under `f`.
    pub rhs: Program,
    /// The feedback `G(X)`.
    pub control: Program,
    /// Closed loop.
    pub closed_loop: Program,
    /// The Lyapunov functional.
    pub lyapunov: Program,
    /// The constant slots at the spec's default parameters and formulation, computed as
    /// `Model::new` computes them (`None` if that `A` is not positive definite).
    pub baked: Option<Vec<f64>>,
    /// Whether the Jacobians were asked for ([`Emission::jacobians`]).
    pub jacobians_requested: bool,
    /// The Jacobians of the closed and open loop, `None` above [`crate::jacobian::MAX_MODES`]
    /// modal coordinates or when not asked for.
    pub jacobians: Option<crate::jacobian::LoweredJacobians>,
    /// In the table form, the tables and their programs; the state programs above are then the
    /// core around the modal loops (inputs include the modal sums, and `rhs`, `closed_loop`
    /// end with the projections `v_pc` instead of `qdot`, `qddot`).
    pub tables: Option<Tables>,
    /// In the table form (up to [`modal::JACOBIAN_LIMIT`] modal coordinates), the derivatives
    /// of the core programs from which the Jacobians are assembled.
    pub core_jacobians: Option<modal::CoreJacobians>,
}

/// The upper triangle of a symmetric 3x3 matrix, in the order used everywhere.
pub const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// What to emit besides the state functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Emission {
    /// The shape of the state functions.
    pub form: Form,
    /// Whether to derive and emit the Jacobians (where the form and size allow). The runners
    /// of `simulate`, `eval` and `sweep` do not call them, and they are most of the emitted
    /// code of a straight-line model (their dense q-block's constants), so those builds leave
    /// them out; committed models and exports keep them.
    pub jacobians: bool,
}

impl Emission {
    /// The form `spec`'s size calls for ([`Form::for_modes`]), with Jacobians.
    pub fn for_spec(spec: &Spec) -> Emission {
        Emission {
            form: Form::for_modes(spec.modal_count()),
            jacobians: true,
        }
    }
}

/// Derives and lowers a spec in the form its size calls for ([`Form::for_modes`]).
pub fn compile(spec: &Spec) -> Compiled {
    compile_as(spec, Form::for_modes(spec.modal_count()))
}

/// Derives and lowers a spec in the given form, with Jacobians.
pub fn compile_as(spec: &Spec, form: Form) -> Compiled {
    compile_with(
        spec,
        &Emission {
            form,
            jacobians: true,
        },
    )
}

/// Derives and lowers a spec as `emission` asks.
pub fn compile_with(spec: &Spec, emission: &Emission) -> Compiled {
    match emission.form {
        Form::StraightLine => {
            let mut arena = Arena::new();
            let mechanics = mechanics::derive(&mut arena, spec);
            lower_all(spec, arena, mechanics, None, emission.jacobians)
        }
        Form::Tables => {
            let mut arena = Arena::new();
            let (mechanics, tables) = derive_tables(&mut arena, spec);
            lower_all(spec, arena, mechanics, Some(tables), emission.jacobians)
        }
    }
}

/// The modes of a table-form model that are derived one by one, for the report.
pub const REPORTED_MODES: usize = 60;

/// The mechanics of the table form: the same equations around modal sums.
fn derive_tables(arena: &mut Arena, spec: &Spec) -> (Mechanics, Tables) {
    let mut zeros = Vec::new();
    let appendages = crate::appendage::derive(arena, spec, &mut zeros, REPORTED_MODES);
    let body = mechanics::body_inertia(arena, spec, &mut zeros);
    let total_inertia = mechanics::mat_add(arena, &body, &appendages.frozen_inertia, 1);
    let paper_mass = mechanics::mat_add(arena, &total_inertia, &appendages.coupling_gram, -1);
    let appendage_frequencies = appendages.frequencies(spec);
    let groups = appendages.table_groups(arena, spec);
    let mut tables = modal::layout(arena, &groups);
    let gram = modal::modal_gram(arena, &tables, &groups);
    let schur_complement = mechanics::mat_add(arena, &total_inertia, &gram, -1);
    let inverse_mass = mechanics::inverse_mass_symbols(arena, &paper_mass, &schur_complement);
    let state = mechanics::state_symbols(arena, spec);
    let mut summed = modal::SummedModes::new(arena, &tables, &groups);
    let sum_symbols = summed.symbols();
    let eq = mechanics::equations(
        arena,
        spec,
        &state,
        &total_inertia,
        &inverse_mass,
        &mut summed,
        &mut zeros,
    );
    let mechanics = Mechanics {
        frozen_inertia: appendages.frozen_inertia,
        total_inertia,
        coupling_gram: appendages.coupling_gram,
        paper_mass,
        schur_complement,
        inverse_mass,
        modes: appendages.modes,
        structural_zeros: zeros,
        appendage_frequencies,
        rhs: eq.rhs,
        control: eq.control,
        closed_loop: eq.closed_loop,
        lyapunov: eq.lyapunov,
        state,
        torque: eq.torque,
    };
    tables.sum_symbols = sum_symbols;
    (mechanics, tables)
}

/// Lowers the derived expressions of either form.
fn lower_all(
    spec: &Spec,
    mut arena: Arena,
    mechanics: Mechanics,
    tables: Option<Tables>,
    with_jacobians: bool,
) -> Compiled {
    let mut constants = ConstantTable::default();
    let runtime = crate::lower::runtime_program;
    let rhs = runtime(&mut arena, &mut constants, &mechanics.rhs);
    let control = runtime(&mut arena, &mut constants, &mechanics.control);
    let closed_loop = runtime(&mut arena, &mut constants, &mechanics.closed_loop);
    let lyapunov = runtime(&mut arena, &mut constants, &[mechanics.lyapunov]);
    // Before the constants program: the Jacobians hoist their own constants into the table.
    let (jacobians, core_jacobians) = match &tables {
        _ if !with_jacobians => (None, None),
        None => (
            crate::jacobian::lower(&mut arena, &mut constants, &mechanics),
            None,
        ),
        Some(t) if spec.modal_count() <= modal::JACOBIAN_LIMIT => (
            None,
            Some(modal::core_jacobians(
                &mut arena,
                &mut constants,
                t,
                &mechanics,
            )),
        ),
        Some(_) => (None, None),
    };

    let masses: Vec<crate::expr::Id> = UPPER
        .iter()
        .map(|&(i, j)| mechanics.paper_mass[i][j])
        .chain(UPPER.iter().map(|&(i, j)| mechanics.schur_complement[i][j]))
        .collect();
    let mass = constant_program(&mut arena, &masses);
    let constant_program = constant_program(&mut arena, &constants.slots);

    let mut params = BTreeSet::new();
    let mut inverse = BTreeSet::new();
    let fills = tables.iter().flat_map(|t| {
        t.groups
            .iter()
            .flat_map(|p| [&p.fill_modes, &p.fill_coupled])
    });
    for program in [&mass, &constant_program].into_iter().chain(fills) {
        for op in operands(program) {
            match op {
                Operand::Param(p) => {
                    params.insert(p);
                }
                Operand::InverseMass(i, j) => {
                    inverse.insert((i, j));
                }
                _ => {}
            }
        }
    }
    let baked = match tables {
        None => model_constants(spec, &mass, &constant_program, spec.formulation)
            .map(|(_, slots)| slots),
        Some(_) => None,
    };
    Compiled {
        jacobians_requested: with_jacobians,
        baked,
        spec: spec.clone(),
        structural_zeros: mechanics.structural_zeros.clone(),
        arena,
        mechanics,
        used_params: params.into_iter().collect(),
        used_inverse: inverse.into_iter().collect(),
        mass,
        constants,
        constant_program,
        rhs,
        control,
        closed_loop,
        lyapunov,
        jacobians,
        tables,
        core_jacobians,
    }
}

impl Compiled {
    /// The shape of the state functions.
    pub fn form(&self) -> Form {
        if self.tables.is_some() {
            Form::Tables
        } else {
            Form::StraightLine
        }
    }

    /// The modal sums a program reads (table form; empty otherwise).
    pub fn modal_sums_read(program: &Program) -> BTreeSet<usize> {
        operands(program)
            .filter_map(|op| match op {
                Operand::Modal(i) => Some(i),
                _ => None,
            })
            .collect()
    }

    /// Additions and multiplications of one `closed_loop` call: the lowered program's own
    /// count, plus, in the table form, the operations of the loops (read off the layout).
    pub fn closed_loop_flops(&self) -> usize {
        let n = self.closed_loop.op_count();
        let mut flops = n.add + n.mul;
        let Some(tables) = &self.tables else {
            return flops;
        };
        let used = Compiled::modal_sums_read(&self.closed_loop);
        for t in &tables.groups {
            for b in &t.coupled {
                let comps = (0..t.width()).filter(|&c| b.components[c]).count();
                let sums = (0..t.width())
                    .filter(|&c| b.components[c])
                    .filter(|&c| t.elastic_sum[c].is_some_and(|i| used.contains(&i)))
                    .count();
                // Sums: a multiply-add per mode and component (two with damping), and per
                // sum the merge of the accumulator groups and the fold of their two lanes
                // (`2 * groups` additions).
                let per_mode = if tables.damped { 4 } else { 2 };
                let lanes = modal::SUM_LANES * modal::sum_groups(b.cols.count);
                flops += sums * (per_mode * b.len() + lanes);
                // qddot: restoring * q (plus damper * qdot), the dot product with v, and the
                // subtraction.
                let own = if tables.damped { 3 } else { 1 };
                flops += b.len() * (own + 2 * comps);
            }
            let own = if tables.damped { 3 } else { 1 };
            flops += own * t.uncoupled.iter().map(|b| b.len()).sum::<usize>();
        }
        flops
    }
}

/// The group Gram matrices `G_g` (their upper triangles row by row: 11, 12, 22 for two
/// components, 11, 12, 13, 22, 23, 33 for three; [`modal::GroupTables::gram_entries`]) at the
/// spec's parameter values, as `Model::new` sums them (by interpreting the table-filling
/// programs in the same order); empty for the straight-line form, which has no such symbols.
pub fn group_grams(c: &Compiled) -> Vec<Vec<f64>> {
    let Some(tables) = &c.tables else {
        return Vec::new();
    };
    let mut out = vec![Vec::new(); tables.groups.len()];
    for t in &tables.groups {
        let n = t.width();
        let mut gram = vec![0.0; n * (n + 1) / 2];
        let entries = t.gram_entries();
        for b in &t.coupled {
            for row in b.rows.indices() {
                for col in b.cols.indices() {
                    let v = modal::fill_values(&t.fill_coupled, &c.spec, t, row + 1, col + 1);
                    // Outputs: beta (n), elastic (n), inertial (n).
                    for &(entry, a, b) in &entries {
                        gram[entry] += v[a] * v[2 * n + b];
                    }
                }
            }
        }
        out[t.group] = gram;
    }
    out
}

/// Every operand of a program, instructions and outputs.
pub fn operands(program: &Program) -> impl Iterator<Item = Operand> + '_ {
    use crate::lower::Instr;
    program
        .instrs
        .iter()
        .flat_map(|i| match *i {
            Instr::Add(a, b) | Instr::Sub(a, b) | Instr::Mul(a, b) | Instr::Div(a, b) => vec![a, b],
            Instr::Neg(a) | Instr::Sqrt(a) => vec![a],
        })
        .chain(program.outputs.iter().copied())
}

/// What `Model::new` computes for the spec's parameter values and `formulation`, obtained by
/// interpreting the programs it runs with the same arithmetic: the mass program's outputs
/// (the upper triangles of `L`, 0..6, and `S`, 6..12) and the constant slots. `None` if that
/// `A` is not positive definite. The baked literals and the tests of emission use it.
pub fn model_constants(
    spec: &Spec,
    mass: &Program,
    constants: &Program,
    formulation: model_spec::Formulation,
) -> Option<(Vec<f64>, Vec<f64>)> {
    constants_with_grams(spec, mass, constants, formulation, &[])
}

/// As [`model_constants`] for either form of `c`: in the table form the mass program reads the
/// group Gram matrices, summed as `Model::new` sums them ([`group_grams`]).
pub fn compiled_constants(
    c: &Compiled,
    formulation: model_spec::Formulation,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let grams = group_grams(c);
    constants_with_grams(&c.spec, &c.mass, &c.constant_program, formulation, &grams)
}

/// [`model_constants`] with the Gram entries `grams[group][entry]` (NaN where absent).
fn constants_with_grams(
    spec: &Spec,
    mass: &Program,
    constants: &Program,
    formulation: model_spec::Formulation,
    grams: &[Vec<f64>],
) -> Option<(Vec<f64>, Vec<f64>)> {
    let param = |op: Operand| match op {
        Operand::Param(p) => p.value(spec),
        Operand::Gram(group, entry) => grams
            .get(group)
            .and_then(|g| g.get(entry))
            .copied()
            .unwrap_or(f64::NAN),
        _ => f64::NAN,
    };
    let masses = crate::lower::interpret(mass, param);
    let a: [f64; 6] = match formulation {
        model_spec::Formulation::Paper => masses.get(..6)?.try_into().ok()?,
        model_spec::Formulation::Consistent => masses.get(6..12)?.try_into().ok()?,
    };
    let ainv = inverse_positive_definite(a)?;
    let values = crate::lower::interpret(constants, |op| match op {
        Operand::Param(p) => p.value(spec),
        Operand::InverseMass(i, j) => {
            let k = UPPER.iter().position(|&e| e == (i, j)).unwrap_or(0);
            ainv[k]
        }
        _ => f64::NAN,
    });
    Some((masses, values))
}

/// The emitted `inverse_positive_definite`, operation for operation.
fn inverse_positive_definite(a: [f64; 6]) -> Option<[f64; 6]> {
    let [a11, a12, a13, a22, a23, a33] = a;
    let c11 = a22 * a33 - a23 * a23;
    let c12 = a13 * a23 - a12 * a33;
    let c13 = a12 * a23 - a13 * a22;
    let minors = [
        a11,
        a11 * a22 - a12 * a12,
        a11 * c11 + a12 * c12 + a13 * c13,
    ];
    if minors.iter().any(|m| m.is_nan() || *m <= 0.0) {
        return None;
    }
    let det = minors[2];
    let c22 = a11 * a33 - a13 * a13;
    let c23 = a12 * a13 - a11 * a23;
    let c33 = a11 * a22 - a12 * a12;
    Some([
        c11 / det,
        c12 / det,
        c13 / det,
        c22 / det,
        c23 / det,
        c33 / det,
    ])
}
