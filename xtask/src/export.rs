//! `cargo xtask export`: the model of a spec for use outside this workspace. The module that
//! `gen` emits is wrapped in a small generated crate (as the scratch runners are), built in
//! release mode under `target/export-build/`, and the products are copied into `--out`
//! (default `target/export/<name>/`).
//!
//! `--to c` ([`c`]): `lib<name>.so`, `lib<name>.a` and the C99 header `<name>.h`.
//! `--to fmu` ([`fmu`]): `<name>.fmu`, an FMI 2.0 Model Exchange unit for linux64.
//! `--to python` ([`python`]): a wheel `<name>-0.1.0-*.whl` built by maturin (PyO3) for the
//! interpreter of `--python`, the active virtual environment or the `PATH` ([`maturin`]).
//!
//! The spec is loaded and the model derived before anything is written, so a malformed spec
//! leaves `--out` untouched; each product is replaced atomically.

pub mod c;
pub mod fmu;
pub mod maturin;
pub mod python;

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
    /// A Python wheel (PyO3, built with maturin).
    Python,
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
    /// With `--to python`: the interpreter to build the wheel for (default: the active
    /// virtual environment's `python`, else `python3` on the PATH).
    #[arg(long, value_name = "PATH")]
    pub python: Option<PathBuf>,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    if args.python.is_some() && args.to != Target::Python {
        return Err(Failure::input(
            "--python applies only to --to python (the interpreter the wheel is built for)",
        ));
    }
    let spec = args.model.load()?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| workspace::root().join("target/export").join(&spec.name));
    let (written, python) = match args.to {
        Target::C => (export_c(&spec, &out, &command(args))?, None),
        Target::Fmu => (export_fmu(&spec, &out, &command(args))?, None),
        Target::Python => {
            let (written, python) =
                export_python(&spec, &out, &command(args), args.python.as_deref())?;
            (written, Some(python))
        }
    };
    let root = workspace::root();
    let mut text = String::new();
    for path in &written {
        text.push_str(&format!("wrote {}\n", workspace::relative(&root, path)));
    }
    if let Some(python) = python {
        text.push_str(&format!(
            "the wheel is for {} (Python {}, {}); install it with\n    {} -m pip install {}\n",
            python.path.display(),
            python.version,
            python.origin,
            python.path.display(),
            written
                .iter()
                .map(|p| workspace::relative(&root, p))
                .collect::<Vec<_>>()
                .join(" ")
        ));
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
        Target::Python => " --to python",
    });
    s
}

/// Whether the emitted module of `spec` has the Jacobian functions (straight-line form always;
/// table form up to its Jacobian limit).
fn has_jacobians(spec: &Spec) -> bool {
    let n = spec.modal_count();
    match derive::modal::Form::for_modes(n) {
        derive::modal::Form::StraightLine => n <= derive::jacobian::MAX_MODES,
        derive::modal::Form::Tables => n <= derive::modal::JACOBIAN_LIMIT,
    }
}

/// Writes the wrapper crate `target/export-build/<dir>/` (files rewritten only when they
/// change, so a second export rebuilds nothing); returns its directory.
fn write_crate(dir_name: &str, files: &[(&str, String)]) -> Result<PathBuf, Failure> {
    let dir = workspace::root().join("target/export-build").join(dir_name);
    for (path, text) in files {
        let path = dir.join(path);
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            workspace::write_atomically(&path, text)?;
        }
    }
    Ok(dir)
}

/// Writes and builds the wrapper crate; returns the directory of the build products.
fn build_crate(
    spec: &Spec,
    dir_name: &str,
    manifest: &str,
    files: &[(&str, String)],
) -> Result<PathBuf, Failure> {
    let mut all = vec![("Cargo.toml", manifest.to_string())];
    all.extend(files.iter().cloned());
    let dir = write_crate(dir_name, &all)?;
    // One target directory per crate: the C and the FMU crate both make `lib<name>.so`.
    let target = workspace::root()
        .join("target/export-target")
        .join(dir_name);
    crate::build::run(&crate::build::Build {
        manifest: &dir.join("Cargo.toml"),
        target: &target,
        rustflags: None,
        what: format!("the export crate {} of `{}`", dir.display(), spec.name),
        why: "the library to package".into(),
    })?;
    Ok(target.join("release"))
}

