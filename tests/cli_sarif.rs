//! `--format sarif` of `check` and `verify`: the SARIF 2.1.0 structure, one
//! result per obligation that does not hold, its level, and locations relative
//! to the manifest's folder (the spec's TOML line, the XML nodes of the
//! counterexample).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn btltl(args: &[&str], cwd: &Path) -> (Option<i32>, Value, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run btltl");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let v: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)));
    (out.status.code(), v, stderr)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The 1-based line of the first line of `text` containing `needle` (after
/// line `after`).
fn line_of(text: &str, needle: &str, after: usize) -> usize {
    text.lines()
        .enumerate()
        .skip(after)
        .find(|(_, l)| l.contains(needle))
        .map(|(i, _)| i + 1)
        .unwrap_or_else(|| panic!("{needle} not found"))
}

/// The log's one run, checked for the parts every log must have.
fn run_of(v: &Value) -> &Value {
    assert_eq!(v["version"], "2.1.0");
    assert_eq!(
        v["$schema"],
        "https://json.schemastore.org/sarif-2.1.0.json"
    );
    let runs = v["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 1);
    let run = &runs[0];
    let driver = &run["tool"]["driver"];
    assert_eq!(driver["name"], "btltl");
    assert_eq!(driver["version"], env!("CARGO_PKG_VERSION"));
    let rules: Vec<&str> = driver["rules"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_str().unwrap())
        .collect();
    for kind in ["spec", "refinement", "contract", "interface", "pre"] {
        assert!(rules.contains(&kind), "no rule {kind}: {rules:?}");
    }
    for r in run["results"].as_array().expect("results") {
        let i = r["ruleIndex"].as_u64().unwrap() as usize;
        assert_eq!(rules[i], r["ruleId"], "ruleIndex points at ruleId");
    }
    run
}

fn results(run: &Value) -> &Vec<Value> {
    run["results"].as_array().unwrap()
}

fn physical(loc: &Value) -> (&str, u64, u64) {
    let p = &loc["physicalLocation"];
    (
        p["artifactLocation"]["uri"].as_str().unwrap(),
        p["region"]["startLine"].as_u64().unwrap(),
        p["region"]["startColumn"].as_u64().unwrap(),
    )
}

#[test]
fn mars_rover_failure_is_located_in_toml_and_xml() {
    let fixture = root().join("fixtures/mars_rover");
    // Run from the project root, naming the fixture by a relative path: the
    // URIs must still be relative to the manifest's folder.
    let (code, v, stderr) = btltl(
        &[
            "check",
            "fixtures/mars_rover",
            "--no-cache",
            "--format",
            "sarif",
        ],
        &root(),
    );
    assert_eq!(code, Some(1), "{stderr}");
    let run = run_of(&v);
    let base = run["originalUriBaseIds"]["%SRCROOT%"]["uri"]
        .as_str()
        .unwrap();
    assert!(
        base.starts_with("file:///") && base.ends_with("/fixtures/mars_rover/"),
        "{base}"
    );
    // Exactly the obligations that do not hold (per the JSON report).
    let (_, json, _) = btltl(
        &[
            "check",
            "fixtures/mars_rover",
            "--no-cache",
            "--format",
            "json",
        ],
        &root(),
    );
    let failing: Vec<&str> = json["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["status"] != "holds")
        .map(|o| o["id"].as_str().unwrap())
        .collect();
    let ids: Vec<&str> = results(run)
        .iter()
        .map(|r| r["properties"]["obligation"].as_str().unwrap())
        .collect();
    assert_eq!(ids, failing);
    let r = results(run)
        .iter()
        .find(|r| r["properties"]["obligation"] == "spec:rover")
        .expect("spec:rover fails");
    assert_eq!(r["ruleId"], "spec");
    assert_eq!(r["level"], "error");
    let text = r["message"]["text"].as_str().unwrap();
    assert!(text.contains("running UnfoldPanels"), "{text}");
    let (uri, line, column) = physical(&r["locations"][0]);
    assert_eq!(uri, "btltl.toml");
    assert_eq!(
        r["locations"][0]["physicalLocation"]["artifactLocation"]["uriBaseId"],
        "%SRCROOT%"
    );
    let manifest = std::fs::read_to_string(fixture.join("btltl.toml")).unwrap();
    let name_line = line_of(&manifest, "name = \"rover\"", 0);
    assert_eq!(line as usize, name_line - 1, "the [[specs]] line");
    assert_eq!(column, 1);
    // The counterexample's leaves, at their XML elements.
    let xml = std::fs::read_to_string(fixture.join("trees/rover.xml")).unwrap();
    let related = r["relatedLocations"].as_array().expect("relatedLocations");
    let unfold = related
        .iter()
        .find(|l| {
            l["logicalLocations"][0]["fullyQualifiedName"]
                == "MarsRover/ReactiveFallback/ReactiveSequence[0]/UnfoldPanels"
        })
        .expect("UnfoldPanels runs in the counterexample");
    let (uri, line, column) = physical(unfold);
    assert_eq!(uri, "trees/rover.xml");
    let want = line_of(&xml, "<UnfoldPanels/>", 0);
    assert_eq!(line as usize, want);
    let indent = xml.lines().nth(want - 1).unwrap().find('<').unwrap();
    assert_eq!(column as usize, indent + 1);
    let tree = related
        .iter()
        .find(|l| l["logicalLocations"][0]["fullyQualifiedName"] == "MarsRover")
        .expect("the tree is a related location");
    let (uri, line, _) = physical(tree);
    assert_eq!(uri, "trees/rover.xml");
    assert_eq!(
        line as usize,
        line_of(&xml, "<BehaviorTree ID=\"MarsRover\">", 0)
    );
}

fn temp_project(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-sarif-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (file, text) in files {
        let path = dir.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

/// `Main` runs a SubTree `Worker`; the leaf that is RUNNING is in `Worker`.
const TREES: &str = r#"<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <IsReady/>
      <SubTree ID="Worker"/>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="Worker">
    <ReactiveFallback>
      <IsDone/>
      <Work/>
    </ReactiveFallback>
  </BehaviorTree>
</root>
"#;

const CONTRACTS: &str = r#"
[contracts.IsReady]
condition = "ready"

[contracts.IsDone]
condition = "done"

[contracts.Work]
success = "done"
guarantee = "F done"

[environments.never]
guarantee = "false"
"#;

fn manifest(specs: &str) -> String {
    format!("[project]\ntrees = [\"bt/*.xml\"]\ncontracts = [\"c/*.toml\"]\n{specs}")
}

#[test]
fn failing_spec_in_a_subtree_vacuous_spec_and_holding_project() {
    let failing = manifest(
        r#"
[[specs]]
name = "ready-means-done"
tree = "Main"
formula = "G(ready -> done)"

[[specs]]
name = "nothing-runs"
tree = "Main"
environment = "never"
formula = "G ready"
"#,
    );
    let dir = temp_project(
        "failing",
        &[
            ("bt/trees.xml", TREES),
            ("c/leaves.toml", CONTRACTS),
            ("btltl.toml", &failing),
        ],
    );
    let (code, v, stderr) = btltl(&["check", "--no-cache", "--format", "sarif"], &dir);
    assert_eq!(code, Some(1), "{stderr}");
    let run = run_of(&v);
    let by_id = |id: &str| {
        results(run)
            .iter()
            .find(|r| r["properties"]["obligation"] == id)
            .unwrap_or_else(|| panic!("no result for {id}: {v}"))
    };
    let fails = by_id("spec:ready-means-done");
    assert_eq!(fails["level"], "error");
    let (uri, line, _) = physical(&fails["locations"][0]);
    assert_eq!((uri, line), ("btltl.toml", 5));
    // A violation is `ready & !done`: then `Work` runs. It is placed inside the SubTree's target tree.
    let work = fails["relatedLocations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| {
            l["logicalLocations"][0]["fullyQualifiedName"]
                .as_str()
                .is_some_and(|p| p.ends_with("/Work"))
        })
        .unwrap_or_else(|| panic!("Work never runs? {fails}"));
    let (uri, line, column) = physical(work);
    assert_eq!(uri, "bt/trees.xml");
    assert_eq!((line, column), (11, 7));
    let vacuous = by_id("spec:nothing-runs");
    assert_eq!(vacuous["properties"]["status"], "vacuous");
    assert_eq!(vacuous["level"], "warning");
    assert_eq!(results(run).len(), 2, "only what does not hold: {v}");

    let holding = manifest(
        r#"
[[specs]]
name = "progress"
tree = "Main"
formula = "G(ready -> F(done | !ready))"
"#,
    );
    std::fs::write(dir.join("btltl.toml"), holding).unwrap();
    let (code, v, stderr) = btltl(&["check", "--no-cache", "--format", "sarif"], &dir);
    assert_eq!(code, Some(0), "{stderr}");
    let run = run_of(&v);
    assert!(results(run).is_empty(), "{v}");
    assert_eq!(run["invocations"][0]["executionSuccessful"], true);

    // Bad input: still a SARIF log, marked unsuccessful, the error located.
    std::fs::write(
        dir.join("btltl.toml"),
        manifest("\n[[specs]]\nname = \"x\"\ntree = \"Main\"\nformula = \"G (\"\n"),
    )
    .unwrap();
    let (code, v, stderr) = btltl(&["check", "--no-cache", "--format", "sarif"], &dir);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("btltl.toml:8:"), "{stderr}");
    let run = run_of(&v);
    assert!(results(run).is_empty());
    let inv = &run["invocations"][0];
    assert_eq!(inv["executionSuccessful"], false);
    let note = &inv["toolExecutionNotifications"][0];
    assert_eq!(note["level"], "error");
    let (uri, line, _) = physical(&note["locations"][0]);
    assert_eq!((uri, line), ("btltl.toml", 8));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn verify_places_its_result_at_the_tree() {
    let dir = temp_project(
        "verify",
        &[("bt/trees.xml", TREES), ("c/leaves.toml", CONTRACTS)],
    );
    let (code, v, stderr) = btltl(
        &[
            "verify",
            "bt/trees.xml",
            "--tree",
            "Main",
            "--contracts",
            "c/leaves.toml",
            "--spec",
            "G !done",
            "--format",
            "sarif",
        ],
        &dir,
    );
    assert_eq!(code, Some(1), "{stderr}");
    let run = run_of(&v);
    let [r] = &results(run)[..] else {
        panic!("one result: {v}")
    };
    assert_eq!(r["ruleId"], "spec");
    assert_eq!(r["level"], "error");
    assert_eq!(physical(&r["locations"][0]), ("bt/trees.xml", 2, 3));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two files define `MainTree`, each with a SubTree `Worker` of its own: a
/// spec on `b.xml#MainTree` is located in `b.xml`, its RUNNING leaf in
/// `b.xml`'s `Worker` (BehaviorTree.CPP resolves a SubTree in its own file
/// first), not nowhere, as when the bare ID was looked up.
#[test]
fn a_tree_named_by_file_is_located_in_its_file() {
    let tree = |leaf: &str| {
        format!(
            "<root BTCPP_format=\"4\" main_tree_to_execute=\"MainTree\">\n  <BehaviorTree ID=\"MainTree\">\n    \
             <Sequence>\n      <Check/>\n      <SubTree ID=\"Worker\"/>\n    </Sequence>\n  </BehaviorTree>\n  \
             <BehaviorTree ID=\"Worker\">\n    <{leaf}/>\n  </BehaviorTree>\n</root>\n"
        )
    };
    let (a, b) = (tree("WorkA"), tree("WorkB"));
    let manifest = "[project]\ntrees = [\"bt/*.xml\"]\n\n[contracts.Check]\ncondition = \"ok\"\n\n\
                    [contracts.WorkB]\nguarantee = \"true\"\n\n[environments.ready]\nguarantee = \"G ok\"\n\n\
                    [[specs]]\nname = \"s\"\ntree = \"bt/b.xml#MainTree\"\nenvironment = \"ready\"\n\
                    formula = \"F done\"\n";
    let dir = temp_project(
        "by-file",
        &[("bt/a.xml", &a), ("bt/b.xml", &b), ("btltl.toml", manifest)],
    );
    let (code, v, err) = btltl(&["check", "--no-cache", "--format", "sarif"], &dir);
    assert_eq!(code, Some(1), "{err}");
    let run = run_of(&v);
    let spec = results(run)
        .iter()
        .find(|r| r["properties"]["obligation"] == "spec:s")
        .expect("the spec's result");
    let related = spec["relatedLocations"]
        .as_array()
        .expect("related locations");
    let leaf = related
        .iter()
        .find(|l| {
            l["message"]["text"]
                .as_str()
                .is_some_and(|t| t.contains("WorkB"))
        })
        .unwrap_or_else(|| panic!("no RUNNING WorkB: {spec}"));
    assert_eq!(
        physical(leaf),
        ("bt/b.xml", line_of(&b, "<WorkB/>", 0) as u64, 5),
        "{leaf}"
    );
    let tree_loc = related.last().unwrap();
    assert_eq!(physical(tree_loc).0, "bt/b.xml", "{tree_loc}");
}
