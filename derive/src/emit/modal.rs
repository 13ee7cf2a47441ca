//! Emission of the table form ([`crate::modal`]): the `Model` with its constant tables,
//! a constructor that fills them in loops over the mode numbers, and state functions whose
//! modal part is loops over the tables around the straight-line core.
//!
//! Loop shapes are chosen for the vectoriser: structure of arrays; per block row one slice of
//! exact length is taken for every array (one bounds check per row, none in the inner loop);
//! reductions accumulate into up to four two-lane groups per block (consecutive column pairs
//! go to consecutive groups), so the inner loop has no loop-carried dependency and needs no
//! reassociation; the groups are added lane by lane, then the lanes in order, at the end. The
//! tables are 16-byte aligned and, when a plate's rows have an even length, its block rows
//! start at even entries of the coupling tables, so the pairs are memory operands of SSE2
//! arithmetic.

use super::{Constructor, Context, idx, operand, statements, statements_storing};
use crate::compile::Compiled;
use crate::lower::{Operand, Program};
use crate::modal::{Block, GroupTables, SUM_LANES as LANES, Tables};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};
use std::collections::BTreeSet;

/// The global state-order index of the first mode of row `r` of a block, and the span of
/// modes one block row covers.
fn row_geometry(t: &GroupTables, b: &Block) -> (usize, usize, usize) {
    let m2 = t.grid[1];
    let first = t.first_mode + b.rows.start * m2 + b.cols.start;
    let row_stride = b.rows.step * m2;
    let span = (b.cols.count - 1) * b.cols.step + 1;
    (first, row_stride, span)
}

