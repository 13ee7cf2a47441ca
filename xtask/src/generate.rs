//! `cargo xtask gen`: derive the committed models and emit them into `generated/`.
//!
//! The set of committed models, with the options each was generated with, is recorded in
//! `generated/models.toml`. Everything is produced in memory first; only when every model
//! has been derived and emitted are files replaced, each atomically (temporary file, then
//! rename), and only those whose content changed. `--check` writes nothing and names the
//! stale files. The generator never reads `generated/` except this manifest and the files it
//! compares, so it works when the generated crate is stale or does not compile.

use crate::Failure;
use crate::workspace;
use model_spec::Spec;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Options of `cargo xtask gen`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Regenerate only this spec (added to generated/models.toml if new).
    #[arg(long)]
    pub spec: Option<PathBuf>,
    /// Override every plate's mode grid, e.g. `3x3`; the model's name then carries the grid.
    /// Applied to model-spec/paper.toml when no --spec is given.
    #[arg(long, value_parser = model_spec::parse_modes)]
    pub modes: Option<[u32; 2]>,
    /// Write nothing; fail and name the files that differ from what the generator produces.
    #[arg(long)]
    pub check: bool,
    /// Write the module and report of `--spec` into this directory instead of `generated/`
    /// (the committed models and `generated/models.toml` are left alone).
    #[arg(long, conflicts_with = "check")]
    pub out: Option<PathBuf>,
    /// With `--out`: the form of the state functions, `straight` or `tables` (default: the
    /// one the model's size calls for).
    #[arg(long, requires = "out", value_parser = derive::modal::Form::parse)]
    pub form: Option<derive::modal::Form>,
    /// With `--spec`: rebind a model name that is registered for another spec file to this
    /// one (without it, `gen` refuses to overwrite another spec's model).
    #[arg(long, requires = "spec", conflicts_with_all = ["check", "out"])]
    pub replace: bool,
    /// Unregister the model NAME: delete its module and report and drop it from
    /// generated/models.toml and generated/src/lib.rs.
    #[arg(long, value_name = "NAME", conflicts_with_all = ["spec", "modes", "check", "out"])]
    pub remove: Option<String>,
}

/// One committed model: the spec it comes from and the options it was generated with.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Module name.
    pub name: String,
    /// Spec path relative to the workspace root, with `/` separators.
    pub spec: String,
    /// Mode override `MxN`, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modes: Option<String>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    #[serde(default)]
    model: Vec<Entry>,
}

const MANIFEST: &str = "generated/models.toml";

impl Entry {
    /// The command that regenerates this model, as written in its headers.
    pub fn command(&self) -> String {
        match &self.modes {
            Some(m) => format!("cargo xtask gen --spec {} --modes {m}", self.spec),
            None => format!("cargo xtask gen --spec {}", self.spec),
        }
    }

    /// Loads the spec and applies the mode override. The errors say that the spec path comes
    /// from the manifest, and how to unregister a model whose spec is gone.
    pub fn load(&self, root: &Path) -> Result<Spec, Failure> {
        let path = root.join(&self.spec);
        if !path.is_file() {
            return Err(Failure::input(format!(
                "{MANIFEST}: model `{name}` is registered with the spec `{spec}`, which does not \
                 exist; restore that file, or unregister the model with \
                 `cargo xtask gen --remove {name}`",
                name = self.name,
                spec = self.spec
            )));
        }
        let spec = crate::spec::load_spec(&path).map_err(|f| Failure {
            status: f.status,
            message: format!(
                "{}\n(the spec of model `{}`, registered in {MANIFEST})",
                f.message, self.name
            ),
        })?;
        Ok(match &self.modes {
            Some(m) => spec
                .with_modes(model_spec::parse_modes(m).map_err(Failure::input)?)
                .map_err(Failure::input)?,
            None => spec,
        })
    }
}

/// The models committed by default, when there is no manifest yet.
fn default_entries() -> Vec<Entry> {
    vec![
        Entry {
            name: "paper".into(),
            spec: workspace::DEFAULT_SPEC.into(),
            modes: None,
        },
        Entry {
            name: "paper_3x3".into(),
            spec: workspace::DEFAULT_SPEC.into(),
            modes: Some("3x3".into()),
        },
        Entry {
            name: "three_plates".into(),
            spec: "model-spec/three-plates.toml".into(),
            modes: None,
        },
    ]
}

