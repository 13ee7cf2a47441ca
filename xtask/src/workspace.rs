//! Where the workspace is, and how files are replaced: atomically, or not at all.
//!
//! The root is found at run time from the current directory, never from where the xtask
//! binary was compiled: two clones that share one target directory share the binary, and
//! each must act on the tree the user stands in.

use crate::Failure;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The spec every command uses when none is given, relative to the workspace root.
pub const DEFAULT_SPEC: &str = "model-spec/paper.toml";

/// The first directory, from `start` upwards, whose `Cargo.toml` has a `[workspace]` table
/// with the member `xtask`.
pub fn locate_from(start: &Path) -> Result<PathBuf, Failure> {
    for dir in start.ancestors() {
        let manifest = dir.join("Cargo.toml");
        let Ok(text) = std::fs::read_to_string(&manifest) else {
            continue;
        };
        let Ok(value) = text.parse::<toml::Table>() else {
            continue;
        };
        let has_xtask = value
            .get("workspace")
            .and_then(|w| w.get("members"))
            .and_then(|m| m.as_array())
            .is_some_and(|m| m.iter().any(|v| v.as_str() == Some("xtask")));
        if has_xtask {
            return Ok(dir.to_path_buf());
        }
    }
    Err(Failure::input(format!(
        "{}: not inside the plates project (no Cargo.toml with a [workspace] whose members \
         include \"xtask\" here or above); run cargo xtask from a checkout of the project",
        start.display()
    )))
}

/// The workspace root for this process, from the current directory (see [`locate_from`]).
pub fn locate() -> Result<PathBuf, Failure> {
    static ROOT: OnceLock<Result<PathBuf, (i32, String)>> = OnceLock::new();
    ROOT.get_or_init(|| {
        let cwd = std::env::current_dir().map_err(|e| (2, format!("no current directory: {e}")))?;
        locate_from(&cwd).map_err(|f| (f.status, f.message))
    })
    .clone()
    .map_err(|(status, message)| Failure { status, message })
}

/// The workspace root; `main` has checked with [`locate`] that there is one, so this only
/// exits (with the same message) when the library is used outside the project.
pub fn root() -> PathBuf {
    match locate() {
        Ok(root) => root,
        Err(failure) => {
            eprintln!("{failure}");
            std::process::exit(failure.status);
        }
    }
}

/// `path` relative to `root` with `/` separators when it lies inside; otherwise as given.
pub fn relative(root: &Path, path: &Path) -> String {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let clean = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let (absolute, root) = (clean(&absolute), clean(root));
    match absolute.strip_prefix(&root) {
        Ok(rel) => rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join("/"),
        Err(_) => path.display().to_string(),
    }
}

/// Replaces `path` by `text` atomically: a temporary file in the same directory, flushed,
/// then renamed over the target.
pub fn write_atomically(path: &Path, text: &str) -> Result<(), Failure> {
    write_bytes_atomically(path, text.as_bytes())
}

/// As [`write_atomically`], for any bytes (libraries, archives).
pub fn write_bytes_atomically(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::other(format!("cannot create {}: {e}", dir.display())))?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{file_name}.tmp{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Failure::other(format!("cannot write {}: {e}", path.display()))
    })
}

/// FNV-1a, 64 bit, in hex: a stable fingerprint of some bytes (not a security hash).
pub fn fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}
