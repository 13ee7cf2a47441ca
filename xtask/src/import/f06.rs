//! The tables of a Nastran SOL 103 `.f06` file, read line by line into plain data.
//!
//! The f06 is a line printer listing: column 1 is the carriage control (`1` starts a page,
//! `0` a blank line before), every page begins with a header (title ... `PAGE n`, the
//! subtitle, the label with `SUBCASE n` at the right), and a long table continues on the next
//! page below the same header and a repetition of its own heading lines. [`parse`] keeps one
//! state (the table being read), skips page headers without leaving it and leaves it at the
//! first line that is neither a row, a blank, nor one of its heading lines; rows then append
//! to the table of the subcase named by the page label. Nothing here checks the physics
//! (that is `nastran.rs`), only that every row holds the numbers it must: a row whose first
//! token is a mode number but whose numbers do not parse is an error at that line, not the
//! end of the table. The parser takes `&str`, returns `Result`, never panics (the `nastran`
//! fuzz target checks it) and bounds what it keeps ([`MAX_BYTES`], [`MAX_ROWS`]).

use std::collections::BTreeMap;

/// The largest f06 read: real SOL 103 outputs of one appendage are far smaller.
pub const MAX_BYTES: usize = 64 << 20;
/// Rows kept per table and case-control lines kept, so hostile input cannot grow memory.
pub const MAX_ROWS: usize = 20_000;

/// The eigenvalue table's heading, as printed (letters spaced).
pub const EIGENVALUES: &str = "R E A L   E I G E N V A L U E S";
/// The MEFFMASS participation-factor table.
pub const PARTICIPATION: &str = "MODAL PARTICIPATION FACTORS";
/// The MEFFMASS effective-mass table.
pub const EFFECTIVE_MASS: &str = "MODAL EFFECTIVE MASS";
/// The MEFFMASS 6x6 mass matrix of the A-set (the DOFs that move elastically).
pub const A_SET: &str = "A-SET RIGID BODY MASS MATRIX";
/// The grid point weight generator's heading (`PARAM,GRDPNT`).
pub const WEIGHT_GENERATOR: &str =
    "O U T P U T   F R O M   G R I D   P O I N T   W E I G H T   G E N E R A T O R";
/// The case control echo's heading.
pub const CASE_CONTROL: &str = "C A S E    C O N T R O L   E C H O";

/// A number as printed, with half a unit in its last printed digit: what "equal to the
/// printed digits" allows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num {
    pub value: f64,
    pub half_ulp: f64,
}

/// A line of a parse error: 1-based, 0 when there is no line to point at.
#[derive(Clone, Debug, PartialEq)]
pub struct ParseError {
    pub line: usize,
    pub message: String,
}

/// The table of `slot`, opened at `line` by its heading if it was not yet.
fn open<R>(slot: &mut Option<Table<R>>, line: usize) -> &mut Table<R> {
    slot.get_or_insert(Table {
        line,
        rows: Vec::new(),
    })
}

/// Appends a row (at `line`) to the table `name` of `slot`, refusing more than [`MAX_ROWS`].
fn push_row<R>(
    slot: &mut Option<Table<R>>,
    line: usize,
    name: &str,
    row: R,
) -> Result<(), ParseError> {
    let table = open(slot, line);
    if table.rows.len() >= MAX_ROWS {
        return error(line, format!("more than {MAX_ROWS} modes in {name}"));
    }
    table.rows.push(row);
    Ok(())
}

fn error<T>(line: usize, message: impl Into<String>) -> Result<T, ParseError> {
    Err(ParseError {
        line,
        message: message.into(),
    })
}

/// One row of the eigenvalue table.
#[derive(Clone, Debug)]
pub struct EigenRow {
    pub line: usize,
    pub mode: u32,
    pub radians: Num,
    pub cycles: Num,
    pub generalized_mass: Num,
}

/// One row of a MEFFMASS per-mode table: mode, frequency (Hz), T1 T2 T3 R1 R2 R3.
#[derive(Clone, Debug)]
pub struct ModeRow {
    pub line: usize,
    pub mode: u32,
    pub cycles: Num,
    pub values: [Num; 6],
}

/// A table: the line of its (first) heading and its rows.
#[derive(Clone, Debug, Default)]
pub struct Table<R> {
    pub line: usize,
    pub rows: Vec<R>,
}

