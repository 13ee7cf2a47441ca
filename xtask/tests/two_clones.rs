//! Two checkouts, one xtask binary (as with a shared `CARGO_TARGET_DIR`): each command acts on
//! the checkout it is run in, and outside any checkout it refuses with a clear error.
//!
//! The checkouts are copies of what `gen` reads and writes (the workspace manifest, the specs
//! and `generated/`), made under the system's temporary directory; the binary is the one
//! cargo built for this test. In checkout B a committed module is edited: `gen --check` must
//! fail in B and pass in A, and `gen` in B must repair B and leave A alone. A binary that took
//! its root from where it was compiled would check and write this repository in both.

use std::path::Path;
use std::process::Command;

mod common;

use common::{checkout, repository, xtask};

#[test]
fn each_checkout_is_its_own() {
    let base = std::env::temp_dir().join(format!("plates-two-clones-{}", std::process::id()));
    let (a, b) = (base.join("a"), base.join("b"));
    checkout(&a);
    checkout(&b);
    let module = Path::new("generated/src/paper.rs");
    let edited = format!(
        "{}// edited in checkout B\n",
        std::fs::read_to_string(b.join(module)).unwrap()
    );
    std::fs::write(b.join(module), &edited).unwrap();

    let in_b = xtask(&b, &["gen", "--check"]);
    let stderr = String::from_utf8_lossy(&in_b.stderr);
    assert!(!in_b.status.success(), "gen --check in B passed: {stderr}");
    assert!(stderr.contains("generated/src/paper.rs"), "{stderr}");

    // From a subdirectory of A, A is checked (and is fresh).
    let in_a = xtask(&a.join("generated/src"), &["gen", "--check"]);
    assert!(
        in_a.status.success(),
        "gen --check in A failed: {}",
        String::from_utf8_lossy(&in_a.stderr)
    );

    // `gen` in B repairs B's module and writes nothing into A.
    let a_before = std::fs::read(a.join(module)).unwrap();
    let repaired = xtask(&b, &["gen"]);
    assert!(
        repaired.status.success(),
        "{}",
        String::from_utf8_lossy(&repaired.stderr)
    );
    assert_eq!(
        std::fs::read(b.join(module)).unwrap(),
        std::fs::read(repository().join(module)).unwrap()
    );
    assert_eq!(std::fs::read(a.join(module)).unwrap(), a_before);
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn outside_a_checkout_is_an_error() {
    let dir = std::env::temp_dir().join(format!("plates-no-checkout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = xtask(&dir, &["gen", "--check"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("not inside the plates project"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn concurrent_gens_leave_the_tree_consistent() {
    // Two `gen --spec` runs at once, each registering a new model: both end up in
    // generated/models.toml and generated/src/lib.rs, and `gen --check` passes afterwards.
    let dir = std::env::temp_dir().join(format!("plates-concurrent-gen-{}", std::process::id()));
    checkout(&dir);
    let mut specs = Vec::new();
    for name in ["first", "second"] {
        let text = std::fs::read_to_string(dir.join("model-spec/paper.toml"))
            .unwrap()
            .replace("name = \"paper\"", &format!("name = \"{name}\""));
        let path = dir.join(format!("model-spec/{name}.toml"));
        std::fs::write(&path, text).unwrap();
        specs.push(path);
    }
    let handles: Vec<_> = specs
        .iter()
        .cloned()
        .map(|spec| {
            let dir = dir.clone();
            std::thread::spawn(move || {
                Command::new(env!("CARGO_BIN_EXE_xtask"))
                    .args(["gen", "--spec"])
                    .arg(&spec)
                    .current_dir(&dir)
                    .output()
                    .expect("xtask runs")
            })
        })
        .collect();
    for h in handles {
        let out = h.join().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let manifest = std::fs::read_to_string(dir.join("generated/models.toml")).unwrap();
    let lib = std::fs::read_to_string(dir.join("generated/src/lib.rs")).unwrap();
    for name in ["first", "second"] {
        assert!(
            manifest.contains(&format!("name = \"{name}\"")),
            "{manifest}"
        );
        assert!(lib.contains(&format!("pub mod {name};")), "{lib}");
    }
    let check = xtask(&dir, &["gen", "--check"]);
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
