//! TOML parsing and validation of a spec, with located diagnostics.
//!
//! Placeholder first version: parses well-formed specs; full validation follows.

use crate::{Body, Control, Formulation, Plate, Spec};
use serde::Deserialize;
use std::path::Path;

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The spec is refused.
    Error,
    /// The spec is accepted, but the user should know.
    Warning,
}

/// One located message about a spec file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The file as the user named it.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The dotted key, e.g. `plate[1].size`.
    pub key: String,
    /// What was expected and what was found.
    pub message: String,
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        write!(
            f,
            "{}:{}:{}: {level}: `{}`: {}",
            self.file, self.line, self.column, self.key, self.message
        )
    }
}

/// All errors of a file (and any warnings found before them).
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl std::fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for d in &self.0 {
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: String,
    formulation: String,
    body: RawBody,
    control: RawControl,
    #[serde(default)]
    plate: Vec<RawPlate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    inertia: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControl {
    k: f64,
    alpha: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlate {
    name: String,
    size: [f64; 2],
    offset: [f64; 3],
    axes: [[f64; 3]; 3],
    density: f64,
    stiffness: f64,
    modes: [u32; 2],
}

/// Parses and validates spec text; `file` is used in the diagnostics only.
/// On success returns the spec and its warnings.
pub fn parse_str(file: &str, text: &str) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    let raw: RawSpec = toml::from_str(text).map_err(|e| {
        Diagnostics(vec![Diagnostic {
            severity: Severity::Error,
            file: file.to_string(),
            line: 1,
            column: 1,
            key: String::new(),
            message: e.message().to_string(),
        }])
    })?;
    let spec = Spec {
        name: raw.name,
        formulation: Formulation::from_name(&raw.formulation).unwrap_or(Formulation::Paper),
        body: Body {
            inertia: raw.body.inertia,
        },
        control: Control {
            k: raw.control.k,
            alpha: raw.control.alpha,
        },
        plates: raw
            .plate
            .into_iter()
            .map(|p| Plate {
                name: p.name,
                size: p.size,
                offset: p.offset,
                axes: p.axes,
                density: p.density,
                stiffness: p.stiffness,
                modes: p.modes,
            })
            .collect(),
    };
    Ok((spec, Vec::new()))
}

/// Reads, parses and validates a spec file.
pub fn load(path: &Path) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        Diagnostics(vec![Diagnostic {
            severity: Severity::Error,
            file: file.clone(),
            line: 0,
            column: 0,
            key: String::new(),
            message: format!("cannot read the file: {e}"),
        }])
    })?;
    parse_str(&file, &text)
}