fn read_manifest(root: &Path) -> Result<Vec<Entry>, Failure> {
    let path = root.join(MANIFEST);
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            let m: Manifest = toml::from_str(&text)
                .map_err(|e| Failure::input(format!("{}: {}", path.display(), e)))?;
            Ok(m.model)
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(default_entries()),
        Err(e) => Err(Failure::other(format!("{}: {e}", path.display()))),
    }
}

fn manifest_text(entries: &[Entry]) -> Result<String, Failure> {
    let body = toml::to_string(&Manifest {
        model: entries.to_vec(),
    })
    .map_err(|e| Failure::other(format!("cannot write the manifest: {e}")))?;
    Ok(format!(
        "# Generated by `cargo xtask gen`, do not edit by hand: the committed models and the\n# options each was generated with. `cargo xtask gen --check` compares against these.\n\n{body}"
    ))
}

/// Derives one model; returns its module and report files.
pub fn emit_entry(root: &Path, entry: &Entry) -> Result<Vec<(PathBuf, String)>, Failure> {
    let spec = entry.load(root)?;
    let files = derive::generate(&spec, &entry.command())
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", entry.name)))?;
    Ok(vec![
        (
            root.join("generated/src")
                .join(format!("{}.rs", files.name)),
            files.module,
        ),
        (
            root.join("generated/reports")
                .join(format!("{}.md", files.name)),
            files.report,
        ),
    ])
}

/// Takes the tree's generation lock (`target/xtask-gen.lock`), waiting for another `gen`.
fn lock(root: &Path) -> Result<std::fs::File, Failure> {
    let path = root.join("target/xtask-gen.lock");
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::other(format!("cannot create {}: {e}", dir.display())))?;
    }
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| Failure::other(format!("cannot open {}: {e}", path.display())))?;
    file.lock()
        .map_err(|e| Failure::other(format!("cannot lock {}: {e}", path.display())))?;
    Ok(file)
}

/// The manifest entry for `--spec`/`--modes`.
fn entry_for(root: &Path, spec: Option<&Path>, modes: Option<[u32; 2]>) -> Result<Entry, Failure> {
    let spec_path = spec
        .map(Path::to_path_buf)
        .unwrap_or_else(|| root.join(workspace::DEFAULT_SPEC));
    let relative = workspace::relative(root, &spec_path);
    let loaded = crate::spec::load_spec(&root.join(&relative))?;
    let name = match modes {
        Some(m) => loaded.with_modes(m).map_err(Failure::input)?.name,
        None => loaded.name,
    };
    Ok(Entry {
        name,
        spec: relative,
        modes: modes.map(|m| format!("{}x{}", m[0], m[1])),
    })
}

/// `--out DIR`: one spec's module and report into a directory of the user's.
fn emit_into(root: &Path, args: &Args, dir: &Path) -> Result<(), Failure> {
    let entry = entry_for(root, args.spec.as_deref(), args.modes)?;
    let spec = entry.load(root)?;
    let form = args
        .form
        .unwrap_or_else(|| derive::modal::Form::for_modes(spec.modal_count()));
    let start = Instant::now();
    let files = derive::generate_as(&spec, form, &entry.command())
        .map_err(|e| Failure::other(format!("emission of `{}` failed: {e}", entry.name)))?;
    eprintln!(
        "derived `{}` ({} form, N = {}) in {:.3} s: module {} bytes, report {} bytes",
        entry.name,
        form.as_str(),
        spec.modal_count(),
        start.elapsed().as_secs_f64(),
        files.module.len(),
        files.report.len()
    );
    for (name, text) in [
        (format!("{}.rs", files.name), &files.module),
        (format!("{}.md", files.name), &files.report),
    ] {
        workspace::write_atomically(&dir.join(name), text)?;
    }
    Ok(())
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let root = workspace::root();
    if let Some(dir) = &args.out {
        return emit_into(&root, args, dir);
    }
    // One `gen` at a time per tree: each reads the manifest and rewrites it with its own
    // entry, so two at once could each drop the other's model. The lock is released when the
    // file is closed, also if the process dies.
    let _lock = lock(&root)?;
    let mut entries = read_manifest(&root)?;
    if let Some(name) = &args.remove {
        return remove(&root, entries, name);
    }
    let targets: Vec<Entry> = if args.spec.is_some() || args.modes.is_some() {
        let e = entry_for(&root, args.spec.as_deref(), args.modes)?;
        if let Some(registered) = entries.iter().find(|x| x.name == e.name)
            && (registered.spec != e.spec || registered.modes != e.modes)
            && !args.replace
        {
            return Err(rebinding(&root, registered, &e));
        }
        entries.retain(|x| x.name != e.name);
        entries.push(e.clone());
        vec![e]
    } else {
        entries.clone()
    };
    entries.sort();
    if args.check {
        // Check mode regenerates everything recorded, whatever the options.
        return check(&root);
    }
    let mut files: BTreeMap<PathBuf, String> = BTreeMap::new();
    for entry in &targets {
        let start = Instant::now();
        for (path, text) in emit_entry(&root, entry)? {
            files.insert(path, text);
        }
        eprintln!(
            "derived `{}` in {:.3} s",
            entry.name,
            start.elapsed().as_secs_f64()
        );
    }
    files.extend(shared_files(&root, &entries)?);
    let mut written = 0;
    for (path, text) in &files {
        if std::fs::read_to_string(path).ok().as_deref() != Some(text.as_str()) {
            workspace::write_atomically(path, text)?;
            written += 1;
        }
    }
    eprintln!(
        "{} file(s) written, {} unchanged",
        written,
        files.len() - written
    );
    Ok(())
}

