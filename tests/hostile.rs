//! Hostile input, through the real binary: entity bombs, DTDs and external
//! entities, deep nesting, huge files and attributes, too many nodes, SubTree
//! bombs, invalid UTF-8, NUL characters, deeply nested TOML, and includes that
//! try to leave the project folder or loop. Each is refused with exit 2 and a
//! message naming the file (and line and column where there is one), and
//! leaves no `.btltl` cache behind. No timing is asserted: each run just has
//! to finish.

use std::path::{Path, PathBuf};
use std::process::Command;

const MANIFEST: &str = "[project]\ntrees = [\"trees/*.xml\"]\ncontracts = [\"contracts/*.toml\"]\n\n\
                        [[specs]]\nname = \"s\"\ntree = \"Main\"\nformula = \"G F a\"\n";

/// A tree file whose `Main` tree holds `body`, after `before` under `<root>`.
fn tree(before: &str, body: &str) -> String {
    format!(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\n{before}\n\
         <BehaviorTree ID=\"Main\">\n{body}\n</BehaviorTree>\n</root>\n"
    )
}

/// A project whose `Main` tree is one `ReactiveFallback` of `leaves` leaves
/// without contracts, on one line: the wide-node reproducer of the limits
/// tests. Returns the project folder and its tree file.
fn wide_fallback(name: &str, leaves: usize) -> (PathBuf, String) {
    let leaves: String = (0..leaves).map(|i| format!("<L{i}/>")).collect();
    let body = format!("<ReactiveFallback>{leaves}</ReactiveFallback>");
    let dir = project(name, &[("trees/main.xml", tree("", &body).as_bytes())]);
    let file = dir.join("trees/main.xml").to_str().unwrap().to_string();
    (dir, file)
}

