//! Parse arbitrary UTF-8. A success must be no deeper than `MAX_DEPTH` and print
//! to text that parses back to the same formula; an error must point at a line
//! and column inside the input.
//!
//! Run from the project root with `cargo fuzz run ltl_parse` (nightly, or
//! `RUSTC_BOOTSTRAP=1` on stable).

#![no_main]

use btltl::ltl::parse::MAX_DEPTH;
use btltl::ltl::{Store, parse};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let mut store = Store::new();
    match parse(&mut store, src) {
        Ok(f) => {
            assert!(store.depth(f) <= MAX_DEPTH);
            let text = store.to_text(f);
            let again = parse(&mut store, &text)
                .unwrap_or_else(|e| panic!("{src:?} printed as {text:?}, which fails: {e}"));
            assert_eq!(again, f, "{src:?} printed as {text:?}");
        }
        Err(e) => {
            let lines: Vec<&str> = src.split('\n').collect();
            assert!((1..=lines.len()).contains(&e.line), "{src:?}: {e}");
            let width = lines[e.line - 1].chars().count();
            assert!((1..=width + 1).contains(&e.column), "{src:?}: {e}");
        }
    }
});
