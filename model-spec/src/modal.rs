//! Finite-element modal data of one appendage: the project's modal-data file (TOML), its
//! validation with located diagnostics, and its conversion to SI units.
//!
//! The file describes the fixed-interface normal modes of an appendage analysed clamped at its
//! interface point A (README, "Appendages from finite-element modal data"):
//!
//! ```toml
//! format = 1
//! interface = "GRID 101"                 # the interface point's name
//! source = "array.f06, SUBCASE 1"        # optional, free text
//! units = { length = "m", mass = "kg" }  # m | mm | cm | in | ft, kg | g | t | lbm | slug; time is s
//!
//! [mass]
//! all = [[...], ...]      # M_A^all: the whole appendage's rigid-body mass matrix about A (6x6)
//! free = [[...], ...]     # M_A^free: that of the degrees of freedom that move elastically
//!
//! [[mode]]                # one per mode
//! frequency = 12.57       # omega_k, rad/s, > 0
//! generalized_mass = 1.0  # m_k > 0
//! participation = [T1, T2, T3, R1, R2, R3]   # MPF_k about A, basic frame
//! damping = 0.01          # optional modal damping ratio >= 0
//! ```
//!
//! Matrices are in the order `T1 T2 T3 R1 R2 R3` of the FE model's basic frame. Checks:
//! sizes, finiteness, symmetry (to 1e-6 of the largest entry, the printed precision of FE
//! output), `omega_k > 0`, `m_k > 0`, `M_A^free` and `M_A^all - M_A^free` positive
//! semidefinite (to the same relative precision).

// Index loops over 6x6 matrices read like the formulas they transcribe.
#![allow(clippy::needless_range_loop)]

use crate::check::{Ctx, Table, Value, index};
use crate::location::LineIndex;
use crate::parse::{Diagnostic, Diagnostics, Severity};
use crate::{Damping, geometry};
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// An appendage described by finite-element modal data (`[[modal]]`): fixed-interface normal
/// modes about its interface point A, read from a modal-data file ([`crate::modal`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Modal {
    /// A unique name among all appendages.
    pub name: String,
    /// The data file as the spec names it (relative to the spec file).
    pub data_file: String,
    /// The interface point A, body coordinates.
    pub attach: [f64; 3],
    /// The FE model's basic axes in body coordinates: `axes[j]` is column `j` of `R`
    /// (det = -1 allowed: a mirrored FE model).
    pub axes: [[f64; 3]; 3],
    /// The number of modes retained: the first `modes` of the file.
    pub modes: usize,
    /// Modal damping ratios of the retained modes: the spec's `damping` for every mode, or the
    /// file's ratios (0 where it has none).
    pub damping: Damping,
    /// The file's contents, in SI units.
    pub data: ModalData,
}

impl Modal {
    /// The frame `R` row-major, as [`crate::Plate::rotation`].
    pub fn rotation(&self) -> [[f64; 3]; 3] {
        geometry::frame_matrix(&self.axes)
    }

    /// `det R`.
    pub fn determinant(&self) -> f64 {
        geometry::determinant(&self.axes)
    }

    /// The retained modes.
    pub fn retained(&self) -> &[ModalMode] {
        &self.data.modes[..self.modes]
    }

    /// The labels of its modes in state order: `1`, `2`, ...
    pub fn mode_labels(&self) -> Vec<String> {
        (1..=self.modes).map(|k| k.to_string()).collect()
    }
}

/// One mode of the data.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalMode {
    /// `omega_k` in rad/s.
    pub frequency: f64,
    /// The generalised mass `m_k`.
    pub generalized_mass: f64,
    /// `MPF_k = Phi_k^T M D_A / m_k`, `T1 T2 T3 R1 R2 R3`.
    pub participation: [f64; 6],
    /// The modal damping ratio, if the file gives one.
    pub damping: Option<f64>,
}

impl ModalMode {
    /// `L_k = m_k MPF_k`.
    pub fn participation_moments(&self) -> [f64; 6] {
        self.participation.map(|p| p * self.generalized_mass)
    }
}

