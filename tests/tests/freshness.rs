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
    let spec = plate_tests::specs::three_plates();
    let a = derive::generate(&spec, "cmd").unwrap();
    let b = derive::generate(&spec, "cmd").unwrap();
    assert_eq!(a.module, b.module);
    assert_eq!(a.report, b.report);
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
