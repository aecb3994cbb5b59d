//! End to end on Nav2's default NavigateToPose tree
//! (`fixtures/nav2_navigator`): with its RecoveryNodes, PipelineSequence and
//! memory Sequence/Fallback lowered exactly, the four properties the real
//! tree has hold (the goal is reached once failures stop, the robot keeps
//! following, no recovery behavior runs without failures, the root never
//! fails without failures), and progress without an environment fails.
//! (`simulate::btcpp` replays that counterexample on the real tree.)

use serde_json::Value;
use std::path::Path;

mod common;

#[test]
fn nav2_navigator_is_proved_where_the_real_tree_is_right() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/nav2_navigator");
    // (A generous limit: the decisions take seconds, and CI machines are
    // busy.)
    let (code, json) = common::check_json_with(&dir, &["--timeout", "900"]);
    let statuses = common::statuses(&json);
    for holds in [
        "spec:reaches-goal-once-failures-stop",
        "spec:keeps-following",
        "spec:no-recovery-without-failures",
        "spec:root-never-fails",
    ] {
        assert_eq!(statuses[holds], "holds", "{holds}: {json}");
    }
    assert_eq!(statuses["spec:reaches-goal"], "fails", "{json}");
    assert_eq!(code, 1, "{json}");
    let obligations = json["obligations"].as_array().unwrap();
    let find = |id: &str| -> &Value {
        obligations
            .iter()
            .find(|o| o["id"] == id)
            .unwrap_or_else(|| panic!("no {id}"))
    };
    // The RecoveryNodes and the PipelineSequence are exact: no per-instant
    // choice of the last child ticked, no pipeline abstraction.
    let notes = find("spec:root-never-fails")["notes"].to_string();
    assert!(!notes.contains("@last"), "{notes}");
    assert!(!notes.contains("abstraction: PipelineSequence"), "{notes}");
    assert!(notes.contains("abstraction: RoundRobin"), "{notes}");
    // The failing spec comes with a counterexample.
    let fails = find("spec:reaches-goal");
    let cex = &fails["counterexample"];
    assert!(
        cex["cycle"].as_array().is_some_and(|c| !c.is_empty()),
        "{fails}"
    );
}
