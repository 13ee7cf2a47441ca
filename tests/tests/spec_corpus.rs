//! The malformed-spec corpus and the robustness of spec loading.
//!
//! Every file in `tests/corpus/malformed/` goes through `xtask::spec::load_spec`, the code
//! path of `cargo xtask spec`, and must fail with exit status 2 and a diagnostic matching the
//! file's `# expect:` header (see `tests/corpus/README.md`). The other tests check the
//! committed specs, hostile input (empty, binary, non-UTF-8, huge, deeply nested, truncated),
//! that all errors of a file are reported together, warnings, positions and the E/h/nu path.

use model_spec::{Severity, parse_str};
use std::path::{Path, PathBuf};
use xtask::spec::load_spec;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn corpus_dir() -> PathBuf {
    root().join("corpus").join("malformed")
}

fn committed(name: &str) -> PathBuf {
    plate_tests::specs::path(name)
}

/// A scratch file in the system temp dir, removed on drop.
struct TempFile(PathBuf);

impl TempFile {
    fn new(name: &str, bytes: &[u8]) -> TempFile {
        let path =
            std::env::temp_dir().join(format!("plate-spec-corpus-{}-{name}", std::process::id()));
        std::fs::write(&path, bytes).expect("write a temp file");
        TempFile(path)
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Deterministic pseudo-random bytes (xorshift64*).
fn noise(len: usize, mut seed: u64) -> Vec<u8> {
    let mut out = Vec::with_capacity(len);
    while out.len() < len {
        seed ^= seed >> 12;
        seed ^= seed << 25;
        seed ^= seed >> 27;
        out.extend_from_slice(&seed.wrapping_mul(0x2545_F491_4F6C_DD1D).to_le_bytes());
    }
    out.truncate(len);
    out
}

/// Loads `path` through the CLI path and returns the failure message, asserting status 2.
fn refused(path: &Path) -> String {
    match load_spec(path) {
        Ok(spec) => panic!("{} was accepted: {spec:?}", path.display()),
        Err(f) => {
            assert_eq!(f.status, 2, "{}: exit status for bad input", path.display());
            assert!(!f.message.is_empty());
            f.message
        }
    }
}

struct Expect {
    line: usize,
    key: String,
    fragment: String,
}

/// Parses `# expect: line=N key=K fragment=TEXT` (the fragment runs to the end of the line).
fn expectation(first_line: &str) -> Result<Expect, String> {
    let rest = first_line
        .strip_prefix("# expect:")
        .ok_or("the first line must start with `# expect:`")?;
    let (head, fragment) = rest.split_once("fragment=").ok_or("missing `fragment=`")?;
    let mut line = None;
    let mut key = None;
    for word in head.split_whitespace() {
        match word.split_once('=') {
            Some(("line", n)) => line = n.parse().ok(),
            Some(("key", k)) => key = Some(k.to_string()),
            _ => return Err(format!("unexpected `{word}` in the header")),
        }
    }
    Ok(Expect {
        line: line.ok_or("missing or bad `line=`")?,
        key: key.ok_or("missing `key=`")?,
        fragment: fragment.trim_end().to_string(),
    })
}

#[test]
fn every_malformed_spec_is_refused_with_the_expected_diagnostic() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(corpus_dir())
        .expect("read tests/corpus/malformed")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 30,
        "the corpus needs at least 30 cases, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for path in &files {
        let bytes = std::fs::read(path).expect("read a corpus file");
        let first = String::from_utf8_lossy(bytes.split(|&b| b == b'\n').next().unwrap_or(&[]))
            .into_owned();
        let name = path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let expect = match expectation(&first) {
            Ok(e) => e,
            Err(why) => {
                failures.push(format!("{name}: bad header: {why}"));
                continue;
            }
        };
        let message = refused(path);
        let shown = path.display().to_string();
        let line_tag = format!("{shown}:{}:", expect.line);
        let key_tag = format!("`{}`:", expect.key);
        let hit = message.lines().any(|l| {
            l.starts_with(&line_tag)
                && l.contains(" error: ")
                && l.contains(&key_tag)
                && l.contains(&expect.fragment)
        });
        if !hit {
            failures.push(format!(
                "{name}: expected an error at line {} for `{}` containing {:?}; got:\n{message}",
                expect.line, expect.key, expect.fragment
            ));
        }
        assert!(message.contains(&name), "{name}: the file name is missing");
    }
    assert!(
        failures.is_empty(),
        "{} of {} corpus cases failed:\n\n{}",
        failures.len(),
        files.len(),
        failures.join("\n\n")
    );
}