/// The refusal to rebind the registered model `registered.name` to another spec (or mode grid).
fn rebinding(root: &Path, registered: &Entry, new: &Entry) -> Failure {
    // Point at the `name` key of the new spec, where the fix goes.
    let text = std::fs::read_to_string(root.join(&new.spec)).unwrap_or_default();
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with("name") && l.contains('='))
        .map_or(1, |i| i + 1);
    let with = |e: &Entry| match &e.modes {
        Some(m) => format!("`{}` with --modes {m}", e.spec),
        None => format!("`{}`", e.spec),
    };
    Failure::input(format!(
        "{spec}:{line}:1: error: name: the model name `{name}` is already registered in \
         {MANIFEST} for {old}; generating {new} under the same name would overwrite \
         generated/src/{name}.rs.\n  help: give this spec a `name` of its own, or pass \
         --replace to rebind `{name}` to {new} on purpose",
        spec = new.spec,
        name = new.name,
        old = with(registered),
        new = with(new),
    ))
}

/// `--remove NAME`: the manifest and the crate root without the model first (each replaced
/// atomically), then its module and report deleted; an interruption leaves at most files that
/// nothing refers to.
fn remove(root: &Path, mut entries: Vec<Entry>, name: &str) -> Result<(), Failure> {
    if !entries.iter().any(|e| e.name == name) {
        let names: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
        return Err(Failure::input(format!(
            "--remove {name}: no model `{name}` is registered in {MANIFEST} (registered: {})",
            names.join(", ")
        )));
    }
    entries.retain(|e| e.name != name);
    for (path, text) in shared_files(root, &entries)? {
        workspace::write_atomically(&path, &text)?;
    }
    for path in [
        root.join("generated/src").join(format!("{name}.rs")),
        root.join("generated/reports").join(format!("{name}.md")),
    ] {
        match std::fs::remove_file(&path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                return Err(Failure::other(format!(
                    "cannot delete {}: {e}",
                    path.display()
                )));
            }
        }
    }
    eprintln!(
        "removed model `{name}` (generated/src/{name}.rs, generated/reports/{name}.md, its \
         entry in {MANIFEST}); code that uses `generated::{name}` must go too"
    );
    Ok(())
}

fn shared_files(root: &Path, entries: &[Entry]) -> Result<Vec<(PathBuf, String)>, Failure> {
    let names: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    let lib =
        derive::crate_root(&names, "cargo xtask gen").map_err(|e| Failure::other(e.to_string()))?;
    Ok(vec![
        (root.join("generated/src/lib.rs"), lib),
        (root.join(MANIFEST), manifest_text(entries)?),
    ])
}

/// Compares every committed file with what the generator produces now.
pub fn stale_files(root: &Path) -> Result<Vec<PathBuf>, Failure> {
    let entries = read_manifest(root)?;
    let mut expected = shared_files(root, &entries)?;
    for e in &entries {
        expected.extend(emit_entry(root, e)?);
    }
    Ok(expected
        .into_iter()
        .filter(|(path, text)| std::fs::read_to_string(path).ok().as_deref() != Some(text.as_str()))
        .map(|(path, _)| path)
        .collect())
}

fn check(root: &Path) -> Result<(), Failure> {
    let stale = stale_files(root)?;
    if stale.is_empty() {
        eprintln!("generated/ is up to date");
        return Ok(());
    }
    let list: Vec<String> = stale
        .iter()
        .map(|p| format!("  {}", workspace::relative(root, p)))
        .collect();
    Err(Failure::other(format!(
        "these files were not up-to-date, run `cargo xtask gen`:\n{}",
        list.join("\n")
    )))
}
