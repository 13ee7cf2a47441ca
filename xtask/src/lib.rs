//! The project's command line as a library: one module per task, so that the tests drive
//! exactly the code paths the CLI runs. `main.rs` only parses arguments and dispatches.

pub mod analyze;
pub mod bench;
pub mod build;
pub mod engine;
pub mod eval;
pub mod export;
pub mod failure;
pub mod generate;
pub mod import;
pub mod options;
pub mod scratch;
pub mod simulate;
pub mod spec;
pub mod sweep;
pub mod terminal;
pub mod view;
pub mod workspace;

pub use failure::Failure;
