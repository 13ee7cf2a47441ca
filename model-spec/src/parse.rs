//! Reading and parsing a spec file: diagnostics, file-level checks (size, UTF-8), TOML syntax.
//!
//! [`parse_str`] parses the text with the `toml` crate into a spanned document tree
//! ([`toml::de::DeTable`]) and hands it to [`crate::validate`], which checks every key by hand
//! so that all semantic errors of a file are reported together. A TOML syntax error stops
//! there: only the first one (by position) is reported, since later ones are often echoes of it.
//!
//! Every diagnostic carries the file, a 1-based `line:column` computed from byte spans, and
//! the dotted key (`plate[2].axes[1]`, indices 1-based). File-level problems (too large, not
//! UTF-8) use the key `(file)`; a syntax error uses the key it occurs in or after, or
//! `(document)` before the first key. A file that cannot be opened or read, or is a directory,
//! has no position: its diagnostic shows the file and the operating system's reason only.

use crate::Spec;
use crate::location::LineIndex;
use std::io::Read;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// The largest spec accepted, in bytes (1 MiB). Real specs are a few kilobytes; anything
/// larger is refused before it is parsed (and `load` never reads more than this).
pub const MAX_SPEC_BYTES: usize = 1 << 20;

/// The key used in diagnostics about the file as a whole.
pub(crate) const FILE_KEY: &str = "(file)";

/// The key used for syntax errors before the first key of the document.
const DOCUMENT_KEY: &str = "(document)";

/// How serious a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The spec is refused.
    Error,
    /// The spec is accepted, but the user should know.
    Warning,
}

/// One located message about a spec file.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// The file as the user named it.
    pub file: String,
    /// 1-based line; 0 for a diagnostic that has no position in the file (the file could
    /// not be opened or read), which is then shown without `line:column`.
    pub line: usize,
    /// 1-based column (0 with `line == 0`).
    pub column: usize,
    /// The dotted key, e.g. `plate[1].size`.
    pub key: String,
    /// What was expected and what was found.
    pub message: String,
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let level = match self.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
        };
        if self.line == 0 {
            // Nothing was read, so there is no place to point at (and no key).
            return write!(f, "{}: {level}: {}", self.file, self.message);
        }
        write!(
            f,
            "{}:{}:{}: {level}: `{}`: {}",
            self.file, self.line, self.column, self.key, self.message
        )
    }
}

/// All errors of a file (and any warnings found before them).
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The errors only (without warnings).
    pub fn errors(&self) -> impl Iterator<Item = &Diagnostic> {
        self.0.iter().filter(|d| d.severity == Severity::Error)
    }
}

impl std::fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for d in &self.0 {
            writeln!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}

fn file_error(file: &str, line: usize, column: usize, message: String) -> Diagnostics {
    Diagnostics(vec![Diagnostic {
        severity: Severity::Error,
        file: file.to_string(),
        line,
        column,
        key: FILE_KEY.to_string(),
        message,
    }])
}

fn too_large(file: &str, size: String) -> Diagnostics {
    file_error(
        file,
        1,
        1,
        format!(
            "expected a spec of at most {MAX_SPEC_BYTES} bytes (1 MiB), found {size} bytes; \
             this is not a spec file"
        ),
    )
}

/// Parses and validates spec text; `file` is used in the diagnostics only.
/// On success returns the spec and its warnings; on failure all errors (and warnings), in
/// the order of their position in the file.
pub fn parse_str(file: &str, text: &str) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    parse_str_in(file, text, None)
}

/// [`parse_str`] for a spec whose relative paths (the `data` files of `[[modal]]`
/// appendages) are relative to `base`; `None`: to the current directory.
pub fn parse_str_in(
    file: &str,
    text: &str,
    base: Option<&Path>,
) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    if text.len() > MAX_SPEC_BYTES {
        return Err(too_large(file, text.len().to_string()));
    }
    let lines = LineIndex::new(text);
    let (doc, errors) = DeTable::parse_recoverable(text);
    if let Some(first) = errors
        .iter()
        .min_by_key(|e| e.span().map_or(usize::MAX, |s| s.start))
    {
        return Err(Diagnostics(vec![syntax_error(
            file,
            &lines,
            doc.get_ref(),
            first,
        )]));
    }
    crate::validate::validate(file, lines, &doc, base)
}