/// The contents of a modal-data file, in SI units (m, kg, s).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalData {
    /// The interface point's name.
    pub interface: String,
    /// Where the data come from (free text).
    pub source: Option<String>,
    /// The units the file states, `(length, mass)`, before conversion.
    pub units: (String, String),
    /// The modes, in the file's order.
    pub modes: Vec<ModalMode>,
    /// `M_A^all`.
    pub mass_all: [[f64; 6]; 6],
    /// `M_A^free`.
    pub mass_free: [[f64; 6]; 6],
    /// FNV-1a hash of the file's bytes: the data are part of the model.
    pub fingerprint: u64,
}

impl ModalData {
    /// The effective-mass fractions of the first `n` modes:
    /// `diag(sum_k L_k L_k^T / m_k) / diag(M_A^free)` (NaN where `M_A^free` has a zero
    /// diagonal entry).
    pub fn effective_mass_fractions(&self, n: usize) -> [f64; 6] {
        let mut out = [0.0; 6];
        for m in self.modes.iter().take(n) {
            let l = m.participation_moments();
            for (i, o) in out.iter_mut().enumerate() {
                *o += l[i] * l[i] / m.generalized_mass;
            }
        }
        for (i, o) in out.iter_mut().enumerate() {
            *o /= self.mass_free[i][i];
        }
        out
    }
}

/// The factor of a length unit to metres.
fn length_unit(name: &str) -> Option<f64> {
    Some(match name {
        "m" => 1.0,
        "mm" => 1e-3,
        "cm" => 1e-2,
        "in" => 0.0254,
        "ft" => 0.3048,
        _ => return None,
    })
}

/// The factor of a mass unit to kilograms.
fn mass_unit(name: &str) -> Option<f64> {
    Some(match name {
        "kg" => 1.0,
        "g" => 1e-3,
        "t" => 1e3,
        "lbm" => 0.453_592_37,
        "slug" => 14.593_902_937_206_364,
        _ => return None,
    })
}

const TOP_KEYS: [&str; 6] = ["format", "interface", "source", "units", "mass", "mode"];
const UNIT_KEYS: [&str; 2] = ["length", "mass"];
const MASS_KEYS: [&str; 2] = ["all", "free"];
const MODE_KEYS: [&str; 4] = ["frequency", "generalized_mass", "participation", "damping"];
/// More modes than this are refused before anything is allocated.
pub const MAX_MODAL_MODES: usize = 2048;

/// Parses and validates modal-data text; `file` names it in the diagnostics.
pub fn parse_modal_str(
    file: &str,
    text: &str,
) -> Result<(ModalData, Vec<Diagnostic>), Diagnostics> {
    let lines = LineIndex::new(text);
    let (doc, errors) = DeTable::parse_recoverable(text);
    if let Some(first) = errors
        .iter()
        .min_by_key(|e| e.span().map_or(usize::MAX, |s| s.start))
    {
        return Err(Diagnostics(vec![crate::parse::syntax_error(
            file,
            &lines,
            doc.get_ref(),
            first,
        )]));
    }
    let mut cx = Ctx::new(file, lines);
    let root = Table {
        map: doc.get_ref(),
        span: 0..0,
        path: String::new(),
    };
    let data = data(&mut cx, &root, fingerprint(text.as_bytes()));
    let mut diagnostics = std::mem::take(&mut cx.diagnostics);
    diagnostics.sort_by_key(|d| (d.line, d.column));
    let has_errors = diagnostics.iter().any(|d| d.severity == Severity::Error);
    match data {
        Some(d) if !has_errors => Ok((d, diagnostics)),
        _ => Err(Diagnostics(diagnostics)),
    }
}

/// Reads, parses and validates a modal-data file.
pub fn load_modal(path: &Path) -> Result<(ModalData, Vec<Diagnostic>), Diagnostics> {
    let text = crate::parse::read_text(path)?;
    parse_modal_str(&path.display().to_string(), &text)
}

