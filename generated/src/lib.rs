//! Emitted models.
#![no_std]
