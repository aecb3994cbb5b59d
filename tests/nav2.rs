//! End to end on a Nav2 tree: `btltl check fixtures/nav2` (Nav2's
//! FollowPoint tree with hand-written contracts) proves the spec that holds,
//! and refutes the one that fails with a counterexample naming the Nav2
//! nodes ticked and running at each step.

use serde_json::Value;
use std::path::Path;

mod common;

fn check_fixture() -> (i32, Value) {
    common::check_json(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/nav2"))
}

fn obligation<'a>(json: &'a Value, id: &str) -> &'a Value {
    json["obligations"]
        .as_array()
        .expect("obligations")
        .iter()
        .find(|o| o["id"] == id)
        .unwrap_or_else(|| panic!("no obligation {id} in {json}"))
}

#[test]
fn nav2_follow_point_holds_and_fails_as_stated() {
    let (code, json) = check_fixture();
    // One spec fails: exit 1.
    assert_eq!(code, 1, "{json}");
    let summary = &json["summary"];
    assert_eq!(summary["fails"], 1, "{summary}");
    assert_eq!(summary["error"], 0, "{summary}");

    let holds = obligation(&json, "spec:keeps-following");
    assert_eq!(holds["status"], "holds", "{holds}");
    // The proof goes through the RateController's abstraction (its period
    // is a clock) and the PipelineSequence's exact state.
    let notes = holds["notes"].to_string();
    assert!(notes.contains("abstraction: RateController"), "{notes}");
    assert!(!notes.contains("abstraction: PipelineSequence"), "{notes}");

    let fails = obligation(&json, "spec:reaches-point");
    assert_eq!(fails["status"], "fails", "{fails}");
    let cex = &fails["counterexample"];
    let steps = cex["prefix"].as_array().unwrap().len() + cex["cycle"].as_array().unwrap().len();
    assert!(steps > 0, "{cex}");
    let running = cex["running"].as_array().expect("running");
    let ticked = cex["ticked"].as_array().expect("ticked");
    assert_eq!(running.len(), steps, "{cex}");
    assert_eq!(ticked.len(), steps, "{cex}");
    // The robot never arrives: in the cycle FollowPath runs (re-planning
    // may run in between), under Nav2's pipeline, for ever.
    let follow = "FollowPoint/PipelineSequence/KeepRunningUntilFailure/FollowPath";
    let plan = "FollowPoint/PipelineSequence/RateController/Sequence/GoalUpdater/ComputePathToPose";
    let cycle_start = cex["prefix"].as_array().unwrap().len();
    let mut follows = false;
    for step in &running[cycle_start..] {
        let paths: Vec<&str> = step
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_str().unwrap())
            .collect();
        assert!(paths.iter().all(|p| [follow, plan].contains(p)), "{cex}");
        follows |= paths.contains(&follow);
    }
    assert!(follows, "FollowPath never runs in the cycle: {cex}");
    // Each step says what the Nav2 nodes returned.
    for step in ticked {
        let step = step.as_object().expect("a map from node path to status");
        assert_eq!(step["FollowPoint/PipelineSequence"], "RUNNING", "{cex}");
        assert!(
            step.keys()
                .any(|k| k.starts_with("FollowPoint/PipelineSequence/RateController")),
            "{cex}"
        );
    }
}
