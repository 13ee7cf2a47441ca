//! The options that say which model a command works on, shared by `eval`, `simulate` and
//! `analyze`: the spec file (default `model-spec/paper.toml` in the workspace), the mode grid
//! that replaces every plate's; the formulation and gains of the commands that linearise one
//! closed loop ([`LoopOptions`]); and the integrator of `simulate` and `sweep --simulate`
//! ([`parse_method`]). (The formulation is `model_spec::Formulation`, a clap `ValueEnum` of its
//! own.)

use crate::Failure;
use crate::spec::load_spec;
use crate::workspace;
use model_spec::{Formulation, Spec};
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

/// `--formulation`, `--k` and `--alpha` of the commands that linearise one closed loop
/// (`analyze`, `view`; flattened into their options).
#[derive(Clone, Debug, Default, clap::Args)]
pub struct LoopOptions {
    /// `paper` (A = L) or `consistent` (A = S); default: the spec's.
    #[arg(long, value_enum)]
    pub formulation: Option<Formulation>,
    /// Damping gain k (>= 0); default: the spec's.
    #[arg(long, allow_negative_numbers = true)]
    pub k: Option<f64>,
    /// Attitude weights `A1,A2,A3` (>= 0 each), as for `eval` and `simulate`; default: the
    /// spec's.
    #[arg(long, value_name = "A1,A2,A3", allow_hyphen_values = true)]
    pub alpha: Option<String>,
}

impl LoopOptions {
    /// The formulation and the gain, with `--alpha` written into `spec`'s control.
    pub fn apply(&self, spec: &mut Spec) -> Result<(Formulation, f64), Failure> {
        if let Some(text) = &self.alpha {
            spec.control.alpha = crate::eval::parse_alpha(text)?;
        }
        Ok((
            self.formulation.unwrap_or(spec.formulation),
            self.k.unwrap_or(spec.control.k),
        ))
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
        Method::Condensed,
        Method::Dop853,
        Method::Dopri5,
    ]
    .into_iter()
    .find(|m| m.as_str() == text)
    .ok_or_else(|| format!("`{text}` is not one of auto, imex, imex4, condensed, dop853, dopri5"))
}
