//! Arbitrary bytes as a BehaviorTree.CPP file: decoded, read, gathered into a
//! forest and every tree lowered with default contracts; each step succeeds or
//! fails with a position inside the input, never a panic (`checks::xml_read`).
//!
//! Run from the project root with `cargo fuzz run xml_read` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

#[path = "../checks.rs"]
#[allow(dead_code)]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::xml_read(data));
