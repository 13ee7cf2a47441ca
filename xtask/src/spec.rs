//! `cargo xtask spec [FILE | --spec FILE]`: validate a spec and print its plates, modes and
//! state layout (the paper's spec when no file is given, as for every other command).
//!
//! [`load_spec`] is the one way every task reads a spec: it prints warnings to stderr and
//! turns errors into a [`Failure`] with exit status 2 whose message lists every diagnostic.

use crate::Failure;
use model_spec::{Formulation, Spec};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Options of `cargo xtask spec`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The spec file (TOML), e.g. `model-spec/paper.toml`; default `model-spec/paper.toml` in
    /// the workspace. The same as `--spec FILE`.
    #[arg(value_name = "FILE", conflicts_with = "spec")]
    pub file: Option<PathBuf>,
    /// The spec file (TOML), as `--spec` of the other commands.
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
}

impl Args {
    /// The spec file given (positionally or by `--spec`), or the paper's.
    pub fn path(&self) -> PathBuf {
        crate::options::spec_path(self.file.as_deref().or(self.spec.as_deref()))
    }
}

/// Runs the task: validates the spec and prints the summary to stdout.
pub fn run(args: &Args) -> Result<(), Failure> {
    let path = args.path();
    let spec = load_spec(&path)?;
    crate::terminal::print(&summary(&spec, &shown_path(&path)))?;
    Ok(())
}

/// A path for messages: relative to the workspace root when it lies inside it (the default
/// spec is found there as an absolute path), else as given.
fn shown_path(path: &Path) -> String {
    path.strip_prefix(crate::workspace::root())
        .unwrap_or(path)
        .display()
        .to_string()
}

/// Loads and validates a spec, printing its warnings to stderr. Errors (with any warnings)
/// become a [`Failure`] with exit status 2.
pub fn load_spec(path: &Path) -> Result<Spec, Failure> {
    let (spec, warnings) = model_spec::load(path)?;
    for w in &warnings {
        eprintln!("{w}");
    }
    Ok(spec)
}

/// A number in the shortest form that reads back exactly (`1`, `0.5`, `-0.48`).
fn num(x: f64) -> String {
    // `{}` prints f64 without an exponent and round-trips; `-0` is shown as `0`.
    if x == 0.0 {
        "0".to_string()
    } else {
        format!("{x}")
    }
}

/// A computed number, rounded to 12 significant digits so that rounding noise
/// (`1.5120000000000002`) does not show.
fn rounded(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return num(x);
    }
    let digits = 11 - x.abs().log10().floor() as i32;
    let text = if digits > 0 {
        format!("{x:.*}", digits as usize)
    } else {
        format!("{x:.0}")
    };
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    if text == "-0" { "0".to_string() } else { text }
}

fn vector(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("({})", parts.join(", "))
}

/// Names of a contiguous range of state coordinates: `a`, or `a .. b`.
fn name_range(names: &[String], range: std::ops::Range<usize>) -> String {
    match (names.get(range.start), range.len()) {
        (_, 0) => "(none)".to_string(),
        (Some(a), 1) => a.clone(),
        (Some(a), _) => match names.get(range.end - 1) {
            Some(b) => format!("{a} .. {b}"),
            None => a.clone(),
        },
        (None, _) => "?".to_string(),
    }
}

