//! From the tables of a SOL 103 f06 ([`super::f06`]) to the modal data of one appendage
//! clamped at its interface grid A, with the checks that make the numbers trustworthy.
//!
//! - The subcase: the one given by `--subcase`, or the only one with eigenvalues.
//! - A: the grid of `MEFFMASS(GRID=A, ...)` in the case control echo (the subcase's own line
//!   before the global one), else the "AT REFERENCE POINT" of the MEFFMASS summary.
//! - Modes: the eigenvalue table (RADIANS, GENERALIZED MASS), MODAL PARTICIPATION FACTORS
//!   (MPF about A) and MODAL EFFECTIVE MASS must list the same modes at the same frequencies;
//!   every effective mass must equal `m_k MPF_ki^2` to the printed digits.
//! - `M_A^free`: the A-SET RIGID BODY MASS MATRIX, symmetric to printed precision.
//! - `M_A^all`: the weight generator's MO about its reference point P moved to A by
//!   [`rigid::moved`]. `d = A - P` is `--grid-location`, or by default follows from the two
//!   first moments: `M_tr = -m [c - P]x` for MO and `-m [c - A]x` for the A-set matrix, so
//!   `d = (c - P) - (c - A) = (vex(M_tr^free) - vex(M_tr^MO)) / m`. That holds only when both
//!   matrices see the same mass, i.e. when no mass sits on the constrained points (then the
//!   translational masses agree); otherwise the A-set matrix lacks a part of the first
//!   moment and A cannot be found from it, so the import asks for `--grid-location`.
//!
//! Errors name the file, the line where there is one, the missing table and the case
//! control line that prints it. Nothing here touches the file system.

use super::f06::{self, F06, Matrix, ModeRow, Num, Subcase};
use super::modal::{Modal, Mode};
use super::rigid::{self, M6};
use std::fmt::Write as _;

/// `--units`: Nastran records none, the user states them.
pub const LENGTHS: [&str; 5] = ["m", "mm", "cm", "in", "ft"];
pub const MASSES: [&str; 5] = ["kg", "g", "t", "lbm", "slug"];

/// What the command line adds to the file.
#[derive(Clone, Debug)]
pub struct Options {
    pub subcase: Option<u32>,
    /// A's coordinates relative to the weight generator's reference point (basic frame).
    pub grid_location: Option<[f64; 3]>,
    pub length: String,
    pub mass: String,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            subcase: None,
            grid_location: None,
            length: "m".into(),
            mass: "kg".into(),
        }
    }
}

/// Why an f06 cannot be imported: `file:line: error: message` (no line: `file: error: ...`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportError {
    pub file: String,
    pub line: usize,
    pub message: String,
}

impl std::fmt::Display for ImportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.line == 0 {
            write!(f, "{}: error: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: error: {}", self.file, self.line, self.message)
        }
    }
}

/// The result: the modal data and the summary to print.
#[derive(Clone, Debug)]
pub struct Imported {
    pub modal: Modal,
    pub summary: String,
}

/// The case control commands that matter here, with their lines.
#[derive(Default)]
struct CaseControl {
    subcases: Vec<(u32, usize)>,
    /// (subcase scope, GRID= value, line, text)
    meffmass: Vec<(Option<u32>, Option<String>, usize, String)>,
    /// (subcase scope, text) of METHOD and SPC.
    method: Vec<(Option<u32>, String)>,
    spc: Vec<(Option<u32>, String)>,
}

fn case_control(f06: &F06) -> CaseControl {
    let mut cc = CaseControl::default();
    let mut scope = None;
    for l in &f06.case_control {
        let upper = l.text.to_ascii_uppercase();
        let compact: String = upper.chars().filter(|c| !c.is_whitespace()).collect();
        let mut words = upper.split_whitespace();
        let first = words.next().unwrap_or("");
        if first == "SUBCASE" {
            if let Some(n) = words.next().and_then(|w| w.parse().ok()) {
                scope = Some(n);
                cc.subcases.push((n, l.line));
            }
        } else if compact.starts_with("MEFFMASS") {
            let grid = compact.split_once("GRID=").map(|(_, rest)| {
                rest.chars()
                    .take_while(|c| *c != ',' && *c != ')')
                    .collect::<String>()
            });
            cc.meffmass.push((scope, grid, l.line, l.text.clone()));
        } else if compact.starts_with("METHOD") {
            cc.method.push((scope, l.text.clone()));
        } else if compact.starts_with("SPC=") || compact.starts_with("SPC(") {
            cc.spc.push((scope, l.text.clone()));
        }
    }
    cc
}

