//! `btltl check`, `verify` and `behavior` on small manifests written on the fly:
//! bad manifests are exit 2 with file, line and column; verdicts and vacuity.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TREE: &str = r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <IsReady/>
      <Work/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
"#;

fn project(name: &str, manifest: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-cli-check-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tree.xml"), TREE).unwrap();
    std::fs::write(dir.join("btltl.toml"), manifest).unwrap();
    dir
}

fn btltl(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .arg(dir)
        .output()
        .expect("run btltl")
}

const GOOD: &str = r#"[project]
trees = ["tree.xml"]

[contracts.IsReady]
condition = "ready"

[contracts.Work]
success = "done"
guarantee = "F done"

[[specs]]
name = "progress"
tree = "Main"
formula = "G(ready -> F(done | !ready))"

[[specs]]
name = "never-done"
tree = "Main"
formula = "G !done"
"#;

#[test]
fn verdicts_and_exit_codes() {
    let dir = project("good", GOOD);
    let out = btltl(&["check", "--format", "json"], &dir);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let status = |id: &str| {
        v["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .map(|o| o["status"].as_str().unwrap().to_string())
    };
    assert_eq!(status("spec:progress").as_deref(), Some("holds"));
    assert_eq!(status("spec:never-done").as_deref(), Some("fails"));
    assert_eq!(status("contract:Work").as_deref(), Some("holds"));
    assert_eq!(v["summary"]["fails"], 1);
}

fn assert_bad(name: &str, manifest: &str, want: &str) {
    let dir = project(name, manifest);
    let out = btltl(&["check"], &dir);
    let err =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert!(err.contains(want), "{name}: expected {want:?} in\n{err}");
}

#[test]
fn bad_manifests_name_file_line_and_column() {
    let unknown_tree = GOOD.replace(
        "tree = \"Main\"\nformula = \"G !done\"",
        "tree = \"Nope\"\nformula = \"G !done\"",
    );
    assert_bad("unknown-tree", &unknown_tree, "btltl.toml:18:8");
    let bad_ltl = GOOD.replace("formula = \"G !done\"", "formula = \"G (!done\"");
    assert_bad("bad-ltl", &bad_ltl, "btltl.toml:19:20");
    let overlap = GOOD.replace(
        "success = \"done\"",
        "success = \"done\"\nfailure = \"done | ready\"",
    );
    assert_bad("overlap", &overlap, "btltl.toml:");
    let unknown_env = GOOD.replace(
        "name = \"progress\"",
        "name = \"progress\"\nenvironment = \"mars\"",
    );
    assert_bad("unknown-env", &unknown_env, "btltl.toml:");
    let temporal_success = GOOD.replace("success = \"done\"", "success = \"F done\"");
    assert_bad("temporal-success", &temporal_success, "btltl.toml:");
}

#[test]
fn a_spec_over_no_run_is_vacuous_not_holds() {
    let m = GOOD.to_string()
        + r#"
[environments.impossible]
guarantee = "false"

[[specs]]
name = "vacuous"
tree = "Main"
environment = "impossible"
formula = "G !done"
"#;
    let dir = project("vacuous", &m);
    let out = btltl(&["check", "--format", "json"], &dir);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let o = v["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:vacuous")
        .unwrap();
    assert_eq!(o["status"], "vacuous");
}

#[test]
fn verify_and_behavior_work_without_a_manifest() {
    let dir = project("oneoff", GOOD);
    let contracts = dir.join("contracts.toml");
    std::fs::write(
        &contracts,
        "[contracts.IsReady]\ncondition = \"ready\"\n[contracts.Work]\nsuccess = \"done\"\nguarantee = \"F done\"\n",
    )
    .unwrap();
    let tree = dir.join("tree.xml");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_btltl"))
            .args(args)
            .output()
            .unwrap()
    };
    let t = tree.to_str().unwrap();
    let c = contracts.to_str().unwrap();
    let out = run(&["verify", t, "--contracts", c, "--spec", "G !done"]);
    assert_eq!(out.status.code(), Some(1));
    let out = run(&[
        "verify",
        t,
        "--contracts",
        c,
        "--spec",
        "G(ready -> F(done | !ready))",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = run(&["verify", t, "--contracts", c, "--spec", "F done"]);
    assert_eq!(out.status.code(), Some(1), "never ready, never done");
    let out = run(&[
        "verify",
        t,
        "--contracts",
        c,
        "--spec",
        "F done",
        "--env",
        "G ready",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "always ready: Work runs until done"
    );
    let out = run(&["verify", t, "--spec", "G (", "--contracts", c]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&["behavior", t, "--contracts", c, "--format", "json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["tree"], "Main");
    assert!(v["success"].as_str().unwrap().contains("done"));
}

/// A runaway obligation is stopped by its limit and reported as `timeout`
/// (exit 3); the other obligations are still decided and reported. Neither
/// the timeout nor its absence of a verdict is written to the cache.
#[test]
fn a_resource_limit_stops_one_obligation_and_the_rest_are_reported() {
    let dir = project("limits", GOOD);
    let cache = dir.join("cache");
    let run = |extra: &[&str]| {
        let mut args = vec!["check", "--format", "json", "--cache"];
        let c = cache.to_str().unwrap().to_string();
        args.push(&c);
        args.extend_from_slice(extra);
        let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
            .args(&args)
            .arg(&dir)
            .env("BTLTL_SECRET_DIR", dir.join("secret"))
            .output()
            .unwrap();
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (out.status.code(), json)
    };
    // Two automaton states are too few for either spec with the explicit
    // engine; the contracts' checks are propositional and need none.
    let (code, json) = run(&["--engine", "explicit", "--max-states", "2"]);
    assert_eq!(code, Some(3), "{json}");
    let status = |j: &serde_json::Value, id: &str| {
        j["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .unwrap_or_else(|| panic!("no {id} in {j}"))["status"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(status(&json, "spec:progress"), "timeout");
    assert_eq!(status(&json, "contract:Work"), "holds");
    let stopped = json["summary"]["timeout"].as_u64().unwrap();
    assert!(stopped >= 1);
    // With the default limits both specs get their verdicts: nothing stale
    // was kept.
    let (code, json) = run(&[]);
    assert_eq!(code, Some(1), "{json}");
    assert_eq!(status(&json, "spec:progress"), "holds");
    assert_eq!(status(&json, "spec:never-done"), "fails");
    // Exactly the stopped ones are decided now; the rest come from the cache.
    assert_eq!(json["summary"]["decided"], stopped, "{json}");
}

/// Probable typos are warned about on stderr, with file:line:col, and
/// change no verdict: a contract keyed by no node (with the nearest node
/// ID), a contract keyed by a built-in, a spec proposition nothing mentions.
#[test]
fn typos_are_warned_about() {
    let manifest = r#"[project]
trees = ["tree.xml"]

[contracts.IsReady]
condition = "ready"

[contracts.Wrok]
success = "done"

[contracts.Sequence]
success = "true"

[[specs]]
name = "s"
tree = "Main"
formula = "G (ready | !ready) | redy"
"#;
    let dir = project("typos", manifest);
    let out = btltl(&["check", "--no-cache", "--quiet"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("btltl.toml:7:12: contract \"Wrok\" is keyed by no node of any tree (did you mean \"Work\"?)"),
        "{err}"
    );
    assert!(
        err.contains("btltl.toml:10:12: contract \"Sequence\" is keyed by a built-in node"),
        "{err}"
    );
    assert!(
        err.contains("proposition \"redy\" of spec \"s\" is in no contract or environment"),
        "{err}"
    );
    assert!(!err.contains("\"ready\""), "{err}");
    // The spec is valid whatever the warnings say.
    assert_eq!(out.status.code(), Some(0), "{err}");
    // A built-in in the wrong case.
    let dir = project("case", GOOD);
    std::fs::write(
        dir.join("tree.xml"),
        TREE.replace(
            "<ReactiveSequence>",
            "<ReactiveSequence><inverter><IsReady/></inverter>",
        ),
    )
    .unwrap();
    let out = btltl(&["check", "--no-cache", "--quiet"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tree.xml:3:23: node \"inverter\" is not the built-in \"Inverter\""),
        "{err}"
    );
    // A correct manifest gets none.
    let dir = project("no-typos", GOOD);
    let out = btltl(&["check", "--no-cache", "--quiet"], &dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("warning"), "{err}");
}

/// A tree's abstractions and defaulted leaves are summarised once per tree
/// in text output, listed per obligation with `--verbose`, and always all in
/// the JSON notes.
#[test]
fn tree_notes_are_summarised_once_per_tree() {
    let manifest = r#"[project]
trees = ["tree.xml"]

[[specs]]
name = "one"
tree = "Main"
formula = "G true"

[[specs]]
name = "two"
tree = "Main"
formula = "F true"
"#;
    let dir = project("tree-notes", manifest);
    // Both leaves lack a contract: the same two notes for either spec.
    let text = String::from_utf8(btltl(&["check", "--no-cache"], &dir).stdout).unwrap();
    assert_eq!(
        text.matches("tree Main: 2 leaves without a contract")
            .count(),
        1,
        "{text}"
    );
    assert!(!text.contains("has no contract"), "{text}");
    let verbose =
        String::from_utf8(btltl(&["check", "--no-cache", "--verbose"], &dir).stdout).unwrap();
    assert_eq!(
        verbose
            .matches("leaf Main/ReactiveSequence/IsReady has no contract")
            .count(),
        2
    );
    assert!(!verbose.contains("tree Main:"), "{verbose}");
    let json = btltl(&["check", "--no-cache", "--format", "json"], &dir).stdout;
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    for ob in v["obligations"].as_array().unwrap() {
        let notes = ob["notes"].to_string();
        assert!(notes.contains("Work has no contract"), "{notes}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The scalable families as trees (`synth::families`, the benchmarks of the
/// engines on composed formulas): their flat forms are unsatisfiable, so
/// each tree's spec holds; without its environment each fails (an alarm
/// may stay raised, a set flag may be cleared), so the check is not
/// vacuous either way.
#[test]
fn the_families_as_trees_hold_and_fail_without_their_environment() {
    use btltl::synth::families::{patrol_tree, sticky_tree, write};
    for (name, files) in [("patrol", patrol_tree(4)), ("sticky", sticky_tree(4))] {
        let dir =
            std::env::temp_dir().join(format!("btltl-cli-check-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write(&dir, &files).unwrap();
        let out = btltl(&["--format", "json", "check", "--no-cache"], &dir);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let spec = v["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["kind"] == "spec")
            .expect("a spec obligation");
        assert_eq!(spec["status"], "holds", "{name}: {v}");
        assert_eq!(out.status.code(), Some(0), "{name}: {v}");
        let manifest = dir.join("btltl.toml");
        let text = std::fs::read_to_string(&manifest).unwrap();
        let without = text
            .replace("environment = \"settle\"\n", "")
            .replace("environment = \"sticky\"\n", "");
        assert_ne!(without, text);
        std::fs::write(&manifest, without).unwrap();
        let out = btltl(&["--format", "json", "check", "--no-cache"], &dir);
        assert_eq!(out.status.code(), Some(1), "{name} without its environment");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
