//! What the build id hashes (`build.rs` includes this file; so does
//! `tests/build_id.rs`). The id keys everything the cache keeps that a build
//! *derived*, so it must change with every source that can change such a
//! value, and only with those: an edit to a `tests.rs` file, a comment, the
//! command line or the synthetic-repository generator keeps every user's
//! cache warm (an inline `#[cfg(test)]` module is still hashed). Comment
//! lines are recognised without reading string literals: no hashed literal
//! spans lines that start with `//` (a literal that did would not change
//! the id when those lines change).
//!
//! Left out: `src/cli/` and `src/main.rs` (they parse flags and print; every
//! option that reaches a cached value is part of that value's key), `src/synth/`
//! (test and benchmark repositories), `src/testing.rs`, every `tests.rs`
//! and the test-only BehaviorTree.CPP simulator `src/simulate/btcpp.rs`.
//! In what is kept, lines that are only a comment and blank lines are
//! dropped, and trailing spaces trimmed.

use std::path::{Path, PathBuf};

/// Whether `rel` (a path below the crate root, `/`-separated) is hashed.
pub fn hashed(rel: &str) -> bool {
    let left_out = rel.starts_with("src/cli/")
        || rel.starts_with("src/synth/")
        || rel == "src/main.rs"
        || rel == "src/testing.rs"
        || rel == "src/simulate/btcpp.rs"
        || rel.ends_with("/tests.rs");
    !left_out
}

/// `text` without what cannot change what the code computes: comment-only
/// lines, blank lines, trailing spaces.
pub fn normalise(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = line.trim_end();
        let code = line.trim_start();
        if code.is_empty() || code.starts_with("//") {
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The build id of the crate at `root`: a blake3 of the hashed sources
/// (normalised), `Cargo.toml` and `Cargo.lock`, each with its path.
pub fn build_id(root: &Path) -> String {
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    files.sort();
    files.push(root.join("Cargo.toml"));
    files.push(root.join("Cargo.lock"));
    let mut h = blake3::Hasher::new();
    for f in &files {
        let rel = f
            .strip_prefix(root)
            .unwrap_or(f)
            .to_string_lossy()
            .replace('\\', "/");
        if !hashed(&rel) {
            continue;
        }
        let raw = std::fs::read(f).unwrap_or_default();
        let text = if rel.ends_with(".rs") {
            normalise(&String::from_utf8_lossy(&raw)).into_bytes()
        } else {
            raw
        };
        h.update(rel.as_bytes());
        h.update(&(text.len() as u64).to_le_bytes());
        h.update(&text);
    }
    h.finalize().to_hex().to_string()
}