/// The index expression of column `j` inside a row slice.
fn column(step: usize) -> TokenStream {
    if step == 1 {
        quote!(j)
    } else {
        let s = idx(step);
        quote!(j * #s)
    }
}

/// Loops computing the modal sums in `used` (elastic and momentum sums of each plate and the
/// energy sum), as locals `s<i>`.
fn sum_loops(tables: &Tables, used: &BTreeSet<usize>) -> TokenStream {
    let mut body = TokenStream::new();
    for &i in used {
        let s = format_ident!("s{}", i);
        // Sums start at -0.0, the identity of IEEE addition (-0.0 + x == x for every x, while
        // 0.0 + -0.0 is 0.0): the compiler then drops the first addition of every chain, and
        // the vectoriser no longer reorders lanes around it (measured at 10x10: 60 fewer lane
        // swaps).
        body.extend(quote!(let mut #s = -0.0f64;));
    }
    for t in &tables.groups {
        // (sum index, component, its terms: (table, reads q or qdot)); with damping the
        // elastic sums gain `(d_k / mu_k) beta_k qdot_k`.
        type Terms = Vec<(TokenStream, bool)>;
        let mut plate_parts: Vec<(usize, usize, Terms)> = Vec::new();
        for c in 0..t.width() {
            let ci = idx(c);
            if let Some(i) = t.elastic_sum[c].filter(|i| used.contains(i)) {
                let mut terms = vec![(quote!(self.elastic[#ci]), true)];
                if tables.damped {
                    terms.push((quote!(self.damped[#ci]), false));
                }
                plate_parts.push((i, c, terms));
            }
            if let Some(i) = t.momentum_sum[c].filter(|i| used.contains(i)) {
                plate_parts.push((i, c, vec![(quote!(self.coupling[#ci]), false)]));
            }
        }
        for b in &t.coupled {
            let parts: Vec<(usize, Terms)> = plate_parts
                .iter()
                .filter(|p| b.components[p.1])
                .map(|p| (p.0, p.2.clone()))
                .collect();
            if parts.is_empty() {
                continue;
            }
            let (first, row_stride, span) = row_geometry(t, b);
            let (rows, cols) = (idx(b.rows.count), idx(b.cols.count));
            let (first, row_stride, span, offset) =
                (idx(first), idx(row_stride), idx(span), idx(b.table_offset));
            let col = column(b.cols.step);
            let group_count = crate::modal::sum_groups(b.cols.count);
            let groups = idx(group_count);
            let mut lanes = TokenStream::new();
            let mut slices = TokenStream::new();
            let mut step = TokenStream::new();
            let mut fold = TokenStream::new();
            let mut merge = TokenStream::new();
            let needs_q = parts.iter().any(|p| p.1.iter().any(|t| t.1));
            let needs_qdot = parts.iter().any(|p| p.1.iter().any(|t| !t.1));
            if needs_q {
                slices.extend(quote!(let qr = &q[base..][..#span];));
            }
            if needs_qdot {
                slices.extend(quote!(let qdr = &qdot[base..][..#span];));
            }
            for (i, terms) in &parts {
                let lane = format_ident!("lane{}", i);
                let s = format_ident!("s{}", i);
                lanes.extend(quote!(let mut #lane = [[-0.0f64; LANES]; #groups];));
                let mut products = Vec::new();
                for (n, (table, reads_q)) in terms.iter().enumerate() {
                    let tab = format_ident!("{}{}", ["tab", "tabd"][n], i);
                    slices.extend(quote!(let #tab = &#table[t..][..#cols];));
                    let x = if *reads_q { quote!(qr) } else { quote!(qdr) };
                    products.push(quote!(#tab[j] * #x[#col]));
                }
                step.extend(quote!(#lane[g][l] += #(#products)+*;));
                merge.extend(quote!(#lane[0][l] += #lane[g][l];));
                fold.extend(quote!(#s += #lane[0][l];));
            }
            let chunk = LANES * group_count;
            let full = idx(b.cols.count / chunk);
            let rest = idx(b.cols.count % chunk);
            let done = idx(b.cols.count / chunk * chunk);
            let remainder = if b.cols.count % chunk == 0 {
                TokenStream::new()
            } else {
                quote! {
                    for e in 0..#rest {
                        let (g, l) = (e / LANES, e % LANES);
                        let j = #done + e;
                        #step
                    }
                }
            };
            body.extend(quote! {
                {
                    #lanes
                    for r in 0..#rows {
                        let base = #first + r * #row_stride;
                        let t = #offset + r * #cols;
                        #slices
                        for c in 0..#full {
                            for g in 0..#groups {
                                for l in 0..LANES {
                                    let j = (c * #groups + g) * LANES + l;
                                    #step
                                }
                            }
                        }
                        #remainder
                    }
                    // The groups are added lane by lane first (vector additions), then the
                    // two lanes of the first.
                    for g in 1..#groups {
                        for l in 0..LANES {
                            #merge
                        }
                    }
                    for l in 0..LANES {
                        #fold
                    }
                }
            });
        }
    }
    if used.contains(&tables.energy_sum) {
        let s = format_ident!("s{}", tables.energy_sum);
        body.extend(quote! {
            for k in 0..MODES {
                #s += self.modal_mass[k] * (qdot[k] * qdot[k] - self.restoring[k] * (q[k] * q[k]));
            }
        });
    }
    body
}

/// Loops writing `qddot_k = -(kappa_k q_k + d_k qdot_k) / mu_k - (beta_k / mu_k) . v_p` into
/// `dqd` (`d_k` only in a damped model), with the
/// projections `v_pc` as locals `v<j>` (index into `tables.projections`). Long because it is
/// mostly the `quote!` of the emitted loops, one per kind of block of the layout.
fn accelerations(tables: &Tables) -> TokenStream {
    let mut body = TokenStream::new();
    // A mode's own acceleration `-(kappa q + d qdot) / mu`, at row-slice index `i`, and the
    // slices it reads besides `qr` and `restoring`.
    let own = |i: TokenStream| {
        if tables.damped {
            quote!(restoring[#i] * qr[#i] + damper[#i] * qdr[#i])
        } else {
            quote!(restoring[#i] * qr[#i])
        }
    };
    let own_slices = |span: &proc_macro2::Literal| {
        if tables.damped {
            quote! {
                let qdr = &qdot[base..][..#span];
                let damper = &self.damper[base..][..#span];
            }
        } else {
            TokenStream::new()
        }
    };
    for t in &tables.groups {
        let terms: Vec<(usize, usize)> = tables
            .projections
            .iter()
            .enumerate()
            .filter(|(_, (p, _))| *p == t.group)
            .map(|(j, &(_, c))| (j, c))
            .collect();
        for b in &t.coupled {
            let mut slices = TokenStream::new();
            let mut dots = Vec::new();
            for &(j, c) in terms.iter().filter(|(_, c)| b.components[*c]) {
                let tab = format_ident!("inertial{}", c);
                let v = format_ident!("v{}", j);
                let ci = idx(c);
                let cols = idx(b.cols.count);
                slices.extend(quote!(let #tab = &self.inertial[#ci][t..][..#cols];));
                dots.push(quote!(#tab[j] * #v));
            }
            let offset = idx(b.table_offset);
            let cols = idx(b.cols.count);
            let (first, row_stride, span) = row_geometry(t, b);
            let rows = idx(b.rows.count);
            let (first, row_stride, span) = (idx(first), idx(row_stride), idx(span));
            let col = column(b.cols.step);
            let extra = own_slices(&span);
            let own_i = own(quote!(i));
            body.extend(quote! {
                for r in 0..#rows {
                    let base = #first + r * #row_stride;
                    let t = #offset + r * #cols;
                    let qr = &q[base..][..#span];
                    let restoring = &self.restoring[base..][..#span];
                    #extra
                    let out = &mut dqd[base..][..#span];
                    #slices
                    for j in 0..#cols {
                        let i = #col;
                        out[i] = #own_i - (#(#dots)+*);
                    }
                }
            });
        }
        for b in &t.uncoupled {
            let (first, row_stride, span) = row_geometry(t, b);
            let (rows, cols) = (idx(b.rows.count), idx(b.cols.count));
            let (first, row_stride, span) = (idx(first), idx(row_stride), idx(span));
            let col = column(b.cols.step);
            let extra = own_slices(&span);
            let own_i = own(quote!(i));
            body.extend(quote! {
                for r in 0..#rows {
                    let base = #first + r * #row_stride;
                    let qr = &q[base..][..#span];
                    let restoring = &self.restoring[base..][..#span];
                    #extra
                    let out = &mut dqd[base..][..#span];
                    for j in 0..#cols {
                        let i = #col;
                        out[i] = #own_i;
                    }
                }
            });
        }
    }
    body
}

/// The elastic and the momentum sums of every plate.
fn sum_sets(tables: &Tables) -> (BTreeSet<usize>, BTreeSet<usize>) {
    let mut elastic = BTreeSet::new();
    let mut momentum = BTreeSet::new();
    for t in &tables.groups {
        elastic.extend(t.elastic_sum.iter().flatten());
        momentum.extend(t.momentum_sum.iter().flatten());
    }
    (elastic, momentum)
}

/// The helper methods shared by the state functions and the Jacobians: the elastic sums, the
/// momentum sums and the plate accelerations, each emitted once and not inlined (one copy to
/// compile, whatever number of functions use it).
fn helpers(tables: &Tables) -> TokenStream {
    let (elastic, momentum) = sum_sets(tables);
    let one = |set: &BTreeSet<usize>| {
        let body = sum_loops(tables, set);
        let values: Vec<TokenStream> = (0..tables.sums)
            .map(|i| {
                if set.contains(&i) {
                    let s = format_ident!("s{}", i);
                    quote!(#s)
                } else {
                    quote!(0.0)
                }
            })
            .collect();
        quote! {
            let (q, qdot) = x[12..].split_at(MODES);
            let _ = (q, qdot);
            #body
            [#(#values),*]
        }
    };
    let elastic_body = one(&elastic);
    let momentum_body = one(&momentum);
    let accelerations = accelerations(tables);
    let qdot_slice = if tables.damped {
        quote!(let qdot = &x[12 + MODES..];)
    } else {
        TokenStream::new()
    };
    let v_names: Vec<proc_macro2::Ident> = (0..tables.projections.len())
        .map(|j| format_ident!("v{}", j))
        .collect();
    quote! {
        /// `S_pc = sum_k beta_kc (kappa_k q_k + d_k qdot_k) / mu_k` of every plate and
        /// component (the other entries 0; `d_k = 0` without damping).
        #[inline(always)]
        fn elastic_sums_inline(&self, x: &[f64; DIM]) -> [f64; SUMS] {
            #elastic_body
        }

        /// [`Model::elastic_sums_inline`], compiled once for the functions that are not hot.
        #[inline(never)]
        fn elastic_sums(&self, x: &[f64; DIM]) -> [f64; SUMS] {
            self.elastic_sums_inline(x)
        }

        /// `H_pc = sum_k beta_kc qdot_k` of every plate and component (the other entries 0).
        #[inline(never)]
        fn momentum_sums(&self, x: &[f64; DIM]) -> [f64; SUMS] {
            #momentum_body
        }

        /// `qddot_k = -(kappa_k q_k + d_k qdot_k) / mu_k - (beta_k / mu_k) . v_p` into `dx`,
        /// from the projections `v_pc = (R_p^T wdot)_c` (`d_k = 0` without damping).
        #[inline(always)]
        fn accelerations_inline(&self, x: &[f64; DIM], v: &[f64; PROJECTIONS], dx: &mut [f64; DIM]) {
            let [#(#v_names),*] = *v;
            let q = &x[12..12 + MODES];
            #qdot_slice
            let dqd = &mut dx[12 + MODES..];
            #accelerations
        }

        /// [`Model::accelerations_inline`], compiled once for the functions that are not hot.
        #[inline(never)]
        fn accelerations(&self, x: &[f64; DIM], v: &[f64; PROJECTIONS], dx: &mut [f64; DIM]) {
            self.accelerations_inline(x, v, dx)
        }
    }
}

/// Calls of the sum helpers for the sums in `used`, bound to locals `s<i>`; the energy sum (of
/// `lyapunov` only) is a loop in place.
fn sums(tables: &Tables, used: &BTreeSet<usize>) -> TokenStream {
    sums_calling(tables, used, false)
}

/// As [`sums`]; `hot` calls the inlined copy of the elastic sums (for `closed_loop_into`, the
/// function a simulation calls).
fn sums_calling(tables: &Tables, used: &BTreeSet<usize>, hot: bool) -> TokenStream {
    let (elastic, momentum) = sum_sets(tables);
    let mut body = TokenStream::new();
    let elastic_call = if hot {
        quote!(self.elastic_sums_inline(x))
    } else {
        quote!(self.elastic_sums(x))
    };
    for (set, call) in [
        (&elastic, elastic_call),
        (&momentum, quote!(self.momentum_sums(x))),
    ] {
        let wanted: Vec<usize> = used.intersection(set).copied().collect();
        if wanted.is_empty() {
            continue;
        }
        let names: Vec<proc_macro2::Ident> =
            wanted.iter().map(|i| format_ident!("s{}", i)).collect();
        let indices: Vec<proc_macro2::Literal> = wanted.iter().map(|&i| idx(i)).collect();
        body.extend(quote! {{
            let sums = #call;
            (#(#names),*,) = (#(sums[#indices]),*,);
        }});
        let decl: Vec<TokenStream> = names.iter().map(|n| quote!(let #n: f64;)).collect();
        body = quote!(#(#decl)* #body);
    }
    if used.contains(&tables.energy_sum) {
        let energy: BTreeSet<usize> = [tables.energy_sum].into();
        body.extend(sum_loops(tables, &energy));
    }
    body
}

/// The body of `rhs_into` / `closed_loop_into`: sums, the core (storing `dx[0..12]`, binding
/// the projections), `qdot`, and the plate accelerations.
fn state_derivative(tables: &Tables, core: &Program, hot: bool) -> TokenStream {
    let sums = sums_calling(tables, &Compiled::modal_sums_read(core), hot);
    let accelerations = if hot {
        quote!(accelerations_inline)
    } else {
        quote!(accelerations)
    };
    let stored = Program {
        instrs: core.instrs.clone(),
        outputs: core.outputs[..12].to_vec(),
    };
    let core_body = statements_storing(&stored, Context::StateFunction, "dx");
    let projections: Vec<TokenStream> = core.outputs[12..]
        .iter()
        .enumerate()
        .map(|(j, &op)| {
            let v = format_ident!("v{}", j);
            let value = operand(op, "t", Context::StateFunction);
            quote!(let #v = #value;)
        })
        .collect();
    let v_names: Vec<proc_macro2::Ident> = (0..core.outputs.len() - 12)
        .map(|j| format_ident!("v{}", j))
        .collect();
    quote! {
        #sums
        #core_body
        #(#projections)*
        dx[12..12 + MODES].copy_from_slice(&x[12 + MODES..]);
        self.#accelerations(x, &[#(#v_names),*], dx);
    }
}

/// The statements of a table-filling program inside the loops of `Model::new`, its outputs
/// written by `store(k, value)`; `mode_m`, `mode_n` and the signs are defined when used.
fn fill(
    program: &Program,
    prefix: &str,
    m: TokenStream,
    n: TokenStream,
    data: &TokenStream,
) -> (TokenStream, Vec<TokenStream>) {
    let ops: BTreeSet<String> = crate::compile::operands(program)
        .filter_map(|op| match op {
            Operand::ModeNumber(a) => Some(format!("n{a}")),
            Operand::ModeSign(a) => Some(format!("s{a}")),
            Operand::ModeData(_) => Some("data".to_string()),
            _ => None,
        })
        .collect();
    let mut head = TokenStream::new();
    if ops.contains("data") {
        head.extend(quote!(let mode_data = &#data;));
    }
    for (a, number) in [m, n].iter().enumerate() {
        if ops.contains(&format!("n{a}")) {
            let id = format_ident!("{}", ["mode_m", "mode_n"][a]);
            head.extend(quote!(let #id = (#number) as f64;));
        }
        if ops.contains(&format!("s{a}")) {
            let id = format_ident!("{}", ["sign_m", "sign_n"][a]);
            head.extend(quote!(let #id = if (#number) % 2 == 0 { 1.0f64 } else { -1.0f64 };));
        }
    }
    let (body, out) = statements(program, prefix, Context::Constructor);
    (quote!(#head #body), out)
}

/// The table-filling loops of `Model::new` and the plate Gram sums.
fn fill_tables(tables: &Tables) -> TokenStream {
    let mut body = TokenStream::new();
    for t in &tables.groups {
        let (m1, m2) = (idx(t.grid[0]), idx(t.grid[1]));
        let first = idx(t.first_mode);
        // The plate's per-mode numbers (a Ritz basis, a damping profile), as a table of
        // `Model::new`, one row per mode.
        let data_name = format_ident!("{}", t.data_name);
        let width = t.mode_data.first().map_or(0, Vec::len);
        if width > 0 {
            let rows: Vec<TokenStream> = t
                .mode_data
                .iter()
                .map(|row| {
                    let v = row.iter().map(|&x| super::literal(x));
                    quote!([#(#v),*])
                })
                .collect();
            let (width, count) = (idx(width), idx(t.mode_data.len()));
            body.extend(quote! {
                const #data_name: [[f64; #width]; #count] = [#(#rows),*];
            });
        }
        let data = quote!(#data_name[(m - 1) * #m2 + (n - 1)]);
        let (fill_modes, out) = fill(&t.fill_modes, "f", quote!(m), quote!(n), &data);
        let (w2, mu) = (&out[0], &out[1]);
        let damper = out
            .get(2)
            .map(|d| quote!(damper[k] = -(#d);))
            .unwrap_or_default();
        body.extend(quote! {
            for m in 1..=#m1 {
                for n in 1..=#m2 {
                    let k = #first + (m - 1) * #m2 + (n - 1);
                    #fill_modes
                    restoring[k] = -(#w2);
                    modal_mass[k] = #mu;
                    #damper
                }
            }
        });
        // One copy of the coupled closed forms per plate, run over the plate's blocks given
        // as data: `(first m, step, rows, first n, step, columns, table offset)`.
        let blocks: Vec<TokenStream> = t
            .coupled
            .iter()
            .map(|b| {
                let v = [
                    b.rows.start + 1,
                    b.rows.step,
                    b.rows.count,
                    b.cols.start + 1,
                    b.cols.step,
                    b.cols.count,
                    b.table_offset,
                ]
                .map(idx);
                quote!([#(#v),*])
            })
            .collect();
        let n_blocks = idx(t.coupled.len());
        let (fill_coupled, out) = fill(&t.fill_coupled, "f", quote!(m), quote!(n), &data);
        // The outputs come table by table, one per component of the group (a narrower group
        // than the tables leaves its last table's entries 0).
        let width = t.width();
        let mut stores: Vec<TokenStream> = Vec::new();
        for (k, name) in ["coupling", "elastic", "inertial", "damped"]
            .iter()
            .take(out.len() / width)
            .enumerate()
        {
            let name = format_ident!("{}", name);
            for c in 0..width {
                let (ci, value) = (idx(c), &out[width * k + c]);
                stores.push(quote!(#name[#ci][t] = #value;));
            }
        }
        if !t.coupled.is_empty() {
            body.extend(quote! {
                let blocks: [[usize; 7]; #n_blocks] = [#(#blocks),*];
                for [m0, ms, rows, n0, ns, cols, offset] in blocks {
                    for r in 0..rows {
                        let m = m0 + r * ms;
                        for j in 0..cols {
                            let n = n0 + j * ns;
                            let t = offset + r * cols + j;
                            #fill_coupled
                            #(#stores)*
                        }
                    }
                }
            });
        }
        // G_p = sum_k beta_k beta_k^T / mu_k over the plate's table entries (the zeros of
        // coupled rows and the padding add exact zeros).
        let (lo, hi) = (idx(t.first_coupled), idx(t.first_coupled + t.coupled_count));
        for (entry, ca, cb) in t.gram_entries() {
            let g = format_ident!("gram{}_{}", t.group + 1, entry);
            let (ca, cb) = (idx(ca), idx(cb));
            body.extend(quote! {
                let mut #g = 0.0f64;
                for t in #lo..#hi {
                    #g += coupling[#ca][t] * inertial[#cb][t];
                }
            });
        }
    }
    body
}

/// The `Model` of the table form: struct, constructor and state functions. Long because it is
/// one `quote!` of the emitted struct and its methods, which reads best in one piece.
pub(crate) fn model(c: &Compiled, tables: &Tables, k: &Constructor) -> TokenStream {
    let Constructor {
        head,
        constants,
        const_names,
    } = k;
    let coupled = idx(tables.coupled);
    let width = idx(tables.width);
    let lanes = idx(LANES);
    let n_sums = idx(tables.sums);
    let n_projections = idx(tables.projections.len());
    let helper_fns = helpers(tables);
    // The tables of plates and beams have two components; modal data adds a third.
    let coupling_doc = if tables.width == 2 {
        " `beta_k` (plate frame, components 1 and 2; `b_k = R_p beta_k`).".to_string()
    } else {
        format!(
            " `beta_k` (components 1 to {} on the group's directions: a plate's in-plane axes, a \
             beam plane's two, the body axes for modal data; `b_k = sum_c beta_kc e_c`).",
            tables.width
        )
    };
    let core_rows = if c.core_jacobians.is_some() {
        quote! {
            /// Rows of the core: `dg~` (9), `wdot` (3), the projections.
            const CORE_ROWS: usize = 12 + PROJECTIONS;
        }
    } else {
        TokenStream::new()
    };
    let fill = fill_tables(tables);
    let (damping_fields, damping_locals, damping_init) = if tables.damped {
        (
            quote! {
                /// `-d_k / mu_k`, state order: the damping acceleration of `q_k` per unit
                /// rate (stored negated, as `restoring`).
                damper: Table<MODES>,
                /// `(d_k / mu_k) beta_k`.
                damped: [Table<COUPLED>; #width],
            },
            quote! {
                let mut damper = [0.0f64; MODES];
                let mut damped = [[0.0f64; COUPLED]; #width];
            },
            quote!(damper: Table(damper), damped: damped.map(Table),),
        )
    } else {
        Default::default()
    };
    let rhs_body = state_derivative(tables, &c.rhs, false);
    let cl_body = state_derivative(tables, &c.closed_loop, true);
    let ctl_sums = sums(tables, &Compiled::modal_sums_read(&c.control));
    let (ctl_body, ctl_out) = statements(&c.control, "t", Context::StateFunction);
    let v_sums = sums(tables, &Compiled::modal_sums_read(&c.lyapunov));
    let (v_body, v_out) = statements(&c.lyapunov, "t", Context::StateFunction);
    let v_out = &v_out[0];
    let jacobian_fns = c
        .core_jacobians
        .as_ref()
        .map(|j| jacobians(tables, j))
        .unwrap_or_default();
    let plates = &tables.groups;
    let loops_doc = format!(
        "Cost per call: the straight-line core ({} operations) and loops over the tables: \
         {} modes with a nonzero coupling, in coupled rows of {} table entries in {} blocks; \
         {} uncoupled modes in {} blocks.",
        c.closed_loop.instrs.len(),
        plates.iter().map(|t| t.nonzero_count).sum::<usize>(),
        tables.coupled,
        plates.iter().map(|t| t.coupled.len()).sum::<usize>(),
        plates
            .iter()
            .map(GroupTables::uncoupled_count)
            .sum::<usize>(),
        plates.iter().map(|t| t.uncoupled.len()).sum::<usize>(),
    );
    quote! {
        /// Entries of each coupling table: the coupled rows of every plate (their modes with
        /// a zero coupling included), each block padded to an even length.
        pub const COUPLED: usize = #coupled;
        /// Lanes of one accumulator of a modal sum (an SSE2 register of two `f64`).
        const LANES: usize = #lanes;
        /// Number of modal sums (elastic and momentum per plate and component, and the energy).
        const SUMS: usize = #n_sums;
        /// Number of plate-frame projections `v_pc` of `wdot`.
        const PROJECTIONS: usize = #n_projections;
        #core_rows

        /// A model with its closed forms evaluated for one set of parameters: the constants of
        /// the straight-line core and the modal tables (structure of arrays). The coupling
        /// tables hold the coupled rows only, plate by plate, block by block.
        #[derive(Clone, Debug)]
        pub struct Model {
            c: [f64; CONSTANTS],
            formulation: Formulation,
            /// `-kappa_k / mu_k`, state order: the restoring acceleration of `q_k` per unit
            /// deflection (stored negated, which saves a negation per mode and call).
            restoring: Table<MODES>,
            /// `mu_k`, state order.
            modal_mass: [f64; MODES],
            #[doc = #coupling_doc]
            coupling: [Table<COUPLED>; #width],
            /// `(kappa_k / mu_k) beta_k`.
            elastic: [Table<COUPLED>; #width],
            /// `beta_k / mu_k`.
            inertial: [Table<COUPLED>; #width],
            #damping_fields
        }

        /// The entries of a modal table, aligned to 16 bytes: where a block row starts at an
        /// even index (every row of the coupling tables when the rows have an even length),
        /// a loop reads two entries as the memory operand of one SSE2 instruction instead of
        /// a separate unaligned load.
        #[derive(Clone, Debug)]
        #[repr(C, align(16))]
        struct Table<const N: usize>([f64; N]);

        impl<const N: usize> core::ops::Deref for Table<N> {
            type Target = [f64; N];
            fn deref(&self) -> &[f64; N] {
                &self.0
            }
        }

        impl Model {
            /// Evaluates the closed forms once (the modal tables in loops over the mode
            /// numbers); refuses parameters that are not physical and an `A` that is not
            /// positive definite.
            pub fn new(params: &Params) -> Result<Model, Error> {
                #head
                let mut restoring = [0.0f64; MODES];
                let mut modal_mass = [0.0f64; MODES];
                let mut coupling = [[0.0f64; COUPLED]; #width];
                let mut elastic = [[0.0f64; COUPLED]; #width];
                let mut inertial = [[0.0f64; COUPLED]; #width];
                #damping_locals
                #fill
                #constants
                Ok(Model {
                    c: [#(#const_names),*],
                    formulation: params.formulation,
                    restoring: Table(restoring),
                    modal_mass,
                    coupling: coupling.map(Table),
                    elastic: elastic.map(Table),
                    inertial: inertial.map(Table),
                    #damping_init
                })
            }

            /// The formulation this model was built with.
            pub fn formulation(&self) -> Formulation {
                self.formulation
            }

            /// The precomputed constants of the straight-line core.
            pub fn constants(&self) -> &[f64; CONSTANTS] {
                &self.c
            }

            #[doc = "Open-loop right-hand side `Phi(X)` under the torque `f`, written into `dx`."]
            #[doc = #loops_doc]
            pub fn rhs_into(&self, x: &[f64; DIM], f: &[f64; 3], dx: &mut [f64; DIM]) {
                #rhs_body
            }

            /// Open-loop right-hand side `Phi(X)` under the torque `f`.
            pub fn rhs(&self, x: &[f64; DIM], f: &[f64; 3]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.rhs_into(x, f, &mut dx);
                dx
            }

            /// The feedback `G(X) = -k w + w x K + tau`.
            pub fn control(&self, x: &[f64; DIM]) -> [f64; 3] {
                #ctl_sums
                #ctl_body
                [#(#ctl_out),*]
            }

            #[doc = "Closed-loop right-hand side `Phi(X)` with `f = G(X)`, written into `dx`."]
            #[doc = #loops_doc]
            pub fn closed_loop_into(&self, x: &[f64; DIM], dx: &mut [f64; DIM]) {
                #cl_body
            }

            /// Closed-loop right-hand side `Phi(X)` with `f = G(X)`.
            pub fn closed_loop(&self, x: &[f64; DIM]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.closed_loop_into(x, &mut dx);
                dx
            }

            /// The Lyapunov functional `V(X)`.
            pub fn lyapunov(&self, x: &[f64; DIM]) -> f64 {
                let (q, qdot) = x[12..].split_at(MODES);
                #v_sums
                #v_body
                #v_out
            }

            #jacobian_fns

            #helper_fns
        }
    }
}

/// What a modal sum is: its plate, plate-frame component, and whether it sums over `q`
/// (elastic) or `qdot` (momentum).
fn sum_meaning(tables: &Tables, i: usize) -> Option<(&GroupTables, usize, bool)> {
    tables.groups.iter().find_map(|t| {
        (0..t.width()).find_map(|c| {
            if t.elastic_sum[c] == Some(i) {
                Some((t, c, true))
            } else if t.momentum_sum[c] == Some(i) {
                Some((t, c, false))
            } else {
                None
            }
        })
    })
}

/// The row of the output matrix (or of the projection rows `rv`) that core output `r` fills.
fn core_row(r: usize) -> TokenStream {
    if r < 12 {
        let r = idx(r);
        quote!(jac[#r])
    } else {
        let p = idx(r - 12);
        quote!(rv[#p])
    }
}

/// One table-form Jacobian: the core derivatives, the chain rule through the modal sums as
/// loops over the tables, the rows of `qdot` and of the plate accelerations.
fn jacobian_body(tables: &Tables, j: &crate::modal::CoreJacobian, by_torque: bool) -> TokenStream {
    use crate::modal::CoreColumn;
    let (body, out) = super::array_statements(&j.program, Context::StateFunction);
    let sums = sums(tables, &Compiled::modal_sums_read(&j.program));
    let width = if by_torque { quote!(3) } else { quote!(DIM) };
    let projections = idx(tables.projections.len());
    // Core derivatives by the attitude, rate or torque go straight into their rows; those by
    // the modal sums into `ds[sum][row]`, spread over the columns of `q` / `qdot` by a shared
    // helper.
    let mut fill = TokenStream::new();
    let mut by_sum = Vec::new();
    for (&(r, col), value) in j.entries.iter().zip(&out) {
        match col {
            CoreColumn::State(c) | CoreColumn::Torque(c) => {
                let row = core_row(r);
                let c = idx(c);
                fill.extend(quote!(#row[#c] = #value;));
            }
            CoreColumn::Sum(i) => {
                let (i, r) = (idx(i), idx(r));
                by_sum.push(quote!(ds[#i][#r] = #value;));
            }
        }
    }
    if !by_sum.is_empty() {
        fill.extend(quote! {
            let mut ds = [[0.0f64; CORE_ROWS]; SUMS];
            #(#by_sum)*
            self.jacobian_spread_sums(&ds, jac, &mut rv);
        });
    }
    let rows = if by_torque {
        quote!(self.jacobian_plate_rows(&rv, jac);)
    } else {
        quote! {
            for k in 0..MODES {
                jac[12 + k][12 + MODES + k] = 1.0;
            }
            self.jacobian_plate_rows(&rv, jac);
            self.jacobian_plate_diagonal(jac);
        }
    };
    quote! {
        let (q, qdot) = x[12..].split_at(MODES);
        let _ = (q, qdot);
        #sums
        #body
        for row in jac.iter_mut() {
            *row = [0.0; #width];
        }
        // The rows of the projections v_pc = (R_p^T wdot)_c, through which every plate
        // acceleration depends on the state.
        let mut rv = [[0.0f64; #width]; #projections];
        #fill
        #rows
    }
}

/// The helpers of the Jacobians, shared by the three: the chain rule through the modal sums,
/// the rows of the plate accelerations, and their diagonal. Long because it is the `quote!` of
/// three emitted functions.
fn jacobian_helpers(tables: &Tables) -> TokenStream {
    let mut spread = TokenStream::new();
    for i in 0..tables.sums {
        let Some((t, c, elastic)) = sum_meaning(tables, i) else {
            continue;
        };
        let ci = idx(c);
        let table = if elastic {
            quote!(self.elastic[#ci])
        } else {
            quote!(self.coupling[#ci])
        };
        let column_base = if elastic {
            quote!(12)
        } else {
            quote!(12 + MODES)
        };
        // With damping an elastic sum reads `qdot` too, through the `damped` table.
        let mut reads = vec![(table, column_base)];
        if elastic && tables.damped {
            reads.push((quote!(self.damped[#ci]), quote!(12 + MODES)));
        }
        let mut loops = TokenStream::new();
        for (table, column_base) in &reads {
            for b in t.coupled.iter().filter(|b| b.components[c]) {
                let (first, row_stride, _) = row_geometry(t, b);
                let (rows, cols) = (idx(b.rows.count), idx(b.cols.count));
                let (first, row_stride, offset) =
                    (idx(first), idx(row_stride), idx(b.table_offset));
                let col = column(b.cols.step);
                loops.extend(quote! {
                    for r in 0..#rows {
                        for j in 0..#cols {
                            let k = #column_base + #first + r * #row_stride + #col;
                            let e = #table[#offset + r * #cols + j];
                            for (row, dr) in jac.iter_mut().zip(&d[..12]) {
                                row[k] += dr * e;
                            }
                            for (row, dr) in rv.iter_mut().zip(&d[12..]) {
                                row[k] += dr * e;
                            }
                        }
                    }
                });
            }
        }
        let i = idx(i);
        spread.extend(quote! {
            let d = &ds[#i];
            if d.iter().any(|v| *v != 0.0) {
                #loops
            }
        });
    }
    let mut rows = TokenStream::new();
    for t in &tables.groups {
        let terms: Vec<(usize, usize)> = tables
            .projections
            .iter()
            .enumerate()
            .filter(|(_, (p, _))| *p == t.group)
            .map(|(j, &(_, c))| (j, c))
            .collect();
        for b in &t.coupled {
            let (first, row_stride, _) = row_geometry(t, b);
            let (nrows, cols) = (idx(b.rows.count), idx(b.cols.count));
            let (first, row_stride, offset) = (idx(first), idx(row_stride), idx(b.table_offset));
            let col = column(b.cols.step);
            let used: Vec<(usize, usize)> = terms
                .iter()
                .copied()
                .filter(|&(_, c)| b.components[c])
                .collect();
            let weights: Vec<TokenStream> = used
                .iter()
                .map(|&(_, c)| {
                    let ci = idx(c);
                    quote!(self.inertial[#ci][t])
                })
                .collect();
            let names: Vec<proc_macro2::Ident> =
                (0..used.len()).map(|i| format_ident!("g{}", i)).collect();
            let sources: Vec<TokenStream> = used
                .iter()
                .map(|&(j, _)| {
                    let j = idx(j);
                    quote!(rv[#j][i])
                })
                .collect();
            // The row count goes through `black_box` so that the compiler keeps this loop
            // (it writes whole rows of the output, so unrolling gains nothing): unrolled, it
            // made the 20x20 module compile about a third longer.
            rows.extend(quote! {
                for r in 0..core::hint::black_box(#nrows) {
                    for j in 0..#cols {
                        let k = #first + r * #row_stride + #col;
                        let t = #offset + r * #cols + j;
                        #(let #names = #weights;)*
                        let row = &mut jac[12 + MODES + k];
                        for i in 0..W {
                            row[i] = -(#(#names * #sources)+*);
                        }
                    }
                }
            });
        }
    }
    let damper_diagonal = if tables.damped {
        quote! {
            for k in 0..MODES {
                jac[12 + MODES + k][12 + MODES + k] += self.damper[k];
            }
        }
    } else {
        TokenStream::new()
    };
    quote! {
        /// Adds the derivatives by the modal sums, `ds[sum][core row]`, times the tables, into
        /// the columns of `q` and `qdot` of the core rows (`jac[0..12]`, `rv`).
        #[inline(never)]
        fn jacobian_spread_sums(
            &self,
            ds: &[[f64; CORE_ROWS]; SUMS],
            jac: &mut [[f64; DIM]; DIM],
            rv: &mut [[f64; DIM]; PROJECTIONS],
        ) {
            #spread
        }

        /// The rows of the coupled plate accelerations: `-(beta_k / mu_k) . d v_p`.
        #[inline(never)]
        fn jacobian_plate_rows<const W: usize>(
            &self,
            rv: &[[f64; W]; PROJECTIONS],
            jac: &mut [[f64; W]; DIM],
        ) {
            #rows
        }

        /// `d qddot_k / d q_k` gains `-kappa_k / mu_k` and `d qddot_k / d qdot_k` gains
        /// `-d_k / mu_k` (coupled rows hold the rest already, uncoupled rows are zero
        /// otherwise).
        #[inline(never)]
        fn jacobian_plate_diagonal(&self, jac: &mut [[f64; DIM]; DIM]) {
            for k in 0..MODES {
                jac[12 + MODES + k][12 + k] += self.restoring[k];
            }
            #damper_diagonal
        }
    }
}

/// The three Jacobian functions of the table form.
fn jacobians(tables: &Tables, j: &crate::modal::CoreJacobians) -> TokenStream {
    let cl = jacobian_body(tables, &j.closed_loop, false);
    let xs = jacobian_body(tables, &j.rhs_state, false);
    let fs = jacobian_body(tables, &j.rhs_torque, true);
    let helpers = jacobian_helpers(tables);
    quote! {
        #helpers

        /// Jacobian of the closed loop `d Phi(X, G(X)) / dX`, written into `jac`
        /// (`jac[i][j]` = d output i / d input j); every entry is written. The matrix is
        /// `DIM x DIM` doubles: allocate it on the heap for large models.
        pub fn closed_loop_jacobian(&self, x: &[f64; DIM], jac: &mut [[f64; DIM]; DIM]) {
            #cl
        }

        /// Jacobian of the open loop `d Phi(X, f) / dX`, written into `jac`.
        pub fn rhs_jacobian_state(&self, x: &[f64; DIM], f: &[f64; 3], jac: &mut [[f64; DIM]; DIM]) {
            let _ = f;
            #xs
        }

        /// Jacobian of the open loop `d Phi(X, f) / df`, written into `jac`.
        pub fn rhs_jacobian_torque(&self, x: &[f64; DIM], f: &[f64; 3], jac: &mut [[f64; 3]; DIM]) {
            let _ = f;
            #fs
        }
    }
}
