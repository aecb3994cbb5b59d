//! Replays every committed fuzz seed and crash regression (`fuzz/corpus/TARGET/`
//! and `fuzz/regressions/TARGET/`) through the checks the fuzz targets run
//! (`fuzz/checks.rs`, the same file), so that `cargo test` catches a
//! regression without a fuzzer. A check panics on a violation, which fails
//! the test naming the file.

#[path = "../fuzz/checks.rs"]
mod checks;

use std::path::Path;

/// Every file of `fuzz/corpus/TARGET` and `fuzz/regressions/TARGET`, run
/// through `check`; returns how many were replayed.
fn replay(target: &str, check: fn(&[u8])) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut count = 0;
    let mut failures = Vec::new();
    for folder in ["corpus", "regressions"] {
        let dir = root.join(folder).join(target);
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap();
            count += 1;
            if std::panic::catch_unwind(|| check(&data)).is_err() {
                failures.push(file.display().to_string());
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{target}: checks failed on {failures:?}"
    );
    count
}

#[test]
fn ltl_parse_seeds() {
    assert!(replay("ltl_parse", checks::ltl_parse) >= 20);
}

#[test]
fn xml_read_seeds() {
    assert!(replay("xml_read", checks::xml_read) >= 20);
}

#[test]
fn manifest_read_seeds() {
    assert!(replay("manifest_read", checks::manifest_read) >= 20);
}

#[test]
fn text_output_seeds() {
    assert!(replay("text_output", checks::text_output) >= 20);
}

/// The characters that broke text output before (escapes, line separators,
/// zero-width and tag characters, invalid UTF-8) and plain ones.
const PIECES: &[&[u8]] = &[
    b"a",
    b"Z",
    b"|",
    b"/",
    b"@",
    b" ",
    b",",
    b"(",
    b"\"",
    b":",
    b"\n",
    b"\r",
    b"\t",
    b"\x1b[2K",
    b"\x00",
    b"\x7f",
    b"\xff",
    b"\xc3",
    b"<&",
    "\u{200b}".as_bytes(),
    "\u{2028}".as_bytes(),
    "\u{e0041}".as_bytes(),
    "\u{202e}".as_bytes(),
    "\u{4e2d}".as_bytes(),
    "\u{1f600}".as_bytes(),
    "\u{ad}".as_bytes(),
];

/// Up to `pieces` random [`PIECES`], and now and then a name of 65,536+
/// characters.
fn random_input(rng: &mut btltl::ltl::random::Rng, pieces: usize) -> Vec<u8> {
    let mut data = Vec::new();
    for _ in 0..rng.below(pieces) {
        data.extend_from_slice(PIECES[rng.below(PIECES.len())]);
    }
    if rng.below(50) == 0 {
        data.extend(std::iter::repeat_n(b'x', 65_536 + rng.below(100)));
    }
    data
}

/// Without a fuzzer: 3,000 random inputs through the text-output check.
#[test]
fn text_output_on_random_names() {
    let mut rng = btltl::ltl::random::Rng::new(17);
    for _ in 0..3000 {
        checks::text_output(&random_input(&mut rng, 40));
    }
}

#[test]
fn check_report_seeds() {
    assert!(replay("check_report", checks::check_report) >= 10);
}

/// Without a fuzzer: 300 random inputs through the whole report of a check
/// (each is a tree lowered and decided).
#[test]
fn check_report_on_random_names() {
    let mut rng = btltl::ltl::random::Rng::new(23);
    for _ in 0..300 {
        checks::check_report(&random_input(&mut rng, 60));
    }
}

/// A check that panics on a seed fails the replay.
#[test]
fn a_panicking_check_fails_the_replay() {
    let caught = std::panic::catch_unwind(|| replay("xml_read", |_| panic!("a found bug")));
    assert!(caught.is_err());
}

/// The checks can fail: positions outside the input are caught.
#[test]
fn the_checks_can_fail() {
    // An LTL check that is handed a parse error at a wrong position panics;
    // here, directly: the shared assertion on positions.
    let caught = std::panic::catch_unwind(|| checks::assert_inside("a\nb", 3, 1, "past the end"));
    assert!(caught.is_err());
    let caught = std::panic::catch_unwind(|| checks::assert_inside("ab", 1, 4, "past the line"));
    assert!(caught.is_err());
    checks::assert_inside("ab", 1, 3, "just past the end is allowed");
}

/// The shared corpus (read in place, not copied) replays too: every
/// BehaviorTree.CPP file through the XML check.
#[test]
fn shared_corpus_xml_files() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    let mut count = 0;
    for dir in std::fs::read_dir(&corpus).unwrap() {
        let dir = dir.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&dir).unwrap() {
            let file = file.unwrap().path();
            if file.extension().is_some_and(|e| e == "xml") {
                checks::xml_read(&std::fs::read(&file).unwrap());
                count += 1;
            }
        }
    }
    assert!(count > 100, "{count} corpus files");
}
