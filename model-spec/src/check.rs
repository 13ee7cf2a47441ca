//! The checking context and typed accessors for the spanned TOML tree.
//!
//! Every accessor either returns the value or records an error naming the key, the position
//! of the offending value (or of the table, for a missing key), what was expected and what
//! was found, and returns `None`. Callers carry on with the other keys, so that all
//! independent errors of a file are reported at once.

use crate::location::LineIndex;
use crate::parse::{Diagnostic, Severity};
use crate::suggest;
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A value of the document with its byte span.
pub(crate) type Value<'i> = Spanned<DeValue<'i>>;

/// A table of the document, with the span diagnostics about missing keys point at and its
/// dotted path (`""` for the document itself).
pub(crate) struct Table<'t, 'i> {
    pub(crate) map: &'t DeTable<'i>,
    pub(crate) span: Range<usize>,
    pub(crate) path: String,
}

impl<'t, 'i> Table<'t, 'i> {
    /// The dotted path of `name` inside this table.
    pub(crate) fn key(&self, name: &str) -> String {
        join(&self.path, name)
    }

    /// The value of `name`, if present.
    pub(crate) fn get(&self, name: &str) -> Option<&'t Value<'i>> {
        self.map.get(name)
    }

    /// The span of the key `name` (not its value), if present.
    pub(crate) fn key_span(&self, name: &str) -> Option<Range<usize>> {
        self.map.get_key_value(name).map(|(k, _)| k.span())
    }
}