/// A printed 6x6 matrix and the line of its heading; `row_lines[i]` is where row i is.
#[derive(Clone, Debug)]
pub struct Matrix {
    pub line: usize,
    pub row_lines: [usize; 6],
    pub m: [[Num; 6]; 6],
}

/// The grid point weight generator's output: its reference point and `MO` about it.
#[derive(Clone, Debug)]
pub struct WeightGenerator {
    pub line: usize,
    pub reference_point: String,
    pub mo: Matrix,
}

/// One command of the case control echo: its line in the f06 and its text.
#[derive(Clone, Debug)]
pub struct CaseLine {
    pub line: usize,
    pub text: String,
}

/// The tables of one subcase (`None`: pages without a `SUBCASE` label).
#[derive(Clone, Debug, Default)]
pub struct Subcase {
    pub eigenvalues: Option<Table<EigenRow>>,
    pub participation: Option<Table<ModeRow>>,
    pub effective_mass: Option<Table<ModeRow>>,
    pub a_set: Option<Matrix>,
    /// "AT REFERENCE POINT n" of the MEFFMASS summary, with its line.
    pub meff_reference: Option<(String, usize)>,
}

/// Everything read from an f06.
#[derive(Clone, Debug, Default)]
pub struct F06 {
    pub lines: usize,
    pub case_control: Vec<CaseLine>,
    pub weight_generator: Option<WeightGenerator>,
    pub subcases: BTreeMap<Option<u32>, Subcase>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum RowTable {
    Eigen,
    Participation,
    Effective,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum MatrixKind {
    ASet,
    Mo,
}

/// What the line being read belongs to.
enum State {
    Outside,
    CaseControl,
    Rows(RowTable),
    Matrix {
        kind: MatrixKind,
        heading: usize,
        rows: Vec<([Num; 6], usize)>,
    },
}

/// Parses a Fortran real as Nastran prints it: `1.234567E+02`, `-1.2E-03`, `1.2D+03`,
/// `0.0`, `12`, and the E-less `1.234567+02` / `1.2-03`. NaN, infinities, `****` and
/// values that overflow are refused.
pub fn number(token: &str) -> Option<Num> {
    let s = token.trim();
    if s.is_empty() || s.len() > 40 || !s.is_ascii() {
        return None;
    }
    let b = s.as_bytes();
    // Split mantissa and exponent: at E/D, or at a sign that follows a digit or the point.
    let mut split = None;
    for i in 1..b.len() {
        let c = b[i];
        if c == b'E' || c == b'e' || c == b'D' || c == b'd' {
            split = Some((i, i + 1));
            break;
        }
        if (c == b'+' || c == b'-') && (b[i - 1].is_ascii_digit() || b[i - 1] == b'.') {
            split = Some((i, i));
            break;
        }
    }
    let (mantissa, exponent) = match split {
        Some((end, start)) => (&s[..end], &s[start..]),
        None => (s, ""),
    };
    let digits = mantissa.trim_start_matches(['+', '-']);
    if digits.is_empty()
        || !digits.bytes().all(|c| c.is_ascii_digit() || c == b'.')
        || digits.bytes().filter(|&c| c == b'.').count() > 1
        || !digits.bytes().any(|c| c.is_ascii_digit())
    {
        return None;
    }
    let exp: i32 = if exponent.is_empty() {
        if split.is_some() {
            return None;
        }
        0
    } else {
        let e = exponent.strip_prefix('+').unwrap_or(exponent);
        let body = e.strip_prefix('-').unwrap_or(e);
        if body.is_empty() || body.len() > 4 || !body.bytes().all(|c| c.is_ascii_digit()) {
            return None;
        }
        e.parse().ok()?
    };
    let decimals = digits.split_once('.').map_or(0, |(_, f)| f.len()) as i32;
    let value: f64 = format!("{mantissa}e{exp}").parse().ok()?;
    if !value.is_finite() {
        return None;
    }
    let half_ulp = 0.5 * 10f64.powi(exp - decimals);
    Some(Num { value, half_ulp })
}

/// Letters and words separated by single spaces, for comparing headings.
fn squeezed(t: &str) -> String {
    t.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Heading {
    CaseControl,
    Eigen,
    Participation,
    Effective,
    ASet,
    WeightGenerator,
}

fn heading(t: &str) -> Option<Heading> {
    let s = squeezed(t);
    let is = |h: &str| s == squeezed(h);
    if is(CASE_CONTROL) {
        Some(Heading::CaseControl)
    } else if is(EIGENVALUES) || s == "REAL EIGENVALUES" {
        Some(Heading::Eigen)
    } else if is(PARTICIPATION) {
        Some(Heading::Participation)
    } else if is(EFFECTIVE_MASS) {
        Some(Heading::Effective)
    } else if is(A_SET) {
        Some(Heading::ASet)
    } else if is(WEIGHT_GENERATOR) {
        Some(Heading::WeightGenerator)
    } else {
        None
    }
}

/// A page's first line: carriage control `1` and `PAGE n` at the end.
fn page_header(raw: &str) -> bool {
    if !raw.starts_with('1') {
        return false;
    }
    let words: Vec<&str> = raw.split_whitespace().rev().take(2).collect();
    words.len() == 2 && words[1] == "PAGE" && words[0].bytes().all(|c| c.is_ascii_digit())
}

/// `SUBCASE n` at the end of a page label.
fn subcase_label(t: &str) -> Option<u32> {
    let words: Vec<&str> = t.split_whitespace().rev().take(2).collect();
    if words.len() == 2 && words[1] == "SUBCASE" {
        words[0].parse().ok()
    } else {
        None
    }
}

/// The text of a line without its carriage control character.
fn body(raw: &str) -> &str {
    match raw.as_bytes().first() {
        Some(b'1' | b'0' | b' ' | b'+') => &raw[1..],
        _ => raw,
    }
}

fn numbers<const N: usize>(
    tokens: &[&str],
    line: usize,
    table: &str,
    columns: &[&str; N],
) -> Result<[Num; N], ParseError> {
    let mut out = [Num {
        value: 0.0,
        half_ulp: 0.0,
    }; N];
    for (i, (tok, col)) in tokens.iter().zip(columns).enumerate() {
        out[i] = number(tok).ok_or_else(|| ParseError {
            line,
            message: format!("`{tok}` in column {col} of {table} is not a number"),
        })?;
    }
    Ok(out)
}

/// Reads the tables of an f06. Errors point at a line of the text (1-based).
pub fn parse(text: &str) -> Result<F06, ParseError> {
    if text.len() > MAX_BYTES {
        return error(
            0,
            format!(
                "{} bytes is more than the {MAX_BYTES} an f06 may have",
                text.len()
            ),
        );
    }
    let mut f06 = F06::default();
    let mut state = State::Outside;
    let mut subcase: Option<u32> = None;
    // Lines of the page header still to come after a `PAGE n` line.
    let mut header_left = 0;
    let mut n = 0;
    for (index, raw) in text.lines().enumerate() {
        n = index + 1;
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        if page_header(raw) {
            header_left = 2;
            subcase = None;
            continue;
        }
        let t = body(raw).trim();
        let head = heading(t);
        if header_left > 0 && head.is_none() {
            header_left -= 1;
            if let Some(s) = subcase_label(t) {
                subcase = Some(s);
            }
            continue;
        }
        header_left = 0;
        if let Some(h) = head {
            if let State::Matrix {
                kind,
                heading,
                rows,
            } = &state
            {
                return unfinished(*kind, *heading, rows.len(), n);
            }
            let tables = f06.subcases.entry(subcase).or_default();
            state = match h {
                Heading::CaseControl => State::CaseControl,
                Heading::Eigen => {
                    open(&mut tables.eigenvalues, n);
                    State::Rows(RowTable::Eigen)
                }
                Heading::Participation => {
                    open(&mut tables.participation, n);
                    State::Rows(RowTable::Participation)
                }
                Heading::Effective => {
                    open(&mut tables.effective_mass, n);
                    State::Rows(RowTable::Effective)
                }
                Heading::ASet => State::Matrix {
                    kind: MatrixKind::ASet,
                    heading: n,
                    rows: vec![],
                },
                Heading::WeightGenerator => {
                    f06.weight_generator = None;
                    State::Matrix {
                        kind: MatrixKind::Mo,
                        heading: n,
                        rows: vec![],
                    }
                }
            };
            continue;
        }
        // The MEFFMASS summary names its reference point once per subcase.
        if let Some(rest) = squeezed(t).strip_prefix("AT REFERENCE POINT ") {
            if let Some(point) = rest.split_whitespace().next() {
                f06.subcases.entry(subcase).or_default().meff_reference =
                    Some((point.to_string(), n));
            }
            continue;
        }
        state = match state {
            State::Outside => State::Outside,
            State::CaseControl => case_control_line(&mut f06, t, n)?,
            State::Rows(which) => {
                let tables = f06.subcases.entry(subcase).or_default();
                row(tables, which, t, n)?
            }
            State::Matrix {
                kind,
                heading,
                mut rows,
            } => {
                if t.is_empty() || t.starts_with("***") || squeezed(t) == "M O" {
                    State::Matrix {
                        kind,
                        heading,
                        rows,
                    }
                } else if let Some(point) = t.strip_prefix("REFERENCE POINT =") {
                    if kind == MatrixKind::Mo {
                        f06.weight_generator = Some(WeightGenerator {
                            line: heading,
                            reference_point: point.trim().to_string(),
                            mo: empty_matrix(heading),
                        });
                    }
                    State::Matrix {
                        kind,
                        heading,
                        rows,
                    }
                } else if let Some(inner) = t.strip_prefix('*').and_then(|r| r.strip_suffix('*')) {
                    let tokens: Vec<&str> = inner.split_whitespace().collect();
                    let name = match kind {
                        MatrixKind::ASet => A_SET,
                        MatrixKind::Mo => "the weight generator's MO",
                    };
                    if tokens.len() != 6 {
                        return error(
                            n,
                            format!(
                                "row {} of {name} has {} numbers, not 6",
                                rows.len() + 1,
                                tokens.len()
                            ),
                        );
                    }
                    let cols = ["T1", "T2", "T3", "R1", "R2", "R3"];
                    rows.push((numbers(&tokens, n, name, &cols)?, n));
                    if rows.len() == 6 {
                        finish(&mut f06, subcase, kind, heading, &rows);
                        State::Outside
                    } else {
                        State::Matrix {
                            kind,
                            heading,
                            rows,
                        }
                    }
                } else {
                    return unfinished(kind, heading, rows.len(), n);
                }
            }
        };
    }
    if let State::Matrix {
        kind,
        heading,
        rows,
    } = &state
    {
        return unfinished(*kind, *heading, rows.len(), n);
    }
    f06.lines = n;
    Ok(f06)
}

fn empty_matrix(line: usize) -> Matrix {
    Matrix {
        line,
        row_lines: [0; 6],
        m: [[Num {
            value: 0.0,
            half_ulp: 0.0,
        }; 6]; 6],
    }
}

fn finish(
    f06: &mut F06,
    subcase: Option<u32>,
    kind: MatrixKind,
    heading: usize,
    rows: &[([Num; 6], usize)],
) {
    let mut matrix = empty_matrix(heading);
    for (i, (r, line)) in rows.iter().enumerate().take(6) {
        matrix.m[i] = *r;
        matrix.row_lines[i] = *line;
    }
    match kind {
        MatrixKind::ASet => {
            f06.subcases.entry(subcase).or_default().a_set = Some(matrix);
        }
        MatrixKind::Mo => {
            let reference_point = f06
                .weight_generator
                .take()
                .map_or_else(|| "0".to_string(), |w| w.reference_point);
            f06.weight_generator = Some(WeightGenerator {
                line: heading,
                reference_point,
                mo: matrix,
            });
        }
    }
}

fn unfinished<T>(
    kind: MatrixKind,
    heading: usize,
    rows: usize,
    line: usize,
) -> Result<T, ParseError> {
    let name = match kind {
        MatrixKind::ASet => A_SET.to_string(),
        MatrixKind::Mo => format!("the MO matrix of {WEIGHT_GENERATOR}"),
    };
    error(
        line,
        format!("{name} (line {heading}) ends after {rows} of its 6 rows: is the file truncated?"),
    )
}

/// One line inside the case control echo: `COUNT  TEXT`, until `BEGIN BULK`.
fn case_control_line(f06: &mut F06, t: &str, n: usize) -> Result<State, ParseError> {
    if t.is_empty() || t == "COMMAND" || t == "COUNT" {
        return Ok(State::CaseControl);
    }
    let Some((count, text)) = t.split_once(char::is_whitespace) else {
        return Ok(State::Outside);
    };
    if count.parse::<u32>().is_err() {
        return Ok(State::Outside);
    }
    let text = text.trim();
    if squeezed(text)
        .to_ascii_uppercase()
        .starts_with("BEGIN BULK")
    {
        return Ok(State::Outside);
    }
    if f06.case_control.len() >= MAX_ROWS {
        return error(n, format!("more than {MAX_ROWS} case control lines"));
    }
    f06.case_control.push(CaseLine {
        line: n,
        text: text.to_string(),
    });
    Ok(State::CaseControl)
}

/// One line inside a per-mode table: a row, a heading line, `TOTAL`, or the table's end.
fn row(tables: &mut Subcase, which: RowTable, t: &str, n: usize) -> Result<State, ParseError> {
    let same = Ok(State::Rows(which));
    if t.is_empty() || t.starts_with("MODE") || t.starts_with("NO.") || t.starts_with("TOTAL") {
        return same;
    }
    let tokens: Vec<&str> = t.split_whitespace().collect();
    let Some(mode) = tokens.first().and_then(|w| w.parse::<u32>().ok()) else {
        return Ok(State::Outside);
    };
    match which {
        RowTable::Eigen => {
            if tokens.len() != 7 {
                return error(
                    n,
                    format!(
                        "mode {mode} of {EIGENVALUES} has {} fields, not 7 (MODE NO., \
                         EXTRACTION ORDER, EIGENVALUE, RADIANS, CYCLES, GENERALIZED MASS, \
                         GENERALIZED STIFFNESS): is the file truncated?",
                        tokens.len()
                    ),
                );
            }
            let cols = [
                "EIGENVALUE",
                "RADIANS",
                "CYCLES",
                "GENERALIZED MASS",
                "GENERALIZED STIFFNESS",
            ];
            let v = numbers(&tokens[2..], n, EIGENVALUES, &cols)?;
            push_row(
                &mut tables.eigenvalues,
                n,
                EIGENVALUES,
                EigenRow {
                    line: n,
                    mode,
                    radians: v[1],
                    cycles: v[2],
                    generalized_mass: v[3],
                },
            )?;
        }
        RowTable::Participation | RowTable::Effective => {
            let name = if which == RowTable::Participation {
                PARTICIPATION
            } else {
                EFFECTIVE_MASS
            };
            if tokens.len() != 8 {
                return error(
                    n,
                    format!(
                        "mode {mode} of {name} has {} fields, not 8 (MODE NO., FREQUENCY, T1, \
                         T2, T3, R1, R2, R3): is the file truncated?",
                        tokens.len()
                    ),
                );
            }
            let cols = ["FREQUENCY", "T1", "T2", "T3", "R1", "R2", "R3"];
            let v = numbers(&tokens[1..], n, name, &cols)?;
            let slot = if which == RowTable::Participation {
                &mut tables.participation
            } else {
                &mut tables.effective_mass
            };
            push_row(
                slot,
                n,
                name,
                ModeRow {
                    line: n,
                    mode,
                    cycles: v[0],
                    values: [v[1], v[2], v[3], v[4], v[5], v[6]],
                },
            )?;
        }
    }
    same
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fortran_numbers() {
        let v = |s: &str| number(s).map(|n| n.value);
        assert_eq!(v("1.234567E+02"), Some(123.4567));
        assert_eq!(v("-1.2E-03"), Some(-0.0012));
        assert_eq!(v("1.234567+02"), Some(123.4567));
        assert_eq!(v("-1.2-03"), Some(-0.0012));
        assert_eq!(v("1.5D+01"), Some(15.0));
        assert_eq!(v("0.0"), Some(0.0));
        assert_eq!(v("7"), Some(7.0));
        for bad in [
            "NaN",
            "nan",
            "inf",
            "1.0E+999",
            "**********",
            "1.2.3",
            "E+02",
            "1.0E",
            "-",
            "",
        ] {
            assert_eq!(v(bad), None, "{bad}");
        }
        let h = number("1.234567E+02").unwrap().half_ulp;
        assert!((h - 0.5e-4).abs() < 1e-18, "{h}");
    }

    #[test]
    fn page_headers_and_labels() {
        assert!(page_header(
            "1    TITLE                     JULY   8, 2014  MD NASTRAN   4/27/11   PAGE    10"
        ));
        assert!(!page_header("1News file -  (April 5, 2011):"));
        assert_eq!(subcase_label("      SUBCASE 2   "), Some(2));
        assert_eq!(subcase_label("DEFAULT"), None);
    }
}
