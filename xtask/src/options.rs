//! The options that say which model a command works on, shared by `eval`, `simulate` and
//! `analyze`: the spec file (default `model-spec/paper.toml` in the workspace), the mode grid
//! that replaces every plate's; and the integrator of `simulate` and `sweep --simulate`
//! ([`parse_method`]). (The formulation is `model_spec::Formulation`, a clap `ValueEnum` of its
//! own.)

use crate::Failure;
use crate::spec::load_spec;
use crate::workspace;
use model_spec::Spec;
use std::path::{Path, PathBuf};

/// `--spec` and `--modes` of `cargo xtask eval` and `cargo xtask simulate` (flattened into
/// their options).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ModelOptions {
    /// The spec file (TOML); default `model-spec/paper.toml` in the workspace.
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Replace every plate's mode grid, e.g. `3x3`.
    #[arg(long, value_name = "MxN", value_parser = model_spec::parse_modes)]
    pub modes: Option<[u32; 2]>,
}

impl ModelOptions {
    /// The spec of `--spec` (default: the paper's) with `--modes` applied.
    pub fn load(&self) -> Result<Spec, Failure> {
        load_with_modes(self.spec.as_deref(), self.modes)
    }
}

/// `spec`, or `model-spec/paper.toml` in the workspace when it is not given.
pub fn spec_path(spec: Option<&Path>) -> PathBuf {
    spec.map(Path::to_path_buf)
        .unwrap_or_else(|| workspace::root().join(workspace::DEFAULT_SPEC))
}

/// The spec at [`spec_path`]`(spec)` with every plate's mode grid replaced by `modes`, if given.
pub fn load_with_modes(spec: Option<&Path>, modes: Option<[u32; 2]>) -> Result<Spec, Failure> {
    let spec = load_spec(&spec_path(spec))?;
    Ok(match modes {
        None => spec,
        Some(m) => spec.with_modes(m).map_err(Failure::input)?,
    })
}

/// `--method auto|imex|dop853|dopri5` (and `imex4`, the 4th-order pair kept for comparison).
pub fn parse_method(text: &str) -> Result<dynamics::integrate::Method, String> {
    use dynamics::integrate::Method;
    [
        Method::Auto,
        Method::Imex,
        Method::Imex4,
        Method::Dop853,
        Method::Dopri5,
    ]
    .into_iter()
    .find(|m| m.as_str() == text)
    .ok_or_else(|| format!("`{text}` is not one of auto, imex, imex4, dop853, dopri5"))
}
