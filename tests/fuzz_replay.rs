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

/// Without a fuzzer: 3,000 random inputs through the text-output check,
/// drawn from the characters that broke text output before (escapes, line
/// separators, zero-width and tag characters, invalid UTF-8) and plain
/// ones, some of them long.
#[test]
fn text_output_on_random_names() {
    use btltl::ltl::random::Rng;
    let pieces: &[&[u8]] = &[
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
        "\u{200b}".as_bytes(),
        "\u{2028}".as_bytes(),
        "\u{e0041}".as_bytes(),
        "\u{202e}".as_bytes(),
        "\u{4e2d}".as_bytes(),
        "\u{1f600}".as_bytes(),
        "\u{ad}".as_bytes(),
    ];
    let mut rng = Rng::new(17);
    for _ in 0..3000 {
        let mut data = Vec::new();
        for _ in 0..rng.below(40) {
            data.extend_from_slice(pieces[rng.below(pieces.len())]);
        }
        if rng.below(50) == 0 {
            data.extend(std::iter::repeat_n(b'x', 65_536 + rng.below(100)));
        }
        checks::text_output(&data);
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
