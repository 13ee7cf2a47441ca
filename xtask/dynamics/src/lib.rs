//! Numerical building blocks of the `simulate` command: adaptive Runge–Kutta
//! integration with dense output ([`integrate`]) and line/scatter plots ([`plot`]).

pub mod integrate;
pub mod plot;
