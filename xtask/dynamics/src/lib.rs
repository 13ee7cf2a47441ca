//! Numerical building blocks of the `simulate` command: adaptive Runge–Kutta
//! integration with dense output ([`integrate`]), the stiff linear part of a model read from its
//! engine and its `O(N)` implicit solves ([`linear_part`]), the engine-agnostic model
//! interface ([`engine`]), the closed-loop simulation task ([`trajectory`]),
//! the closed loop in the eigen-coordinates of its linear part with the fast ones in closed form
//! ([`condensed`], feature `study`), the JSON request/response protocol of compiled model
//! runners ([`runner`]), the metrics
//! of design studies and the sweep runner ([`study`], feature `study`), the structured
//! spectrum of the linearised closed loop ([`spectrum`], feature `study`) and line/scatter plots
//! ([`plot`], feature `plot`); both features are on by default.

#[cfg(feature = "study")]
pub mod condensed;
pub mod engine;
pub mod integrate;
pub mod linear_part;
#[cfg(feature = "plot")]
pub mod plot;
pub mod runner;
#[cfg(feature = "study")]
pub mod spectrum;
#[cfg(feature = "study")]
pub mod study;
pub mod trajectory;

pub use engine::Engine;
pub use trajectory::{Sample, Trajectory, simulate};