/// The human-readable summary printed by `cargo xtask spec`. Long because it writes the
/// summary top to bottom (model, body, control, each plate, the state layout) as it reads.
pub fn summary(spec: &Spec, file: &str) -> String {
    let mut out = String::new();
    let layout = spec.layout();
    let names = spec.state_names();
    let a = match spec.formulation {
        Formulation::Paper => "A = L = I + J - C",
        Formulation::Consistent => "A = S = I + J - sum_k b_k b_k^T / mu_k",
    };
    // Writing to a String cannot fail; the results are ignored deliberately.
    let _ = writeln!(out, "spec `{}` ({file}): valid", spec.name);
    let _ = writeln!(out, "  formulation  {} ({a})", spec.formulation);
    let _ = writeln!(out, "  body         I = diag{}", vector(&spec.body.inertia));
    let _ = writeln!(
        out,
        "  control      k = {}, alpha = {}",
        num(spec.control.k),
        vector(&spec.control.alpha)
    );
    let _ = writeln!(out, "  plates       {}", spec.plates.len());
    if !spec.beams.is_empty() {
        let _ = writeln!(out, "  beams        {}", spec.beams.len());
    }
    if !spec.modals.is_empty() {
        let _ = writeln!(out, "  modal data   {}", spec.modals.len());
    }

    let mut first_q = layout.deflection;
    for (p, plate) in spec.plates.iter().enumerate() {
        let count = plate.mode_count();
        let r = plate.rotation();
        // The plate's corner in body coordinates, R d.
        let rd: Vec<String> = r
            .iter()
            .map(|row| rounded(row.iter().zip(&plate.offset).map(|(a, b)| a * b).sum()))
            .collect();
        let rd = format!("({})", rd.join(", "));
        let _ = writeln!(out);
        let _ = writeln!(out, "  plate[{}] `{}`", p + 1, plate.name);
        let _ = writeln!(
            out,
            "    size       l1 = {}, l2 = {}",
            num(plate.size[0]),
            num(plate.size[1])
        );
        let _ = writeln!(
            out,
            "    offset     d = {} (plate frame), R d = {} (body frame)",
            vector(&plate.offset),
            rd
        );
        frame_lines(&mut out, &r, plate.determinant(), "");
        let _ = writeln!(out, "    density    rho = {}", num(plate.density));
        let _ = writeln!(out, "    stiffness  a = {}", num(plate.stiffness));
        let _ = writeln!(
            out,
            "    modes      {} x {} = {count} modal coordinate{}",
            plate.modes[0],
            plate.modes[1],
            if count == 1 { "" } else { "s" }
        );
        let q = first_q..first_q + count;
        let qd = layout.modal + q.start..layout.modal + q.end;
        let edges: Vec<String> = model_spec::EDGE_NAMES
            .iter()
            .zip(&plate.edges)
            .map(|(name, e)| format!("{name} = {}", e.as_str()))
            .collect();
        let _ = writeln!(
            out,
            "    edges      {} ({})",
            plate.edge_letters(),
            edges.join(", ")
        );
        if let Some(nu) = plate.poisson_ratio {
            let _ = writeln!(out, "    poisson    nu = {}", num(nu));
        }
        let damping = match &plate.damping.profile {
            _ if plate.damping.is_zero() => "none".to_string(),
            None => format!("zeta = {} (every mode)", num(plate.damping.scale)),
            Some(profile) => {
                let z: Vec<String> = (0..profile.len())
                    .map(|k| num(plate.damping.ratio(k)))
                    .collect();
                format!("zeta_k = {}", shortened(&z, 12))
            }
        };
        let _ = writeln!(out, "    damping    {damping}");
        let shown = if plate.is_simply_supported() {
            let pairs: Vec<String> = plate
                .mode_numbers()
                .map(|(m, n)| format!("({m},{n})"))
                .collect();
            if pairs.len() <= 12 {
                pairs.join(" ")
            } else {
                format!(
                    "{} ... {} (m outer, n inner)",
                    pairs[..6].join(" "),
                    pairs[pairs.len() - 2..].join(" ")
                )
            }
        } else {
            format!(
                "Ritz basis of {} x {} beam functions, modes by ascending frequency",
                plate.modes[0], plate.modes[1]
            )
        };
        let label = if plate.is_simply_supported() {
            "(m, n)"
        } else {
            "basis"
        };
        let _ = writeln!(out, "    {label:<10} {shown}");
        let omega: Vec<String> = derive::appendage::fixed_body_frequencies(spec, p)
            .iter()
            .map(|&w| rounded(w))
            .collect();
        let _ = writeln!(
            out,
            "    omega      {} rad/s (fixed body, state order)",
            shortened(&omega, 12)
        );
        coordinate_lines(&mut out, q.clone(), qd, &names);
        first_q = q.end;
    }

    for (b, beam) in spec.beams.iter().enumerate() {
        first_q = describe_beam(&mut out, spec, b, beam, first_q, &names);
    }
    for (m, modal) in spec.modals.iter().enumerate() {
        first_q = describe_modal(&mut out, spec, m, modal, first_q, &names);
    }

    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "state: N = {} modal coordinates, dim X = 12 + 2N = {}",
        layout.modal, layout.dim
    );
    let mut rows: Vec<(std::ops::Range<usize>, String)> = vec![
        (layout.attitude..layout.rate, "g~ (attitude)".to_string()),
        (
            layout.rate..layout.deflection,
            "w (angular velocity)".to_string(),
        ),
    ];
    let mut start = layout.deflection;
    for prefix in ["q", "qdot"] {
        for appendage in spec.appendages() {
            let end = start + appendage.mode_count();
            rows.push((start..end, format!("{prefix} of `{}`", appendage.name())));
            start = end;
        }
    }
    let width = rows
        .iter()
        .map(|(r, _)| format!("X[{}..{}]", r.start, r.end).len())
        .max()
        .unwrap_or(0);
    for (range, what) in rows {
        let r = format!("X[{}..{}]", range.start, range.end);
        let _ = writeln!(
            out,
            "  {r:<width$}  {what:<24} {}",
            name_range(&names, range)
        );
    }
    out
}

