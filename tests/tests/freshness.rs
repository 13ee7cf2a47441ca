//! The committed generated code is what the generator produces now, byte for byte, and the
//! generator is deterministic.

use plate_tests::specs::root;
use std::path::Path;

#[test]
fn committed_models_are_up_to_date() {
    let stale = xtask::generate::stale_files(root()).expect("the generator runs");
    assert!(
        stale.is_empty(),
        "these files were not up-to-date, run `cargo xtask gen`: {stale:?}"
    );
}

#[test]
fn generation_is_deterministic() {
    // Both forms: the table form lays out blocks and sums from maps that must not leak
    // their iteration order into the text.
    for spec in [
        plate_tests::specs::three_plates(),
        plate_tests::specs::three_plates_6x6(),
        plate_tests::specs::four_plates(),
    ] {
        let a = derive::generate(&spec, "cmd").unwrap();
        let b = derive::generate(&spec, "cmd").unwrap();
        assert_eq!(a.module, b.module, "{}", spec.name);
        assert_eq!(a.report, b.report, "{}", spec.name);
    }
}

#[test]
fn table_form_does_not_grow_with_the_modes() {
    // The emitted module of the table form grows with the plates, not with N: the paper at
    // 20x20 (N = 800) is within 10 % of 10x10 (N = 200), and far below the straight-line
    // form's size at 10x10.
    let paper = plate_tests::specs::paper();
    let size = |modes: [u32; 2], form| {
        derive::generate_as(&paper.with_modes(modes).unwrap(), form, "cmd")
            .unwrap()
            .module
            .len()
    };
    let tables_10 = size([10, 10], derive::modal::Form::Tables);
    let tables_20 = size([20, 20], derive::modal::Form::Tables);
    let straight_10 = size([10, 10], derive::modal::Form::StraightLine);
    assert!(
        tables_20 * 10 <= tables_10 * 11,
        "tables: {tables_10} bytes at 10x10, {tables_20} at 20x20"
    );
    assert!(
        tables_10 * 4 < straight_10,
        "tables {tables_10} bytes vs straight-line {straight_10} at 10x10"
    );
}

#[test]
fn a_bad_spec_leaves_generated_untouched() {
    // `gen --spec` on a malformed spec fails before anything is written.
    let dir = std::env::temp_dir().join(format!("plates-bad-spec-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"bad\"\nformulation = \"paper\"\n[body]\ninertia = [1, 1]\n",
    )
    .unwrap();
    let before = snapshot(&root().join("generated"));
    let args = xtask::generate::Args {
        spec: Some(bad),
        modes: None,
        check: false,
        out: None,
        form: None,
        replace: false,
        remove: None,
    };
    let err = xtask::generate::run(&args).expect_err("a bad spec is refused");
    assert_eq!(err.status, 2);
    assert!(err.message.contains("bad.toml"), "{}", err.message);
    assert_eq!(before, snapshot(&root().join("generated")));
    let _ = std::fs::remove_dir_all(&dir);
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}
