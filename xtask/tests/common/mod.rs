//! Helpers of the tests that run the xtask binary: this repository, scratch checkouts of what
//! `gen` reads and writes, and the binary run in a directory.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// This repository's root (the parent of the xtask crate).
pub fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask has a parent")
        .to_path_buf()
}

pub fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// A checkout with what `gen` needs.
pub fn checkout(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).unwrap();
    let repo = repository();
    std::fs::copy(repo.join("Cargo.toml"), dir.join("Cargo.toml")).unwrap();
    copy_tree(&repo.join("generated"), &dir.join("generated"));
    std::fs::create_dir_all(dir.join("model-spec")).unwrap();
    for entry in std::fs::read_dir(repo.join("model-spec")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            std::fs::copy(
                &path,
                dir.join("model-spec").join(path.file_name().unwrap()),
            )
            .unwrap();
        }
    }
}

pub fn xtask(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the xtask binary runs")
}
