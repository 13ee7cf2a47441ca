//! Replays the committed fuzz corpora (`tests/fuzz/corpus/<target>/`) through the same
//! functions the fuzz targets run (`plate_tests::fuzzing`), on the stable toolchain: every
//! input that libFuzzer kept for new coverage, and every crash it found once fixed, stays a
//! regression test. None may panic; the derivation inputs also compare the derived model with
//! the evaluator.

use std::path::PathBuf;

fn corpus(target: &str) -> Vec<PathBuf> {
    let dir = plate_tests::specs::root()
        .join("tests/fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus", dir.display());
    files
}

fn replay(target: &str, run: fn(&[u8])) {
    let files = corpus(target);
    for path in &files {
        let data = std::fs::read(path).expect("corpus file");
        let outcome = std::panic::catch_unwind(|| run(&data));
        assert!(outcome.is_ok(), "{target}: {} panics", path.display());
    }
    eprintln!("{target}: {} corpus inputs replayed", files.len());
}

#[test]
fn spec_corpus_replays() {
    replay("spec", plate_tests::fuzzing::spec_bytes);
}

#[test]
fn eval_state_corpus_replays() {
    replay("eval_state", plate_tests::fuzzing::eval_state_bytes);
}

#[test]
fn derivation_corpus_replays() {
    replay("derivation", plate_tests::fuzzing::derivation);
}

#[test]
fn nastran_corpus_replays() {
    replay("nastran", plate_tests::fuzzing::nastran);
}

#[test]
fn modal_data_corpus_replays() {
    replay("modal_data", plate_tests::fuzzing::modal_data_bytes);
}
