//! Arbitrary bytes as a `btltl.toml` and as a contracts file, read without
//! touching the file system; a manifest that reads is checked against a fixed
//! tree, which its contracts must lower (`checks::manifest_read`).
//!
//! Run from the project root with `cargo fuzz run manifest_read` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

#[path = "../checks.rs"]
#[allow(dead_code)]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::manifest_read(data));