/// `path.name`, or `name` at the top level.
pub(crate) fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// A number for a message: plain notation for moderate magnitudes, else scientific
/// (`1e300`, not three hundred digits).
pub(crate) fn show(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `key[index]` with a 1-based index.
pub(crate) fn index(key: &str, i: usize) -> String {
    format!("{key}[{}]", i + 1)
}

/// Collects diagnostics for one file.
pub(crate) struct Ctx<'a> {
    pub(crate) file: &'a str,
    pub(crate) lines: LineIndex<'a>,
    pub(crate) diagnostics: Vec<Diagnostic>,
    /// The directory relative paths in the file are relative to (`None`: the current one).
    pub(crate) base: Option<std::path::PathBuf>,
    /// `(table path, known key)` pairs already suggested for an unknown key: a missing key
    /// that was suggested is not reported a second time.
    suggested: Vec<(String, &'static str)>,
}

impl<'a> Ctx<'a> {
    /// A context for `file` whose text is indexed by `lines`.
    pub(crate) fn new(file: &'a str, lines: LineIndex<'a>) -> Ctx<'a> {
        Ctx {
            file,
            lines,
            diagnostics: Vec::new(),
            base: None,
            suggested: Vec::new(),
        }
    }

    fn push(&mut self, severity: Severity, span: &Range<usize>, key: &str, message: String) {
        let (line, column) = self.lines.position(span.start);
        self.diagnostics.push(Diagnostic {
            severity,
            file: self.file.to_string(),
            line,
            column,
            key: key.to_string(),
            message,
        });
    }

    /// Records an error at `span`.
    pub(crate) fn error(&mut self, span: &Range<usize>, key: &str, message: impl Into<String>) {
        self.push(Severity::Error, span, key, message.into());
    }

    /// Records a warning at `span`.
    pub(crate) fn warning(&mut self, span: &Range<usize>, key: &str, message: impl Into<String>) {
        self.push(Severity::Warning, span, key, message.into());
    }

    /// The 1-based line of byte `offset`.
    pub(crate) fn line_of(&self, offset: usize) -> usize {
        self.lines.position(offset).0
    }

    /// The value as written in the file, shortened, for "found `...`".
    pub(crate) fn literal(&self, v: &Value<'_>) -> String {
        self.lines.excerpt(&v.span(), 40)
    }

    /// A description of a value for "found ...": its type and, for scalars, the literal.
    pub(crate) fn found(&self, v: &Value<'_>) -> String {
        let lit = self.literal(v);
        match v.get_ref() {
            DeValue::String(_) => format!("the string `{lit}`"),
            DeValue::Integer(_) => format!("the integer `{lit}`"),
            DeValue::Float(_) => format!("the float `{lit}`"),
            DeValue::Boolean(_) => format!("the boolean `{lit}`"),
            DeValue::Datetime(_) => format!("the datetime `{lit}`"),
            DeValue::Array(a) => match a.len() {
                0 => "an empty array".to_string(),
                1 => "an array of 1 element".to_string(),
                n => format!("an array of {n} elements"),
            },
            DeValue::Table(_) => "a table".to_string(),
        }
    }

    /// Records one error per key of `table` that is not in `known`, with a suggestion for
    /// typos, or a hint where the key belongs (from `home`), or the list of known keys.
    pub(crate) fn unknown_keys(
        &mut self,
        table: &Table<'_, '_>,
        known: &[&'static str],
        home: impl Fn(&str) -> Option<&'static str>,
    ) {
        for (key, _) in table.map.iter() {
            let name: &str = key.get_ref();
            if known.contains(&name) {
                continue;
            }
            // The key as named (quotes stripped), unless it holds characters that need the
            // escaping of the excerpt.
            let shown = if name.len() <= 40
                && name
                    .chars()
                    .all(|c| c.is_alphanumeric() || "_-".contains(c))
            {
                name.to_string()
            } else {
                self.lines.excerpt(&key.span(), 40)
            };
            let where_ = if table.path.is_empty() {
                String::new()
            } else {
                format!(" in `{}`", table.path)
            };
            let message = if let Some(best) = suggest::closest(name, known) {
                self.suggested.push((table.path.clone(), best));
                format!("unknown key `{shown}`; did you mean `{best}`?")
            } else if let Some(place) = home(name) {
                format!("unknown key `{shown}`{where_}; `{name}` belongs in {place}")
            } else {
                let list = known
                    .iter()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                format!("unknown key `{shown}`{where_}; expected one of {list}")
            };
            self.error(&key.span(), &table.key(name), message);
        }
    }

    /// Whether an unknown key of `table` was reported as a likely typo of `name`.
    pub(crate) fn was_suggested(&self, table: &Table<'_, '_>, name: &str) -> bool {
        self.suggested
            .iter()
            .any(|(path, key)| *path == table.path && *key == name)
    }

    /// The value of a required key; a missing key is an error at the table, unless an unknown
    /// key of the table was already reported as a likely typo of it.
    pub(crate) fn required<'t, 'i>(
        &mut self,
        table: &Table<'t, 'i>,
        name: &str,
        expected: &str,
    ) -> Option<&'t Value<'i>> {
        let v = table.get(name);
        if v.is_none() && !self.was_suggested(table, name) {
            let inside = if table.path.is_empty() {
                String::new()
            } else {
                format!(" in `{}`", table.path)
            };
            self.error(
                &table.span,
                &table.key(name),
                format!("missing key `{name}`{inside} (expected {expected})"),
            );
        }
        v
    }

    /// A table value.
    pub(crate) fn table<'t, 'i>(
        &mut self,
        v: &'t Value<'i>,
        key: &str,
        expected: &str,
    ) -> Option<Table<'t, 'i>> {
        match v.get_ref() {
            DeValue::Table(map) => Some(Table {
                map,
                span: v.span(),
                path: key.to_string(),
            }),
            _ => {
                let found = self.found(v);
                self.error(
                    &v.span(),
                    key,
                    format!("expected {expected}, found {found}"),
                );
                None
            }
        }
    }

    /// A string value.
    pub(crate) fn string<'t>(
        &mut self,
        v: &'t Value<'_>,
        key: &str,
        expected: &str,
    ) -> Option<&'t str> {
        match v.get_ref() {
            DeValue::String(s) => Some(s),
            _ => {
                let found = self.found(v);
                self.error(
                    &v.span(),
                    key,
                    format!("expected {expected}, found {found}"),
                );
                None
            }
        }
    }

    /// An array of exactly `len` elements; `what` describes the elements (plural).
    pub(crate) fn array<'t, 'i>(
        &mut self,
        v: &'t Value<'i>,
        key: &str,
        len: usize,
        what: &str,
    ) -> Option<&'t [Value<'i>]> {
        match v.get_ref() {
            DeValue::Array(items) if items.len() == len => Some(items),
            _ => {
                let found = self.found(v);
                self.error(
                    &v.span(),
                    key,
                    format!("expected an array of {len} {what}, found {found}"),
                );
                None
            }
        }
    }

    /// A finite number; integers are accepted and converted.
    pub(crate) fn number(&mut self, v: &Value<'_>, key: &str) -> Option<f64> {
        let lit = self.literal(v);
        let x = match v.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(n) => n as f64,
                Err(_) => {
                    self.error(
                        &v.span(),
                        key,
                        format!(
                            "expected a number, found the integer `{lit}`, which does not fit \
                             in 64 bits"
                        ),
                    );
                    return None;
                }
            },
            DeValue::Float(f) => match f.as_str().parse::<f64>() {
                Ok(x) => x,
                Err(_) => {
                    self.error(&v.span(), key, format!("expected a number, found `{lit}`"));
                    return None;
                }
            },
            _ => {
                let found = self.found(v);
                self.error(&v.span(), key, format!("expected a number, found {found}"));
                return None;
            }
        };
        if x.is_finite() {
            return Some(x);
        }
        let why = if x.is_nan() || lit.contains("inf") {
            String::new()
        } else {
            ", which overflows a 64-bit float".to_string()
        };
        self.error(
            &v.span(),
            key,
            format!("expected a finite number, found `{lit}`{why}"),
        );
        None
    }

    /// A finite number for which `ok` holds; otherwise an error "expected {expected}".
    pub(crate) fn number_where(
        &mut self,
        v: &Value<'_>,
        key: &str,
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Option<f64> {
        let x = self.number(v, key)?;
        if ok(x) {
            Some(x)
        } else {
            let lit = self.literal(v);
            self.error(
                &v.span(),
                key,
                format!("expected {expected}, found `{lit}`"),
            );
            None
        }
    }

    /// An array of `N` finite numbers for which `ok` holds; every element is checked (and
    /// reported, as `key[i]`) before giving up.
    pub(crate) fn numbers<const N: usize>(
        &mut self,
        v: &Value<'_>,
        key: &str,
        ok: impl Fn(f64) -> bool,
        expected: &str,
    ) -> Option<[f64; N]> {
        let items = self.array(v, key, N, "numbers")?;
        let mut out = [0.0; N];
        let mut good = true;
        for (i, (item, slot)) in items.iter().zip(out.iter_mut()).enumerate() {
            match self.number_where(item, &index(key, i), &ok, expected) {
                Some(x) => *slot = x,
                None => good = false,
            }
        }
        good.then_some(out)
    }

    /// An integer in `lo..=hi`; floats and out-of-range integers are errors.
    pub(crate) fn integer_in(
        &mut self,
        v: &Value<'_>,
        key: &str,
        lo: u32,
        hi: u32,
        what: &str,
    ) -> Option<u32> {
        let lit = self.literal(v);
        let expected = format!("{what} between {lo} and {hi}");
        match v.get_ref() {
            DeValue::Integer(i) => {
                let n = i64::from_str_radix(i.as_str(), i.radix()).ok();
                match n.and_then(|n| u32::try_from(n).ok()) {
                    Some(n) if (lo..=hi).contains(&n) => Some(n),
                    _ => {
                        self.error(
                            &v.span(),
                            key,
                            format!("expected {expected}, found `{lit}`"),
                        );
                        None
                    }
                }
            }
            DeValue::Float(_) => {
                self.error(
                    &v.span(),
                    key,
                    format!("expected a whole number ({expected}), found the float `{lit}`"),
                );
                None
            }
            _ => {
                let found = self.found(v);
                self.error(
                    &v.span(),
                    key,
                    format!("expected {expected}, found {found}"),
                );
                None
            }
        }
    }
}