/// A fresh project folder: the default manifest and `trees/main.xml` unless
/// `files` (relative path, contents) replaces them.
fn project(name: &str, files: &[(&str, &[u8])]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("trees")).unwrap();
    std::fs::create_dir_all(dir.join("contracts")).unwrap();
    std::fs::write(dir.join("btltl.toml"), MANIFEST).unwrap();
    std::fs::write(dir.join("trees/main.xml"), tree("", "<A/>")).unwrap();
    for (file, text) in files {
        let path = dir.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

/// Run btltl with `args`; the exit code and stdout + stderr.
fn btltl(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .output()
        .expect("run btltl");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

/// `btltl check DIR` is exit 2, its output holds every piece of `expected`,
/// and no cache folder was made.
fn refused(dir: &Path, expected: &[&str]) {
    refused_by(dir, &["check", dir.to_str().unwrap()], expected);
}

fn refused_by(dir: &Path, args: &[&str], expected: &[&str]) {
    let (code, text) = btltl(args);
    assert_eq!(code, Some(2), "{args:?}: {text}");
    for piece in expected {
        assert!(text.contains(piece), "{args:?}: no {piece:?} in:\n{text}");
    }
    assert!(!text.contains("panicked"), "{text}");
    assert!(!dir.join(".btltl").exists(), "{args:?} made a cache");
}

/// The name of `file` of the project as btltl prints it.
fn shown(dir: &Path, file: &str) -> String {
    dir.join(file).display().to_string()
}

// ---------------------------------------------------------------- XML ----

#[test]
fn billion_laughs() {
    let mut dtd = String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n<!ENTITY l0 \"lol\">\n");
    for i in 1..10 {
        let refs = format!("&l{};", i - 1).repeat(10);
        dtd.push_str(&format!("<!ENTITY l{i} \"{refs}\">\n"));
    }
    dtd.push_str("]>\n");
    let text = dtd + &tree("", "<A x=\"&l9;\"/>");
    let dir = project("laughs", &[("trees/main.xml", text.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "DOCTYPE",
        ],
    );
}

#[test]
fn external_entity() {
    let text =
        "<?xml version=\"1.0\"?>\n<!DOCTYPE root [<!ENTITY x SYSTEM \"file:///etc/passwd\">]>\n"
            .to_string()
            + &tree("", "<A x=\"&x;\"/>");
    let dir = project("external", &[("trees/main.xml", text.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "DOCTYPE",
        ],
    );
}

#[test]
fn undeclared_entity() {
    let text = tree("", "<A x=\"&nope;\"/>");
    let dir = project("entity", &[("trees/main.xml", text.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:4:7: ", shown(&dir, "trees/main.xml")),
            "unknown entity reference",
        ],
    );
}

#[test]
fn deep_xml_nesting() {
    let n = 100_000;
    let body = "<Inverter>".repeat(n) + "<A/>" + &"</Inverter>".repeat(n);
    let dir = project("deep", &[("trees/main.xml", tree("", &body).as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:4:", shown(&dir, "trees/main.xml")),
            "nested deeper than",
        ],
    );
    // Deep outside a tree too (in the node models): read without recursion.
    let models = "<TreeNodesModel><Action ID=\"A\">".to_string()
        + &"<x>".repeat(n)
        + &"</x>".repeat(n)
        + "</Action></TreeNodesModel><Bad/>";
    let dir = project(
        "deep-models",
        &[("trees/main.xml", tree(&models, "<A/>").as_bytes())],
    );
    refused(
        &dir,
        &[&shown(&dir, "trees/main.xml"), "unexpected element <Bad>"],
    );
}

#[test]
fn huge_file_and_huge_attribute() {
    // Just over the 16 MiB cap, as a comment and as one attribute value.
    let big = 16 * 1024 * 1024 + 1;
    let comment = format!("<!--{}-->", "x".repeat(big));
    let dir = project(
        "huge",
        &[("trees/main.xml", tree(&comment, "<A/>").as_bytes())],
    );
    refused(
        &dir,
        &[
            &format!("{}:1:1: ", shown(&dir, "trees/main.xml")),
            "16 MiB",
        ],
    );
    let attr = format!("<A x=\"{}\"/>", "y".repeat(big));
    let dir = project(
        "huge-attr",
        &[("trees/main.xml", tree("", &attr).as_bytes())],
    );
    refused(
        &dir,
        &[
            &format!("{}:1:1: ", shown(&dir, "trees/main.xml")),
            "16 MiB",
        ],
    );
}

#[test]
fn too_many_nodes() {
    let body = format!("<Sequence>{}</Sequence>", "<A/>".repeat(1_100_000));
    let dir = project("nodes", &[("trees/main.xml", tree("", &body).as_bytes())]);
    refused(&dir, &[&shown(&dir, "trees/main.xml"), "XML nodes"]);
}

#[test]
fn subtree_bomb() {
    // Ten references per tree, eleven trees deep: 10^10 nodes inlined.
    let mut text = String::from("<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\n");
    for t in 0..12 {
        let id = if t == 0 {
            "Main".to_string()
        } else {
            format!("T{t}")
        };
        let kids = if t < 11 {
            format!("<SubTree ID=\"T{}\"/>", t + 1).repeat(10)
        } else {
            "<A/>".to_string()
        };
        text.push_str(&format!(
            "<BehaviorTree ID=\"{id}\"><Sequence>{kids}</Sequence></BehaviorTree>\n"
        ));
    }
    text.push_str("</root>\n");
    let dir = project("bomb", &[("trees/main.xml", text.as_bytes())]);
    refused(
        &dir,
        &[
            &shown(&dir, "trees/main.xml"),
            "nodes once SubTrees are inlined",
        ],
    );
}

#[test]
fn invalid_utf8_in_xml() {
    let mut bytes = b"<root BTCPP_format=\"4\">\n<BehaviorTree ID=\"Main\">\n  <A x=\"".to_vec();
    bytes.extend_from_slice(b"\xff\xfe\"/>\n</BehaviorTree>\n</root>\n");
    let dir = project("utf8", &[("trees/main.xml", &bytes)]);
    refused(
        &dir,
        &[
            &format!("{}:3:9: ", shown(&dir, "trees/main.xml")),
            "invalid UTF-8",
        ],
    );
}

#[test]
fn nul_in_xml() {
    let text = tree("", "<A\0/>");
    let dir = project("nul", &[("trees/main.xml", text.as_bytes())]);
    refused(
        &dir,
        &[&format!("{}:4:3: ", shown(&dir, "trees/main.xml")), "NUL"],
    );
}

// --------------------------------------------------------------- TOML ----

#[test]
fn deep_toml_arrays_and_tables() {
    let n = 100_000;
    let arrays = format!(
        "{MANIFEST}\n[contracts.A]\nsuccess = {}{}\n",
        "[".repeat(n),
        "]".repeat(n)
    );
    let dir = project("toml-arrays", &[("btltl.toml", arrays.as_bytes())]);
    refused(
        &dir,
        &[&format!("{}:11:", shown(&dir, "btltl.toml")), "recursion"],
    );

    let tables = format!(
        "[contracts.A]\nsuccess = {}1{}\n",
        "{a=".repeat(n),
        "}".repeat(n)
    );
    let dir = project("toml-tables", &[("contracts/c.toml", tables.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:2:", shown(&dir, "contracts/c.toml")),
            "recursion",
        ],
    );

    let dotted = format!("[contracts.{}]\nsuccess = \"a\"\n", vec!["a"; n].join("."));
    let dir = project("toml-dotted", &[("contracts/c.toml", dotted.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:1:", shown(&dir, "contracts/c.toml")),
            "recursion",
        ],
    );
}

#[test]
fn huge_toml_files() {
    let big = 16 * 1024 * 1024 + 1;
    let manifest = format!("{MANIFEST}# {}\n", "x".repeat(big));
    let dir = project("toml-huge", &[("btltl.toml", manifest.as_bytes())]);
    refused(
        &dir,
        &[&format!("{}:1:1: ", shown(&dir, "btltl.toml")), "16 MiB"],
    );

    let contracts = format!("[contracts.A]\nsuccess = \"{}\"\n", "a".repeat(big));
    let dir = project(
        "toml-huge-contracts",
        &[("contracts/c.toml", contracts.as_bytes())],
    );
    refused(
        &dir,
        &[
            &format!("{}:1:1: ", shown(&dir, "contracts/c.toml")),
            "16 MiB",
        ],
    );
}

#[test]
fn invalid_utf8_and_nul_in_toml() {
    let mut manifest = MANIFEST.as_bytes().to_vec();
    manifest.extend_from_slice(b"# caf\xc3\x28\n");
    let dir = project("toml-utf8", &[("btltl.toml", &manifest)]);
    refused(
        &dir,
        &[
            &format!("{}:9:6: ", shown(&dir, "btltl.toml")),
            "invalid UTF-8",
        ],
    );

    let contracts = "[contracts.A]\nsuccess = \"a\0\"\n";
    let dir = project("toml-nul", &[("contracts/c.toml", contracts.as_bytes())]);
    refused(
        &dir,
        &[
            &format!("{}:2:13: ", shown(&dir, "contracts/c.toml")),
            "NUL",
        ],
    );

    // `verify --contracts FILE` reads through the same checks.
    let dir = project("toml-nul-verify", &[("c.toml", contracts.as_bytes())]);
    let (file, contracts) = (shown(&dir, "trees/main.xml"), shown(&dir, "c.toml"));
    refused_by(
        &dir,
        &["verify", &file, "--spec", "G a", "--contracts", &contracts],
        &[&format!("{contracts}:2:13: "), "NUL"],
    );
}

// ----------------------------------------------------------- includes ----

fn including(path_attrs: &str) -> String {
    tree(
        &format!("<include {path_attrs}/>"),
        "<SubTree ID=\"Other\"/>",
    )
}

fn other() -> String {
    "<root BTCPP_format=\"4\"><BehaviorTree ID=\"Other\"><A/></BehaviorTree></root>\n".to_string()
}

#[test]
fn includes_inside_the_project_are_followed() {
    // A `..` that stays inside the project is fine; the included tree is
    // only reachable through the include (it is not under trees/).
    let dir = project(
        "include-ok",
        &[
            (
                "trees/main.xml",
                including("path=\"../lib/other.xml\"").as_bytes(),
            ),
            ("lib/other.xml", other().as_bytes()),
        ],
    );
    // (--no-cache: the refusal below checks that it writes no cache.)
    let (code, text) = btltl(&["check", "--no-cache", dir.to_str().unwrap()]);
    assert!(matches!(code, Some(0 | 1)), "{text}");
    assert!(text.contains("spec:s"), "{text}");
    // `verify FILE.xml`: the file's folder is the root, so this include is
    // outside it and refused.
    let file = shown(&dir, "trees/main.xml");
    refused_by(
        &dir,
        &["verify", &file, "--spec", "G F a"],
        &[&format!("{file}:2:1: "), "outside the project folder"],
    );
    // ... and one inside it is followed.
    let dir = project(
        "include-ok-verify",
        &[
            ("trees/main.xml", including("path=\"other.xml\"").as_bytes()),
            ("trees/other.xml", other().as_bytes()),
        ],
    );
    let (code, text) = btltl(&["verify", &shown(&dir, "trees/main.xml"), "--spec", "G F a"]);
    assert!(matches!(code, Some(0 | 1)), "{text}");
}

#[test]
fn include_escaping_with_dotdot() {
    // The target exists (beside the project folder), so only confinement can
    // refuse it.
    let name = format!("btltl-hostile-{}-outside-dotdot.xml", std::process::id());
    std::fs::write(std::env::temp_dir().join(&name), other()).unwrap();
    let written = format!("../../{name}");
    let dir = project(
        "include-dotdot",
        &[(
            "trees/main.xml",
            including(&format!("path=\"{written}\"")).as_bytes(),
        )],
    );
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            &format!("\"{written}\""),
            "outside the project folder",
        ],
    );
}

#[test]
fn include_with_an_absolute_path() {
    let target = std::env::temp_dir().join(format!("btltl-hostile-{}-abs.xml", std::process::id()));
    std::fs::write(&target, other()).unwrap();
    let attrs = format!("path=\"{}\"", target.display());
    let dir = project(
        "include-abs",
        &[("trees/main.xml", including(&attrs).as_bytes())],
    );
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "absolute path",
        ],
    );
}

#[cfg(unix)]
#[test]
fn include_through_a_symlink_to_outside() {
    let outside =
        std::env::temp_dir().join(format!("btltl-hostile-{}-outside", std::process::id()));
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("other.xml"), other()).unwrap();
    let dir = project(
        "include-symlink",
        &[(
            "trees/main.xml",
            including("path=\"link/other.xml\"").as_bytes(),
        )],
    );
    std::os::unix::fs::symlink(&outside, dir.join("trees/link")).unwrap();
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "outside the project folder",
        ],
    );
    // A symlink to a file, the same.
    let dir = project(
        "include-symlink-file",
        &[("trees/main.xml", including("path=\"other.xml\"").as_bytes())],
    );
    std::os::unix::fs::symlink(outside.join("other.xml"), dir.join("trees/other.xml")).unwrap();
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "outside",
        ],
    );
}

