//! Sets `BTLTL_BUILD_ID`: a blake3 of this crate's sources and locked
//! dependencies. Everything the cache stores that this build *derived* (plan
//! records, parsed files, verdicts) is keyed by it, so a rebuilt tool never
//! trusts what another build of it worked out: a change to the reader, the
//! lowering or an engine invalidates the cache without anyone having to
//! remember to bump a version.

use std::path::{Path, PathBuf};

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

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    files.sort();
    files.push(root.join("Cargo.toml"));
    files.push(root.join("Cargo.lock"));
    let mut h = blake3::Hasher::new();
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap_or(f);
        let text = std::fs::read(f).unwrap_or_default();
        h.update(rel.to_string_lossy().as_bytes());
        h.update(&(text.len() as u64).to_le_bytes());
        h.update(&text);
    }
    println!("cargo:rustc-env=BTLTL_BUILD_ID={}", h.finalize().to_hex());
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.lock");
}
