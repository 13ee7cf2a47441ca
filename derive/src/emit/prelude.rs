//! The items before the model in every module: its sizes, `Formulation`, `Error` with the
//! messages of `Model::new`, `PlateParams` and `Params` with the spec's values as defaults,
//! and the checked inverse of `A`. The same for both forms.

use super::{idx, literal};
use crate::compile::Compiled;
use proc_macro2::TokenStream;
use quote::quote;

/// The prelude of the module of `c`.
pub(super) fn prelude(c: &Compiled) -> TokenStream {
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
            let damping = literal(p.damping.scale);
            quote!(PlateParams {
                size: [#(#size),*],
                offset: [#(#offset),*],
                density: #density,
                stiffness: #stiffness,
                damping: #damping,
            })
        })
        .collect();

    let AppendageItems {
        field: beam_field,
        items: beam_items,
        default: beam_default,
    } = beams(c);
    let AppendageItems {
        field: modal_field,
        items: modal_items,
        default: modal_default,
    } = modals(c);
    let spec_value_reason = if spec.beams.is_empty() {
        "the plate's modes were computed for it"
    } else {
        "the appendage's modes were computed for it"
    };
    let spec_value_message = format!(
        "the {{}} is fixed at {{:e}} in this model, since {spec_value_reason}; regenerate from a spec with the new value to change it"
    );
    let emits_jacobians = c.jacobians.is_some() || c.core_jacobians.is_some();
    quote! {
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

        impl core::error::Error for UnknownFormulation {}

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
            /// A parameter is fixed at its spec value: the side of a plate whose modes were
            /// computed for it when the model was generated.
            SpecValue {
                /// Which parameter.
                parameter: &'static str,
                /// The only value the model accepts.
                value: f64,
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
                    Error::SpecValue { parameter, value } => write!(
                        f,
                        #spec_value_message,
                        parameter, value
                    ),
                    Error::NonPhysical { parameter, requirement, value } => {
                        write!(f, "the {} must be {}, found {:e}", parameter, requirement, value)
                    }
                }
            }
        }

        /// So that `?` turns it into `Box<dyn Error>` in the caller's code.
        impl core::error::Error for Error {}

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
            /// Damping scale: the modal damping ratio, or the factor on the per-mode ratios.
            pub damping: f64,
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
            #beam_field
            #modal_field
        }

        #beam_items
        #modal_items

        impl Default for Params {
            fn default() -> Self {
                Params {
                    formulation: #default_formulation,
                    inertia: [#(#inertia),*],
                    k: #k,
                    alpha: [#(#alpha),*],
                    plates: [#(#plate_defaults),*],
                    #beam_default
                    #modal_default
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
    }
}

/// The emitted pieces of one kind of appendage with its own parameters (all empty when the
/// spec has none of that kind): its field of `Params`, its items, and the field's default.
#[derive(Default)]
struct AppendageItems {
    field: Option<TokenStream>,
    items: Option<TokenStream>,
    default: Option<TokenStream>,
}

/// The beams' pieces: `BeamParams`, the field `beams` of `Params` and its default, and the
/// `sqrt` of `Model::new`.
fn beams(c: &Compiled) -> AppendageItems {
    let spec = &c.spec;
    if spec.beams.is_empty() {
        return AppendageItems::default();
    }
    let count = idx(spec.beams.len());
    let defaults: Vec<TokenStream> = spec
        .beams
        .iter()
        .map(|b| {
            let root = b.root.map(literal);
            let length = literal(b.length);
            let mass = literal(b.mass_per_length);
            let stiffness = b.bending_stiffness.map(literal);
            let tip_mass = literal(b.tip_mass);
            let tip_inertia = literal(b.tip_inertia);
            let tip_axial = literal(b.tip_axial_inertia);
            let damping = literal(b.damping.scale);
            quote!(BeamParams {
                root: [#(#root),*],
                length: #length,
                mass_per_length: #mass,
                bending_stiffness: [#(#stiffness),*],
                tip_mass: #tip_mass,
                tip_inertia: #tip_inertia,
                tip_axial_inertia: #tip_axial,
                damping: #damping,
            })
        })
        .collect();
    let sqrt = uses_sqrt(c).then(|| {
        quote! {
            /// The correctly rounded square root of a positive finite `x` (NaN otherwise), in
            /// integer arithmetic: `f64::sqrt` is not in `core`. Equal to `f64::sqrt` bit for bit.
            fn sqrt(x: f64) -> f64 {
                if !(x > 0.0 && x <= f64::MAX) {
                    return if x == 0.0 { 0.0 } else { f64::NAN };
                }
                let bits = x.to_bits();
                let biased = (bits >> 52) as i32;
                // x = m 2^e with an integer m.
                let (mut m, mut e) = if biased == 0 {
                    (bits as u128, -1074i32)
                } else {
                    (((bits & 0xF_FFFF_FFFF_FFFF) | (1u64 << 52)) as u128, biased - 1075)
                };
                if e & 1 != 0 {
                    m <<= 1;
                    e -= 1;
                }
                // Shift m by an even amount so that its top bit is bit 110 or 111: the root
                // then has 56 bits, three below the 53 kept.
                let top = 127 - m.leading_zeros() as i32;
                let mut shift = 110 - top;
                shift += shift & 1;
                m <<= shift;
                e -= shift;
                // Bit-by-bit integer root: r = floor(sqrt(m)), m - r^2 left in `rest`.
                let mut rest = m;
                let mut r: u128 = 0;
                let mut one: u128 = 1 << 126;
                while one > rest {
                    one >>= 2;
                }
                while one != 0 {
                    if rest >= r + one {
                        rest -= r + one;
                        r = (r >> 1) + one;
                    } else {
                        r >>= 1;
                    }
                    one >>= 2;
                }
                // Round to nearest, ties to even, on the three dropped bits and the remainder.
                let mut q = (r >> 3) as u64;
                let dropped = (r & 7) as u64;
                if dropped > 4 || (dropped == 4 && (rest != 0 || q & 1 == 1)) {
                    q += 1;
                }
                let mut exponent = e / 2 + 3;
                if q == 1u64 << 53 {
                    q >>= 1;
                    exponent += 1;
                }
                f64::from_bits((((exponent + 52 + 1023) as u64) << 52) | (q & 0xF_FFFF_FFFF_FFFF))
            }
        }
    });
    AppendageItems {
        field: Some(quote! {
            /// The beams, in state order after the plates.
            pub beams: [BeamParams; BEAMS],
        }),
        items: Some(quote! {
            /// Number of beams.
            pub const BEAMS: usize = #count;

            /// Parameters of one beam. The length, the mass per length and the tip body are
            /// fixed at their spec values when a tip body loads the beam (its modes were
            /// computed for them); the root, the bending stiffness and the damping are free.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct BeamParams {
                /// The root point, body coordinates.
                pub root: [f64; 3],
                /// Length `l`.
                pub length: f64,
                /// Mass per unit length `m'`.
                pub mass_per_length: f64,
                /// Bending stiffness `EI_2, EI_3`.
                pub bending_stiffness: [f64; 2],
                /// Tip body mass `m_t`.
                pub tip_mass: f64,
                /// Tip body rotary inertia `j_t` about the axes normal to the beam.
                pub tip_inertia: f64,
                /// Tip body rotary inertia `j_1` about the beam axis.
                pub tip_axial_inertia: f64,
                /// Damping scale: the modal damping ratio, or the factor on the per-mode ratios.
                pub damping: f64,
            }

            #sqrt
        }),
        default: Some(quote!(beams: [#(#defaults),*],)),
    }
}

/// The emitted pieces of a model with modal-data appendages (all empty without):
/// `ModalParams`, the field `modals` of `Params` and its default.
fn modals(c: &Compiled) -> AppendageItems {
    let spec = &c.spec;
    if spec.modals.is_empty() {
        return AppendageItems::default();
    }
    let count = idx(spec.modals.len());
    let defaults: Vec<TokenStream> = spec
        .modals
        .iter()
        .map(|m| {
            let attach = m.attach.map(literal);
            let damping = literal(m.damping.scale);
            quote!(ModalParams {
                attach: [#(#attach),*],
                damping: #damping,
            })
        })
        .collect();
    AppendageItems {
        field: Some(quote! {
            /// The appendages from finite-element modal data, in state order after the beams.
            pub modals: [ModalParams; MODALS],
        }),
        items: Some(quote! {
            /// Number of appendages from modal data.
            pub const MODALS: usize = #count;

            /// Parameters of one appendage from modal data: its interface point and damping
            /// scale (the data's numbers and the frame are constants of the model).
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct ModalParams {
                /// The interface point A, body coordinates.
                pub attach: [f64; 3],
                /// Damping scale: the factor on the modes' damping ratios.
                pub damping: f64,
            }
        }),
        default: Some(quote!(modals: [#(#defaults),*],)),
    }
}

/// Whether `Model::new` takes a square root (a damped beam).
fn uses_sqrt(c: &Compiled) -> bool {
    let fills = c.tables.iter().flat_map(|t| {
        t.groups
            .iter()
            .flat_map(|g| [&g.fill_modes, &g.fill_coupled])
    });
    [&c.constant_program, &c.mass]
        .into_iter()
        .chain(fills)
        .any(|p| {
            p.instrs
                .iter()
                .any(|i| matches!(i, crate::lower::Instr::Sqrt(_)))
        })
}
