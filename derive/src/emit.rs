//! Emission: Rust tokens for one model module, built with `quote`, checked by parsing with
//! `syn` and formatted with `prettyplease` (so the output does not depend on rustfmt).
//!
//! The module is self-contained (`no_std`, no dependencies, no `unsafe`): constants, the
//! `Params` of the spec, `Model::new` (closed forms evaluated once) and the allocation-free
//! state functions on fixed-size arrays.

use crate::compile::Compiled;
use crate::lower::{Instr, Operand, Program};
use crate::params::Param;
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};

mod constructor;
mod modal;
mod prelude;
mod state;

pub(crate) use constructor::Constructor;

/// An index literal without the `usize` suffix.
fn idx(i: usize) -> proc_macro2::Literal {
    proc_macro2::Literal::usize_unsuffixed(i)
}

fn literal(v: f64) -> TokenStream {
    if v == std::f64::consts::PI {
        return quote!(core::f64::consts::PI);
    }
    let lit = syn::LitFloat::new(&format!("{:?}", v.abs()), Span::call_site());
    if v.is_sign_negative() {
        quote!((-#lit))
    } else {
        quote!(#lit)
    }
}

/// How operands that are not temporaries are spelled in one function.
#[derive(Clone, Copy)]
enum Context<'a> {
    /// Inside `Model::new`: parameters are locals, `inv(A)` entries are locals.
    Constructor,
    /// Inside a state function: constants are `self.c[i]`.
    StateFunction,
    /// Inside a state function of `Baked`: constants are the literals of the spec's defaults.
    Baked(&'a [f64]),
}

fn operand(op: Operand, prefix: &str, ctx: Context<'_>) -> TokenStream {
    match op {
        Operand::Temp(i) => {
            let id = format_ident!("{}{}", prefix, i);
            quote!(#id)
        }
        Operand::State(i) => {
            let i = idx(i);
            quote!(x[#i])
        }
        Operand::Torque(i) => {
            let i = idx(i);
            quote!(f[#i])
        }
        Operand::Constant(i) => match ctx {
            Context::StateFunction => {
                let i = idx(i);
                quote!(self.c[#i])
            }
            Context::Constructor => {
                let id = format_ident!("c{}", i);
                quote!(#id)
            }
            Context::Baked(values) => literal(values[i]),
        },
        Operand::Param(p) => {
            let id = format_ident!("{}", p.name());
            quote!(#id)
        }
        Operand::InverseMass(i, j) => {
            let id = format_ident!("ainv{}{}", i + 1, j + 1);
            quote!(#id)
        }
        Operand::Literal(v) => literal(v),
        Operand::Modal(i) => {
            let id = format_ident!("s{}", i);
            quote!(#id)
        }
        Operand::Gram(group, entry) => {
            let id = format_ident!("gram{}_{}", group + 1, entry);
            quote!(#id)
        }
        Operand::ModeNumber(axis) => {
            let id = format_ident!("{}", ["mode_m", "mode_n"][axis]);
            quote!(#id)
        }
        Operand::ModeSign(axis) => {
            let id = format_ident!("{}", ["sign_m", "sign_n"][axis]);
            quote!(#id)
        }
        Operand::ModeData(c) => {
            let c = idx(c);
            quote!(mode_data[#c])
        }
    }
}

/// One instruction as one Rust binary (or unary) operation, its operands written by `o`.
fn instruction(instr: &Instr, o: &impl Fn(Operand) -> TokenStream) -> TokenStream {
    match *instr {
        Instr::Add(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a + #b)
        }
        Instr::Sub(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a - #b)
        }
        Instr::Mul(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a * #b)
        }
        Instr::Div(a, b) => {
            let (a, b) = (o(a), o(b));
            quote!(#a / #b)
        }
        Instr::Neg(a) => {
            let a = o(a);
            quote!(-#a)
        }
        Instr::Sqrt(a) => {
            let a = o(a);
            quote!(sqrt(#a))
        }
    }
}

/// The `let` statements of a program; returns them and the output expressions.
fn statements(
    program: &Program,
    prefix: &str,
    ctx: Context<'_>,
) -> (TokenStream, Vec<TokenStream>) {
    let mut body = TokenStream::new();
    for (i, instr) in program.instrs.iter().enumerate() {
        let t = format_ident!("{}{}", prefix, i);
        let o = |x: Operand| operand(x, prefix, ctx);
        let rhs = instruction(instr, &o);
        body.extend(quote!(let #t = #rhs;));
    }
    let outputs = program
        .outputs
        .iter()
        .map(|&op| operand(op, prefix, ctx))
        .collect();
    (body, outputs)
}

/// The statements of a program that writes its outputs into `target[i]`, each store placed
/// right after the instruction that computes it: values leave registers as soon as they are
/// final, instead of all being kept live (and spilled) until the end of a long function.
fn statements_storing(program: &Program, ctx: Context<'_>, target: &str) -> TokenStream {
    let target = format_ident!("{}", target);
    let mut stores_after: Vec<Vec<usize>> = vec![Vec::new(); program.instrs.len()];
    let mut body = TokenStream::new();
    for (i, &op) in program.outputs.iter().enumerate() {
        match op {
            Operand::Temp(t) => stores_after[t as usize].push(i),
            other => {
                // Copies of the state and constants need no computation: store them first.
                let value = operand(other, "t", ctx);
                let i = idx(i);
                body.extend(quote!(#target[#i] = #value;));
            }
        }
    }
    for (k, instr) in program.instrs.iter().enumerate() {
        let t = format_ident!("t{}", k);
        let o = |x: Operand| operand(x, "t", ctx);
        let rhs = instruction(instr, &o);
        body.extend(quote!(let #t = #rhs;));
        for &i in &stores_after[k] {
            let i = idx(i);
            body.extend(quote!(#target[#i] = #t;));
        }
    }
    body
}

/// As [`statements`], but the temporaries are the entries of one local array `t` instead of
/// one `let` each. Thousands of `let`s in one function nest as many lexical scopes, and LLVM's
/// debug-info emission recurses once per scope: a debug build of a model whose constructor has
/// the Jacobians' constants (~5000 temporaries at 3x3 modes) overflows rustc's stack. Used for
/// the constructor and the Jacobian functions, whose size grows as `N^2`.
fn array_statements(program: &Program, ctx: Context<'_>) -> (TokenStream, Vec<TokenStream>) {
    let o = |x: Operand| match x {
        Operand::Temp(i) => {
            let i = idx(i as usize);
            quote!(t[#i])
        }
        other => operand(other, "t", ctx),
    };
    let mut body = TokenStream::new();
    let n = program.instrs.len();
    if n > 0 {
        let n = idx(n);
        body.extend(quote!(let mut t = [0.0f64; #n];));
    }
    for (i, instr) in program.instrs.iter().enumerate() {
        let i = idx(i);
        let rhs = instruction(instr, &o);
        body.extend(quote!(t[#i] = #rhs;));
    }
    let outputs = program.outputs.iter().map(|&op| o(op)).collect();
    (body, outputs)
}

fn param_access(p: Param) -> TokenStream {
    // The field path is written once, in `Param::field` (the sweep runner sets it too).
    format!("params.{}", p.field())
        .parse()
        .unwrap_or_else(|_| quote!(compile_error!("unparsable parameter path")))
}

/// The whole module of one model, formatted.
pub fn module(c: &Compiled, doc: &str) -> Result<String, crate::Error> {
    let prelude = prelude::prelude(c);
    let constructor = constructor::constructor(c);
    let baked = state::baked(c);
    let (jacobian_doc, jacobian_fns) = jacobians(c);
    let doc = format!("{}\n\n{jacobian_doc}", doc.trim_end());
    let model = match &c.tables {
        Some(tables) => modal::model(c, tables, &constructor),
        None => straight_line_model(c, &constructor, jacobian_fns),
    };
    let doc_lines = doc_lines(&doc);
    let tokens = quote! {
        #(#![doc = #doc_lines])*
        #![allow(non_snake_case, unused_parens, clippy::all)]

        #prelude

        #model

        #baked
    };
    format_file(tokens, &format!("module of `{}`", c.spec.name))
}

/// The `Model` of the straight-line form: the constants as one array, the state functions
/// reading them.
fn straight_line_model(c: &Compiled, k: &Constructor, jacobian_fns: TokenStream) -> TokenStream {
    let Constructor {
        head,
        constants,
        const_names,
    } = k;
    let methods = state::methods(
        [&c.rhs, &c.control, &c.closed_loop, &c.lyapunov],
        Context::StateFunction,
        quote! {
            /// Open-loop right-hand side `Phi(X)` under the torque `f`.
            pub fn rhs(&self, x: &[f64; DIM], f: &[f64; 3]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.rhs_into(x, f, &mut dx);
                dx
            }
        },
        quote! {
            /// Closed-loop right-hand side `Phi(X)` with `f = G(X)`.
            pub fn closed_loop(&self, x: &[f64; DIM]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.closed_loop_into(x, &mut dx);
                dx
            }
        },
    );
    quote! {
        /// A model with its closed forms evaluated for one set of parameters.
        #[derive(Clone, Debug)]
        pub struct Model {
            c: [f64; CONSTANTS],
            formulation: Formulation,
        }

        impl Model {
            /// Evaluates the closed forms once; refuses parameters that are not physical and an
            /// `A` that is not positive definite.
            pub fn new(params: &Params) -> Result<Model, Error> {
                #head
                #constants
                Ok(Model { c: [#(#const_names),*], formulation: params.formulation })
            }

            /// The formulation this model was built with.
            pub fn formulation(&self) -> Formulation {
                self.formulation
            }

            /// The precomputed constants (see the model's report for their closed forms).
            pub fn constants(&self) -> &[f64; CONSTANTS] {
                &self.c
            }

            #methods

            #jacobian_fns
        }
    }
}

/// The module-doc paragraph on the Jacobians and the three Jacobian functions (none above
/// [`crate::jacobian::MAX_MODES`] modal coordinates).
fn jacobians(c: &Compiled) -> (String, TokenStream) {
    let max = crate::jacobian::MAX_MODES;
    if !c.jacobians_requested {
        let doc =
            " Jacobians: not emitted (this build of the model does not use them).\n".to_string();
        return (doc, TokenStream::new());
    }
    if c.tables.is_some() {
        let limit = crate::modal::JACOBIAN_LIMIT;
        let doc = if c.core_jacobians.is_some() {
            format!(
                " Jacobians (table form): the symbolic derivatives of the straight-line core by the\n                  attitude, the rate, the torque and the modal sums, and the chain rule through the\n                  tables as loops. Emitted for at most {limit} modal coordinates: the output is the\n                  dense `DIM x DIM` matrix, which every call writes in full.\n"
            )
        } else {
            format!(
                " Jacobians: not emitted, this model has {} modal coordinates and the limit of the\n                  table form is {limit} (the output alone is `DIM x DIM` doubles).\n",
                c.spec.modal_count()
            )
        };
        return (doc, TokenStream::new());
    }
    let Some(j) = &c.jacobians else {
        let doc = format!(
            " Jacobians: not emitted, this model has {} modal coordinates and the limit is {max}\n \
             (the q-block of the Jacobian is dense, its size grows as N^2).\n",
            c.spec.modal_count()
        );
        return (doc, TokenStream::new());
    };
    let dim = c.spec.dim();
    let doc = format!(
        " Jacobians (symbolic derivatives of the same expressions, lowered with the same constants):\n \
         `closed_loop_jacobian` {} of {} entries structurally nonzero, `rhs_jacobian_state` {} of\n \
         {}, `rhs_jacobian_torque` {} of {}. They are emitted only for at most {max} modal\n \
         coordinates: the q-block is dense (every qddot_k depends on every q_j through wdot), so\n \
         the number of entries grows as N^2.\n",
        j.closed_loop.entries.len(),
        dim * dim,
        j.rhs_state.entries.len(),
        dim * dim,
        j.rhs_torque.entries.len(),
        dim * 3,
    );
    let function = |lj: &crate::jacobian::LoweredJacobian, what: &str| {
        let (body, out) = array_statements(&lj.program, Context::StateFunction);
        let rows: Vec<_> = lj.entries.iter().map(|&(r, _)| idx(r)).collect();
        let cols: Vec<_> = lj.entries.iter().map(|&(_, c)| idx(c)).collect();
        let summary = format!(
            "{what}, written into `jac` (`jac[i][j]` = d output i / d input j); every entry is \
             written, the {} structurally nonzero ones computed, the others set to 0.",
            lj.entries.len()
        );
        let cost = cost_per_call(lj.program.op_count());
        (summary, cost, body, rows, cols, out)
    };
    let (cl_doc, cl_cost, cl_body, cl_r, cl_c, cl_out) = function(
        &j.closed_loop,
        "Jacobian of the closed loop `d Phi(X, G(X)) / dX`",
    );
    let (xs_doc, xs_cost, xs_body, xs_r, xs_c, xs_out) =
        function(&j.rhs_state, "Jacobian of the open loop `d Phi(X, f) / dX`");
    let (fs_doc, fs_cost, fs_body, fs_r, fs_c, fs_out) = function(
        &j.rhs_torque,
        "Jacobian of the open loop `d Phi(X, f) / df`",
    );
    let tokens = quote! {
        #[doc = #cl_doc]
        #[doc = #cl_cost]
        pub fn closed_loop_jacobian(&self, x: &[f64; DIM], jac: &mut [[f64; DIM]; DIM]) {
            let _ = x;
            #cl_body
            *jac = [[0.0; DIM]; DIM];
            #(jac[#cl_r][#cl_c] = #cl_out;)*
        }

        #[doc = #xs_doc]
        #[doc = #xs_cost]
        pub fn rhs_jacobian_state(&self, x: &[f64; DIM], f: &[f64; 3], jac: &mut [[f64; DIM]; DIM]) {
            let _ = (x, f);
            #xs_body
            *jac = [[0.0; DIM]; DIM];
            #(jac[#xs_r][#xs_c] = #xs_out;)*
        }

        #[doc = #fs_doc]
        #[doc = #fs_cost]
        pub fn rhs_jacobian_torque(&self, x: &[f64; DIM], f: &[f64; 3], jac: &mut [[f64; 3]; DIM]) {
            let _ = (x, f);
            #fs_body
            *jac = [[0.0; 3]; DIM];
            #(jac[#fs_r][#fs_c] = #fs_out;)*
        }
    };
    (doc, tokens)
}

/// One doc attribute per line, so that the formatter prints `//!` lines.
pub fn doc_lines(doc: &str) -> Vec<String> {
    doc.trim_end()
        .lines()
        .map(|l| l.trim_end().to_string())
        .collect()
}

/// The cost line of a state function's documentation.
fn cost_per_call(n: crate::lower::OpCount) -> String {
    format!(
        "Cost per call: {} additions, {} multiplications, {} divisions, {} negations.",
        n.add, n.mul, n.div, n.neg
    )
}

/// Checks tokens by parsing them as a file and formats them; `item` names the file in errors.
pub fn format_file(tokens: TokenStream, item: &str) -> Result<String, crate::Error> {
    let file: syn::File = syn::parse2(tokens).map_err(|e| {
        crate::Error::new(
            crate::Stage::Emission,
            item,
            format!("the emitted code does not parse: {e}"),
        )
    })?;
    Ok(prettyplease::unparse(&file))
}
