//! `cargo xtask import nastran`: the fixtures of `tests/fixtures/nastran/` (our own lumped-mass
//! models in MD Nastran's SOL 103 layout, with their unrounded values in `*.expect.json`) and
//! the malformed corpus of `tests/corpus/nastran/`.
//!
//! The written file is read back with `toml` and compared with the f06's printed numbers
//! (bit for bit: the import writes what it parsed) and with the model behind the fixture (to
//! the printed digits), which checks the move of the weight generator's MO to A
//! independently of the code. Every refusal must write nothing.

mod common;

use std::path::{Path, PathBuf};
use xtask::import::{NastranArgs, Units, import_nastran};

fn fixture(name: &str) -> PathBuf {
    common::repository()
        .join("tests/fixtures/nastran")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plates-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

fn args(file: &Path, out: &Path) -> NastranArgs {
    NastranArgs {
        file: file.to_path_buf(),
        out: Some(out.to_path_buf()),
        subcase: None,
        grid_location: None,
        units: Units {
            length: "m".into(),
            mass: "kg".into(),
        },
    }
}

fn f64s(v: &toml::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_float().unwrap())
        .collect()
}

fn matrix(v: &toml::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(f64s).collect()
}

fn json_matrix(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// Equal to 7 printed significant digits, relative to the largest entry of the row: the
/// model's exact zeros come out of the eigen solver as 1e-17 and are printed as such.
fn close_rows(got: &[f64], want: &[f64], what: &str) {
    let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-6 * w.abs() + 2e-6 * scale,
            "{what}[{i}]: {g} written, {w} in the model"
        );
    }
}

/// The numbers of the rows of the f06 table under `heading` with `fields` whitespace fields
/// (first field a mode number), across page breaks: an independent, plain reading of the
/// fixture (not a general f06 reader).
fn printed_rows(text: &str, heading: &str, fields: usize) -> Vec<Vec<f64>> {
    let mut rows = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        let t = line.get(1..).unwrap_or("").trim();
        if t == heading {
            inside = true;
            continue;
        }
        let tokens: Vec<&str> = t.split_whitespace().collect();
        if inside && tokens.len() == fields && tokens[0].parse::<u32>().is_ok() {
            rows.push(tokens[1..].iter().map(|x| x.parse().unwrap()).collect());
        } else if t.starts_with("TOTAL") {
            // The MEFFMASS tables end with their TOTAL row; the fixture has no other rows
            // of 7 fields after the eigenvalues.
            inside = false;
        }
    }
    rows
}

fn import_ok(a: &NastranArgs) -> (String, toml::Table) {
    let summary = import_nastran(a).unwrap_or_else(|f| panic!("{}", f.message));
    let text = std::fs::read_to_string(a.out.as_ref().unwrap()).unwrap();
    // Every file the import writes is one the spec's modal-data reader accepts.
    if let Err(e) = model_spec::parse_modal_str("imported.modal.toml", &text) {
        panic!("the reader refuses the written file:\n{e}\n{text}");
    }
    (
        summary,
        text.parse::<toml::Table>()
            .expect("the written file is TOML"),
    )
}