/// Reads, parses and validates a spec file. The file is read as bytes (at most
/// [`MAX_SPEC_BYTES`] + 1 of them); text that is not UTF-8 is an error located at the first
/// bad byte.
pub fn load(path: &Path) -> Result<(Spec, Vec<Diagnostic>), Diagnostics> {
    let file = path.display().to_string();
    let text = read_text(path)?;
    parse_str_in(&file, &text, Some(path.parent().unwrap_or(Path::new(""))))
}

/// The text of a file of at most [`MAX_SPEC_BYTES`] bytes, or the located reason it cannot
/// be read (unreadable, a directory, too large, not UTF-8).
pub(crate) fn read_text(path: &Path) -> Result<String, Diagnostics> {
    let file = path.display().to_string();
    // A file that cannot be opened or read has no position to report: line 0 (see
    // `Diagnostic::line`), and the reason the operating system gives.
    let cannot_read =
        |e: std::io::Error| file_error(&file, 0, 0, format!("cannot read the file: {e}"));
    let handle = std::fs::File::open(path).map_err(cannot_read)?;
    let meta = handle.metadata().map_err(cannot_read)?;
    if meta.is_dir() {
        return Err(file_error(
            &file,
            0,
            0,
            "expected a spec file, found a directory".to_string(),
        ));
    }
    if meta.len() > MAX_SPEC_BYTES as u64 {
        return Err(too_large(&file, meta.len().to_string()));
    }
    // The size may change between `metadata` and `read` (or the file be a pipe): read at most
    // one byte more than allowed, so that the limit holds whatever happens.
    let mut bytes = Vec::new();
    handle
        .take(MAX_SPEC_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot_read)?;
    if bytes.len() > MAX_SPEC_BYTES {
        return Err(too_large(&file, format!("more than {MAX_SPEC_BYTES}")));
    }
    let text = match std::str::from_utf8(&bytes) {
        Ok(text) => text,
        Err(e) => {
            let good = e.valid_up_to();
            // `good` is a character boundary, so the prefix is valid UTF-8.
            let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
            let (line, column) = LineIndex::new(prefix).position(good);
            let byte = bytes.get(good).copied().unwrap_or(0);
            return Err(file_error(
                &file,
                line,
                column,
                format!(
                    "expected UTF-8 text, found the byte 0x{byte:02X} at offset {good}, \
                     which is not valid UTF-8 (is this a binary file?)"
                ),
            ));
        }
    };
    Ok(text.to_string())
}

/// Turns the first TOML syntax error into a diagnostic, naming the key it occurs in or after.
pub(crate) fn syntax_error(
    file: &str,
    lines: &LineIndex<'_>,
    doc: &DeTable<'_>,
    error: &toml::de::Error,
) -> Diagnostic {
    let span = error.span().unwrap_or(0..0);
    let (line, column) = lines.position(span.start);
    let mut keys = Vec::new();
    collect_keys(doc, "", &mut keys);
    let raw = error.message().trim();
    // The last key before the error (or at it): the error is in its value or just after it.
    let before = keys
        .iter()
        .filter(|(s, path)| s.start <= span.start && !path.is_empty())
        .max_by_key(|(s, _)| s.start);
    let found = if span.is_empty() {
        lines.describe_at(span.start)
    } else {
        format!("`{}`", lines.excerpt(&span, 30))
    };
    let (key, message) = if raw == "duplicate key" {
        // The duplicate itself is not in the recovered document; its first definition is,
        // preferably in the same table as the key just before the error.
        let name = lines.excerpt(&span, 60);
        let parent = before.map_or("", |(_, p)| parent_of(p));
        let same_name = |p: &str| p.rsplit('.').next() == Some(name.as_str());
        let first = keys
            .iter()
            .filter(|(s, p)| s.start < span.start && same_name(p) && parent_of(p) == parent)
            .max_by_key(|(s, _)| s.start)
            .or_else(|| {
                keys.iter()
                    .filter(|(s, p)| s.start < span.start && same_name(p))
                    .max_by_key(|(s, _)| s.start)
            });
        match first {
            Some((first, path)) => (
                path.clone(),
                format!(
                    "duplicate key `{name}`: it is already set on line {}",
                    lines.position(first.start).0
                ),
            ),
            None => (
                if parent.is_empty() {
                    name.clone()
                } else {
                    format!("{parent}.{name}")
                },
                format!("duplicate key `{name}`: each key may be set only once"),
            ),
        }
    } else {
        let key = match before {
            Some((_, path)) => path.clone(),
            None => DOCUMENT_KEY.to_string(),
        };
        (key, format!("invalid TOML: {raw}; found {found}"))
    };
    Diagnostic {
        severity: Severity::Error,
        file: file.to_string(),
        line,
        column,
        key,
        message,
    }
}

