//! `btltl check --format json` against independently computed verdicts: the
//! random trees of `../shared/cases/` and the Mars rover fixture.

mod common;
use common::statuses;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// `check --format json` with the cache in `cache` (a scratch folder: the
/// shared cases must never get a `.btltl` folder), or without one.
fn check_json_with(dir: &Path, cache: Option<&Path>) -> (Option<i32>, Value) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_btltl"));
    cmd.args(["check", "--format", "json"]).arg(dir);
    match cache {
        Some(c) => cmd
            .arg("--cache")
            .arg(c)
            .env("BTLTL_SECRET_DIR", c.join("secret")),
        None => cmd.arg("--no-cache"),
    };
    let out = cmd.output().expect("run btltl");
    let text = String::from_utf8_lossy(&out.stdout);
    let v = serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "{}: {e}\nstdout: {text}\nstderr: {}",
            dir.display(),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code(), v)
}

fn check_json(dir: &Path) -> (Option<i32>, Value) {
    check_json_with(dir, None)
}

fn expected(dir: &Path) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(dir.join("expected.json")).unwrap();
    let v: BTreeMap<String, String> = serde_json::from_str(&text).unwrap();
    v
}

/// Every counterexample must come with a `running` entry per step.
fn check_counterexamples(v: &Value, dir: &Path) {
    for o in v["obligations"].as_array().unwrap() {
        if o["status"] == "fails" && o["kind"] == "spec" {
            let c = &o["counterexample"];
            let steps =
                c["prefix"].as_array().unwrap().len() + c["cycle"].as_array().unwrap().len();
            assert!(
                !c["cycle"].as_array().unwrap().is_empty(),
                "{}",
                dir.display()
            );
            assert_eq!(
                c["running"].as_array().unwrap().len(),
                steps,
                "{}",
                dir.display()
            );
        }
    }
}

#[test]
fn shared_cases_agree_with_the_reference() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/cases"));
    let mut dirs: Vec<_> = std::fs::read_dir(root)
        .expect("../shared/cases")
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("expected.json").is_file())
        .collect();
    dirs.sort();
    assert!(dirs.len() >= 10, "only {} cases", dirs.len());
    let mut specs = 0;
    let mut wrong = Vec::new();
    let scratch = std::env::temp_dir().join(format!("btltl-cases-cache-{}", std::process::id()));
    for dir in &dirs {
        let (_, v) = check_json(dir);
        let got = statuses(&v);
        // The same verdicts through the cache: stored, then read back.
        let cache = scratch.join(dir.file_name().unwrap());
        for round in ["cold", "warm"] {
            let (_, c) = check_json_with(dir, Some(&cache));
            assert_eq!(statuses(&c), got, "{}: {round} cache run", dir.display());
            if round == "warm" {
                assert_eq!(
                    c["summary"]["decided"],
                    0,
                    "{}: warm run decided",
                    dir.display()
                );
            }
        }
        for (name, want) in expected(dir) {
            specs += 1;
            let id = format!("spec:{name}");
            match got.get(&id) {
                Some(status) if *status == want => {}
                other => wrong.push(format!(
                    "{}: {id}: expected {want}, got {other:?}",
                    dir.display()
                )),
            }
        }
        check_counterexamples(&v, dir);
    }
    let _ = std::fs::remove_dir_all(&scratch);
    eprintln!(
        "{} cases, {specs} specs, {} disagreements",
        dirs.len(),
        wrong.len()
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn mars_rover_reports_every_outcome_of_the_paper() {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mars_rover"));
    let (code, v) = check_json(dir);
    let got = statuses(&v);
    for (id, want) in expected(dir) {
        assert_eq!(got.get(&id), Some(&want), "{id}");
    }
    assert_eq!(code, Some(1), "the paper's first tree fails");
    check_counterexamples(&v, dir);
    // The paper's counterexample: lowpower and storm at once, the rover unfolds
    // its panels (charging) and is damaged.
    let rover = v["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:rover")
        .unwrap();
    let c = &rover["counterexample"];
    let steps: Vec<&Value> = c["prefix"]
        .as_array()
        .unwrap()
        .iter()
        .chain(c["cycle"].as_array().unwrap())
        .collect();
    let running = c["running"].as_array().unwrap();
    let damaged_step = steps
        .iter()
        .position(|s| s["damaged"] == true)
        .expect("the counterexample shows damage");
    let s = steps[damaged_step];
    assert_eq!(s["storm"], true);
    assert_eq!(s["lowpower"], true);
    assert_eq!(s["charging"], true);
    let leaf = running[damaged_step][0].as_str().unwrap();
    assert!(leaf.ends_with("UnfoldPanels"), "{leaf}");
}