#[test]
fn boom_numbers_are_the_printed_tables_and_the_model() {
    let f06 = fixture("boom.f06");
    let out = scratch("boom.modal.toml");
    let (summary, doc) = import_ok(&args(&f06, &out));
    let text = std::fs::read_to_string(&f06).unwrap();
    let expect: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("boom.expect.json")).unwrap())
            .unwrap();

    assert_eq!(doc["format"].as_integer(), Some(1));
    assert_eq!(doc["interface"].as_str(), Some("GRID 101"));
    assert_eq!(doc["source"].as_str(), Some("boom.f06, SUBCASE 1"));
    assert_eq!(doc["units"]["length"].as_str(), Some("m"));
    assert_eq!(doc["units"]["mass"].as_str(), Some("kg"));

    let modes = doc["mode"].as_array().unwrap();
    // 9 modes over two pages of the eigenvalue table.
    let eigen = printed_rows(&text, "R E A L   E I G E N V A L U E S", 7);
    let mpf = printed_rows(&text, "MODAL PARTICIPATION FACTORS", 8);
    let eff = printed_rows(&text, "MODAL EFFECTIVE MASS", 8);
    assert_eq!(
        (modes.len(), eigen.len(), mpf.len(), eff.len()),
        (9, 9, 9, 9)
    );
    let want = expect["modes"].as_array().unwrap();
    let mut previous = 0.0;
    for (k, m) in modes.iter().enumerate() {
        let omega = m["frequency"].as_float().unwrap();
        let gm = m["generalized_mass"].as_float().unwrap();
        let p = f64s(&m["participation"]);
        // Bit for bit what the f06 prints (EXTRACTION ORDER, EIGENVALUE, RADIANS, ...).
        assert_eq!(omega, eigen[k][2], "mode {k} RADIANS");
        assert_eq!(gm, eigen[k][4], "mode {k} GENERALIZED MASS");
        assert_eq!(p, mpf[k][1..].to_vec(), "mode {k} MPF");
        assert!(omega > previous, "ascending frequencies");
        previous = omega;
        // The model behind the fixture, to the printed digits.
        let w = &want[k];
        close_rows(
            &[omega, gm],
            &[
                w["frequency"].as_f64().unwrap(),
                w["generalized_mass"].as_f64().unwrap(),
            ],
            "mode",
        );
        let wp: Vec<f64> = w["participation"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        close_rows(&p, &wp, &format!("mode {k} participation"));
        // The recomputed effective mass m_k MPF^2 equals the file's MODAL EFFECTIVE MASS.
        for i in 0..6 {
            let recomputed = gm * p[i] * p[i];
            let printed = eff[k][1 + i];
            assert!(
                (recomputed - printed).abs() <= 2e-6 * printed.abs() + 5e-7 * 1e-6,
                "mode {k} dof {i}: {recomputed} vs {printed}"
            );
        }
    }
    // M_A^free as printed; M_A^all is MO moved from the origin to A (the model's matrix about A).
    let free = matrix(&doc["mass"]["free"]);
    let all = matrix(&doc["mass"]["all"]);
    let want_free = json_matrix(&expect["free"]);
    let want_all = json_matrix(&expect["all"]);
    for i in 0..6 {
        close_rows(&free[i], &want_free[i], "free");
        close_rows(&all[i], &want_all[i], "all");
        for j in 0..6 {
            assert_eq!(all[i][j], all[j][i], "M_A^all symmetric");
            assert_eq!(free[i][j], free[j][i], "M_A^free symmetric");
        }
    }
    // The summary: the location from the first moments, the fractions (all modes: 1).
    assert!(summary.contains("from the first moments"), "{summary}");
    assert!(
        summary.contains("GRID 101 sits at (1, 0.49999999999999994, -0.25) m"),
        "{summary}"
    );
    assert!(
        summary.contains("T1 1.000000") && summary.contains("R3 1.000000"),
        "{summary}"
    );
    assert!(
        summary.contains("Nastran does not record units"),
        "{summary}"
    );
    assert!(summary.contains("MODAL EFFECTIVE MASS as printed") && summary.contains("recomputed"));
}

#[test]
fn mass_on_the_clamped_grid_needs_the_grid_location() {
    let f06 = fixture("boom_mass_at_a.f06");
    let out = scratch("mass_at_a.modal.toml");
    let mut a = args(&f06, &out);
    let f = import_nastran(&a).unwrap_err();
    assert_eq!(f.status, 2);
    assert!(
        f.message.contains("pass --grid-location X,Y,Z"),
        "{}",
        f.message
    );
    assert!(
        f.message
            .contains("translational mass 4.8 (MO), the A-set 4.3"),
        "{}",
        f.message
    );
    assert!(!out.exists(), "nothing written on error");

    a.grid_location = Some(xtask::import::Location([1.0, 0.5, -0.25]));
    let (summary, doc) = import_ok(&a);
    assert!(summary.contains("given by --grid-location"), "{summary}");
    let expect: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("boom_mass_at_a.expect.json")).unwrap(),
    )
    .unwrap();
    let all = matrix(&doc["mass"]["all"]);
    let want_all = json_matrix(&expect["all"]);
    assert_eq!(
        want_all[0][0], 4.8,
        "the fixture has 0.5 on the clamped grid"
    );
    for i in 0..6 {
        close_rows(&all[i], &want_all[i], "all");
    }
    // A wrong location moves M^all to the wrong point, where it no longer contains the
    // elastic part: refused, nothing written.
    std::fs::remove_file(&out).unwrap();
    a.grid_location = Some(xtask::import::Location([0.0, 0.0, 0.0]));
    let f = import_nastran(&a).unwrap_err();
    assert!(f.message.contains("check --grid-location"), "{}", f.message);
    assert!(!out.exists(), "nothing written on error");
}

