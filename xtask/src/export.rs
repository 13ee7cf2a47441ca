//! `cargo xtask export`: the model of a spec for use outside this workspace. The module that
//! `gen` emits is wrapped in a small generated crate (as the scratch runners are), built in
//! release mode under `target/export-build/`, and the products are copied into `--out`
//! (default `target/export/<name>/`).
//!
//! `--to c` ([`c`]): `lib<name>.so`, `lib<name>.a` and the C99 header `<name>.h`.
//! `--to fmu` ([`fmu`]): `<name>.fmu`, an FMI 2.0 Model Exchange unit for linux64.
//!
//! The spec is loaded and the model derived before anything is written, so a malformed spec
//! leaves `--out` untouched; each product is replaced atomically.

pub mod c;
pub mod fmu;

use crate::Failure;
use crate::options::ModelOptions;
use crate::workspace;
use model_spec::Spec;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What to export to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// A shared and a static library with a C99 header.
    C,
    /// An FMI 2.0 Model Exchange unit.
    Fmu,
}

/// Options of `cargo xtask export`.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: ModelOptions,
    /// The kind of export.
    #[arg(long, value_enum)]
    pub to: Target,
    /// Output directory (default `target/export/<name>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let spec = args.model.load()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| workspace::root().join("target/export").join(&spec.name));
    let written = match args.to {
        Target::C => export_c(&spec, &out, &command(args))?,
        Target::Fmu => export_fmu(&spec, &out, &command(args))?,
    };
    let root = workspace::root();
    let mut text = String::new();
    for path in written {
        text.push_str(&format!("wrote {}\n", workspace::relative(&root, &path)));
    }
    crate::terminal::print(&text)
}

/// The command line named in the products' headers.
fn command(args: &Args) -> String {
    let root = workspace::root();
    let spec = crate::options::spec_path(args.model.spec.as_deref());
    let mut s = format!(
        "cargo xtask export --spec {}",
        workspace::relative(&root, &spec)
    );
    if let Some([m, n]) = args.model.modes {
        s.push_str(&format!(" --modes {m}x{n}"));
    }
    s.push_str(match args.to {
        Target::C => " --to c",
        Target::Fmu => " --to fmu",
    });
    s
}

/// Whether the emitted module of `spec` has the Jacobian functions.
fn has_jacobians(spec: &Spec) -> bool {
    crate::engine::generated_has_jacobian(spec)
}

/// Writes the wrapper crate `target/export-build/<dir>/` (files rewritten only when they
/// change, so a second export rebuilds nothing) and builds it; returns the directory of the
/// build products.
fn build_crate(
    spec: &Spec,
    dir_name: &str,
    manifest: &str,
    files: &[(&str, String)],
) -> Result<PathBuf, Failure> {
    let root = workspace::root();
    let dir = root.join("target/export-build").join(dir_name);
    let mut all: Vec<(PathBuf, &str)> = vec![(dir.join("Cargo.toml"), manifest)];
    all.extend(files.iter().map(|(p, t)| (dir.join(p), t.as_str())));
    for (path, text) in all {
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            workspace::write_atomically(&path, text)?;
        }
    }
    // One target directory per crate: the C and the FMU crate both make `lib<name>.so`.
    let target = root.join("target/export-target").join(dir_name);
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args(["build", "--release", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .env_remove("RUSTFLAGS")
        .status()
        .map_err(|e| Failure::other(format!("cannot run cargo: {e}")))?;
    if !status.success() {
        return Err(Failure::other(format!(
            "building the export crate {} of `{}` failed",
            dir.display(),
            spec.name
        )));
    }
    Ok(target.join("release"))
}

/// Copies `from` to `to` through a temporary file and a rename.
fn copy_atomically(from: &Path, to: &Path) -> Result<(), Failure> {
    let tmp = to.with_extension(format!("tmp{}", std::process::id()));
    let fail = |e: std::io::Error| Failure::other(format!("cannot write {}: {e}", to.display()));
    if let Some(parent) = to.parent() {
        std::fs::create_dir_all(parent).map_err(fail)?;
    }
    std::fs::copy(from, &tmp).map_err(fail)?;
    std::fs::rename(&tmp, to).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}

/// The C export of `spec` into `out`; returns the paths written.
pub fn export_c(spec: &Spec, out: &Path, command: &str) -> Result<Vec<PathBuf>, Failure> {
    let files = derive::generate(spec, command)
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", spec.name)))?;
    let jacobians = has_jacobians(spec);
    let name = &spec.name;
    let manifest = format!(
        "[package]\nname = \"{}-c\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\nname = \"{name}\"\ncrate-type = [\"cdylib\", \"staticlib\"]\n\n\
         [profile.release]\ncodegen-units = 1\n\n[workspace]\n",
        name.replace('_', "-")
    );
    let release = build_crate(
        spec,
        &format!("{name}-c"),
        &manifest,
        &[
            ("src/model.rs", files.module),
            ("src/lib.rs", c::wrapper(spec, jacobians)),
        ],
    )?;
    let header = out.join(format!("{name}.h"));
    workspace::write_atomically(&header, &c::header(spec, jacobians, command))?;
    let mut written = vec![header];
    for lib in [format!("lib{name}.so"), format!("lib{name}.a")] {
        let to = out.join(&lib);
        copy_atomically(&release.join(&lib), &to)?;
        written.push(to);
    }
    Ok(written)
}

/// The FMU export of `spec` into `out/<name>.fmu`; returns the path written.
pub fn export_fmu(spec: &Spec, out: &Path, command: &str) -> Result<Vec<PathBuf>, Failure> {
    use std::io::Write as _;
    let files = derive::generate(spec, command)
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", spec.name)))?;
    let name = &spec.name;
    let guid = fmu::guid(&files.module);
    let manifest = format!(
        "[package]\nname = \"{}-fmu\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\nname = \"{name}\"\ncrate-type = [\"cdylib\"]\n\n\
         [profile.release]\ncodegen-units = 1\n\n[workspace]\n",
        name.replace('_', "-")
    );
    let release = build_crate(
        spec,
        &format!("{name}-fmu"),
        &manifest,
        &[
            ("src/model.rs", files.module),
            ("src/lib.rs", fmu::wrapper(spec).replace("{GUID}", &guid)),
        ],
    )?;
    let library = std::fs::read(release.join(format!("lib{name}.so")))
        .map_err(|e| Failure::other(format!("cannot read the FMU's library: {e}")))?;
    let description = fmu::model_description(spec, &guid, command);
    // The zip in memory, entries with the zip format's fixed default time: the same spec
    // gives the same bytes.
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let fail = |e: &dyn std::fmt::Display| Failure::other(format!("cannot write the FMU: {e}"));
    for (entry, bytes) in [
        ("modelDescription.xml".to_string(), description.as_bytes()),
        (format!("binaries/linux64/{name}.so"), library.as_slice()),
    ] {
        zip.start_file(entry, options).map_err(|e| fail(&e))?;
        zip.write_all(bytes).map_err(|e| fail(&e))?;
    }
    let bytes = zip.finish().map_err(|e| fail(&e))?.into_inner();
    let path = out.join(format!("{name}.fmu"));
    std::fs::create_dir_all(out).map_err(|e| fail(&e))?;
    let tmp = out.join(format!(".{name}.fmu.tmp{}", std::process::id()));
    std::fs::write(&tmp, &bytes).map_err(|e| fail(&e))?;
    std::fs::rename(&tmp, &path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(&e)
    })?;
    Ok(vec![path])
}