/// FNV-1a, 64 bits.
fn fingerprint(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn data(cx: &mut Ctx<'_>, root: &Table<'_, '_>, fingerprint: u64) -> Option<ModalData> {
    cx.unknown_keys(root, &TOP_KEYS, |_| None);
    let format = cx
        .required(root, "format", "the format version `format = 1`")
        .and_then(|v| cx.integer_in(v, "format", 1, 1, "a format version"));
    let interface = cx
        .required(
            root,
            "interface",
            "the interface point's name, e.g. `\"GRID 101\"`",
        )
        .and_then(|v| cx.string(v, "interface", "the interface point's name"))
        .map(str::to_string);
    let source = match root.get("source") {
        None => Some(None),
        Some(v) => cx
            .string(v, "source", "free text")
            .map(|s| Some(s.to_string())),
    };
    let units = cx
        .required(root, "units", "`units = { length = \"m\", mass = \"kg\" }`")
        .and_then(|v| units(cx, v));
    let masses = cx
        .required(
            root,
            "mass",
            "a table `[mass]` with `all` and `free` (6x6 each)",
        )
        .and_then(|v| masses(cx, v));
    let modes = modes(cx, root);
    let (units, scale) = units?;
    let (mut all, mut free) = masses?;
    let mut modes = modes?;
    format?;
    // To SI: the translational block scales with the mass, the coupling block with mass x
    // length, the rotational block with mass x length^2; the modal coordinate stays
    // dimensionless, so m_k scales with mass x length^2 and the translational participation
    // factors with 1 / length.
    let (cl, cm) = scale;
    let factor = |i: usize, j: usize| {
        cm * match (i < 3, j < 3) {
            (true, true) => 1.0,
            (false, false) => cl * cl,
            _ => cl,
        }
    };
    for i in 0..6 {
        for j in 0..6 {
            all[i][j] *= factor(i, j);
            free[i][j] *= factor(i, j);
        }
    }
    for m in &mut modes {
        m.generalized_mass *= cm * cl * cl;
        for p in &mut m.participation[..3] {
            *p /= cl;
        }
    }
    Some(ModalData {
        interface: interface?,
        source: source?,
        units,
        modes,
        mass_all: all,
        mass_free: free,
        fingerprint,
    })
}

#[allow(clippy::type_complexity)]
fn units(cx: &mut Ctx<'_>, v: &Value<'_>) -> Option<((String, String), (f64, f64))> {
    let t = cx.table(v, "units", "`{ length = \"m\", mass = \"kg\" }`")?;
    cx.unknown_keys(&t, &UNIT_KEYS, |_| None);
    let one = |cx: &mut Ctx<'_>, key: &str, what: &str, known: fn(&str) -> Option<f64>| {
        let full = t.key(key);
        let v = cx.required(&t, key, what)?;
        let name = cx.string(v, &full, what)?;
        match known(name) {
            Some(f) => Some((name.to_string(), f)),
            None => {
                cx.error(&v.span(), &full, format!("expected {what}, found `{name}`"));
                None
            }
        }
    };
    let length = one(
        cx,
        "length",
        "a length unit: m, mm, cm, in or ft",
        length_unit,
    );
    let mass = one(cx, "mass", "a mass unit: kg, g, t, lbm or slug", mass_unit);
    let (length, cl) = length?;
    let (mass, cm) = mass?;
    Some(((length, mass), (cl, cm)))
}

/// A 6x6 matrix of finite numbers, checked symmetric.
fn matrix(cx: &mut Ctx<'_>, v: &Value<'_>, key: &str) -> Option<[[f64; 6]; 6]> {
    let rows = cx.array(v, key, 6, "rows of 6 numbers (a 6x6 matrix)")?;
    let mut out = [[0.0; 6]; 6];
    let mut good = true;
    for (i, row) in rows.iter().enumerate() {
        match cx.numbers::<6>(row, &index(key, i), |x| x.is_finite(), "a finite number") {
            Some(r) => out[i] = r,
            None => good = false,
        }
    }
    if !good {
        return None;
    }
    let scale = out.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..6 {
        for j in i + 1..6 {
            if (out[i][j] - out[j][i]).abs() > SYMMETRY * scale {
                cx.error(
                    &rows[i].span(),
                    &index(key, i),
                    format!(
                        "expected a symmetric matrix, found entry ({}, {}) = {:e} but ({}, {}) = \
                         {:e}",
                        i + 1,
                        j + 1,
                        out[i][j],
                        j + 1,
                        i + 1,
                        out[j][i]
                    ),
                );
                return None;
            }
        }
    }
    // The mean of the two triangles: both are the same number printed twice.
    for i in 0..6 {
        for j in i + 1..6 {
            let m = 0.5 * (out[i][j] + out[j][i]);
            out[i][j] = m;
            out[j][i] = m;
        }
    }
    Some(out)
}

/// Relative tolerance of symmetry and semidefiniteness: FE output prints about seven digits.
const SYMMETRY: f64 = 1e-6;