#[test]
fn committed_specs_load_without_errors_or_warnings() {
    for name in ["paper.toml", "three-plates.toml"] {
        let path = committed(name);
        let (_, warnings) = model_spec::load(&path).unwrap_or_else(|e| panic!("{name}:\n{e}"));
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
        assert!(load_spec(&path).is_ok());
    }
    let paper = load_spec(&committed("paper.toml")).unwrap();
    assert_eq!(paper.name, "paper");
    assert_eq!(paper.formulation, model_spec::Formulation::Paper);
    assert_eq!(paper.dim(), 16);
    assert_eq!(paper.plates[1].determinant(), -1.0);

    let three = load_spec(&committed("three-plates.toml")).unwrap();
    assert_eq!(three.name, "three_plates");
    assert_eq!(three.formulation, model_spec::Formulation::Consistent);
    assert_eq!(three.plates.len(), 3);
    assert_eq!(three.plates[2].modes, [2, 3]);
    assert_eq!(three.dim(), 12 + 2 * (1 + 1 + 6));
    // Axes are stored exactly as written.
    assert_eq!(three.plates[2].axes[0], [0.36, 0.8, -0.48]);
    assert!(approx::abs_diff_eq!(
        three.plates[2].determinant(),
        1.0,
        epsilon = 1e-12
    ));
    // The first two plates are the paper's.
    assert_eq!(three.plates[..2], paper.plates[..]);
}

#[test]
fn stiffness_from_youngs_modulus_thickness_and_poisson_ratio() {
    let three = load_spec(&committed("three-plates.toml")).unwrap();
    let p = &three.plates[2];
    let expected = (1400.0f64 * 0.1f64.powi(3) / (12.0 * 0.8 * (1.0 - 0.3f64.powi(2)))).sqrt();
    assert!(
        approx::abs_diff_eq!(p.stiffness, expected, epsilon = 1e-15),
        "{}",
        p.stiffness
    );

    // E h^3 / (12 rho (1 - nu^2)) = 12 * 1 / (12 * 1 * 1) = 1 exactly, so a = 1; integers
    // are accepted for every number.
    let text = spec_with_plate(
        "youngs_modulus = 12\nthickness = 1\npoisson_ratio = 0\ndensity = 1",
        "axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]",
    );
    let (spec, _) = parse_str("mat.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec.plates[0].stiffness, 1.0);
    // nu = 0.6 is outside (-1, 0.5).
    let bad = text.replace("poisson_ratio = 0\n", "poisson_ratio = 0.6\n");
    let e = parse_str("mat.toml", &bad).unwrap_err();
    assert!(e.0.iter().any(|d| d.key == "plate[1].poisson_ratio"), "{e}");
}

/// A small valid spec with one plate whose material and orientation lines are given.
fn spec_with_plate(material: &str, orientation: &str) -> String {
    format!(
        "name = \"t\"\nformulation = \"consistent\"\n[body]\ninertia = [1, 2, 3]\n\
         [control]\nk = 1\nalpha = [1, 1, 1]\n[[plate]]\nname = \"p\"\nsize = [1, 2]\n\
         offset = [0, 1, 0]\n{orientation}\n{material}\nmodes = [2, 2]\n"
    )
}

#[test]
fn orientation_presets_and_axis_angle() {
    let inverted = spec_with_plate("density = 1\nstiffness = 0.5", "orientation = \"inverted\"");
    let (spec, _) = parse_str("o.toml", &inverted).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        spec.plates[0].axes,
        [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]
    );
    let turned = spec_with_plate(
        "density = 1\nstiffness = 0.5",
        "axis_angle = { axis = [0, 0, 5], degrees = 90 }",
    );
    let (spec, _) = parse_str("o.toml", &turned).unwrap_or_else(|e| panic!("{e}"));
    let axes = spec.plates[0].axes;
    let expected = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    for (a, b) in axes.iter().flatten().zip(expected.iter().flatten()) {
        assert!(approx::abs_diff_eq!(a, b, epsilon = 1e-15), "{axes:?}");
    }
}

