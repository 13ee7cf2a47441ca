//! Emission: Rust tokens for one model module, built with `quote`, checked by parsing with
//! `syn` and formatted with `prettyplease` (so the output does not depend on rustfmt).
//!
//! The module is self-contained (`no_std`, no dependencies, no `unsafe`): constants, the
//! `Params` of the spec, `Model::new` (closed forms evaluated once) and the allocation-free
//! state functions on fixed-size arrays.

use crate::compile::Compiled;
use crate::lower::{Instr, Operand, Program};
use crate::params::{Param, Requirement};
use proc_macro2::{Span, TokenStream};
use quote::{format_ident, quote};

mod modal;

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
        Operand::Gram(plate, entry) => {
            let id = format_ident!("gram{}_{}", plate + 1, entry);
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
    let idx = |i: usize| idx(i);
    match p {
        Param::Inertia(i) => {
            let i = idx(i);
            quote!(params.inertia[#i])
        }
        Param::Gain => quote!(params.k),
        Param::Alpha(i) => {
            let i = idx(i);
            quote!(params.alpha[#i])
        }
        Param::Size { plate, axis } => {
            let (plate, axis) = (idx(plate), idx(axis));
            quote!(params.plates[#plate].size[#axis])
        }
        Param::Offset { plate, axis } => {
            let (plate, axis) = (idx(plate), idx(axis));
            quote!(params.plates[#plate].offset[#axis])
        }
        Param::Density { plate } => {
            let plate = idx(plate);
            quote!(params.plates[#plate].density)
        }
        Param::Stiffness { plate } => {
            let plate = idx(plate);
            quote!(params.plates[#plate].stiffness)
        }
    }
}

/// The pieces of `Model::new` that both forms share.
pub(crate) struct Constructor {
    /// The parameter checks and the parameters as locals.
    pub head: TokenStream,
    /// The mass program, `A` of the formulation, `inv(A)` and the constant slots as locals
    /// `c0, c1, ...` (may return the error of a matrix that is not positive definite).
    pub constants: TokenStream,
    /// `c0, c1, ...`.
    pub const_names: Vec<TokenStream>,
}

/// The whole module of one model, formatted.
pub fn module(c: &Compiled, doc: &str) -> Result<String, String> {
    let spec = &c.spec;
    let dim = idx(spec.dim());
    let modes = idx(spec.modal_count());
    let plates = idx(spec.plates.len());
    let n_constants = idx(c.constants.slots.len());
    let default_formulation = match spec.formulation {
        model_spec::Formulation::Paper => quote!(Formulation::Paper),
        model_spec::Formulation::Consistent => quote!(Formulation::Consistent),
    };
    let inertia = spec.body.inertia.map(literal);
    let k = literal(spec.control.k);
    let alpha = spec.control.alpha.map(literal);
    let plate_defaults: Vec<TokenStream> = spec
        .plates
        .iter()
        .map(|p| {
            let size = p.size.map(literal);
            let offset = p.offset.map(literal);
            let density = literal(p.density);
            let stiffness = literal(p.stiffness);
            quote!(PlateParams {
                size: [#(#size),*],
                offset: [#(#offset),*],
                density: #density,
                stiffness: #stiffness,
            })
        })
        .collect();

    // Parameter checks of Model::new, one per parameter from its requirement, which also
    // words the error message.
    let mut checks = TokenStream::new();
    for p in Param::all(spec) {
        let access = param_access(p);
        let what = p.describe(spec);
        let requirement = p.requirement(c.structural_zeros.contains(&p));
        let phrase = requirement.phrase();
        let ok = match requirement {
            Requirement::StructuralZero => {
                checks.extend(quote! {
                    if #access != 0.0 {
                        return Err(Error::FixedParameter { parameter: #what });
                    }
                });
                continue;
            }
            Requirement::Finite => quote!(#access.is_finite()),
            Requirement::NonNegative => quote!(#access >= 0.0 && #access.is_finite()),
            Requirement::Positive => quote!(#access > 0.0 && #access.is_finite()),
        };
        checks.extend(quote! {
            if !(#ok) {
                return Err(Error::NonPhysical { parameter: #what, requirement: #phrase, value: #access });
            }
        });
    }
    let used_params: Vec<TokenStream> = c
        .used_params
        .iter()
        .map(|&p| {
            let id = format_ident!("{}", p.name());
            let access = param_access(p);
            quote!(let #id = #access;)
        })
        .collect();

    let (mass_body, mass_out) = statements(&c.mass, "m", Context::Constructor);
    let (paper_a, consistent_a) = mass_out.split_at(6);
    let inverse_locals: Vec<TokenStream> = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]
        .iter()
        .enumerate()
        .filter(|(_, (i, j))| c.used_inverse.contains(&(*i, *j)))
        .map(|(k, (i, j))| {
            let id = format_ident!("ainv{}{}", i + 1, j + 1);
            let k = idx(k);
            quote!(let #id = ainv[#k];)
        })
        .collect();
    let (const_body, const_out) = array_statements(&c.constant_program, Context::Constructor);
    let const_names: Vec<TokenStream> = (0..c.constants.slots.len())
        .map(|i| {
            let id = format_ident!("c{}", i);
            quote!(#id)
        })
        .collect();

    let baked = baked_functions(c);
    let rhs_body = statements_storing(&c.rhs, Context::StateFunction, "dx");
    let cl_body = statements_storing(&c.closed_loop, Context::StateFunction, "dx");
    let (ctl_body, ctl_out) = statements(&c.control, "t", Context::StateFunction);
    let (v_body, v_out) = statements(&c.lyapunov, "t", Context::StateFunction);
    let v_out = &v_out[0];
    let ops = |p: &Program| {
        let n = p.op_count();
        format!(
            "Cost per call: {} additions, {} multiplications, {} divisions, {} negations.",
            n.add, n.mul, n.div, n.neg
        )
    };
    let rhs_ops = ops(&c.rhs);
    let cl_ops = ops(&c.closed_loop);
    let ctl_ops = ops(&c.control);
    let v_ops = ops(&c.lyapunov);

    let (jacobian_doc, jacobian_fns) = jacobians(c);
    let doc = format!("{}\n\n{jacobian_doc}", doc.trim_end());
    let emits_jacobians = c.jacobians.is_some() || c.core_jacobians.is_some();
    let constructor = Constructor {
        head: quote! {
            #checks
            #(#used_params)*
        },
        constants: quote! {
            #mass_body
            let a = match params.formulation {
                Formulation::Paper => [#(#paper_a),*],
                Formulation::Consistent => [#(#consistent_a),*],
            };
            let ainv = inverse_positive_definite(a, params.formulation)?;
            #(#inverse_locals)*
            #const_body
            #(let #const_names = #const_out;)*
        },
        const_names: const_names.clone(),
    };
    let (head, constants) = (&constructor.head, &constructor.constants);
    let model = match &c.tables {
        Some(tables) => modal::model(c, tables, &constructor),
        None => quote! {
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

            #[doc = "Open-loop right-hand side `Phi(X)` under the torque `f`, written into `dx`."]
            #[doc = #rhs_ops]
            pub fn rhs_into(&self, x: &[f64; DIM], f: &[f64; 3], dx: &mut [f64; DIM]) {
                #rhs_body
            }

            /// Open-loop right-hand side `Phi(X)` under the torque `f`.
            pub fn rhs(&self, x: &[f64; DIM], f: &[f64; 3]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.rhs_into(x, f, &mut dx);
                dx
            }

            #[doc = "The feedback `G(X) = -k w + w x K + tau`."]
            #[doc = #ctl_ops]
            pub fn control(&self, x: &[f64; DIM]) -> [f64; 3] {
                #ctl_body
                [#(#ctl_out),*]
            }

            #[doc = "Closed-loop right-hand side `Phi(X)` with `f = G(X)`, written into `dx`."]
            #[doc = #cl_ops]
            pub fn closed_loop_into(&self, x: &[f64; DIM], dx: &mut [f64; DIM]) {
                #cl_body
            }

            /// Closed-loop right-hand side `Phi(X)` with `f = G(X)`.
            pub fn closed_loop(&self, x: &[f64; DIM]) -> [f64; DIM] {
                let mut dx = [0.0; DIM];
                self.closed_loop_into(x, &mut dx);
                dx
            }

            #[doc = "The Lyapunov functional `V(X)`."]
            #[doc = #v_ops]
            pub fn lyapunov(&self, x: &[f64; DIM]) -> f64 {
                #v_body
                #v_out
            }

            #jacobian_fns
        }

        },
    };
    let doc_lines = doc_lines(&doc);
    let tokens = quote! {
        #(#![doc = #doc_lines])*
        #![allow(non_snake_case, unused_parens, clippy::all)]

        /// Dimension of the state vector `X = (g~, w, q, qdot)`.
        pub const DIM: usize = #dim;
        /// Number of modal coordinates `N` over all plates.
        pub const MODES: usize = #modes;
        /// Number of plates.
        pub const PLATES: usize = #plates;
        /// Number of precomputed constants of a `Model`.
        pub const CONSTANTS: usize = #n_constants;
        /// Whether the Jacobian functions are emitted (straight-line form: at most 64 modal
        /// coordinates; table form: at most 1024).
        pub const JACOBIANS: bool = #emits_jacobians;

        /// How the 3x3 matrix `A` of `A wdot = ...` is formed.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Formulation {
            /// `A = L = I + J - C` (the paper's elimination before truncation).
            Paper,
            /// `A = S = I + J - sum_k b_k b_k^T / mu_k` (the truncated Lagrange equations).
            Consistent,
        }

        impl Formulation {
            /// The spelling used in specs and on the command line.
            pub fn as_str(self) -> &'static str {
                match self {
                    Formulation::Paper => "paper",
                    Formulation::Consistent => "consistent",
                }
            }
        }

        /// A name that is neither `paper` nor `consistent`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct UnknownFormulation;

        impl core::fmt::Display for UnknownFormulation {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str("unknown formulation (expected `paper` or `consistent`)")
            }
        }

        impl core::str::FromStr for Formulation {
            type Err = UnknownFormulation;

            /// Parses the spelling of [`Formulation::as_str`]; anything else is refused.
            fn from_str(name: &str) -> Result<Formulation, UnknownFormulation> {
                match name {
                    "paper" => Ok(Formulation::Paper),
                    "consistent" => Ok(Formulation::Consistent),
                    _ => Err(UnknownFormulation),
                }
            }
        }

        /// Why `Model::new` refused a set of parameters.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub enum Error {
            /// The chosen `A` is not positive definite.
            NotPositiveDefinite {
                /// The formulation whose `A` failed.
                formulation: Formulation,
                /// The first leading principal minor (1..=3) that is not positive.
                minor: usize,
                /// Its value.
                value: f64,
            },
            /// A parameter that was zero in the spec is a structural zero of this model.
            FixedParameter {
                /// Which parameter.
                parameter: &'static str,
            },
            /// A parameter's value breaks its requirement (finite; finite and >= 0; finite and
            /// positive).
            NonPhysical {
                /// Which parameter.
                parameter: &'static str,
                /// What its value must be, e.g. `finite and >= 0`.
                requirement: &'static str,
                /// Its value.
                value: f64,
            },
        }

        impl core::fmt::Display for Error {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                match self {
                    Error::NotPositiveDefinite { formulation, minor, value } => {
                        let what = match formulation {
                            Formulation::Paper => "I + J - C",
                            Formulation::Consistent => "I + J - sum b b^T / mu",
                        };
                        write!(
                            f,
                            "A = {} (formulation \"{}\") is not positive definite: leading principal minor {} is {:e}",
                            what, formulation.as_str(), minor, value
                        )
                    }
                    Error::FixedParameter { parameter } => write!(
                        f,
                        "the {} is zero in the spec and a structural zero of this model; regenerate from a spec with a nonzero value to vary it",
                        parameter
                    ),
                    Error::NonPhysical { parameter, requirement, value } => {
                        write!(f, "the {} must be {}, found {:e}", parameter, requirement, value)
                    }
                }
            }
        }

        /// Parameters of one plate.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct PlateParams {
            /// Sides `l1, l2`.
            pub size: [f64; 2],
            /// Offset `d` in the plate frame.
            pub offset: [f64; 3],
            /// Area density `rho`.
            pub density: f64,
            /// Stiffness `a`.
            pub stiffness: f64,
        }

        /// The physical parameters and gains; `Default` gives the spec's values.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Params {
            /// Which `A` the model uses.
            pub formulation: Formulation,
            /// Body inertia `I1, I2, I3`.
            pub inertia: [f64; 3],
            /// Feedback gain `k`.
            pub k: f64,
            /// Attitude weights `alpha_1..3`.
            pub alpha: [f64; 3],
            /// The plates, in state order.
            pub plates: [PlateParams; PLATES],
        }

        impl Default for Params {
            fn default() -> Self {
                Params {
                    formulation: #default_formulation,
                    inertia: [#(#inertia),*],
                    k: #k,
                    alpha: [#(#alpha),*],
                    plates: [#(#plate_defaults),*],
                }
            }
        }

        /// Inverts a symmetric 3x3 matrix given as `(a11, a12, a13, a22, a23, a33)` after checking
        /// that it is positive definite by its leading principal minors.
        fn inverse_positive_definite(a: [f64; 6], formulation: Formulation) -> Result<[f64; 6], Error> {
            let [a11, a12, a13, a22, a23, a33] = a;
            let c11 = a22 * a33 - a23 * a23;
            let c12 = a13 * a23 - a12 * a33;
            let c13 = a12 * a23 - a13 * a22;
            let minors = [a11, a11 * a22 - a12 * a12, a11 * c11 + a12 * c12 + a13 * c13];
            let mut i = 0;
            while i < 3 {
                if !(minors[i] > 0.0) {
                    return Err(Error::NotPositiveDefinite { formulation, minor: i + 1, value: minors[i] });
                }
                i += 1;
            }
            let det = minors[2];
            let c22 = a11 * a33 - a13 * a13;
            let c23 = a12 * a13 - a11 * a23;
            let c33 = a11 * a22 - a12 * a12;
            Ok([c11 / det, c12 / det, c13 / det, c22 / det, c23 / det, c33 / det])
        }

        #model

        #baked
    };
    format_file(tokens)
}

/// `Baked`: the state functions with every constant of `Model::new(&Params::default())`
/// written as a literal, so that the compiler folds ones and shares equal numbers (the
/// counterpart of a code generator that bakes the numbers in). Bit-identical to the model.
fn baked_functions(c: &Compiled) -> TokenStream {
    let Some(values) = c.baked.as_deref() else {
        return TokenStream::new();
    };
    let ctx = Context::Baked(values);
    let special = |p: &Program| crate::specialize::specialize(p, values);
    let rhs_body = statements_storing(&special(&c.rhs), ctx, "dx");
    let cl_body = statements_storing(&special(&c.closed_loop), ctx, "dx");
    let (ctl_body, ctl_out) = statements(&special(&c.control), "t", ctx);
    let (v_body, v_out) = statements(&special(&c.lyapunov), "t", ctx);
    let v_out = &v_out[0];
    let formulation = c.spec.formulation.as_str();
    let doc = format!(
        "The state functions of `Model::new(&Params::default())` (formulation `{formulation}`) \
         with its constants baked in as literals, and the operations that these values make \
         exact dropped (products with 0, factors of ±1, additions of 0): for finite states \
         the same results to the bit, without a constructor and without loading constants."
    );
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, Default)]
        pub struct Baked;

        impl Baked {
            /// Open-loop right-hand side under the torque `f`, written into `dx`.
            pub fn rhs_into(&self, x: &[f64; DIM], f: &[f64; 3], dx: &mut [f64; DIM]) {
                #rhs_body
            }

            /// The feedback `G(X)`.
            pub fn control(&self, x: &[f64; DIM]) -> [f64; 3] {
                #ctl_body
                [#(#ctl_out),*]
            }

            /// Closed-loop right-hand side, written into `dx`.
            pub fn closed_loop_into(&self, x: &[f64; DIM], dx: &mut [f64; DIM]) {
                #cl_body
            }

            /// The Lyapunov functional `V(X)`.
            pub fn lyapunov(&self, x: &[f64; DIM]) -> f64 {
                #v_body
                #v_out
            }
        }
    }
}

/// The module-doc paragraph on the Jacobians and the three Jacobian functions (none above
/// [`crate::jacobian::MAX_MODES`] modal coordinates).
fn jacobians(c: &Compiled) -> (String, TokenStream) {
    let max = crate::jacobian::MAX_MODES;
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
        let n = lj.program.op_count();
        let summary = format!(
            "{what}, written into `jac` (`jac[i][j]` = d output i / d input j); every entry is \
             written, the {} structurally nonzero ones computed, the others set to 0.",
            lj.entries.len()
        );
        let cost = format!(
            "Cost per call: {} additions, {} multiplications, {} divisions, {} negations.",
            n.add, n.mul, n.div, n.neg
        );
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

/// Checks tokens by parsing them as a file and formats them.
pub fn format_file(tokens: TokenStream) -> Result<String, String> {
    let file: syn::File =
        syn::parse2(tokens).map_err(|e| format!("emitted code does not parse: {e}"))?;
    Ok(prettyplease::unparse(&file))
}