#[allow(clippy::type_complexity)]
fn masses(cx: &mut Ctx<'_>, v: &Value<'_>) -> Option<([[f64; 6]; 6], [[f64; 6]; 6])> {
    let t = cx.table(v, "mass", "a table `[mass]` with `all` and `free`")?;
    cx.unknown_keys(&t, &MASS_KEYS, |_| None);
    let all = cx
        .required(
            &t,
            "all",
            "`all`, the whole appendage's 6x6 rigid-body mass matrix about A",
        )
        .and_then(|v| matrix(cx, v, "mass.all"));
    let free_value = cx.required(
        &t,
        "free",
        "`free`, the 6x6 rigid-body mass matrix of the elastic degrees of freedom",
    );
    let free = free_value.and_then(|v| matrix(cx, v, "mass.free"));
    let (all, free) = (all?, free?);
    let span = free_value.map(|v| v.span()).unwrap_or(0..0);
    let scale = all.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let lowest = |m: &[[f64; 6]; 6]| {
        symmetric_eigenvalues(m)
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    };
    let f = lowest(&free);
    if f < -SYMMETRY * scale {
        cx.error(
            &span,
            "mass.free",
            format!("expected a positive semidefinite matrix, found the eigenvalue {f:e}"),
        );
        return None;
    }
    let mut difference = all;
    for i in 0..6 {
        for j in 0..6 {
            difference[i][j] -= free[i][j];
        }
    }
    let d = lowest(&difference);
    if d < -SYMMETRY * scale {
        cx.error(
            &span,
            "mass.free",
            format!(
                "expected `all - free` positive semidefinite (the elastic degrees of freedom \
                 are part of the whole appendage), found the eigenvalue {d:e} of `all - free`"
            ),
        );
        return None;
    }
    Some((all, free))
}

fn modes(cx: &mut Ctx<'_>, root: &Table<'_, '_>) -> Option<Vec<ModalMode>> {
    let Some(v) = root.get("mode") else {
        cx.error(
            &(0..0),
            "mode",
            "expected at least one `[[mode]]` table, found none",
        );
        return None;
    };
    let DeValue::Array(items) = v.get_ref() else {
        let found = cx.found(v);
        cx.error(
            &v.span(),
            "mode",
            format!("expected an array of tables `[[mode]]`, found {found}"),
        );
        return None;
    };
    if items.is_empty() || items.len() > MAX_MODAL_MODES {
        cx.error(
            &v.span(),
            "mode",
            format!(
                "expected between 1 and {MAX_MODAL_MODES} modes, found {}",
                items.len()
            ),
        );
        return None;
    }
    let mut out = Vec::with_capacity(items.len());
    let mut good = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("mode", i);
        let Some(t) = cx.table(item, &key, "a mode table `[[mode]]`") else {
            good = false;
            continue;
        };
        cx.unknown_keys(&t, &MODE_KEYS, |_| None);
        let frequency = cx
            .required(&t, "frequency", "the frequency omega_k in rad/s")
            .and_then(|v| {
                cx.number_where(
                    v,
                    &t.key("frequency"),
                    |x| x > 0.0,
                    "a frequency > 0 (rad/s)",
                )
            });
        let mass = cx
            .required(&t, "generalized_mass", "the generalised mass m_k")
            .and_then(|v| {
                cx.number_where(
                    v,
                    &t.key("generalized_mass"),
                    |x| x > 0.0,
                    "a generalised mass > 0",
                )
            });
        let participation = cx
            .required(
                &t,
                "participation",
                "the six participation factors T1 T2 T3 R1 R2 R3",
            )
            .and_then(|v| {
                cx.numbers::<6>(
                    v,
                    &t.key("participation"),
                    |x| x.is_finite(),
                    "a finite number",
                )
            });
        let damping = match t.get("damping") {
            None => Some(None),
            Some(v) => cx
                .number_where(v, &t.key("damping"), |x| x >= 0.0, "a damping ratio >= 0")
                .map(Some),
        };
        match (frequency, mass, participation, damping) {
            (Some(frequency), Some(generalized_mass), Some(participation), Some(damping)) => out
                .push(ModalMode {
                    frequency,
                    generalized_mass,
                    participation,
                    damping,
                }),
            _ => good = false,
        }
    }
    good.then_some(out)
}

