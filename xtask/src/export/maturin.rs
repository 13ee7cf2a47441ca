//! The tools of the Python export: maturin, which builds the wheel, and the Python
//! interpreter the wheel is built for (the one the user will import it from).
//!
//! maturin is `$MATURIN` if set, else the first of `$VIRTUAL_ENV/bin/maturin`, `maturin` on
//! the `PATH` and `target/venv/bin/maturin` that exists. Where there is none, the virtual
//! environment `target/venv` is created with it (`python3 -m venv target/venv`, then
//! `target/venv/bin/pip install maturin`), after a one-line notice; if that fails, the error
//! names the commands to run by hand.
//!
//! The interpreter is `--python PATH` if given (a bare name such as `python3.12` is looked up
//! on the `PATH`), else the active virtual environment's `$VIRTUAL_ENV/bin/python`, else
//! `python3` on the `PATH`. It is asked for its version, so that a path that is not a working
//! Python is refused before anything is built, and the output can say which one it was.

use crate::Failure;
use crate::workspace;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The Python interpreter a wheel is built for.
#[derive(Clone, Debug)]
pub struct Interpreter {
    /// The interpreter as it is run (symbolic links of a virtual environment not resolved:
    /// the venv's `bin/python` is what makes its `site-packages` the place of the install).
    pub path: PathBuf,
    /// Its version, as `sys.version` begins (`3.11.7`).
    pub version: String,
    /// Where it was found, for the output (`--python`, `$VIRTUAL_ENV`, ...).
    pub origin: String,
}

/// The first executable file `name` in the directories of the `PATH`.
fn on_path(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| is_executable(p))
}

/// Whether `path` is a file that may be executed.
fn is_executable(path: &Path) -> bool {
    let Ok(metadata) = std::fs::metadata(path) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        metadata.is_file() && metadata.permissions().mode() & 0o111 != 0
    }
    #[cfg(not(unix))]
    {
        metadata.is_file()
    }
}

/// `$VIRTUAL_ENV/bin/<name>` if a virtual environment is active and has it.
fn in_active_venv(name: &str) -> Option<PathBuf> {
    let venv = std::env::var_os("VIRTUAL_ENV").filter(|v| !v.is_empty())?;
    Some(PathBuf::from(venv).join("bin").join(name)).filter(|p| is_executable(p))
}

/// The maturin to build with; creates `target/venv` with maturin where there is none.
pub fn maturin() -> Result<PathBuf, Failure> {
    if let Some(path) = std::env::var_os("MATURIN").filter(|v| !v.is_empty()) {
        return Ok(PathBuf::from(path));
    }
    let venv = workspace::root().join("target/venv");
    let ours = venv.join("bin/maturin");
    if let Some(found) = in_active_venv("maturin")
        .or_else(|| on_path("maturin"))
        .or_else(|| Some(ours.clone()).filter(|p| is_executable(p)))
    {
        return Ok(found);
    }
    let commands = "python3 -m venv target/venv && target/venv/bin/pip install maturin";
    eprintln!(
        "no maturin in $VIRTUAL_ENV, on the PATH or in target/venv: installing it into \
         target/venv ({commands})"
    );
    let fail = |why: String| {
        Failure::other(format!(
            "{why}; the Python export needs maturin: run `{commands}` in {} (or `pip install \
             maturin` in your virtual environment, or set MATURIN to its path)",
            workspace::root().display()
        ))
    };
    if !venv.join("bin/python").exists() {
        let python3 = on_path("python3").ok_or_else(|| fail("no python3 on the PATH".into()))?;
        run(Command::new(&python3).args(["-m", "venv"]).arg(&venv))
            .map_err(|e| fail(format!("`python3 -m venv target/venv` failed ({e})")))?;
    }
    run(Command::new(venv.join("bin/pip")).args([
        "install",
        "--quiet",
        "--disable-pip-version-check",
        "maturin",
    ]))
    .map_err(|e| {
        fail(format!(
            "`target/venv/bin/pip install maturin` failed ({e})"
        ))
    })?;
    if !is_executable(&ours) {
        return Err(fail("pip installed no target/venv/bin/maturin".into()));
    }
    Ok(ours)
}

/// Runs `command` to its end; the reason if it could not start or did not succeed.
fn run(command: &mut Command) -> Result<(), String> {
    match command.status() {
        Ok(status) if status.success() => Ok(()),
        Ok(status) => Err(status.to_string()),
        Err(e) => Err(e.to_string()),
    }
}

/// The interpreter to build for: `requested` (`--python`), else the active virtual
/// environment's, else `python3` on the `PATH`; with its version.
pub fn interpreter(requested: Option<&Path>) -> Result<Interpreter, Failure> {
    let (path, origin) = match requested {
        // A bare name is a command name, as a shell would take it.
        Some(p) if p.components().count() == 1 && !p.exists() => {
            let name = p.to_string_lossy();
            let found = on_path(&name).ok_or_else(|| {
                Failure::input(format!("--python {name}: no such command on the PATH"))
            })?;
            (found, format!("--python {name}"))
        }
        Some(p) => {
            let absolute = std::env::current_dir().unwrap_or_default().join(p);
            (absolute, "--python".to_string())
        }
        None => match in_active_venv("python") {
            Some(p) => (p, "the active virtual environment $VIRTUAL_ENV".to_string()),
            None => (
                on_path("python3").ok_or_else(|| {
                    Failure::input(
                        "no python3 on the PATH and no active virtual environment: give the \
                         interpreter to build the wheel for with --python PATH",
                    )
                })?,
                "python3 on the PATH".to_string(),
            ),
        },
    };
    let output = Command::new(&path)
        .args(["-c", "import sys; print(sys.version.split()[0])"])
        .output();
    let refused = |why: String| {
        Failure::input(format!(
            "cannot build the wheel for {} ({origin}): {why}",
            path.display()
        ))
    };
    let output = output.map_err(|e| refused(format!("it cannot be run ({e})")))?;
    if !output.status.success() {
        return Err(refused(format!(
            "it is not a working Python ({}: {})",
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    let version = String::from_utf8_lossy(&output.stdout).trim().to_string();
    Ok(Interpreter {
        path,
        version,
        origin,
    })
}
