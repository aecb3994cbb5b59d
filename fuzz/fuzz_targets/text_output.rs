//! Arbitrary bytes as names in text output: nothing panics, nothing
//! non-printing reaches the terminal, tables stay aligned, JSON stays exact
//! (`checks::text_output`).
//!
//! Run from the project root with `cargo fuzz run text_output` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

#[path = "../checks.rs"]
#[allow(dead_code)]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::text_output(data));
