//! Parse arbitrary UTF-8. A success must be no deeper than `MAX_DEPTH` and print
//! to text that parses back to the same formula; an error must point at a line
//! and column inside the input (`checks::ltl_parse`).
//!
//! Run from the project root with `cargo fuzz run ltl_parse` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

#[path = "../checks.rs"]
#[allow(dead_code)]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::ltl_parse(data));
