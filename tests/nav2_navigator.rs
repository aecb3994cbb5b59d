//! End to end on Nav2's default NavigateToPose tree
//! (`fixtures/nav2_navigator`): with its RecoveryNodes, PipelineSequence and
//! memory Sequence/Fallback lowered exactly, the four properties the real
//! tree has hold (the goal is reached once failures stop, the robot keeps
//! following, no recovery behavior runs without failures, the root never
//! fails without failures, and, by status atoms of nodes that may be ticked
//! twice in one instant, neither the inner RecoveryNodes nor the pipeline
//! ever fails without failures), and progress without an environment fails.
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
        "spec:inner-recoveries-never-fail",
        "spec:replanning-never-fails",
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
    // Notes are objects; those about a node carry its path and position.
    let abstraction = find("spec:root-never-fails")["notes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| {
            n["text"]
                .as_str()
                .is_some_and(|t| t.starts_with("abstraction: RoundRobin"))
        })
        .expect("the RoundRobin's note")
        .clone();
    assert!(
        abstraction["path"]
            .as_str()
            .is_some_and(|p| p.ends_with("/RoundRobin"))
            && abstraction["file"]
                .as_str()
                .is_some_and(|f| f.ends_with(".xml"))
            && abstraction["line"].as_u64().is_some_and(|l| l > 1),
        "{abstraction}"
    );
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

fn check_text(dir: &Path, extra: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args([
            "check",
            "--no-cache",
            "--color",
            "never",
            "--timeout",
            "900",
        ])
        .args(extra)
        .arg(dir)
        .output()
        .expect("btltl runs");
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    String::from_utf8(out.stdout).expect("UTF-8")
}

/// What a person reads: the failing spec's counterexample shows the root's
/// status, the RUNNING leaf and the user's propositions, not btltl's own
/// (those only with --verbose); the report is short; `--quiet` prints the
/// failure and the summary only; and the same input gives the same bytes.
#[test]
fn nav2_navigator_report_is_readable_and_the_same_every_time() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/nav2_navigator");
    let text = check_text(&dir, &[]);
    let table: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.contains("counterexample (a logical run"))
        .skip(1)
        .take_while(|l| !l.contains("the cycle starts here"))
        .collect();
    // Twenty-odd propositions over two steps: one row per proposition, the
    // root's status and the RUNNING leaves first, every row within a
    // terminal's 120 columns (the leaves each step went through below).
    let rows: Vec<&str> = table
        .iter()
        .copied()
        .filter(|l| !l.contains(" via "))
        .collect();
    let starts: Vec<&str> = rows
        .iter()
        .take(3)
        .map(|l| l.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(starts, ["step", "root", "running"], "{}", table.join("\n"));
    assert!(
        rows.iter().any(|l| l.trim_start().starts_with("reached")),
        "{}",
        table.join("\n")
    );
    assert!(
        rows.iter().all(|l| l.chars().count() <= 120),
        "{}",
        table.join("\n")
    );
    assert!(
        !table.iter().any(|l| l.contains('@')),
        "hidden propositions shown: {}",
        table.join("\n")
    );
    assert!(table.len() <= 40, "{}", table.join("\n"));
    let failing: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("FAILS"))
        .take_while(|l| !l.starts_with("holds"))
        .collect();
    assert!(failing.len() <= 40, "{}", failing.join("\n"));
    assert!(text.len() < 12_000, "{} bytes:\n{text}", text.len());
    // Paths read as Nav2 names its nodes (`name=`), not by their IDs.
    assert!(
        text.contains(
            "NavigateToPoseWReplanningAndRecovery/NavigateRecovery/NavigateWithReplanning/"
        ) && !text.contains("/RecoveryNode/PipelineSequence/"),
        "{text}"
    );
    // --verbose adds btltl's own propositions and the times.
    let verbose = check_text(&dir, &["--verbose"]);
    assert!(verbose.contains("@retries>="), "{verbose}");
    assert!(verbose.contains(" ms)"), "{verbose}");
    // --quiet: the failure and the summary line.
    let quiet = check_text(&dir, &["--quiet"]);
    assert!(!quiet.contains("holds "), "{quiet}");
    assert!(quiet.starts_with("FAILS    spec:reaches-goal\n"), "{quiet}");
    assert!(quiet.trim_end().ends_with("0 from the cache)"), "{quiet}");
    // The same bytes every time.
    for _ in 0..4 {
        assert_eq!(check_text(&dir, &[]), text);
    }
    // JSON: the root's status per step, btltl's propositions apart.
    let (_, json) = common::check_json_with(&dir, &["--timeout", "900"]);
    let cex = json["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:reaches-goal")
        .map(|o| &o["counterexample"])
        .expect("the failing spec");
    let steps = cex["prefix"].as_array().unwrap().len() + cex["cycle"].as_array().unwrap().len();
    assert_eq!(cex["root"].as_array().map(Vec::len), Some(steps), "{cex}");
    let user = cex["cycle"][0].as_object().unwrap();
    assert!(
        user.contains_key("reached") && !user.keys().any(|k| k.contains('@')),
        "{cex}"
    );
    let hidden = cex["hidden"]["cycle"][0].as_object().unwrap();
    assert!(
        !hidden.is_empty() && hidden.keys().all(|k| k.contains('@')),
        "{cex}"
    );
}