/// The lines `q X[..] names` and `qdot X[..] names` of an appendage's coordinates.
fn coordinate_lines(
    out: &mut String,
    q: std::ops::Range<usize>,
    qd: std::ops::Range<usize>,
    names: &[String],
) {
    let _ = writeln!(
        out,
        "    q          X[{}..{}]  {}",
        q.start,
        q.end,
        name_range(names, q.clone())
    );
    let _ = writeln!(
        out,
        "    qdot       X[{}..{}]  {}",
        qd.start,
        qd.end,
        name_range(names, qd.clone())
    );
}

/// The lines `R = [ ... ]   det = +1<note>` of an appendage's frame.
fn frame_lines(out: &mut String, r: &[[f64; 3]; 3], det: f64, note: &str) {
    let rows: Vec<Vec<String>> = r
        .iter()
        .map(|row| row.iter().map(|&x| num(x)).collect())
        .collect();
    let width = rows.iter().flatten().map(String::len).max().unwrap_or(1);
    for (i, row) in rows.iter().enumerate() {
        let cells: Vec<String> = row.iter().map(|c| format!("{c:>width$}")).collect();
        let label = if i == 0 { "R =" } else { "   " };
        let tail = if i == 0 {
            format!("   det = {:+}{note}", det.round())
        } else {
            String::new()
        };
        let _ = writeln!(out, "    {label:<10} [ {} ]{tail}", cells.join("  "));
    }
}

/// The lines of beam `b`: frame, root, section, tip body, damping, modes, frequencies and its
/// place in the state; returns the index after its modal coordinates.
fn describe_beam(
    out: &mut String,
    spec: &Spec,
    b: usize,
    beam: &model_spec::Beam,
    first_q: usize,
    names: &[String],
) -> usize {
    let layout = spec.layout();
    let count = beam.mode_count();
    let _ = writeln!(out);
    let _ = writeln!(out, "  beam[{}] `{}`", b + 1, beam.name);
    let _ = writeln!(
        out,
        "    root       r = {} (body frame), clamped",
        vector(&beam.root)
    );
    frame_lines(
        out,
        &beam.rotation(),
        beam.determinant(),
        " (columns e'_1 along the beam, e'_2, e'_3)",
    );
    let _ = writeln!(out, "    length     l = {}", num(beam.length));
    let _ = writeln!(
        out,
        "    mass       m' = {} per unit length",
        num(beam.mass_per_length)
    );
    let _ = writeln!(
        out,
        "    stiffness  EI_2 = {}, EI_3 = {}",
        num(beam.bending_stiffness[0]),
        num(beam.bending_stiffness[1])
    );
    let tip = if beam.has_tip_body() || beam.tip_axial_inertia > 0.0 {
        format!(
            "m_t = {}, j_t = {}, j_1 = {}",
            num(beam.tip_mass),
            num(beam.tip_inertia),
            num(beam.tip_axial_inertia)
        )
    } else {
        "none (free tip)".to_string()
    };
    let _ = writeln!(out, "    tip body   {tip}");
    let damping = match &beam.damping.profile {
        _ if beam.damping.is_zero() => "none".to_string(),
        None => format!("zeta = {} (every mode)", num(beam.damping.scale)),
        Some(profile) => {
            let z: Vec<String> = (0..profile.len())
                .map(|k| num(beam.damping.ratio(k)))
                .collect();
            format!("zeta_k = {}", shortened(&z, 12))
        }
    };
    let _ = writeln!(out, "    damping    {damping}");
    let _ = writeln!(
        out,
        "    modes      {} along e'_2 + {} along e'_3 = {count} modal coordinate{}",
        beam.modes[0],
        beam.modes[1],
        if count == 1 { "" } else { "s" }
    );
    let omega: Vec<String> = derive::appendage::fixed_body_frequencies(spec, spec.beam_number(b))
        .iter()
        .map(|&w| rounded(w))
        .collect();
    let _ = writeln!(
        out,
        "    omega      {} rad/s (fixed body, state order)",
        shortened(&omega, 12)
    );
    let q = first_q..first_q + count;
    let qd = layout.modal + q.start..layout.modal + q.end;
    coordinate_lines(out, q.clone(), qd, names);
    q.end
}

