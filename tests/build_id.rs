//! The build id (`src/build_id.rs`) changes with code that can change a
//! cached value and with nothing else: a comment, a test, the command line
//! keep every user's cache warm; an edit to the lowering does not.

#[path = "../src/build_id.rs"]
mod build_id;

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The crate's `src/`, `Cargo.toml` and `Cargo.lock`, copied to a fresh folder.
fn copy_crate(name: &str) -> PathBuf {
    let to = std::env::temp_dir().join(format!("btltl-build-id-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&to);
    fn copy(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                copy(&p, &to.join(e.file_name()));
            } else {
                std::fs::copy(&p, to.join(e.file_name())).unwrap();
            }
        }
    }
    copy(&root().join("src"), &to.join("src"));
    for f in ["Cargo.toml", "Cargo.lock"] {
        std::fs::copy(root().join(f), to.join(f)).unwrap();
    }
    to
}

fn append(file: &Path, text: &str) {
    let mut s = std::fs::read_to_string(file).unwrap();
    s.push_str(text);
    std::fs::write(file, s).unwrap();
}

#[test]
fn the_binary_carries_the_id_of_its_sources() {
    assert_eq!(btltl::BUILD_ID, build_id::build_id(&root()));
}

#[test]
fn comments_tests_and_the_command_line_keep_the_id() {
    let dir = copy_crate("keep");
    let before = build_id::build_id(&dir);
    append(
        &dir.join("src/lower/mod.rs"),
        "\n// A comment.\n    /// A doc line.\n\n",
    );
    append(
        &dir.join("src/lower/tests.rs"),
        "\n#[test]\nfn another() {}\n",
    );
    append(
        &dir.join("src/cli/check.rs"),
        "\nfn unused_flag_helper() {}\n",
    );
    append(&dir.join("src/synth/mod.rs"), "\nfn more_synthetic() {}\n");
    append(
        &dir.join("src/simulate/btcpp.rs"),
        "\nfn simulate_more() {}\n",
    );
    assert_eq!(build_id::build_id(&dir), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn code_that_derives_cached_values_changes_the_id() {
    for file in [
        "src/lower/retry.rs",
        "src/decide/symbolic.rs",
        "src/read/xml.rs",
        "src/report/mod.rs",
    ] {
        let dir = copy_crate("change");
        let before = build_id::build_id(&dir);
        append(&dir.join(file), "\nconst CHANGED: u8 = 1;\n");
        assert_ne!(build_id::build_id(&dir), before, "{file}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
