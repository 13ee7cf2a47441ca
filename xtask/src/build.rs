//! Cargo builds of the crates the tasks write (scratch runners, exports), with progress: a
//! build that compiles anything says what it builds and why, names each crate as cargo
//! compiles it and reports its duration; a build that finds everything up to date prints
//! nothing. Cargo's own output is read from its stderr (it is not `--quiet`, which would hide
//! the compiling lines), errors are passed through.

use crate::Failure;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

/// One build: the manifest, its target directory, extra `RUSTFLAGS`, and for the messages
/// what is built and why.
pub struct Build<'a> {
    /// `Cargo.toml` of the crate.
    pub manifest: &'a Path,
    /// `CARGO_TARGET_DIR`.
    pub target: &'a Path,
    /// `RUSTFLAGS`, or `None` to build without any.
    pub rustflags: Option<&'a str>,
    /// What is built, e.g. "the simulate runner of `paper_5x5` (straight-line form, N = 50)".
    pub what: String,
    /// Why, e.g. "first build of this model".
    pub why: String,
}

/// Runs `cargo build --release` for `build`; `Ok` when it succeeded.
pub fn run(build: &Build<'_>) -> Result<(), Failure> {
    let mut cargo = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cargo
        .args(["build", "--release", "--color", "never", "--manifest-path"])
        .arg(build.manifest)
        .env("CARGO_TARGET_DIR", build.target)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    match build.rustflags {
        Some(flags) => cargo.env("RUSTFLAGS", flags),
        None => cargo.env_remove("RUSTFLAGS"),
    };
    let start = Instant::now();
    let mut child = cargo
        .spawn()
        .map_err(|e| Failure::other(format!("cannot run cargo: {e}")))?;
    let mut announced = false;
    let mut diagnostics = Vec::new();
    if let Some(stderr) = child.stderr.take() {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let trimmed = line.trim_start();
            if let Some(krate) = trimmed.strip_prefix("Compiling ") {
                if !announced {
                    eprintln!("building {} ({})", build.what, build.why);
                    announced = true;
                }
                eprintln!("  compiling {krate}");
            } else if !(trimmed.starts_with("Finished")
                || trimmed.starts_with("Locking")
                || trimmed.starts_with("Adding")
                || trimmed.starts_with("Updating")
                || trimmed.starts_with("Downloading")
                || trimmed.starts_with("Downloaded")
                || trimmed.starts_with("Blocking"))
            {
                diagnostics.push(line);
            }
        }
    }
    let status = child
        .wait()
        .map_err(|e| Failure::other(format!("cannot wait for cargo: {e}")))?;
    if !status.success() {
        for line in &diagnostics {
            eprintln!("{line}");
        }
        return Err(Failure::other(format!("building {} failed", build.what)));
    }
    if announced {
        eprintln!(
            "built {} in {:.1} s",
            build.what,
            start.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