#[test]
fn include_from_a_ros_package() {
    let dir = project(
        "include-ros",
        &[(
            "trees/main.xml",
            including("ros_pkg=\"nav2_bt\" path=\"trees/x.xml\"").as_bytes(),
        )],
    );
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "ROS package",
        ],
    );
}

#[test]
fn include_cycle() {
    let dir = project(
        "include-cycle",
        &[
            (
                "trees/main.xml",
                including("path=\"../lib/a.xml\"").as_bytes(),
            ),
            (
                "lib/a.xml",
                b"<root BTCPP_format=\"4\">\n<include path=\"b.xml\"/></root>\n",
            ),
            (
                "lib/b.xml",
                b"<root BTCPP_format=\"4\">\n  <include path=\"a.xml\"/></root>\n",
            ),
        ],
    );
    refused(
        &dir,
        &[
            &format!("{}:2:3: ", shown(&dir, "lib/b.xml")),
            "include cycle",
        ],
    );
}

#[test]
fn include_of_a_missing_file() {
    let dir = project(
        "include-missing",
        &[("trees/main.xml", including("path=\"nope.xml\"").as_bytes())],
    );
    refused(
        &dir,
        &[
            &format!("{}:2:1: ", shown(&dir, "trees/main.xml")),
            "cannot be read",
        ],
    );
}

