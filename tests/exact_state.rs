//! End to end on exact hidden state and status atoms: `btltl check
//! fixtures/patrol` proves what needs the memory Sequence's index as state
//! (GoToB is not ticked before the robot was at A) and what is stated with
//! status atoms, and refutes a liveness spec with a counterexample that it
//! calls a physical run. Bad atoms are errors naming what they match.

use serde_json::Value;
use std::path::Path;
use std::process::Command;

mod common;

/// A fresh copy of the fixture in a scratch folder named `name`.
fn scratch_copy(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-exact-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    common::copy_dir(&fixture(), &dir);
    dir
}

fn fixture() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/patrol")
}

#[test]
fn patrol_specs_hold_and_fail_as_stated() {
    let (code, json) = common::check_json(&fixture());
    assert_eq!(code, 1, "{json}");
    let st = common::statuses(&json);
    for id in [
        "spec:a-before-b",
        "spec:stop-only-for-obstacles",
        "spec:never-fails-when-clear",
    ] {
        assert_eq!(st[id], "holds", "{id}: {json}");
    }
    assert_eq!(st["spec:reaches-b"], "fails", "{json}");
    let fails = json["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:reaches-b")
        .unwrap();
    let message = fails["message"].as_str().unwrap();
    assert!(
        message.contains("physical run") && message.contains("no node is over-approximated"),
        "{message}"
    );
}

/// The same tree with one `SequenceWithMemory` added: under `tickOnce()`
/// its wake-up may tick the root again within an instant, so the memory
/// Sequence is lowered with its per-instant abstraction and "a-before-b" is
/// no longer proved (sound, less precise); with `tick = "exactly-once"` it
/// is proved again.
#[test]
fn a_wake_up_emitter_under_tick_once_falls_back_to_the_abstraction() {
    let dir = scratch_copy("wake");
    let tree = dir.join("trees/patrol.xml");
    let xml = std::fs::read_to_string(&tree).unwrap().replace(
        "<Stop/>",
        "<SequenceWithMemory><Stop/><Stop/></SequenceWithMemory>",
    );
    std::fs::write(&tree, xml).unwrap();
    let (_, json) = common::check_json(dir.as_path());
    let st = common::statuses(&json);
    assert_eq!(st["spec:a-before-b"], "fails", "{json}");
    let manifest = dir.as_path().join("btltl.toml");
    let toml = std::fs::read_to_string(&manifest).unwrap().replace(
        "trees = [\"trees/*.xml\"]",
        "trees = [\"trees/*.xml\"]\ntick = \"exactly-once\"",
    );
    std::fs::write(&manifest, toml).unwrap();
    let (_, json) = common::check_json(dir.as_path());
    let st = common::statuses(&json);
    assert_eq!(st["spec:a-before-b"], "holds", "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn status_atoms_that_name_nothing_or_several_nodes_are_errors() {
    let dir = scratch_copy("atoms");
    let tree = dir.join("trees/patrol.xml");
    // Two nodes named "Leg".
    let xml = std::fs::read_to_string(&tree)
        .unwrap()
        .replace("<GoToA/>", "<GoToA name=\"Leg\"/>")
        .replace("<GoToB/>", "<GoToB name=\"Leg\"/>");
    std::fs::write(&tree, xml).unwrap();
    let manifest = dir.as_path().join("btltl.toml");
    let mut toml = std::fs::read_to_string(&manifest).unwrap();
    toml.push_str(
        "\n[[specs]]\nname = \"typo\"\ntree = \"Patrol\"\nformula = 'G !\"GoToC:running\"'\n\
         \n[[specs]]\nname = \"twice\"\ntree = \"Patrol\"\nformula = 'G !\"Leg:running\"'\n\
         \n[[specs]]\nname = \"by-name\"\ntree = \"Patrol\"\nformula = 'G (\"Round:failure\" -> blocked)'\n",
    );
    std::fs::write(&manifest, toml).unwrap();
    let (code, json) = common::check_json(dir.as_path());
    assert_eq!(code, 2, "{json}");
    let find = |id: &str| {
        json["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .unwrap_or_else(|| panic!("{id} in {json}"))
            .clone()
    };
    let typo = find("spec:typo");
    assert_eq!(typo["status"], "error");
    assert!(
        typo["message"]
            .as_str()
            .unwrap()
            .contains("no node of tree Patrol"),
        "{typo}"
    );
    let twice = find("spec:twice");
    let m = twice["message"].as_str().unwrap();
    assert!(
        m.contains("is the name of 2 nodes")
            && m.contains("patrol.xml:14:")
            && m.contains("patrol.xml:15:"),
        "{m}"
    );
    // A unique name= is fine: the Sequence "Round" fails only when blocked.
    assert_eq!(find("spec:by-name")["status"], "holds", "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `btltl check` in a subfolder of the project finds the manifest above it
/// (INTERFACE.md: "the current folder, then its parents, like cargo").
#[test]
fn check_finds_the_manifest_from_a_subfolder() {
    let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(["check", "--format", "json", "--no-cache"])
        .current_dir(fixture().join("trees"))
        .output()
        .expect("btltl runs");
    let json: Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&out.stderr)));
    assert_eq!(out.status.code(), Some(1), "{json}");
    assert_eq!(
        common::statuses(&json)["spec:a-before-b"],
        "holds",
        "{json}"
    );
}

/// Nav2's RoundRobin as state (`fixtures/round_robin`): the next tick starts
/// after the child that succeeded and resumes a running one, which the
/// per-instant abstraction (any child may be skipped at any instant) refutes.
#[test]
fn round_robin_specs_hold_and_fail_as_stated() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/round_robin");
    let (code, json) = common::check_json(&dir);
    assert_eq!(code, 1, "{json}");
    let st = common::statuses(&json);
    for id in [
        "spec:wait-follows-spin",
        "spec:resumes-the-running-behavior",
        "spec:never-fails-without-errors",
    ] {
        assert_eq!(st[id], "holds", "{id}: {json}");
    }
    assert_eq!(st["spec:spin-runs-again"], "fails", "{json}");
    let fails = json["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:spin-runs-again")
        .unwrap();
    let message = fails["message"].as_str().unwrap();
    assert!(
        message.contains("no node is over-approximated"),
        "{message}"
    );
    assert!(
        !fails["notes"].to_string().contains("abstraction"),
        "{fails}"
    );
}

