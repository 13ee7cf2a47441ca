//! The state functions (`rhs_into`, `control`, `closed_loop_into`, `lyapunov`) of the
//! straight-line form, emitted once for `Model` (constants read from `self.c`) and once for
//! `Baked` (the spec's constants as literals, exact operations folded away).

use super::{Context, cost_per_call, statements, statements_storing};
use crate::compile::Compiled;
use crate::lower::Program;
use proc_macro2::TokenStream;
use quote::quote;

/// The four state functions as methods; `after_rhs` and `after_closed_loop` follow the
/// `_into` functions (the allocating wrappers of `Model`).
pub(super) fn methods(
    programs: [&Program; 4],
    ctx: Context<'_>,
    after_rhs: TokenStream,
    after_closed_loop: TokenStream,
) -> TokenStream {
    let [rhs, control, closed_loop, lyapunov] = programs;
    let rhs_body = statements_storing(rhs, ctx, "dx");
    let cl_body = statements_storing(closed_loop, ctx, "dx");
    let (ctl_body, ctl_out) = statements(control, "t", ctx);
    let (v_body, v_out) = statements(lyapunov, "t", ctx);
    let v_out = &v_out[0];
    let rhs_ops = cost_per_call(rhs.op_count());
    let cl_ops = cost_per_call(closed_loop.op_count());
    let ctl_ops = cost_per_call(control.op_count());
    let v_ops = cost_per_call(lyapunov.op_count());
    quote! {
        #[doc = "Open-loop right-hand side `Phi(X)` under the torque `f`, written into `dx`."]
        #[doc = #rhs_ops]
        pub fn rhs_into(&self, x: &[f64; DIM], f: &[f64; 3], dx: &mut [f64; DIM]) {
            #rhs_body
        }

        #after_rhs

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

        #after_closed_loop

        #[doc = "The Lyapunov functional `V(X)`."]
        #[doc = #v_ops]
        pub fn lyapunov(&self, x: &[f64; DIM]) -> f64 {
            #v_body
            #v_out
        }
    }
}

/// `Baked`: the state functions with every constant of `Model::new(&Params::default())`
/// written as a literal, so that the compiler folds ones and shares equal numbers (the
/// counterpart of a code generator that bakes the numbers in). Bit-identical to the model.
pub(super) fn baked(c: &Compiled) -> TokenStream {
    let Some(values) = c.baked.as_deref() else {
        return TokenStream::new();
    };
    let ctx = Context::Baked(values);
    let special = |p: &Program| crate::specialize::specialize(p, values);
    let programs = [
        special(&c.rhs),
        special(&c.control),
        special(&c.closed_loop),
        special(&c.lyapunov),
    ];
    let methods = methods(
        [&programs[0], &programs[1], &programs[2], &programs[3]],
        ctx,
        TokenStream::new(),
        TokenStream::new(),
    );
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
            #methods
        }
    }
}
