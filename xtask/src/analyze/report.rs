//! The outputs of `cargo xtask analyze`: the text report, the `--json` object and the plot of
//! the spectrum.

use super::classify::{Analysis, Eigenvalue, Participation, Solver, Status};
use crate::Failure;
use model_spec::AppendageKind;
use std::fmt::Write as _;
use std::path::Path;

/// A number with 6 significant digits, without trailing zeros.
pub(super) fn short(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if x.abs() >= 1e-4 && x.abs() < 1e6 {
        let digits = (5 - x.abs().log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.digits$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".into() } else { s }
    } else {
        format!("{x:.5e}")
    }
}

/// The status column of the text report: the exceptions in capitals.
fn status_text(s: Status) -> &'static str {
    match s {
        Status::Damped => "damped",
        Status::Undamped => "UNDAMPED",
        Status::Growing => "GROWING",
    }
}

/// The readable report: headline, eigenvalue table, undamped list, the full-Jacobian check.
pub fn text_report(a: &Analysis) -> String {
    let mut out = String::new();
    let n = a.mode_names.len();
    let _ = writeln!(
        out,
        "spec `{}`, formulation {}, k = {}, alpha = ({}, {}, {}): closed loop linearised at X = 0 \
         on the attitude manifold, {} states (theta, w, q, qdot)",
        a.spec,
        a.formulation,
        short(a.k),
        short(a.alpha[0]),
        short(a.alpha[1]),
        short(a.alpha[2]),
        6 + 2 * n
    );
    let _ = writeln!(out);
    let growing = a.growing_count();
    if growing > 0 {
        let _ = writeln!(
            out,
            "UNSTABLE: {growing} eigenvalue{} with Re > 0 (the linearisation grows)",
            if growing == 1 { "" } else { "s" }
        );
    }
    let undamped = a.undamped_mode_count();
    let slowest = match a.slowest_damped() {
        Some(e) => format!(
            "{} 1/s (lambda = {} {} {}i; mode: {})",
            short(e.decay_rate()),
            short(e.re),
            if e.im < 0.0 { "-" } else { "+" },
            short(e.im.abs()),
            e.mode
        ),
        None => "none (no eigenvalue is damped)".into(),
    };
    if undamped > 0 {
        let _ = writeln!(
            out,
            "{undamped} mode{} undamped; slowest decay among damped: {slowest}",
            if undamped == 1 { "" } else { "s" }
        );
    } else {
        let _ = writeln!(out, "slowest decay rate: {slowest}");
    }
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "eigenvalues (decay = -Re in 1/s; omega = |Im| in rad/s; f = |Im|/2pi in Hz; \
         undamped when |Re| <= {:.1e}):",
        a.tolerance
    );
    let _ = writeln!(
        out,
        "  {:>14} {:>14} {:>12} {:>12} {:>12}  {:<9} mode",
        "Re", "Im", "decay", "omega", "f", "status"
    );
    for e in &a.eigenvalues {
        let _ = writeln!(
            out,
            "  {:>14} {:>14} {:>12} {:>12} {:>12}  {:<9} {}",
            if e.status == Status::Undamped {
                "0".to_string()
            } else {
                format!("{:.6e}", e.re)
            },
            format!("{:.6e}", e.im),
            short(e.decay_rate()),
            short(e.angular_frequency()),
            short(e.frequency()),
            status_text(e.status),
            e.mode
        );
    }
    let _ = writeln!(out);
    if a.undamped.is_empty() {
        let _ = writeln!(out, "undamped: none, every mode decays");
    } else {
        let _ = writeln!(out, "undamped:");
        for u in &a.undamped {
            let _ = writeln!(
                out,
                "  lambda = 0 {} {}i (omega = {} rad/s, f = {} Hz): {}",
                if u.im < 0.0 { "-" } else { "+" },
                short(u.im.abs()),
                short(u.im.abs()),
                short(u.im.abs() / (2.0 * std::f64::consts::PI)),
                u.reason
            );
        }
    }
    let _ = writeln!(out);
    let heading = if a.appendages.iter().all(|p| p.kind == AppendageKind::Plate) {
        "plates"
    } else {
        "appendages"
    };
    let _ = writeln!(
        out,
        "{heading} on a fixed body (omega in rad/s, ascending):"
    );
    for p in &a.appendages {
        let omega: Vec<String> = p.frequencies.iter().take(8).map(|&w| short(w)).collect();
        let more = if p.frequencies.len() > 8 {
            format!(" ... ({} modes)", p.frequencies.len())
        } else {
            String::new()
        };
        let damped = p.damping_ratios.iter().filter(|&&z| z > 0.0).count();
        let damping = match damped {
            0 => "undamped".to_string(),
            d if d == p.damping_ratios.len() => {
                let lo = p
                    .damping_ratios
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min);
                let hi = p.damping_ratios.iter().copied().fold(0.0, f64::max);
                if lo == hi {
                    format!("zeta = {} on every mode", short(lo))
                } else {
                    format!("zeta = {} .. {}", short(lo), short(hi))
                }
            }
            d => format!("zeta > 0 on {d} of {} modes", p.damping_ratios.len()),
        };
        let _ = writeln!(
            out,
            "  {} ({}, {damping}): {}{more}",
            p.name,
            match p.kind {
                AppendageKind::Plate => p.edges.as_str(),
                AppendageKind::Beam => "beam",
                AppendageKind::Modal => "modal data",
            },
            omega.join(" ")
        );
    }
    if a.structurally_damped > 0 {
        let _ = writeln!(
            out,
            "structural damping: {} of {n} modal coordinates dissipate on their own (d_k > 0), \
             whether or not the feedback reaches them",
            a.structurally_damped
        );
    }
    let _ = writeln!(out);
    let _ = match &a.solver {
        Solver::Structured { backward_error } => writeln!(
            out,
            "solver: structured (deflation, Aberth-Ehrlich roots of det F(s), closed-form \
             eigenvectors), largest backward error {backward_error:.1e}"
        ),
        Solver::Dense { reason } => writeln!(out, "solver: dense reduced Jacobian ({reason})"),
    };
    if let Some(c) = &a.check {
        let _ = writeln!(
            out,
            "check: the dense solver of the reduced Jacobian agrees to {:.1e} (relative); the \
             full {d}x{d} Jacobian (central differences of the oracle): the {z} eigenvalues of \
             the directions leaving SO(3) are at most {:.1e}, the other {r} match to {:.1e}",
            c.dense_mismatch,
            c.removed_zeros,
            c.full_mismatch,
            d = c.full_dim,
            z = c.full_dim - a.eigenvalues.len(),
            r = a.eigenvalues.len(),
        );
    }
    out
}

