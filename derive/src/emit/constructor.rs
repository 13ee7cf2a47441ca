//! `Model::new` up to the model's fields, shared by both forms: one check per parameter (from
//! its requirement, which also words the error), the parameters as locals, `A` of the chosen
//! formulation and its checked inverse, and the constant slots.

use super::{Context, array_statements, idx, param_access, statements};
use crate::compile::Compiled;
use crate::params::{Param, Requirement};
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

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

/// The constructor pieces of `c`.
pub(crate) fn constructor(c: &Compiled) -> Constructor {
    let spec = &c.spec;
    // Parameter checks of Model::new, one per parameter from its requirement, which also
    // words the error message.
    let mut checks = TokenStream::new();
    for p in Param::all(spec) {
        let access = param_access(p);
        let what = p.describe(spec);
        let requirement = p.requirement(spec, c.structural_zeros.contains(&p));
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
            Requirement::SpecValue(bits) => {
                let value = super::literal(f64::from_bits(bits));
                checks.extend(quote! {
                    if #access != #value {
                        return Err(Error::SpecValue { parameter: #what, value: #value });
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
    let inverse_locals: Vec<TokenStream> = crate::compile::UPPER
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

    Constructor {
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
        const_names,
    }
}
