//! Symbolic derivation.