/// The `--json` object.
pub fn json_report(a: &Analysis) -> serde_json::Value {
    use serde_json::json;
    let shares = |list: &[Participation]| -> Vec<serde_json::Value> {
        list.iter()
            .map(|p| json!({"coordinate": p.coordinate, "share": p.share}))
            .collect()
    };
    let eigenvalues: Vec<_> = a
        .eigenvalues
        .iter()
        .map(|e| {
            json!({
                "re": e.re,
                "im": e.im,
                "decay_rate": e.decay_rate(),
                "angular_frequency": e.angular_frequency(),
                "frequency_hz": e.frequency(),
                "status": match e.status {
                    Status::Damped => "damped",
                    Status::Undamped => "undamped",
                    Status::Growing => "growing",
                },
                "mode": e.mode,
                "participation": shares(&e.participation),
                "elastic_participation": shares(&e.elastic_participation),
            })
        })
        .collect();
    let undamped: Vec<_> = a
        .undamped
        .iter()
        .map(|u| {
            json!({
                "re": u.re,
                "im": u.im,
                "reason": u.reason,
                "modes": u.modes,
                "coefficients": u.coefficients,
            })
        })
        .collect();
    let plates: Vec<_> = a
        .appendages
        .iter()
        .filter(|p| p.kind == AppendageKind::Plate)
        .map(|p| {
            json!({
                "name": p.name,
                "edges": p.edges,
                "frequencies": p.frequencies,
                "damping_ratios": p.damping_ratios,
            })
        })
        .collect();
    let appendages: Vec<_> = a
        .appendages
        .iter()
        .map(|p| {
            json!({
                "name": p.name,
                "kind": p.kind.as_str(),
                "frequencies": p.frequencies,
                "damping_ratios": p.damping_ratios,
            })
        })
        .collect();
    json!({
        "spec": a.spec,
        "formulation": a.formulation.as_str(),
        "plates": plates,
        "appendages": appendages,
        "structurally_damped_modes": a.structurally_damped,
        "k": a.k,
        "alpha": a.alpha,
        "eigenvalues": eigenvalues,
        "undamped": undamped,
        "undamped_modes": a.undamped_mode_count(),
        "growing": a.growing_count(),
        "slowest_decay_rate": a.slowest_damped().map(Eigenvalue::decay_rate),
        "tolerance": a.tolerance,
        "solver": match &a.solver {
            Solver::Structured { backward_error } => json!({
                "method": "structured",
                "backward_error": backward_error,
            }),
            Solver::Dense { reason } => json!({"method": "dense", "reason": reason}),
        },
        "dense_mismatch": a.check.as_ref().map(|c| c.dense_mismatch),
        "full_jacobian": a.check.as_ref().map(|c| json!({
            "dim": c.full_dim,
            "removed_zeros_max": c.removed_zeros,
            "mismatch": c.full_mismatch,
        })),
    })
}

/// `svg` or `png` from the file name; anything else is bad input.
pub(super) fn plot_extension(path: &Path) -> Result<String, Failure> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext == "svg" || ext == "png" {
        Ok(ext)
    } else {
        Err(Failure::input(format!(
            "--plot {}: the file must end in .svg or .png",
            path.display()
        )))
    }
}

/// Writes the spectrum (x = Re, y = Im) as SVG or PNG by the file's extension.
pub fn plot(a: &Analysis, path: &Path) -> Result<(), Failure> {
    use dynamics::plot::{Figure, PlotKind, Series, write_png, write_svg};
    let ext = plot_extension(path)?;
    let mut series = Vec::new();
    for (status, label) in [
        (Status::Damped, "damped"),
        (Status::Undamped, "undamped"),
        (Status::Growing, "growing"),
    ] {
        let points: Vec<(f64, f64)> = a
            .eigenvalues
            .iter()
            .filter(|e| e.status == status)
            .map(|e| (e.re, e.im))
            .collect();
        if !points.is_empty() {
            series.push(Series {
                label: label.into(),
                points,
            });
        }
    }
    let fig = Figure {
        title: format!(
            "spectrum of the linearised closed loop: {} ({}, k = {})",
            a.spec,
            a.formulation,
            short(a.k)
        ),
        x_label: "Re lambda (1/s)".into(),
        y_label: "Im lambda (rad/s)".into(),
        log_y: false,
        kind: PlotKind::Scatter,
        series,
    };
    let result = if ext == "svg" {
        write_svg(&fig, path)
    } else {
        write_png(&fig, path)
    };
    result.map_err(|e| Failure::other(e.to_string()))
}
