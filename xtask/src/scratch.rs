//! Scratch crates: a generated model wrapped in a small binary, built in release mode under
//! `target/scratch/`, for specs that are not committed (`eval --engine generated` on an edited
//! spec, benchmarks at large mode grids). Files are rewritten only when their content changes,
//! so a second run does not rebuild.

use crate::Failure;
use crate::workspace;
use model_spec::Spec;
use std::path::PathBuf;

/// What to put around the model module.
pub struct Runner<'a> {
    /// A short name for the crate directory, e.g. `eval` or `bench`.
    pub purpose: &'a str,
    /// The text of `src/main.rs`; it declares `mod model;` itself.
    pub main: &'a str,
    /// Extra `[dependencies]` lines, e.g. `dynamics = { path = "..." }`.
    pub dependencies: &'a [String],
    /// Extra `RUSTFLAGS` (e.g. `-C target-cpu=native` for benchmarks); such builds get a
    /// target directory of their own so they do not invalidate the default ones.
    pub rustflags: Option<&'a str>,
    /// The form of the emitted state functions; `None` for the one the spec's size calls for.
    pub form: Option<derive::modal::Form>,
    /// Whether the runner calls the Jacobians. None of the runners does today, and leaving
    /// them out is most of a straight-line model's compile time.
    pub jacobians: bool,
}

/// Generates the model of `spec`, writes the crate and builds it; returns the binary.
pub fn build(spec: &Spec, runner: &Runner<'_>) -> Result<PathBuf, Failure> {
    let root = workspace::root();
    let form = runner
        .form
        .unwrap_or_else(|| derive::modal::Form::for_emission(spec.modal_count(), runner.jacobians));
    let emission = derive::compile::Emission {
        form,
        jacobians: runner.jacobians,
    };
    let files = derive::generate_with(spec, &emission, "cargo xtask (scratch build)")
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", spec.name)))?;
    // The fingerprint of the model and the main in the name: two specs of one name (or one
    // spec edited) never share a binary, so a running task is not switched to another model
    // by a build for another spec.
    let tag = workspace::fingerprint(format!("{}{}", files.module, runner.main).as_bytes());
    let package = format!(
        "{}-{}-{}-{}",
        runner.purpose,
        spec.name.replace('_', "-"),
        form.as_str(),
        &tag[..12]
    );
    let dir = root.join("target/scratch").join(&package);
    let first = !dir.join("Cargo.toml").exists();
    let manifest = format!(
        "[package]\nname = \"{package}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n[dependencies]\n{}\n\n[profile.release]\ncodegen-units = 1\n\n[workspace]\n",
        runner.dependencies.join("\n")
    );
    for (path, text) in [
        (dir.join("Cargo.toml"), manifest.as_str()),
        (dir.join("src/model.rs"), files.module.as_str()),
        (dir.join("src/main.rs"), runner.main),
    ] {
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            workspace::write_atomically(&path, text)?;
        }
    }
    let target = match runner.rustflags {
        // One target directory per set of flags, so that switching flags rebuilds nothing.
        Some(flags) => {
            let tag: String = flags
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
                .collect();
            root.join(format!("target/scratch-target-flags{tag}"))
        }
        None => root.join("target/scratch-target"),
    };
    let n = spec.modal_count();
    crate::build::run(&crate::build::Build {
        manifest: &dir.join("Cargo.toml"),
        target: &target,
        rustflags: runner.rustflags,
        what: format!(
            "`{}` for {} ({} form, N = {n}{})",
            spec.name,
            match runner.purpose {
                "runner" => "eval and simulate",
                "sweep" => "the sweep runner",
                "bench" => "the benchmark",
                other => other,
            },
            match form {
                derive::modal::Form::StraightLine => "straight-line",
                derive::modal::Form::Tables => "table",
            },
            if runner.jacobians {
                ""
            } else {
                ", without Jacobians"
            }
        ),
        why: if first {
            "first build of this model; later runs reuse it".into()
        } else {
            "its dependencies changed".into()
        },
    })?;
    Ok(target.join("release").join(&package))
}