#[test]
fn empty_file_is_an_error() {
    let f = TempFile::new("empty.toml", b"");
    let message = refused(&f.0);
    assert!(message.contains("missing key `name`"), "{message}");
    assert!(message.contains(":1:1: error: "), "{message}");
}

#[test]
fn binary_file_is_an_error() {
    for seed in 1..=20u64 {
        let f = TempFile::new(&format!("binary-{seed}.toml"), &noise(4096, seed));
        refused(&f.0);
    }
}

#[test]
fn invalid_utf8_is_an_error_at_the_bad_byte() {
    let f = TempFile::new("latin1.toml", b"name = \"paper\"\n# caf\xe9\n");
    let message = refused(&f.0);
    assert!(
        message.contains(":2:6: error: `(file)`: expected UTF-8 text"),
        "{message}"
    );
}

#[test]
fn huge_garbage_file_is_an_error() {
    let mut bytes = noise(20 << 20, 7);
    for b in &mut bytes {
        // Printable-ish garbage with many TOML metacharacters.
        *b = b"ab = [1.\"]#\n{,}x"[(*b % 16) as usize];
    }
    let f = TempFile::new("huge.toml", &bytes);
    let message = refused(&f.0);
    assert!(message.contains("at most"), "{message}");
    // The same text through `parse_str`, and a garbage file just under the size limit, which
    // the TOML parser does see.
    let text = String::from_utf8(bytes).unwrap();
    assert!(parse_str("huge.toml", &text).is_err());
    let under = &text[..model_spec::MAX_SPEC_BYTES - 1];
    assert!(parse_str("under.toml", under).is_err());
    let f = TempFile::new("under.toml", under.as_bytes());
    refused(&f.0);
}

#[test]
fn deeply_nested_arrays_are_an_error() {
    let depth = 200_000;
    let text = format!("x = {}{}\n", "[".repeat(depth), "]".repeat(depth));
    let e = parse_str("deep.toml", &text).unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
    let text = format!("x = {}\n", "[".repeat(depth));
    assert!(parse_str("deep.toml", &text).is_err());
    let text = format!("x = {}\n", "{ a = ".repeat(depth));
    assert!(parse_str("deep.toml", &text).is_err());
}

#[test]
fn truncated_and_mutated_specs_never_panic() {
    let text = std::fs::read_to_string(committed("three-plates.toml")).unwrap();
    for end in (0..text.len()).filter(|&i| text.is_char_boundary(i)) {
        let _ = parse_str("cut.toml", &text[..end]);
    }
    let bytes = text.as_bytes();
    for (i, sub) in noise(3000, 99).chunks(2).enumerate() {
        let mut b = bytes.to_vec();
        let at = (sub[0] as usize * 256 + sub[1] as usize + i) % b.len();
        b[at] = b"[]=\"{},.#\n-0e9x_ "[(sub[0] % 17) as usize];
        if let Ok(t) = std::str::from_utf8(&b) {
            let _ = parse_str("mut.toml", t);
        }
    }
}

