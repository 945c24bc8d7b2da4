//! Helpers shared by the integration tests: paths into data/gait and scratch copies.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// `data/gait` of the repository.
pub fn gait_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/gait")
}

/// A file under `data/gait`.
pub fn gait(rel: &str) -> PathBuf {
    gait_dir().join(rel)
}

/// A fresh scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "footstrike-replay-test-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `bytes` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The text of a real file.
pub fn text(rel: &str) -> String {
    std::fs::read_to_string(gait(rel)).unwrap()
}

/// The first `n` lines of `text`, each with its newline.
pub fn first_lines(text: &str, n: usize) -> String {
    text.split_inclusive('\n').take(n).collect()
}

/// `text` with 1-based line `line` replaced by `with` (newline kept).
pub fn replace_line(text: &str, line: usize, with: &str) -> String {
    text.split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == line {
                format!("{with}\n")
            } else {
                l.to_string()
            }
        })
        .collect()
}