/// BehaviorTree.CPP 4's `SequenceWithMemory` as state under
/// `tick = "exactly-once"` (`fixtures/memory`): the index survives a
/// failure, and a child that completes without having been RUNNING wakes
/// the caller instead of ticking the next child; a child that was RUNNING
/// lets the next one run in the same instant, which the failing spec shows
/// with a physical counterexample.
#[test]
fn sequence_with_memory_specs_hold_and_fail_as_stated() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/memory");
    let (code, json) = common::check_json(&dir);
    assert_eq!(code, 1, "{json}");
    let st = common::statuses(&json);
    for id in [
        "spec:failure-keeps-the-index",
        "spec:wake-up-after-a-condition",
    ] {
        assert_eq!(st[id], "holds", "{id}: {json}");
    }
    let id = "spec:patrol-never-follows-in-one-instant";
    assert_eq!(st[id], "fails", "{json}");
    let fails = json["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == id)
        .unwrap();
    let message = fails["message"].as_str().unwrap();
    assert!(
        message.contains("no node is over-approximated"),
        "{message}"
    );
}

/// A `WaitValueUpdate` never resets its child, so a `Sequence` under it that
/// has one skippable child can answer SKIPPED after enough runs, which a
/// `ReactiveSequence` takes as SUCCESS: `B` is then ticked although `W` did
/// not succeed. A node skipped by its `_skipIf` did not succeed either.
/// (Found in review; both used to "hold": a status atom read the
/// pre-condition wrap's outcome, in which SKIPPED counts as SUCCESS.)
#[test]
fn a_skipped_answer_of_a_never_reset_child_is_not_ruled_out() {
    let dir = std::env::temp_dir().join(format!("btltl-unreset-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("tree.xml"),
        r#"<root BTCPP_format="4">
  <BehaviorTree ID="T">
    <ReactiveSequence>
      <WaitValueUpdate name="W" entry="{goal}">
        <Sequence>
          <RunOnce><Init/></RunOnce>
          <Check/>
        </Sequence>
      </WaitValueUpdate>
      <Act name="B"/>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="P">
    <ReactiveSequence>
      <Probe name="C" _skipIf="busy"/>
      <Act name="D"/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
"#,
    )
    .unwrap();
    std::fs::write(
        dir.join("btltl.toml"),
        r#"[project]
trees = ["tree.xml"]

[contracts.Init]
condition = "init"

[contracts.Check]
condition = "ok"

[contracts.Act]
success = "acted"
failure = "!acted"

[contracts.Probe]
condition = "seen"

[[specs]]
name = "b-only-after-w"
tree = "T"
formula = "G (\"B:ticked\" -> \"W:success\")"

# A node skipped by its pre-condition returned SKIPPED, not SUCCESS.
[[specs]]
name = "d-only-after-c"
tree = "P"
formula = "G (\"D:ticked\" -> \"C:success\")"
"#,
    )
    .unwrap();
    let (code, json) = common::check_json(&dir);
    let st = common::statuses(&json);
    assert_eq!(st["spec:b-only-after-w"], "fails", "{json}");
    assert_eq!(st["spec:d-only-after-c"], "fails", "{json}");
    assert_eq!(code, 1, "{json}");
    let _ = std::fs::remove_dir_all(&dir);
}
