use super::*;

/// A fresh folder holding `files` (relative path, contents).
fn project(tag: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-include-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

fn tree(id: &str, includes: &[&str], main: bool) -> String {
    let inc: String = includes
        .iter()
        .map(|p| format!("<include path=\"{p}\"/>"))
        .collect();
    let main = if main {
        format!(" main_tree_to_execute=\"{id}\"")
    } else {
        String::new()
    };
    format!(
        "<root BTCPP_format=\"4\"{main}>{inc}<BehaviorTree ID=\"{id}\"><A/></BehaviorTree></root>"
    )
}

fn ids(forest: &Forest) -> Vec<&str> {
    forest.tree_ids().collect()
}

#[test]
fn included_trees_join_once_through_diamonds_and_listing() {
    let dir = project(
        "diamond",
        &[
            ("main.xml", &tree("Main", &["sub/b.xml", "c.xml"], true)),
            ("sub/b.xml", &tree("B", &["../d.xml"], true)),
            ("c.xml", &tree("C", &["./d.xml"], false)),
            ("d.xml", &tree("D", &[], false)),
        ],
    );
    // c.xml is listed as well as included: read once, no duplicate tree.
    let forest = read_forest(&[dir.join("main.xml"), dir.join("c.xml")], &dir)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ids(&forest), ["B", "C", "D", "Main"]);
    assert_eq!(forest.outlines().count(), 4);
    // Only the listed file's main tree counts (b.xml is included only).
    assert_eq!(forest.main_trees(), ["Main"]);
    // Included files are named relative to the including file, folded.
    let names: Vec<&str> = forest.outlines().map(|d| &*d.file).collect();
    assert!(names[2].ends_with("diamond/d.xml"), "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.contains("/./") || n.contains("sub/..")),
        "{names:?}"
    );
}

#[test]
fn cycles_are_errors_at_the_include() {
    let dir = project(
        "cycle",
        &[
            ("a.xml", &tree("A", &["b.xml"], false)),
            ("b.xml", &tree("B", &["a.xml"], false)),
        ],
    );
    let e = read_forest(&[dir.join("a.xml")], &dir).unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
    let msg = e.to_string();
    assert!(msg.contains("include cycle"), "{msg}");
    assert!(msg.contains("b.xml:1:"), "{msg}");
}

#[test]
fn escapes_are_refused() {
    let dir = project(
        "escape",
        &[
            ("in/a.xml", &tree("A", &["../outside.xml"], false)),
            ("in/b.xml", &tree("B", &["/etc/hostname"], false)),
            ("outside.xml", &tree("O", &[], false)),
        ],
    );
    let root = dir.join("in");
    let e = read_forest(&[root.join("a.xml"), root.join("b.xml")], &root).unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.0.len(), 2, "{msg}");
    assert!(msg.contains("outside the project folder"), "{msg}");
    assert!(msg.contains("absolute path"), "{msg}");
}