/// The lines of modal appendage `m`: data file, interface, frame, units, modes, frequencies,
/// effective-mass fractions and its place in the state; returns the index after its modal
/// coordinates.
fn describe_modal(
    out: &mut String,
    spec: &Spec,
    m: usize,
    modal: &model_spec::Modal,
    first_q: usize,
    names: &[String],
) -> usize {
    let layout = spec.layout();
    let data = &modal.data;
    let _ = writeln!(out);
    let _ = writeln!(out, "  modal[{}] `{}`", m + 1, modal.name);
    let _ = writeln!(
        out,
        "    data       {} (fingerprint {:016x}{})",
        modal.data_file,
        data.fingerprint,
        data.source
            .as_ref()
            .map_or(String::new(), |s| format!(", source: {s}"))
    );
    let _ = writeln!(
        out,
        "    interface  `{}` at r_A = {} (body frame), clamped in the FE analysis",
        data.interface,
        vector(&modal.attach)
    );
    frame_lines(
        out,
        &modal.rotation(),
        modal.determinant(),
        " (columns: the FE basic axes)",
    );
    let _ = writeln!(
        out,
        "    units      {}, {} in the file (converted to m, kg)",
        data.units.0, data.units.1
    );
    let count = modal.modes;
    let _ = writeln!(
        out,
        "    modes      {count} of the file's {} = {count} modal coordinate{}",
        data.modes.len(),
        if count == 1 { "" } else { "s" }
    );
    let omega: Vec<String> = modal
        .retained()
        .iter()
        .map(|m| rounded(m.frequency))
        .collect();
    let _ = writeln!(
        out,
        "    omega      {} rad/s (fixed interface, state order)",
        shortened(&omega, 12)
    );
    let fractions: Vec<String> = data
        .effective_mass_fractions(count)
        .iter()
        .zip(["T1", "T2", "T3", "R1", "R2", "R3"])
        .map(|(f, d)| {
            if f.is_finite() {
                format!("{d} {:.1}%", 100.0 * f)
            } else {
                format!("{d} -")
            }
        })
        .collect();
    let _ = writeln!(out, "    eff. mass  {}", fractions.join(", "));
    let q = first_q..first_q + count;
    let qd = layout.modal + q.start..layout.modal + q.end;
    coordinate_lines(out, q.clone(), qd, names);
    q.end
}

/// At most `keep` items joined by spaces; longer lists show their first and last few.
fn shortened(items: &[String], keep: usize) -> String {
    if items.len() <= keep {
        items.join(" ")
    } else {
        format!(
            "{} ... {} ({} values)",
            items[..keep - 2].join(" "),
            items[items.len() - 2..].join(" "),
            items.len()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(0.36), "0.36");
        assert_eq!(rounded(1.5120000000000002), "1.512");
        assert_eq!(rounded(-0.13999999999999996), "-0.14");
        assert_eq!(rounded(0.4839999999999999), "0.484");
        assert_eq!(rounded(123456789012345.0), "123456789012345");
        assert_eq!(rounded(-1e-17), "-0.00000000000000001");
        assert_eq!(rounded(2.0), "2");
    }

    #[test]
    fn name_ranges() {
        let names: Vec<String> = ["a", "b", "c"].iter().map(|s| s.to_string()).collect();
        assert_eq!(name_range(&names, 0..1), "a");
        assert_eq!(name_range(&names, 0..3), "a .. c");
        assert_eq!(name_range(&names, 2..2), "(none)");
    }
}