#[test]
fn all_errors_of_a_file_are_reported_at_once() {
    let text = std::fs::read_to_string(committed("paper.toml"))
        .unwrap()
        .replacen("inertia = [1.0, 1.0, 1.0]", "inertia = [1.0, -1.0, 1.0]", 1)
        .replacen("density = 1.0", "densty = 1.0\ndensity = 1.0", 1)
        .replacen("modes = [1, 1]", "modes = [1, 33]", 1);
    let e = parse_str("three.toml", &text).unwrap_err();
    let keys: Vec<&str> = e.0.iter().map(|d| d.key.as_str()).collect();
    assert_eq!(
        keys,
        ["body.inertia[2]", "plate[1].densty", "plate[1].modes[2]"],
        "{e}"
    );
    assert!(e.0.iter().all(|d| d.severity == Severity::Error));
    // In file order.
    assert!(e.0.windows(2).all(|w| w[0].line < w[1].line), "{e}");
}

#[test]
fn zero_gains_are_warnings_not_errors() {
    let text = std::fs::read_to_string(committed("paper.toml"))
        .unwrap()
        .replacen("k = 5.0", "k = 0", 1)
        .replacen("alpha = [1.0, 1.0, 1.0]", "alpha = [1.0, 0.0, 1.0]", 1);
    let (spec, warnings) = parse_str("zero.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec.control.k, 0.0);
    assert_eq!(spec.control.alpha, [1.0, 0.0, 1.0]);
    let keys: Vec<&str> = warnings.iter().map(|d| d.key.as_str()).collect();
    assert_eq!(keys, ["control.k", "control.alpha[2]"]);
    assert!(warnings.iter().all(|d| d.severity == Severity::Warning));
    assert!(
        warnings[0]
            .to_string()
            .starts_with("zero.toml:10:5: warning: `control.k`: ")
    );
    // The CLI path accepts it too.
    let f = TempFile::new("zero.toml", text.as_bytes());
    assert!(load_spec(&f.0).is_ok());
}

#[test]
fn line_and_column_of_a_value_on_line_seven() {
    let text = "name = \"t\"\nformulation = \"paper\"\n[body]\ninertia = [1, 1, 1]\n\
                [control]\nk = 1\n  alpha = [1, 1, -2.5]\n";
    let e = parse_str("pos.toml", text).unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
    let d = &e.0[0];
    assert_eq!((d.line, d.column), (7, 18), "{d}");
    assert_eq!(d.key, "control.alpha[3]");
    assert_eq!(
        d.to_string(),
        "pos.toml:7:18: error: `control.alpha[3]`: expected a gain >= 0, found `-2.5`"
    );
}

#[test]
fn missing_file_and_directory_are_input_errors() {
    let missing = root().join("corpus").join("no-such-file.toml");
    let message = refused(&missing);
    // No position for a file that is not there, and the operating system's reason.
    let shown = missing.display().to_string();
    assert!(
        message.starts_with(&format!("{shown}: error: cannot read the file: ")),
        "{message}"
    );
    assert!(message.contains("No such file or directory"), "{message}");
    assert!(!message.contains(":1:1"), "{message}");
    let message = refused(&corpus_dir());
    assert!(message.contains("directory"), "{message}");
    assert!(!message.contains(":1:1"), "{message}");
}

/// A near miss of a known key (`stifness` beside `poisson_ratio`) is the only error: none is
/// derived from the absence of the key it misspells, and no precision hint is given to axes
/// that rounding does not explain.
#[test]
fn a_near_miss_is_the_only_error_and_skewed_axes_get_no_precision_hint() {
    let message = refused(&corpus_dir().join("unknown-key-near-miss-with-companion.toml"));
    let errors: Vec<&str> = message.lines().filter(|l| l.contains(" error: ")).collect();
    assert_eq!(errors.len(), 1, "{message}");
    assert!(errors[0].contains("did you mean `stiffness`?"), "{message}");
    assert!(!message.contains("missing key"), "{message}");

    let message = refused(&corpus_dir().join("axes-skewed.toml"));
    assert!(!message.contains("full precision"), "{message}");
    let message = refused(&corpus_dir().join("axes-rounded.toml"));
    assert!(message.contains("full precision"), "{message}");
}