// ------------------------------------------------------------- output ----

fn nested_sequences(n: usize) -> String {
    (0..n)
        .map(|i| format!("<Sequence><L{i}/>"))
        .collect::<String>()
        + "<A/>"
        + &"</Sequence>".repeat(n)
}

#[test]
fn behavior_prints_shared_formulas_once_and_stops_past_its_limit() {
    // A shared graph of formulas that prints to about a gigabyte as a tree of
    // text: `behavior` names each shared sub-formula once (`$k := ...`).
    let dir = project(
        "print",
        &[(
            "trees/main.xml",
            tree("", &nested_sequences(100)).as_bytes(),
        )],
    );
    let (code, text) = btltl(&["behavior", &shown(&dir, "trees/main.xml")]);
    assert_eq!(code, Some(0), "{}", &text[..text.len().min(2000)]);
    assert!(
        text.contains("\n$1 := "),
        "{}",
        &text[..text.len().min(2000)]
    );
    assert!(text.len() < 2 << 20, "printed {} bytes", text.len());
    // Past 16 MiB even so (the paths grow with the depth): a resource limit,
    // exit 3, and nothing printed.
    let dir = project(
        "print-huge",
        &[(
            "trees/main.xml",
            tree("", &nested_sequences(490)).as_bytes(),
        )],
    );
    let (code, text) = btltl(&["behavior", &shown(&dir, "trees/main.xml")]);
    assert_eq!(code, Some(3), "{}", &text[..text.len().min(2000)]);
    assert!(text.contains("too large to print"), "{text}");
    assert!(text.len() < 1000, "printed {} bytes", text.len());
}