/// `a.b` of `a.b.c`, `""` of `a`.
fn parent_of(path: &str) -> &str {
    path.rsplit_once('.').map_or("", |(p, _)| p)
}

/// All keys of a (partial) document with their spans and dotted paths; array-of-table
/// elements get 1-based indices (`plate[2].name`).
fn collect_keys(table: &DeTable<'_>, path: &str, out: &mut Vec<(Range<usize>, String)>) {
    for (key, value) in table.iter() {
        let here = if path.is_empty() {
            key.get_ref().to_string()
        } else {
            format!("{path}.{}", key.get_ref())
        };
        out.push((key.span(), here.clone()));
        collect_value_keys(value.get_ref(), &here, out);
    }
}

fn collect_value_keys(value: &DeValue<'_>, path: &str, out: &mut Vec<(Range<usize>, String)>) {
    match value {
        DeValue::Table(t) => collect_keys(t, path, out),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                if let DeValue::Table(t) = item.get_ref() {
                    collect_keys(t, &format!("{path}[{}]", i + 1), out);
                }
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> Diagnostic {
        match parse_str("t.toml", text) {
            Err(d) => d.0.into_iter().next().unwrap(),
            Ok(_) => panic!("expected an error"),
        }
    }

    #[test]
    fn syntax_error_names_the_enclosing_key() {
        let d = err("name = \"x\"\n[body]\ninertia = [1.0, 1.0\n");
        assert_eq!(d.key, "body.inertia");
        assert_eq!(d.line, 3);
        assert!(d.message.starts_with("invalid TOML"), "{}", d.message);
    }

    #[test]
    fn syntax_error_before_any_key() {
        let d = err("= 1\n");
        assert_eq!(d.key, DOCUMENT_KEY);
        assert_eq!((d.line, d.column), (1, 1));
    }

    #[test]
    fn duplicate_key_mentions_the_first_line() {
        let d = err("[control]\nk = 1\nalpha = [1, 1, 1]\nk = 2\n");
        assert_eq!(d.line, 4);
        assert_eq!(d.key, "control.k");
        assert!(d.message.contains("already set on line 2"), "{}", d.message);
    }

    #[test]
    fn oversized_text_is_refused_before_parsing() {
        let text = "#".repeat(MAX_SPEC_BYTES + 1);
        let d = err(&text);
        assert_eq!(d.key, FILE_KEY);
        assert!(d.message.contains("at most"));
    }

    #[test]
    fn display_format() {
        let d = Diagnostic {
            severity: Severity::Warning,
            file: "a.toml".into(),
            line: 3,
            column: 5,
            key: "control.k".into(),
            message: "m".into(),
        };
        assert_eq!(d.to_string(), "a.toml:3:5: warning: `control.k`: m");
    }

    #[test]
    fn a_missing_file_has_no_position_and_the_reason_of_the_system() {
        let path = std::env::temp_dir().join(format!("nothere-{}.toml", std::process::id()));
        let e = load(&path).unwrap_err();
        let shown = e.to_string();
        let file = path.display().to_string();
        assert!(
            shown.starts_with(&format!("{file}: error: cannot read the file: ")),
            "{shown}"
        );
        assert!(!shown.contains(&format!("{file}:1:1")), "{shown}");
        let reason = std::io::Error::from(std::io::ErrorKind::NotFound).to_string();
        assert!(
            shown.contains("No such file or directory") || shown.contains(&reason),
            "{shown}"
        );
    }
}
