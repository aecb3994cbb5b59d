use super::*;
use crate::ltl::parse;

/// A fresh folder holding `files`; removed when dropped.
struct Dir(PathBuf);

impl Dir {
    fn new(tag: &str, files: &[(&str, &str)]) -> Dir {
        let root =
            std::env::temp_dir().join(format!("btltl-manifest-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for (name, text) in files {
            let p = root.join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, text).unwrap();
        }
        Dir(root)
    }

    fn manifest(&self) -> PathBuf {
        self.0.join(MANIFEST_NAME)
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const TREE: &str = r#"<root BTCPP_format="4">
  <BehaviorTree ID="Main"><ReactiveSequence><IsStorm/><Act/></ReactiveSequence></BehaviorTree>
  <BehaviorTree ID="Impl"><Act/></BehaviorTree>
</root>"#;

/// Errors of a manifest (with `files` beside it), with the folder prefix cut.
fn errors(tag: &str, manifest: &str, files: &[(&str, &str)]) -> Vec<String> {
    let mut all = vec![(MANIFEST_NAME, manifest), ("trees/t.xml", TREE)];
    all.extend_from_slice(files);
    let dir = Dir::new(tag, &all);
    let mut store = Store::new();
    let prefix = format!("{}/", dir.0.display());
    match Project::load(&dir.manifest(), &mut store) {
        Ok(_) => vec![],
        Err(e) => {
            e.0.iter()
                .map(|e| e.to_string().replace(&prefix, ""))
                .collect()
        }
    }
}

#[test]
fn reads_a_full_manifest() {
    let manifest = r#"
[project]
trees = ["trees/**/*.xml"]
contracts = ["contracts/*.toml"]

[contracts.IsStorm]
condition = "storm"

[contracts.Act]
success = "done"
failure = 'stuck & !done'
guarantee = """
F done"""

[contracts.Impl]
success = "done"
failure = "stuck & !done"
refinement = "weak"
environment = "base"

[environments.mars]
guarantee = "FG !storm"

[[specs]]
name = "s1"
tree = "Main"
environment = "mars"
formula = "F done"

[[specs]]
name = "s2"
tree = "Main"
formula = "G !crash"

[[refinements]]
name = "r"
implementation = "Impl"
abstract = "Act"
environment = "base"
kind = "weak"
"#;
    let extra = r#"
[contracts.Other]
success = "x"

[environments.base]
guarantee = "GF x"
"#;
    let dir = Dir::new(
        "full",
        &[
            (MANIFEST_NAME, manifest),
            ("trees/t.xml", TREE),
            ("contracts/more.toml", extra),
        ],
    );
    let mut s = Store::new();
    let project = Project::load(&dir.manifest(), &mut s).unwrap_or_else(|e| panic!("{e}"));
    let m = &project.manifest;
    assert_eq!(m.tree_files, [dir.0.join("trees/t.xml")]);
    assert_eq!(m.contract_files, [dir.0.join("contracts/more.toml")]);
    let c = &m.contracts.contracts;
    assert_eq!(
        c.keys().collect::<Vec<_>>(),
        ["Act", "Impl", "IsStorm", "Other"]
    );
    let storm = parse(&mut s, "storm").unwrap();
    let not_storm = parse(&mut s, "!storm").unwrap();
    assert_eq!(c["IsStorm"].behavior, Behavior::new(storm, not_storm, TRUE));
    let act = c["Act"].behavior;
    assert_eq!(act.success, parse(&mut s, "done").unwrap());
    assert_eq!(act.failure, parse(&mut s, "stuck & !done").unwrap());
    assert_eq!(act.guarantee, parse(&mut s, "F done").unwrap());
    assert_eq!(c["Act"].guarantee.as_ref().unwrap().text, "F done");
    assert_eq!(c["Other"].behavior.failure, FALSE);
    assert_eq!(c["Other"].behavior.guarantee, TRUE);
    assert_eq!(
        c["Impl"].refinement.as_ref().unwrap().value,
        RefinementKind::Weak
    );
    assert_eq!(c["Act"].pos.line, 9);
    assert_eq!(c["Act"].pos.column, 12);
    let envs = &m.contracts.environments;
    assert_eq!(envs["mars"].behavior.success, FALSE);
    assert_eq!(
        envs["base"].behavior.guarantee,
        parse(&mut s, "GF x").unwrap()
    );
    assert_eq!(m.specs.len(), 2);
    assert_eq!(m.specs[0].name, "s1");
    assert_eq!(m.specs[0].tree.value, "Main");
    assert_eq!(m.specs[0].environment.as_ref().unwrap().value, "mars");
    assert_eq!(m.specs[1].environment, None);
    assert_eq!(m.specs[1].formula.text, "G !crash");
    assert_eq!(
        (m.specs[1].tree.pos.line, m.specs[1].tree.pos.column),
        (32, 8)
    );
    assert_eq!(m.refinements.len(), 1);
    assert_eq!(m.refinements[0].kind, RefinementKind::Weak);
    assert_eq!(m.refinements[0].abstract_contract.value, "Act");
    assert!(project.forest.tree("Impl").is_some());
    assert_eq!(m.contracts.behaviors()["Act"], act);
    // Found from a subfolder, like cargo.
    assert_eq!(Manifest::find(&dir.0.join("trees")), Some(dir.manifest()));
}

#[test]
fn unknown_keys_and_types() {
    let got = errors(
        "keys",
        "[project]\ntrees = [\"trees/*.xml\"]\nname = \"x\"\n\n[contracts.A]\nsucces = \"p\"\n\n[[specs]]\nname = \"s\"\ntree = \"Main\"\nformula = 3\n\n[spec]\n",
        &[],
    );
    assert_eq!(
        got,
        [
            "btltl.toml:13:2: unknown key `spec` in the manifest (expected `project`, `contracts`, \
             `environments`, `specs`, `refinements`)",
            "btltl.toml:3:1: unknown key `name` in [project] (expected `trees`, `exclude`, `contracts`, `tick`)",
            "btltl.toml:6:1: unknown key `succes` in [contracts.A] (expected `success`, \
             `failure`, `guarantee`, `condition`, `refinement`, `environment`)",
            "btltl.toml:11:11: spec \"s\" formula must be a string holding a formula, found \
             integer",
        ]
    );
}

#[test]
fn ltl_errors_point_into_the_string() {
    // Plain string: the `)` at column 13 of the formula, 26 of the line.
    let m = "[project]\ntrees = [\"trees/*.xml\"]\n[contracts.A]\nguarantee = \"F(a & b) & c)\"\n";
    assert_eq!(
        errors("ltl1", m, &[]),
        [
            "btltl.toml:4:26: LTL syntax error in [contracts.A] guarantee: expected an operator \
          or end of input, found ')'"
        ]
    );
    // Escapes before the error shift it in the file, not in the formula.
    let m = "[project]\ntrees = [\"trees/*.xml\"]\n[contracts.A]\nguarantee = \"\\\"x y\\\" & \\u0061 U )\"\n";
    assert_eq!(
        errors("ltl2", m, &[]),
        [
            "btltl.toml:4:33: LTL syntax error in [contracts.A] guarantee: expected a formula, \
          found ')'"
        ]
    );
    // Multi-line basic string with a trimmed first newline and a line-ending
    // backslash.
    let m = "[project]\ntrees = [\"trees/*.xml\"]\n[[specs]]\nname = \"s\"\ntree = \"Main\"\nformula = \"\"\"\nG(a -> \\\n    F b)\n  & (c d)\"\"\"\n";
    assert_eq!(
        errors("ltl3", m, &[]),
        [
            "btltl.toml:9:8: LTL syntax error in spec \"s\" formula: expected ')' or an \
          operator, found proposition 'd'"
        ]
    );
    // Literal multi-line string.
    let m =
        "[project]\ntrees = [\"trees/*.xml\"]\n[environments.e]\nguarantee = '''\nG a\n  U U'''\n";
    assert_eq!(
        errors("ltl4", m, &[]),
        [
            "btltl.toml:6:5: LTL syntax error in [environments.e] guarantee: expected a formula, \
          found 'U'"
        ]
    );
}

#[test]
fn semantic_errors() {
    let m = r#"[project]
trees = ["trees/*.xml"]
contracts = ["more.toml"]

[contracts.A]
success = "F a"
[contracts.B]
condition = "b"
failure = "c"
[contracts.C]
refinement = "strongest"
[contracts.Act]
success = "x"
environment = "nowhere"
[contracts.Impl]
refinement = "weak"

[[specs]]
name = "s"
tree = "Missing"
environment = "mars"
formula = "true"

[[specs]]
name = "s"
tree = "Main"
formula = "true"

[[specs]]
tree = "Main"

[[refinements]]
name = "r"
implementation = "Nope"
abstract = "Nothing"
"#;
    let more = "[contracts.Impl]\nsuccess = \"y\"\n[project]\n";
    assert_eq!(
        errors("semantic", m, &[("more.toml", more)]),
        [
            "btltl.toml:6:11: [contracts.A] success must be propositional (no X, F, G, U, R, W, \
             M), found \"F a\"",
            "btltl.toml:9:11: [contracts.B]: `condition` is shorthand for success and failure; \
             do not give `failure` as well",
            "btltl.toml:11:14: [contracts.C] refinement must be \"strong\" or \"weak\", found \
             \"strongest\"",
            "btltl.toml:25:8: spec \"s\" is already defined at btltl.toml:18:1",
            "btltl.toml:29:1: [[specs]] has no `name`",
            "btltl.toml:29:1: [[specs]] has no `formula`",
            "more.toml:3:2: unknown key `project` in a contracts file (expected `contracts`, \
             `environments`)",
            "more.toml:1:12: contract \"Impl\" is already defined at btltl.toml:15:12",
            "btltl.toml:14:15: no environment \"nowhere\" (none is defined)",
            "btltl.toml:21:15: no environment \"mars\" (none is defined)",
        ]
    );
    // References to trees and contracts, once the manifest itself is fine.
    let m = r#"[project]
trees = ["trees/*.xml"]
[contracts.Act]
success = "x"
environment = "e"
[environments.e]
[[specs]]
name = "s"
tree = "Missing"
formula = "true"
[[refinements]]
name = "r"
implementation = "Nope"
abstract = "Nothing"
"#;
    assert_eq!(
        errors("refs", m, &[]),
        [
            "btltl.toml:9:8: spec \"s\": no BehaviorTree with ID \"Missing\" (known trees: \
             Impl, Main)",
            "btltl.toml:13:18: refinement \"r\": no BehaviorTree with ID \"Nope\" (known trees: \
             Impl, Main)",
            "btltl.toml:14:12: refinement \"r\": no contract \"Nothing\"",
            "btltl.toml:5:15: `environment` is only for interface contracts, and \"Act\" is not \
             a BehaviorTree ID",
        ]
    );
}

#[test]
fn file_errors() {
    let got = errors(
        "files",
        "[project]\ntrees = [\"nope.xml\", \"none/*.xml\"]\n",
        &[],
    );
    assert_eq!(got.len(), 1, "{got:?}");
    assert!(got[0].starts_with("btltl.toml:2:10: no file \""), "{got:?}");
    let got = errors("empty", "[project]\ntrees = [\"none/*.xml\"]\n", &[]);
    assert_eq!(got, ["btltl.toml:2:10: the `trees` patterns match no file"]);
    let got = errors("syntax", "[project\n", &[]);
    assert_eq!(got.len(), 1);
    assert!(got[0].starts_with("btltl.toml:1:"), "{got:?}");
    assert!(got[0].contains("TOML syntax error"), "{got:?}");
    let got = errors("noproject", "[contracts.A]\n", &[]);
    assert_eq!(got, ["btltl.toml:1:1: the manifest has no [project] table"]);
    let got = errors(
        "badxml",
        "[project]\ntrees = [\"trees/*.xml\"]\n",
        &[(
            "trees/u.xml",
            "<root><BehaviorTree ID=\"Main\"><X/></BehaviorTree></root>",
        )],
    );
    // Another file's `Main` is fine (each is then named FILE#Main); one
    // file defining it twice is not.
    assert!(got.is_empty(), "{got:?}");
    let got = errors(
        "badxml2",
        "[project]\ntrees = [\"trees/*.xml\"]\n",
        &[(
            "trees/u.xml",
            "<root><BehaviorTree ID=\"U\"><X/></BehaviorTree><BehaviorTree ID=\"U\"><Y/>\
             </BehaviorTree></root>",
        )],
    );
    assert_eq!(got.len(), 1);
    assert!(
        got[0] == "trees/u.xml:1:47: BehaviorTree ID \"U\" is already defined at trees/u.xml:1:7",
        "{got:?}"
    );
}

/// Every manifest of the shared cases loads, with its trees.
#[test]
fn loads_the_shared_cases() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/cases");
    let Ok(cases) = std::fs::read_dir(&dir) else {
        eprintln!("no shared cases at {}; skipped", dir.display());
        return;
    };
    let mut n = 0;
    for case in cases {
        let path = case.unwrap().path().join(MANIFEST_NAME);
        let mut s = Store::new();
        let p = Project::load(&path, &mut s).unwrap_or_else(|e| panic!("{e}"));
        assert!(!p.manifest.specs.is_empty());
        assert!(p.forest.tree(&p.manifest.specs[0].tree.value).is_some());
        n += 1;
    }
    assert!(n >= 10, "only {n} cases");
}