/// Names of 65,536 characters and more (the most `format!` pads to) print in
/// text tables without a panic: a proposition of `sat`, and a leaf whose
/// default propositions appear in a counterexample of `verify`.
#[test]
fn very_long_names_print() {
    let name = "a".repeat(65_536);
    let (code, text) = btltl(&["sat", &name]);
    assert_eq!(code, Some(0), "{}", &text[..text.len().min(300)]);
    assert!(!text.contains("panicked"));
    let tag = "A".repeat(70_000);
    let dir = project(
        "long-tag",
        &[(
            "trees/main.xml",
            tree(
                "",
                &format!("<ReactiveSequence><{tag}/><{tag}/></ReactiveSequence>"),
            )
            .as_bytes(),
        )],
    );
    let file = dir.join("trees/main.xml");
    let spec = format!("G F \"Main/ReactiveSequence/{tag}[0]@s\"");
    let (code, text) = btltl(&["verify", "--spec", &spec, file.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{}", &text[..text.len().min(300)]);
    assert!(!text.contains("panicked"));
}

/// A UTF-8 byte-order mark at the start of a `sat -F` file is not part of
/// its first formula.
#[test]
fn byte_order_mark_is_skipped() {
    let dir = project("bom", &[("f.ltl", b"\xEF\xBB\xBFa & !a\n")]);
    let file = dir.join("f.ltl");
    let (code, text) = btltl(&["sat", "-F", file.to_str().unwrap()]);
    assert!(text.contains("line 1: unsat"), "{text}");
    assert_ne!(code, Some(2), "{text}");
}

/// A FIFO where a tree file should be is refused at once (opening one for
/// reading would wait for a writer for ever) by `behavior` and `verify`,
/// and never matched by `check`'s patterns; each run is killed and the test
/// fails after 20 s.
#[cfg(unix)]
#[test]
fn a_fifo_is_refused_not_waited_on() {
    let dir = project("fifo", &[]);
    std::fs::remove_file(dir.join("trees/main.xml")).unwrap();
    let made = Command::new("mkfifo")
        .arg(dir.join("trees/main.xml"))
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let fifo = dir.join("trees/main.xml");
    let fifo = fifo.to_str().unwrap();
    let check = ["check", dir.to_str().unwrap()];
    for args in [
        &["behavior", fifo][..],
        &["verify", fifo, "--spec", "G p"][..],
        &check[..],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_btltl"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed() > std::time::Duration::from_secs(20) {
                let _ = child.kill();
                panic!("{args:?} still waiting on the FIFO after 20 s");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        };
        let out = child.wait_with_output().unwrap();
        let text = String::from_utf8_lossy(&out.stderr).to_string()
            + &String::from_utf8_lossy(&out.stdout);
        assert_eq!(status.code(), Some(2), "{args:?}: {text}");
        // (`check`'s patterns list regular files only: none matches.)
        assert!(
            text.contains("not a regular file") || text.contains("match no file"),
            "{args:?}: {text}"
        );
    }
    assert!(!dir.join(".btltl").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A name of random characters: printable ASCII, every control character,
/// invisible formatting characters (zero-width, bidirectional overrides),
/// and other Unicode. Never `"` or `\` (they would end a quoted
/// proposition).
fn random_name(seed: u64) -> String {
    let mut rng = btltl::ltl::random::Rng::new(seed);
    let specials = [
        '\u{1b}',
        '\r',
        '\n',
        '\t',
        '\u{0}',
        '\u{7}',
        '\u{8}',
        '\u{7f}',
        '\u{85}',
        '\u{9b}',
        '\u{200b}',
        '\u{200e}',
        '\u{202e}',
        '\u{2066}',
        '\u{feff}',
        '\u{ad}',
        '\u{2028}',
        '\u{e0041}',
        'é',
        '漢',
        '🙂',
        'a',
        'Z',
        '[',
        ']',
        '/',
        '%',
        ' ',
        '2',
        'K',
    ];
    let len = rng.range(1, 24);
    (0..len)
        .map(|_| {
            if rng.one_in(3) {
                let printable = (' '..='~').filter(|c| *c != '"' && *c != '\\');
                let printable: Vec<char> = printable.collect();
                *rng.pick(&printable)
            } else {
                *rng.pick(&specials)
            }
        })
        .collect()
}

/// `s` as a TOML basic string's contents: everything but letters and digits
/// as a `\u` escape.
fn toml_escaped(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_string()
            } else if (c as u32) < 0x10000 {
                format!("\\u{:04X}", c as u32)
            } else {
                format!("\\U{:08X}", c as u32)
            }
        })
        .collect()
}

/// For random names with arbitrary control and invisible characters — as a
/// spec's name and as a proposition of its formula, so that they reach the
/// verdict line, the message and the counterexample table — the text report
/// has no raw character of those kinds but the newlines btltl writes, never
/// panics, and exits 0–3 (the spec fails: its counterexample is printed).
#[test]
fn text_output_escapes_every_name() {
    for seed in 0..80u64 {
        let name = random_name(seed);
        let prop = random_name(seed ^ 0xabcd);
        let manifest = format!(
            "[project]\ntrees = [\"trees/*.xml\"]\n\n[[specs]]\nname = \"{}\"\ntree = \"Main\"\n\
             formula = \"G \\\"{}\\\"\"\n",
            toml_escaped(&name),
            toml_escaped(&prop)
        );
        let dir = project(
            &format!("names-{seed}"),
            &[("btltl.toml", manifest.as_bytes())],
        );
        let (code, text) = btltl(&["check", "--no-cache", "--color", "never", &shown(&dir, "")]);
        assert!(
            matches!(code, Some(0..=3)) && !text.contains("panicked"),
            "seed {seed}: exit {code:?}: {text}"
        );
        let raw: Vec<char> = text
            .chars()
            .filter(|&c| {
                (c.is_control() && c != '\n')
                    || matches!(c, '\u{ad}' | '\u{200b}'..='\u{200f}' | '\u{2028}'..='\u{202e}' | '\u{2060}'..='\u{2069}' | '\u{feff}' | '\u{e0000}'..='\u{e007f}')
            })
            .collect();
        assert!(raw.is_empty(), "seed {seed}: raw {raw:?} in: {text:?}");
        // A spec name cannot start a line of its own.
        assert_eq!(
            text.lines()
                .filter(|l| l.starts_with("FAILS") || l.starts_with("holds"))
                .count(),
            1,
            "seed {seed}: {text}"
        );
        // JSON and SARIF keep the name exact: they parse, and hold it.
        for format in ["json", "sarif"] {
            let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
                .args(["check", "--no-cache", "--format", format, &shown(&dir, "")])
                .output()
                .expect("run btltl");
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
                panic!(
                    "seed {seed}: {format} is not JSON ({e}): {:?}",
                    String::from_utf8_lossy(&out.stdout)
                )
            });
            let id = format!("spec:{name}");
            let found = |o: &serde_json::Value| o["id"] == id.as_str();
            let holds_name = match format {
                "json" => v["obligations"].as_array().unwrap().iter().any(found),
                _ => v.to_string().contains(&serde_json::to_string(&id).unwrap()),
            };
            assert!(holds_name, "seed {seed}: {format} lost the name: {v}");
        }
    }
}

