//! The project's modal-data file (`*.modal.toml`, `format = 1`) as the import writes it:
//! fixed-interface normal modes of one appendage about its interface point A, basic frame.
//!
//! Numbers are written with `{:?}` of f64, the shortest text that reads back to the same
//! value, so the file holds exactly what was parsed from the f06. The reader is
//! `model_spec::modal`; this writer only produces the text.

use super::rigid::M6;
use std::fmt::Write as _;

/// One fixed-interface mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// omega_k in rad/s.
    pub frequency: f64,
    /// m_k.
    pub generalized_mass: f64,
    /// MPF_k = Phi_k^T M D_A / m_k, T1 T2 T3 R1 R2 R3 about A.
    pub participation: [f64; 6],
}

/// The content of one modal-data file.
#[derive(Clone, Debug, PartialEq)]
pub struct Modal {
    pub interface: String,
    pub source: String,
    pub length: String,
    pub mass: String,
    /// M_A^all: the whole appendage about A.
    pub all: M6,
    /// M_A^free: the A-set (elastically moving DOFs) about A.
    pub free: M6,
    pub modes: Vec<Mode>,
}

/// A TOML basic string (the names come from the f06 and the command line).
fn quoted(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn row(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn matrix(m: &M6) -> String {
    format!(
        "[{}]",
        m.iter().map(|r| row(r)).collect::<Vec<_>>().join(", ")
    )
}

impl Modal {
    /// The file's text.
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Fixed-interface normal modes of one appendage about its interface point, basic frame."
        );
        let _ = writeln!(s, "# Written by `cargo xtask import nastran`.");
        let _ = writeln!(s, "format = 1");
        let _ = writeln!(s, "interface = {}", quoted(&self.interface));
        let _ = writeln!(s, "source = {}", quoted(&self.source));
        let _ = writeln!(
            s,
            "units = {{ length = {}, mass = {} }}",
            quoted(&self.length),
            quoted(&self.mass)
        );
        let _ = writeln!(s, "\n[mass]");
        let _ = writeln!(s, "all = {}", matrix(&self.all));
        let _ = writeln!(s, "free = {}", matrix(&self.free));
        for m in &self.modes {
            let _ = writeln!(s, "\n[[mode]]");
            let _ = writeln!(s, "frequency = {:?}", m.frequency);
            let _ = writeln!(s, "generalized_mass = {:?}", m.generalized_mass);
            let _ = writeln!(s, "participation = {}", row(&m.participation));
        }
        s
    }
}

/// `diag(sum_k m_k MPF_k MPF_k^T) / diag(M_A^free)` per direction; `None` where the A-set has
/// no mass in that direction (Nastran leaves such columns out of its fraction tables).
pub fn effective_mass_fractions(modal: &Modal) -> [Option<f64>; 6] {
    let mut out = [None; 6];
    for (i, slot) in out.iter_mut().enumerate() {
        let total = modal.free[i][i];
        if total > 0.0 {
            let sum: f64 = modal
                .modes
                .iter()
                .map(|m| m.generalized_mass * m.participation[i] * m.participation[i])
                .sum();
            *slot = Some(sum / total);
        }
    }
    out
}