/// The entry that applies to `subcase`: its own, else the global one.
fn scoped<T>(items: &[(Option<u32>, T)], subcase: Option<u32>) -> Option<&T> {
    items
        .iter()
        .rev()
        .find(|(s, _)| *s == subcase && subcase.is_some())
        .or_else(|| items.iter().rev().find(|(s, _)| s.is_none()))
        .map(|(_, t)| t)
}

const DOF: [&str; 6] = ["T1", "T2", "T3", "R1", "R2", "R3"];

/// Parses and checks an f06 given as text; `file` names it in messages and in `source`.
pub fn import_str(file: &str, text: &str, options: &Options) -> Result<Imported, ImportError> {
    let fail = |line: usize, message: String| ImportError {
        file: file.to_string(),
        line,
        message,
    };
    let f06 = f06::parse(text).map_err(|e| fail(e.line, e.message))?;
    let cc = case_control(&f06);

    // The subcase: tables on unlabelled pages belong to the only subcase there is.
    let with_modes: Vec<Option<u32>> = f06
        .subcases
        .iter()
        .filter(|(_, s)| s.eigenvalues.as_ref().is_some_and(|t| !t.rows.is_empty()))
        .map(|(k, _)| *k)
        .collect();
    if with_modes.is_empty() {
        return Err(fail(
            0,
            format!(
                "no {} table: is this the output of a SOL 103 (normal modes) run? The case \
                 control needs `METHOD = <EIGRL id>` in the subcase",
                f06::EIGENVALUES
            ),
        ));
    }
    let listed = |keys: &[Option<u32>]| {
        keys.iter()
            .map(|k| k.map_or("(unlabelled)".to_string(), |n| n.to_string()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let key = match options.subcase {
        // Pages without a label belong to the only subcase of the case control (or 1).
        Some(n)
            if with_modes == [None]
                && cc.subcases.len() <= 1
                && cc.subcases.first().map_or(1, |s| s.0) == n =>
        {
            None
        }
        Some(n) => {
            if !with_modes.contains(&Some(n)) {
                return Err(fail(
                    0,
                    format!(
                        "no SUBCASE {n} with eigenvalues; the subcases with eigenvalues are: {}",
                        listed(&with_modes)
                    ),
                ));
            }
            Some(n)
        }
        None if with_modes.len() > 1 => {
            return Err(fail(
                0,
                format!(
                    "{} subcases have eigenvalues ({}); choose one with --subcase N",
                    with_modes.len(),
                    listed(&with_modes)
                ),
            ));
        }
        None => with_modes[0],
    };
    // The subcase number for messages: unlabelled pages are the case control's only subcase.
    let number = key.or_else(|| (cc.subcases.len() == 1).then(|| cc.subcases[0].0));
    let empty = Subcase::default();
    let tables = f06.subcases.get(&key).unwrap_or(&empty);
    let eigen = tables.eigenvalues.as_ref().map_or(&[][..], |t| &t.rows[..]);
    let eigen_line = tables.eigenvalues.as_ref().map_or(0, |t| t.line);
    let subcase_name = number.map_or("the subcase".to_string(), |n| format!("SUBCASE {n}"));

    // The interface grid A.
    let meff = cc
        .meffmass
        .iter()
        .rev()
        .find(|m| m.0 == number && number.is_some())
        .or_else(|| cc.meffmass.iter().rev().find(|m| m.0.is_none()));
    let grid = meff
        .and_then(|m| m.1.clone())
        .filter(|g| !g.is_empty())
        .or_else(|| tables.meff_reference.as_ref().map(|r| r.0.clone()));
    let a_name = grid.clone().unwrap_or_else(|| "<A>".to_string());
    let meff_line = format!("MEFFMASS(GRID={a_name}, ALL) = YES");
    // Where a missing MEFFMASS table is reported: the MEFFMASS line, else the eigenvalues.
    let meff_at = meff.map_or(eigen_line, |m| m.2);
    let missing = |table: &str| {
        let why = match meff {
            Some(m) if m.3.to_ascii_uppercase().contains("ALL") => format!(
                "the case control's `{}` asks for it, yet the file does not have it (a \
                 truncated or edited f06?); `{meff_line}` prints it",
                m.3.trim()
            ),
            Some(m) => format!(
                "the case control's `{}` does not print it; use `{meff_line}`",
                m.3.trim()
            ),
            None => format!("add `{meff_line}` to the case control"),
        };
        fail(
            meff_at,
            format!("no {table} table for {subcase_name}: {why}"),
        )
    };
    let participation = tables
        .participation
        .as_ref()
        .ok_or_else(|| missing(f06::PARTICIPATION))?;
    let effective = tables
        .effective_mass
        .as_ref()
        .ok_or_else(|| missing(f06::EFFECTIVE_MASS))?;
    let a_set = tables.a_set.as_ref().ok_or_else(|| missing(f06::A_SET))?;
    let Some(grid) = grid else {
        return Err(fail(
            meff_at,
            format!(
                "cannot name the interface grid: neither a `MEFFMASS(GRID=...)` in the case \
                 control nor a REFERENCE POINT in the MEFFMASS summary; use `{meff_line}`"
            ),
        ));
    };
    let gpwg = f06.weight_generator.as_ref().ok_or_else(|| {
        fail(
            0,
            format!(
                "no {} (the rigid-body mass matrix of the whole appendage): add \
                 `PARAM,GRDPNT,{grid}` to the bulk data",
                f06::WEIGHT_GENERATOR
            ),
        )
    })?;

    // Modes: the same modes in the three tables, at the same frequencies.
    let mut modes: Vec<&f06::EigenRow> = eigen.iter().collect();
    modes.sort_by_key(|r| r.mode);
    for pair in modes.windows(2) {
        if pair[0].mode == pair[1].mode {
            return Err(fail(
                pair[1].line,
                format!(
                    "mode {} appears twice in {}",
                    pair[1].mode,
                    f06::EIGENVALUES
                ),
            ));
        }
    }
    for e in &modes {
        if e.radians.value <= 0.0 || e.generalized_mass.value <= 0.0 {
            return Err(fail(
                e.line,
                format!(
                    "mode {} has frequency {} rad/s and generalized mass {}: both must be > 0 \
                     (a rigid-body mode means the appendage is not clamped at A; check `SPC`)",
                    e.mode, e.radians.value, e.generalized_mass.value
                ),
            ));
        }
    }

    let rows_of = |t: &f06::Table<ModeRow>, name: &str| -> Result<Vec<ModeRow>, ImportError> {
        let mut rows = t.rows.clone();
        rows.sort_by_key(|r| r.mode);
        if rows.len() != modes.len() {
            return Err(fail(
                t.line,
                format!(
                    "{name} lists {} modes, {} (line {eigen_line}) {}: the mode counts must agree",
                    rows.len(),
                    f06::EIGENVALUES,
                    modes.len()
                ),
            ));
        }
        for (r, e) in rows.iter().zip(&modes) {
            if r.mode != e.mode {
                return Err(fail(
                    r.line,
                    format!(
                        "{name} lists mode {} where {} has mode {}",
                        r.mode,
                        f06::EIGENVALUES,
                        e.mode
                    ),
                ));
            }
            if !close(r.cycles, e.cycles, 2.0) {
                return Err(fail(
                    r.line,
                    format!(
                        "mode {}: {name} is at {} Hz, {} (line {}) at {} Hz",
                        r.mode,
                        r.cycles.value,
                        f06::EIGENVALUES,
                        e.line,
                        e.cycles.value
                    ),
                ));
            }
        }
        Ok(rows)
    };
    let mpf = rows_of(participation, f06::PARTICIPATION)?;
    let eff = rows_of(effective, f06::EFFECTIVE_MASS)?;
    // Effective mass = m_k MPF_ki^2 to the printed digits.
    let mut recomputed = Vec::with_capacity(modes.len());
    for ((e, p), f) in modes.iter().zip(&mpf).zip(&eff) {
        let m = e.generalized_mass;
        let mut row = [0.0; 6];
        for i in 0..6 {
            let q = p.values[i];
            let value = m.value * q.value * q.value;
            let half =
                q.value * q.value * m.half_ulp + 2.0 * (m.value * q.value).abs() * q.half_ulp;
            row[i] = value;
            if !close(
                f.values[i],
                Num {
                    value,
                    half_ulp: half,
                },
                1.01,
            ) {
                return Err(fail(
                    f.line,
                    format!(
                        "mode {}, {}: {} prints {:e}, but m_k MPF^2 = {} x ({})^2 = {value:e} \
                         (lines {} and {}): the tables disagree beyond their printed digits",
                        e.mode,
                        DOF[i],
                        f06::EFFECTIVE_MASS,
                        f.values[i].value,
                        m.value,
                        q.value,
                        e.line,
                        p.line
                    ),
                ));
            }
        }
        recomputed.push(row);
    }

    let free = checked_symmetric(a_set, f06::A_SET, &fail)?;
    let mo = checked_symmetric(&gpwg.mo, "the weight generator's MO", &fail)?;

    // Where A is relative to the weight generator's reference point P.
    let moments = first_moments(&gpwg.mo, a_set);
    let (d, how) = match (options.grid_location, &moments) {
        (Some(d), _) => (d, "given by --grid-location".to_string()),
        (None, Ok(d)) => (
            *d,
            "from the first moments of MO and the A-set matrix".to_string(),
        ),
        (None, Err(why)) => {
            return Err(fail(
                gpwg.line,
                format!(
                    "cannot locate GRID {grid} relative to the weight generator's reference point {}: {why}; pass --grid-location X,Y,Z (A in the basic frame, relative to that point)",
                    gpwg.reference_point
                ),
            ));
        }
    };
    let all = rigid::symmetric(&rigid::moved(&mo, d));
    // The whole appendage about A contains its elastic part: a location that breaks this
    // (a wrong --grid-location, or MO of another structure) is refused here rather than by
    // the spec that reads the file.
    let mut difference = all;
    for (row, free_row) in difference.iter_mut().zip(&free) {
        for (x, f) in row.iter_mut().zip(free_row) {
            *x -= f;
        }
    }
    let scale = all.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let lowest = model_spec::modal::symmetric_eigenvalues(&difference)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    if lowest < -1e-6 * scale {
        return Err(fail(
            gpwg.line,
            format!(
                "the weight generator's mass matrix moved to GRID {grid} (offset {d:?} from its \
                 reference point, {}) is not the whole appendage: M_A^all - M_A^free has the \
                 eigenvalue {lowest:e}; check --grid-location (A in the basic frame, relative to \
                 the reference point {})",
                gpwg.reference_point, gpwg.reference_point
            ),
        ));
    }

    let mut out_modes: Vec<Mode> = modes
        .iter()
        .zip(&mpf)
        .map(|(e, p)| Mode {
            frequency: e.radians.value,
            generalized_mass: e.generalized_mass.value,
            participation: p.values.map(|q| q.value),
        })
        .collect();
    // Ascending frequency (Nastran prints them so; equal frequencies keep the mode order).
    out_modes.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));

    let base = std::path::Path::new(file)
        .file_name()
        .map_or(file.to_string(), |n| n.to_string_lossy().into_owned());
    let modal = Modal {
        interface: format!("GRID {grid}"),
        source: format!("{base}, {subcase_name}"),
        length: options.length.clone(),
        mass: options.mass.clone(),
        all,
        free,
        modes: out_modes,
    };

    // The summary.
    let mut s = String::new();
    let scope = number;
    let _ = writeln!(
        s,
        "{file}, {subcase_name}{}{}: {} modes of the appendage clamped at GRID {grid}",
        scoped(&cc.method, scope).map_or(String::new(), |m| format!(", {}", m.trim())),
        scoped(&cc.spc, scope).map_or(String::new(), |m| format!(", {}", m.trim())),
        modes.len()
    );
    let _ = writeln!(
        s,
        "units: length {}, mass {}, time s (from --units: Nastran does not record units)",
        options.length, options.mass
    );
    let _ = writeln!(
        s,
        "\n  mode  omega [rad/s]       f [Hz]     generalized mass"
    );
    for e in &modes {
        let _ = writeln!(
            s,
            "  {:>4}  {:>13.6e}  {:>12.6e}  {:>12.6e}",
            e.mode,
            e.radians.value,
            e.radians.value / std::f64::consts::TAU,
            e.generalized_mass.value
        );
    }
    let table = |s: &mut String, title: &str, rows: &mut dyn Iterator<Item = (u32, [f64; 6])>| {
        let _ = writeln!(
            s,
            "\n{title}\n  mode  {}",
            DOF.map(|d| format!("{d:>13}")).join("")
        );
        for (mode, r) in rows {
            let _ = writeln!(
                s,
                "  {mode:>4}  {}",
                r.map(|x| format!("{x:>13.6e}")).join("")
            );
        }
    };
    table(
        &mut s,
        "MODAL EFFECTIVE MASS as printed in the file:",
        &mut eff.iter().map(|f| (f.mode, f.values.map(|q| q.value))),
    );
    table(
        &mut s,
        "MODAL EFFECTIVE MASS recomputed as m_k MPF_ki^2 (equal to the printed digits):",
        &mut modes.iter().zip(&recomputed).map(|(e, r)| (e.mode, *r)),
    );
    let fractions = super::modal::effective_mass_fractions(&modal);
    let _ = writeln!(
        s,
        "\neffective-mass fraction diag(sum_k m_k MPF_k MPF_k^T) / diag(M_A^free):\n        {}",
        DOF.iter()
            .zip(fractions)
            .map(|(d, f)| match f {
                Some(f) => format!("{d} {f:.6}"),
                None => format!("{d} - (no mass)"),
            })
            .collect::<Vec<_>>()
            .join("  ")
    );
    let _ = writeln!(
        s,
        "\nGRID {grid} sits at ({}) {} from the weight generator's reference point {} ({how})",
        d.map(|x| format!("{x}")).join(", "),
        options.length,
        gpwg.reference_point
    );
    if let (Some(_), Ok(m)) = (options.grid_location, &moments) {
        let _ = writeln!(
            s,
            "  (the first moments put it at ({}))",
            m.map(|x| format!("{x:.6e}")).join(", ")
        );
    }
    let trans_all = mo[0][0];
    let trans_free = free[0][0];
    let _ = writeln!(
        s,
        "translational mass: {trans_all} of the whole appendage (M_A^all), {trans_free} moving \
         elastically (M_A^free)"
    );
    Ok(Imported { modal, summary: s })
}

/// `a == b` to the printed digits: within `factor` times the sum of their half-ulps.
fn close(a: Num, b: Num, factor: f64) -> bool {
    (a.value - b.value).abs() <= factor * (a.half_ulp + b.half_ulp) + f64::MIN_POSITIVE
}

/// The printed matrix as f64, refused when not symmetric: `|a_ij - a_ji|` may be the sum of
/// their half-ulps plus 1e-6 of the largest entry (noise below the precision of the digits
/// that carry information, as in Nastran's `1e-25` off-diagonal terms).
// Index loops: the (i, j) pairs of a matrix, as in the formulas.
#[allow(clippy::needless_range_loop)]
fn checked_symmetric(
    m: &Matrix,
    name: &str,
    fail: &dyn Fn(usize, String) -> ImportError,
) -> Result<M6, ImportError> {
    let largest =
        m.m.iter()
            .flatten()
            .map(|x| x.value.abs())
            .fold(0.0, f64::max);
    for i in 0..6 {
        for j in i + 1..6 {
            let (a, b) = (m.m[i][j], m.m[j][i]);
            if (a.value - b.value).abs() > a.half_ulp + b.half_ulp + 1e-6 * largest {
                return Err(fail(
                    m.row_lines[j],
                    format!(
                        "{name} (line {}) is not symmetric: ({},{}) = {:e} but ({},{}) = {:e}",
                        m.line, DOF[i], DOF[j], a.value, DOF[j], DOF[i], b.value
                    ),
                ));
            }
        }
    }
    let plain = m.m.map(|r| r.map(|x| x.value));
    Ok(rigid::symmetric(&plain))
}

/// `d = A - P` from the first moments (see the module docs), or why it cannot be.
// Index loops: the (i, j) pairs of a matrix, as in the formulas.
#[allow(clippy::needless_range_loop)]
fn first_moments(mo: &Matrix, free: &Matrix) -> Result<[f64; 3], String> {
    let isotropic = |m: &Matrix, name: &str| -> Result<f64, String> {
        let mass = m.m[0][0];
        for i in 0..3 {
            for j in 0..3 {
                let want = if i == j { mass.value } else { 0.0 };
                let x = m.m[i][j];
                if (x.value - want).abs() > x.half_ulp + mass.half_ulp + 1e-6 * mass.value.abs() {
                    return Err(format!(
                        "the translational block of {name} is not m I ({},{}) = {:e}",
                        DOF[i], DOF[j], x.value
                    ));
                }
            }
        }
        if mass.value > 0.0 {
            Ok(mass.value)
        } else {
            Err(format!("{name} has no translational mass"))
        }
    };
    let m_all = isotropic(mo, "MO")?;
    let m_free = isotropic(free, f06::A_SET)?;
    let tolerance = mo.m[0][0].half_ulp + free.m[0][0].half_ulp + 1e-6 * m_all;
    if (m_all - m_free).abs() > tolerance {
        return Err(format!(
            "the whole appendage has translational mass {m_all} (MO), the A-set {m_free}: the \
             mass on the constrained points is missing from the A-set matrix, and with it a \
             part of the first moment that locates A"
        ));
    }
    let plain = |m: &Matrix| m.m.map(|r| r.map(|x| x.value));
    let c_p = rigid::centre(&plain(mo), m_all);
    let c_a = rigid::centre(&plain(free), m_all);
    Ok([c_p[0] - c_a[0], c_p[1] - c_a[1], c_p[2] - c_a[2]])
}
