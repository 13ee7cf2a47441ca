//! Generic runtime evaluator ("the oracle") of the rigid body with Kirchhoff plates and
//! Euler–Bernoulli beams.
//!
//! It evaluates the model's equations (README, "The model") for any [`Spec`] at run time, without code generation
//! and without the generator's closed-form integrals, so that generated code can be checked
//! against something that shares nothing with it but the spec types:
//!
//! - [`quadrature`]: Gauss–Legendre rules computed here by Newton's method;
//! - [`beam`], [`ritz`]: for plates whose edges are not all simply supported, the beam
//!   eigenfunctions (roots found numerically) and the Rayleigh–Ritz modes on their products;
//! - [`cantilever`]: the bending modes of a beam clamped to the body, free or with a tip body
//!   (roots by bisection, evaluated without cancellation); [`hub_beam`]: the exact planar
//!   frequency equation of a hub with one beam, the outside check of the beam coupling;
//! - [`PlateConstants`]: `mu`, `kappa`, `d_k`, `b_k`, `J`, `C`, `L`, `S` over all appendages
//!   (plates, then beams) by Gauss–Legendre quadrature; [`BeamConstants`] per beam;
//! - [`Evaluator`]: the right-hand side (open and closed loop), the feedback law, the
//!   Lyapunov functional and its gradient. The consistent formulation solves the full
//!   `(3 + N)`-square Lagrange mass matrix; the paper formulation solves `L` each call.
//!
//! State order: `X = (g~11..g~33, w1..w3, q_1..q_N, qdot_1..qdot_N)`.

pub mod beam;
mod beam_constants;
pub mod cantilever;
mod constants;
mod evaluator;
pub mod fe_modal;
pub mod hub_beam;
pub mod quadrature;
pub mod ritz;

pub use beam_constants::{BeamConstants, tip_parameters};
pub use constants::{PlateConstants, first_non_positive_minor, leading_minors};
pub use evaluator::{Evaluator, poisson_rhs};
pub use model_spec::{Formulation, Spec};

/// Why the oracle refuses a spec or an input.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// The formulation's `A` fails Sylvester's criterion: leading minor `minor` (1..=3) is
    /// `value <= 0`.
    NotPositiveDefinite {
        /// Which `A`: `L` (paper) or `S` (consistent).
        formulation: Formulation,
        /// 1-based index of the first non-positive leading principal minor.
        minor: usize,
        /// Its value.
        value: f64,
    },
    /// A state (or output) slice of the wrong length.
    StateLength {
        /// `12 + 2 N`.
        expected: usize,
        /// What was passed.
        found: usize,
    },
    /// A spec built in code that no parsed spec could be (non-finite numbers, non-positive
    /// sides or density, too many modes).
    InvalidSpec {
        /// What is wrong, naming the plate or beam.
        reason: String,
    },
    /// `A` passed the minor test but a factorisation still failed (ill-conditioned to
    /// rounding level).
    Singular {
        /// The formulation whose matrix could not be factored.
        formulation: Formulation,
    },
}

impl Error {
    /// The `A` of a formulation, spelled as in the error message.
    pub fn a_matrix_name(formulation: Formulation) -> &'static str {
        match formulation {
            Formulation::Paper => "I + J - C",
            Formulation::Consistent => "I + J - sum b b^T / mu",
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::NotPositiveDefinite {
                formulation,
                minor,
                value,
            } => {
                let what = Error::a_matrix_name(*formulation);
                // Same wording as the generated code.
                write!(
                    f,
                    "A = {what} (formulation \"{formulation}\") is not positive definite: \
                     leading principal minor {minor} is {value:e}"
                )
            }
            Error::StateLength { expected, found } => {
                write!(f, "state vector has length {found}, expected {expected}")
            }
            Error::InvalidSpec { reason } => write!(f, "invalid spec: {reason}"),
            Error::Singular { formulation } => write!(
                f,
                "the matrix of formulation \"{formulation}\" could not be factored \
                 (ill-conditioned to rounding level)"
            ),
        }
    }
}

impl std::error::Error for Error {}