/// A formula of 100,000 operands (far inside the 16 MiB input limit)
/// overflowed the stack (exit 134): BDD operations recurse once per
/// proposition, and decisions now run on threads with the stack for
/// that. Past a million propositions, no verdict (exit 3) with a message.
#[test]
fn a_formula_with_a_hundred_thousand_operands_is_decided() {
    let dir = project("wide", &[]);
    let wide = |n: usize| -> String {
        let ops: Vec<String> = (0..n).map(|i| format!("p{i}")).collect();
        format!("!({})\n", ops.join(" & "))
    };
    std::fs::write(dir.join("wide.ltl"), wide(100_000)).unwrap();
    let (code, text) = btltl(&["sat", "-F", &shown(&dir, "wide.ltl")]);
    assert_eq!(code, Some(0), "{}", &text[..text.len().min(500)]);
    assert!(
        text.starts_with("line 1: sat"),
        "{}",
        &text[..text.len().min(500)]
    );
    std::fs::write(dir.join("wider.ltl"), wide(1_100_000)).unwrap();
    let (code, text) = btltl(&["sat", "-F", &shown(&dir, "wider.ltl")]);
    assert_eq!(code, Some(3), "{}", &text[..text.len().min(500)]);
    assert!(
        text.contains("more than the 1000000 one decision takes"),
        "{text}"
    );
}

/// `trees = ["/**/*.xml"]` walked the whole file system (over 60 s): a
/// pattern that is absolute or goes up with `..` is refused at its position,
/// in `trees`, `contracts` and `exclude` alike.
#[test]
fn patterns_that_leave_the_project_are_refused() {
    for (key, pattern, why) in [
        ("trees", "/**/*.xml", "is absolute"),
        ("trees", "trees/../../*.xml", "goes up a folder"),
        ("contracts", "../contracts/*.toml", "goes up a folder"),
        ("exclude", "/etc/*.xml", "is absolute"),
    ] {
        let trees = if key == "trees" {
            format!("[\"{pattern}\"]")
        } else {
            "[\"trees/*.xml\"]".to_string()
        };
        let other = if key == "trees" {
            String::new()
        } else {
            format!("{key} = [\"{pattern}\"]\n")
        };
        let manifest = format!(
            "[project]\ntrees = {trees}\n{other}\n[[specs]]\nname = \"s\"\ntree = \"Main\"\nformula = \"G F a\"\n"
        );
        let dir = project("outside", &[("btltl.toml", manifest.as_bytes())]);
        let (code, text) = btltl(&["check", "--no-cache", &shown(&dir, "")]);
        assert_eq!(code, Some(2), "{pattern}: {text}");
        assert!(
            text.contains(&format!(
                "btltl.toml:{}:",
                if key == "trees" { 2 } else { 3 }
            )) && text.contains(&format!("pattern \"{pattern}\" {why}")),
            "{pattern}: {text}"
        );
        assert!(
            !dir.join(".btltl").exists(),
            "{pattern}: a cache was written"
        );
    }
}