/// The eigenvalues of a symmetric 6x6 matrix by cyclic Jacobi rotations.
pub fn symmetric_eigenvalues(m: &[[f64; 6]; 6]) -> [f64; 6] {
    let mut a = *m;
    for _ in 0..64 {
        let off: f64 = (0..6)
            .flat_map(|i| (0..6).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off == 0.0 || !off.is_finite() {
            break;
        }
        for p in 0..6 {
            for q in p + 1..6 {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..6 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..6 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    [0, 1, 2, 3, 4, 5].map(|i| a[i][i])
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
format = 1
interface = "GRID 1"
units = { length = "mm", mass = "t" }
[mass]
all = [[2.0, 0, 0, 0, 0, 0], [0, 2.0, 0, 0, 0, 0], [0, 0, 2.0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0], [0, 0, 0, 0, 1.0, 0], [0, 0, 0, 0, 0, 1.0]]
free = [[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0.5, 0, 0], [0, 0, 0, 0, 0.5, 0], [0, 0, 0, 0, 0, 0.5]]
[[mode]]
frequency = 10.0
generalized_mass = 1.0
participation = [0.5, 0, 0, 0, 0.1, 0]
"#;

    #[test]
    fn a_good_file_converts_to_si() {
        let (d, _) = parse_modal_str("a.modal.toml", GOOD).unwrap();
        // t = 1e3 kg, mm = 1e-3 m: translational block x 1e3, rotational x 1e-3.
        assert_eq!(d.mass_all[0][0], 2e3);
        assert!((d.mass_all[3][3] - 1e-3).abs() < 1e-18);
        assert!((d.modes[0].generalized_mass - 1e-3).abs() < 1e-18);
        assert!((d.modes[0].participation[0] - 500.0).abs() < 1e-9);
        assert_eq!(d.modes[0].participation[4], 0.1);
        // Effective mass: L = m MPF is invariant in meaning: (m MPF_1)^2 / m / M_free_11.
        let f = d.effective_mass_fractions(1);
        assert!((f[0] - 0.25).abs() < 1e-12, "{f:?}");
    }

    fn first_error(text: &str) -> (String, String) {
        let e = parse_modal_str("x.toml", text).unwrap_err();
        let d = e.errors().next().unwrap();
        (d.key.clone(), d.message.clone())
    }

    #[test]
    fn bad_files_are_located() {
        let (k, m) = first_error(&GOOD.replace("frequency = 10.0", "frequency = -1.0"));
        assert_eq!(k, "mode[1].frequency");
        assert!(m.contains("> 0"), "{m}");
        let (k, _) = first_error(&GOOD.replace(
            "[0, 1.0, 0, 0, 0, 0], [0, 0, 1.0",
            "[0.3, 1.0, 0, 0, 0, 0], [0, 0, 1.0",
        ));
        assert_eq!(k, "mass.free[1]");
        let (k, m) = first_error(&GOOD.replace("free = [[1.0", "free = [[3.0"));
        assert_eq!(k, "mass.free");
        assert!(m.contains("all - free"), "{m}");
        let (k, _) = first_error(&GOOD.replace("\"mm\"", "\"furlong\""));
        assert_eq!(k, "units.length");
        let (k, _) = first_error(&GOOD.replace(
            "participation = [0.5, 0, 0, 0, 0.1, 0]",
            "participation = [0.5, 0, 0]",
        ));
        assert_eq!(k, "mode[1].participation");
        let (k, _) = first_error(&GOOD.replace("generalized_mass = 1.0", "generalized_mass = nan"));
        assert_eq!(k, "mode[1].generalized_mass");
    }

    #[test]
    fn jacobi_finds_eigenvalues() {
        let mut m = [[0.0; 6]; 6];
        for i in 0..6 {
            m[i][i] = i as f64 + 1.0;
        }
        m[0][1] = 0.5;
        m[1][0] = 0.5;
        let mut e = symmetric_eigenvalues(&m);
        e.sort_by(f64::total_cmp);
        // The 2x2 block [[1, .5], [.5, 2]] has 1.5 -+ sqrt(0.5).
        assert!((e[0] - (1.5 - 0.5f64.sqrt())).abs() < 1e-12);
        assert!((e[5] - 6.0).abs() < 1e-12);
    }
}