/// Copies `from` to `to` through a temporary file and a rename.
fn copy_atomically(from: &Path, to: &Path) -> Result<(), Failure> {
    let bytes = std::fs::read(from)
        .map_err(|e| Failure::other(format!("cannot read {}: {e}", from.display())))?;
    workspace::write_bytes_atomically(to, &bytes)
}

/// The module `gen` emits for `spec`.
fn emit(spec: &Spec, command: &str) -> Result<derive::ModelFiles, Failure> {
    derive::generate(spec, command)
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", spec.name)))
}

/// `Cargo.toml` of a library wrapper crate `<name>-<kind>` whose library is `<name>`.
fn library_manifest(spec: &Spec, kind: &str, crate_types: &str) -> String {
    let name = &spec.name;
    format!(
        "[package]\nname = \"{}-{kind}\"\nversion = \"0.0.0\"\nedition = \"2024\"\npublish = false\n\n\
         [lib]\nname = \"{name}\"\ncrate-type = [{crate_types}]\n\n\
         [profile.release]\ncodegen-units = 1\n\n[workspace]\n",
        name.replace('_', "-")
    )
}

/// The C export of `spec` into `out`; returns the paths written.
pub fn export_c(spec: &Spec, out: &Path, command: &str) -> Result<Vec<PathBuf>, Failure> {
    let files = emit(spec, command)?;
    let jacobians = has_jacobians(spec);
    let name = &spec.name;
    let manifest = library_manifest(spec, "c", "\"cdylib\", \"staticlib\"");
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
    let files = emit(spec, command)?;
    let name = &spec.name;
    let guid = fmu::guid(&files.module);
    let manifest = library_manifest(spec, "fmu", "\"cdylib\"");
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
    workspace::write_bytes_atomically(&path, &bytes)?;
    Ok(vec![path])
}

/// The Python export of `spec`: the wheel in `out`, built for the interpreter `python`
/// (`--python`; see [`maturin::interpreter`] for the default); returns the paths written and
/// the interpreter.
pub fn export_python(
    spec: &Spec,
    out: &Path,
    command: &str,
    python: Option<&Path>,
) -> Result<(Vec<PathBuf>, maturin::Interpreter), Failure> {
    // The interpreter first: a wrong `--python` is refused before anything is built.
    let python = maturin::interpreter(python)?;
    let maturin = maturin::maturin()?;
    let files = emit(spec, command)?;
    let name = &spec.name;
    let dir = write_crate(
        &format!("{name}-python"),
        &[
            ("Cargo.toml", python::manifest(spec)),
            ("pyproject.toml", python::pyproject(spec)),
            ("src/model.rs", files.module),
            ("src/lib.rs", python::wrapper(spec, has_jacobians(spec))),
        ],
    )?;
    eprintln!(
        "building the wheel of `{name}` for {} (Python {}, {}) with {}",
        python.path.display(),
        python.version,
        python.origin,
        maturin.display()
    );
    let wheels = dir.join("wheels");
    let _ = std::fs::remove_dir_all(&wheels);
    let status = Command::new(&maturin)
        .args(["build", "--release", "--quiet", "--interpreter"])
        .arg(&python.path)
        .arg("--out")
        .arg(&wheels)
        .current_dir(&dir)
        .env(
            "CARGO_TARGET_DIR",
            workspace::root()
                .join("target/export-target")
                .join(format!("{name}-python")),
        )
        .env_remove("RUSTFLAGS")
        .status()
        .map_err(|e| {
            Failure::other(format!(
                "cannot run {} ({e}): the Python export needs maturin (`pip install maturin` \
                 in your virtual environment, or set MATURIN to its path)",
                maturin.display()
            ))
        })?;
    if !status.success() {
        return Err(Failure::other(format!(
            "maturin failed to build the wheel of `{name}` in {}",
            dir.display()
        )));
    }
    let mut written = Vec::new();
    let entries = std::fs::read_dir(&wheels)
        .map_err(|e| Failure::other(format!("no wheel in {}: {e}", wheels.display())))?;
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "whl") {
            let to = out.join(entry.file_name());
            copy_atomically(&path, &to)?;
            written.push(to);
        }
    }
    if written.is_empty() {
        return Err(Failure::other(format!(
            "maturin wrote no wheel into {}",
            wheels.display()
        )));
    }
    Ok((written, python))
}
