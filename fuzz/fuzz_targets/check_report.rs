//! Arbitrary bytes as every name a whole check report prints (propositions,
//! the spec, a node's `name=`): lowered, decided and reported in text, JSON
//! and SARIF with nothing panicking and nothing non-printing in the text
//! (`checks::check_report`).
//!
//! Run from the project root with `cargo fuzz run check_report` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

#[path = "../checks.rs"]
#[allow(dead_code)]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check_report(data));