#[test]
fn subcases_are_chosen_or_listed() {
    let f06 = fixture("two_subcases.f06");
    let out = scratch("two.modal.toml");
    let mut a = args(&f06, &out);
    let f = import_nastran(&a).unwrap_err();
    assert_eq!(f.status, 2);
    assert!(
        f.message
            .contains("2 subcases have eigenvalues (1, 2); choose one with --subcase N"),
        "{}",
        f.message
    );
    assert!(!out.exists());
    for (n, modes) in [(1, 9), (2, 8)] {
        a.subcase = Some(n);
        let (summary, doc) = import_ok(&a);
        assert_eq!(doc["mode"].as_array().unwrap().len(), modes, "SUBCASE {n}");
        assert_eq!(
            doc["source"].as_str(),
            Some(format!("two_subcases.f06, SUBCASE {n}").as_str())
        );
        assert!(summary.contains(&format!("METHOD = {n}")), "{summary}");
    }
    a.subcase = Some(3);
    let f = import_nastran(&a).unwrap_err();
    assert!(
        f.message
            .contains("no SUBCASE 3 with eigenvalues; the subcases with eigenvalues are: 1, 2"),
        "{}",
        f.message
    );
}

struct Expect {
    line: usize,
    fragments: Vec<String>,
}

fn expectation(first: &str) -> Result<Expect, String> {
    let rest = first
        .strip_prefix("# expect: line=")
        .ok_or("must start with `# expect: line=`")?;
    let (line, fragment) = rest
        .split_once(" fragment=")
        .ok_or("missing ` fragment=`")?;
    Ok(Expect {
        line: line.parse().map_err(|_| "bad line=")?,
        fragments: fragment
            .trim_end()
            .split(" ... ")
            .map(str::to_string)
            .collect(),
    })
}

#[test]
fn every_malformed_f06_is_refused_where_expected_and_writes_nothing() {
    let dir = common::repository().join("tests/corpus/nastran");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "f06"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "at least 8 cases, found {}", files.len());
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let expect = match expectation(text.lines().next().unwrap_or("")) {
            Ok(e) => e,
            Err(why) => {
                failures.push(format!("{name}: bad header: {why}"));
                continue;
            }
        };
        let out = scratch(&format!("{name}.modal.toml"));
        let message = match import_nastran(&args(path, &out)) {
            Ok(_) => {
                failures.push(format!("{name}: accepted"));
                continue;
            }
            Err(f) => {
                assert_eq!(f.status, 2, "{name}");
                f.message
            }
        };
        assert!(!out.exists(), "{name}: an output file was written");
        let shown = path.display().to_string();
        let tag = if expect.line == 0 {
            format!("{shown}: error: ")
        } else {
            format!("{shown}:{}: error: ", expect.line)
        };
        let mut rest = message.strip_prefix(&tag);
        for fragment in &expect.fragments {
            rest = rest.and_then(|r| r.find(fragment.as_str()).map(|i| &r[i + fragment.len()..]));
        }
        if rest.is_none() {
            failures.push(format!(
                "{name}: expected `{tag}` and {:?}; got:\n{message}",
                expect.fragments
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn the_command_line_refuses_bad_options_and_writes_on_success() {
    let repo = common::repository();
    let out = scratch("cli.modal.toml");
    let f06 = fixture("boom.f06");
    let run = |extra: &[&str]| {
        let mut all = vec![
            "import",
            "nastran",
            f06.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        all.extend_from_slice(extra);
        common::xtask(&repo, &all)
    };
    let bad = run(&["--units", "furlong,kg"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("length `furlong`"));
    let bad = run(&["--grid-location", "1,2"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(!out.exists());
    let good = run(&["--units", "mm,t", "--grid-location", "1,0.5,-0.25"]);
    assert!(
        good.status.success(),
        "{}",
        String::from_utf8_lossy(&good.stderr)
    );
    let doc: toml::Table = std::fs::read_to_string(&out).unwrap().parse().unwrap();
    assert_eq!(doc["units"]["length"].as_str(), Some("mm"));
    assert_eq!(doc["units"]["mass"].as_str(), Some("t"));
    assert!(String::from_utf8_lossy(&good.stdout).contains("wrote "));
}

#[test]
fn hostile_text_is_refused_without_panicking() {
    use xtask::import::nastran::{Options, import_str};
    let boom = std::fs::read_to_string(fixture("boom.f06")).unwrap();
    let o = Options::default();
    for cut in (0..boom.len()).step_by(997) {
        let _ = import_str("cut.f06", &boom[..cut], &o);
    }
    for text in [
        "",
        "\n\n",
        "1 PAGE 1\n",
        "\u{0}\u{ff}",
        "  R E A L   E I G E N V A L U E S\n  1 1 1 1 1 1 1\n",
    ] {
        assert!(import_str("x.f06", text, &o).is_err());
    }
    // 1.234567+02 without the E parses: the same fixture written that way imports.
    let no_e = boom.replace("E+", "+").replace("E-", "-");
    let got = import_str("no_e.f06", &no_e, &o).expect("E-less exponents");
    let want = import_str("boom.f06", &boom, &o).unwrap();
    assert_eq!(got.modal.modes, want.modal.modes);
}