/// The memory budget is the whole process's (`--max-memory`, in MiB): a
/// decision that finds it passed stops with exit 3 naming it, in text and
/// JSON. The explicit engine on the tree-shaped patrol(8) passes any budget
/// (it reached 1.75 GB against its state ceiling); the default portfolio
/// decides the same project inside 40 MiB, as it does a one-leaf tree.
/// (Until the engines' variable orders improved, a 1,000-leaf
/// ReactiveFallback served here: its vacuity question no longer needs
/// 40 MiB.)
#[test]
fn a_memory_budget_stops_a_decision_with_exit_3_naming_it() {
    let dir = std::env::temp_dir().join(format!("btltl-hostile-{}-memory", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    btltl::synth::families::write(&dir, &btltl::synth::families::patrol_tree(8)).unwrap();
    let dir = dir.to_str().unwrap();
    let args = [
        "check",
        dir,
        "--no-cache",
        "--engine",
        "explicit",
        "--max-memory",
        "40",
    ];
    let (code, text) = btltl(&args);
    assert_eq!(code, Some(3), "{text}");
    assert!(text.contains("memory budget of 40 MiB reached"), "{text}");
    let (code, text) = btltl(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(code, Some(3), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).expect("one JSON document");
    let spec = v["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:patrols")
        .expect("the spec's obligation");
    assert_eq!(spec["status"], "timeout", "{text}");
    assert!(
        spec["message"].as_str().unwrap().contains("--max-memory"),
        "{text}"
    );
    let (code, text) = btltl(&["check", dir, "--no-cache", "--max-memory", "40"]);
    assert_eq!(code, Some(0), "{text}");
    // A small tree stays far inside the same budget.
    let small = project("memory-small", &[]);
    let small = small.join("trees/main.xml");
    let (code, text) = btltl(&[
        "verify",
        small.to_str().unwrap(),
        "--spec",
        "G true",
        "--max-memory",
        "40",
    ]);
    assert_eq!(code, Some(0), "{text}");
}

/// The budget holds while a tree is lowered, too: 40,000 leaves of one
/// ReactiveFallback under `--max-memory 80` (before, lowering went on to
/// its 20 s timeout and 1.1 GB of RSS; now it stops in well under a
/// second).
#[test]
fn a_memory_budget_stops_lowering_too() {
    let (_dir, file) = wide_fallback("memory-lowering", 40_000);
    let (code, text) = btltl_within(
        &[
            "verify",
            &file,
            "--spec",
            "G true",
            "--timeout",
            "600",
            "--max-memory",
            "80",
        ],
        300,
    );
    assert_eq!(code, Some(3), "{text}");
    assert!(
        text.contains("memory budget of 80 MiB reached while lowering the tree"),
        "{text}"
    );
}

/// `behavior` under budgets from too small to lower the tree to plenty:
/// each run stops at lowering with exit 3 naming the budget, or prints the
/// behavior with exit 0, and where the budget ran out while simplifying it
/// says the formulas are printed as lowered (until review it printed them
/// without a word). The window where only simplification runs out exists on
/// a 1,000-leaf ReactiveFallback (about 20-24 MiB on the machine this was
/// written on); the scan covers it with room either side.
#[test]
fn behavior_past_the_memory_budget_says_it_is_not_simplified() {
    let (_dir, file) = wide_fallback("memory-behavior", 1_000);
    let (mut stopped, mut unsimplified, mut simplified) = (0, 0, 0);
    for mib in (2..=60).step_by(2) {
        let budget = mib.to_string();
        let (code, text) = btltl(&["--max-memory", &budget, "behavior", &file]);
        let warned = text.contains(&format!(
            "warning: memory budget of {mib} MiB reached while simplifying the behavior"
        ));
        match code {
            Some(3) => {
                assert!(
                    text.contains(&format!(
                        "memory budget of {mib} MiB reached while lowering"
                    )),
                    "{text}"
                );
                stopped += 1;
            }
            Some(0) if warned => {
                assert!(text.contains("success:"), "{text}");
                unsimplified += 1;
            }
            Some(0) => simplified += 1,
            other => panic!("--max-memory {mib}: {other:?}: {text}"),
        }
    }
    assert!(
        stopped > 0 && unsimplified > 0 && simplified > 0,
        "{stopped} stopped, {unsimplified} unsimplified, {simplified} simplified"
    );
}

/// Symbolic links back up the tree under a `**` pattern: two links to the
/// parent and one to the folder itself walked 2^32 paths (`check` ran past
/// a minute); each folder is now walked once, and the tree is read once.
#[cfg(unix)]
#[test]
fn symbolic_link_loops_under_a_double_star_pattern_end() {
    let dir = project("link-loops", &[]);
    let manifest = std::fs::read_to_string(dir.join("btltl.toml")).unwrap();
    let starred = manifest.replace("trees/*.xml", "trees/**/*.xml");
    assert_ne!(manifest, starred, "the manifest names trees/*.xml");
    std::fs::write(dir.join("btltl.toml"), starred).unwrap();
    for (link, to) in [
        ("trees/up1", ".."),
        ("trees/up2", ".."),
        ("trees/here", "."),
    ] {
        std::os::unix::fs::symlink(to, dir.join(link)).unwrap();
    }
    let (code, text) = btltl_within(&["check", dir.to_str().unwrap(), "--no-cache"], 60);
    // A verdict (its leaf has no contract, so `G F a` fails), not a tree
    // defined twice by one file seen through a link.
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("FAILS    spec:s"), "{text}");
}

/// An exclusion names the file itself, whichever way a pattern reaches it:
/// `trees/*/old.xml` reached `old.xml` through the link `trees/a -> b`
/// only, so `trees/b/old.xml` (a second `Main`) was read with the trees and
/// the check failed as bad input.
#[cfg(unix)]
#[test]
fn an_exclusion_holds_through_a_symbolic_link() {
    let manifest = "[project]\ntrees = [\"trees/b/*.xml\"]\nexclude = [\"trees/*/old.xml\"]\n\n\
                    [[specs]]\nname = \"s\"\ntree = \"Main\"\nformula = \"G true\"\n";
    let main = tree("", "<A/>");
    let dir = project(
        "exclude-link",
        &[
            ("btltl.toml", manifest.as_bytes()),
            ("trees/b/main.xml", main.as_bytes()),
            ("trees/b/old.xml", main.as_bytes()),
        ],
    );
    std::fs::remove_file(dir.join("trees/main.xml")).unwrap();
    std::os::unix::fs::symlink("b", dir.join("trees/a")).unwrap();
    let (code, text) = btltl_within(&["check", dir.to_str().unwrap(), "--no-cache"], 60);
    assert_eq!(code, Some(0), "{text}");
}

/// Run btltl with `args`, killed after `secs` seconds (then `None`): the
/// exit code and stdout + stderr.
fn btltl_within(args: &[&str], secs: u64) -> (Option<i32>, String) {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run btltl");
    let (mut out, mut err) = (child.stdout.take().unwrap(), child.stderr.take().unwrap());
    let reader = std::thread::spawn(move || {
        let mut text = String::new();
        let _ = out.read_to_string(&mut text);
        let _ = err.read_to_string(&mut text);
        text
    });
    let start = std::time::Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status.code();
        }
        if start.elapsed().as_secs() >= secs {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    (code, reader.join().unwrap_or_default())
}

/// `--timeout` bounds lowering too: a one-line ReactiveFallback of 99,000
/// leaves (about 2.5 s to lower on a 2-core machine) gives no verdict, exit
/// 3, under a timeout of 0.2 s; one of 40,000 leaves, in `verify` and
/// `check`, with nothing cached for it. (The 40,000 leaves ran past two
/// minutes when reading their positions, and then each child's tick
/// condition, was quadratic; with a timeout of 1 s, they stopped at 3.6 s,
/// the obligation's two decisions each taking the whole timeout.)
#[test]
fn timeout_bounds_lowering() {
    let (huge_dir, huge) = wide_fallback("lowering-timeout-huge", 99_000);
    let (code, text) = btltl_within(
        &[
            "verify",
            &huge,
            "--spec",
            "G true",
            "--timeout",
            "0.2",
            "--quiet",
        ],
        60,
    );
    assert_eq!(code, Some(3), "{text}");
    assert!(
        text.contains("lowering the tree took longer than the timeout (0.2 s)"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(huge_dir);
    let (dir, file) = wide_fallback("lowering-timeout", 40_000);
    let (code, text) = btltl_within(
        &[
            "verify",
            &file,
            "--spec",
            "G true",
            "--timeout",
            "1",
            "--quiet",
        ],
        60,
    );
    assert_eq!(code, Some(3), "{text}");
    assert!(text.contains("no verdict"), "{text}");
    // A wide Parallel (its exact lowering counts over every child: 200
    // children took 50 s and 2.8 GB past a 1 s timeout in review) ends
    // within the limits too.
    let leaves: String = (0..200).map(|i| format!("<L{i}/>")).collect();
    let wide = tree("", &format!("<Parallel>{leaves}</Parallel>"));
    let wide_dir = project("wide-parallel", &[("trees/main.xml", wide.as_bytes())]);
    let wide_file = wide_dir.join("trees/main.xml");
    let (code, text) = btltl_within(
        &[
            "verify",
            wide_file.to_str().unwrap(),
            "--spec",
            "G true",
            "--timeout",
            "1",
        ],
        30,
    );
    assert!(matches!(code, Some(0 | 3)), "{code:?}: {text}");
    let check = [
        "check",
        dir.to_str().unwrap(),
        "--timeout",
        "1",
        "--format",
        "json",
    ];
    for _ in 0..2 {
        let (code, text) = btltl_within(&check, 60);
        assert_eq!(code, Some(3), "{text}");
        // (The JSON document is the first line; a warning follows on stderr.)
        let json = text.lines().next().unwrap_or_default();
        let v: serde_json::Value = serde_json::from_str(json).expect("one JSON document");
        let ob = &v["obligations"][0];
        assert_eq!(ob["status"], "timeout", "{text}");
        assert_eq!(ob["cached"], false, "{text}");
    }
}
