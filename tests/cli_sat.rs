//! `btltl sat` / `btltl entails` as a script sees them: exit codes, JSON, errors.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn btltl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .output()
        .expect("run btltl")
}

fn btltl_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run btltl");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

fn json_lines(out: &Output) -> Vec<Value> {
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

#[test]
fn exit_codes_follow_the_interface() {
    assert_eq!(btltl(&["sat", "F a & G !b"]).status.code(), Some(0));
    assert_eq!(btltl(&["sat", "F a & G !a"]).status.code(), Some(1));
    assert_eq!(btltl(&["entails", "G a", "F a"]).status.code(), Some(0));
    assert_eq!(btltl(&["entails", "F a", "G a"]).status.code(), Some(1));
    assert_eq!(btltl(&["sat", "a U"]).status.code(), Some(2));
    assert_eq!(btltl(&["sat"]).status.code(), Some(2));
}

#[test]
fn json_witness_lists_every_proposition_and_satisfies_the_formula() {
    let out = btltl(&["sat", "--format", "json", "X(a & !b) & F G b"]);
    assert_eq!(out.status.code(), Some(0));
    let v = &json_lines(&out)[0];
    assert_eq!(v["result"], "sat");
    let w = &v["witness"];
    let cycle = w["cycle"].as_array().unwrap();
    assert!(!cycle.is_empty());
    for step in w["prefix"].as_array().unwrap().iter().chain(cycle) {
        let keys: Vec<&String> = step.as_object().unwrap().keys().collect();
        assert_eq!(keys, ["a", "b"]);
    }
    assert!(v["stats"]["states"].is_u64());
    assert!(v["stats"]["millis"].is_number());
    // The cycle of a word of F G b has b everywhere.
    assert!(cycle.iter().all(|s| s["b"] == true));
}

#[test]
fn entails_counterexample_is_a_word_of_lhs_violating_rhs() {
    let out = btltl(&["entails", "--format", "json", "F a", "G a"]);
    let v = &json_lines(&out)[0];
    assert_eq!(v["result"], "fails");
    let w = &v["witness"];
    let steps: Vec<&Value> = w["prefix"]
        .as_array()
        .unwrap()
        .iter()
        .chain(w["cycle"].as_array().unwrap())
        .collect();
    assert!(steps.iter().any(|s| s["a"] == true), "F a holds");
    assert!(steps.iter().any(|s| s["a"] == false), "G a fails");
}

#[test]
fn batch_mode_answers_each_line_in_order() {
    let input = b"a U b\n\n# a comment\nG a & F !a\nfoo bar\nGFa\n";
    let out = btltl_stdin(&["sat", "-F", "-", "--format", "json"], input);
    assert_eq!(
        out.status.code(),
        Some(2),
        "a bad line makes the run exit 2"
    );
    let v = json_lines(&out);
    let results: Vec<&str> = v.iter().map(|x| x["result"].as_str().unwrap()).collect();
    assert_eq!(results, ["sat", "unsat", "error", "sat"]);
    let lines: Vec<u64> = v.iter().map(|x| x["line"].as_u64().unwrap()).collect();
    assert_eq!(lines, [1, 4, 5, 6]);
    assert!(
        v[2]["error"].as_str().unwrap().contains("-:5:5:"),
        "{}",
        v[2]
    );

    let out = btltl_stdin(
        &["entails", "-F", "-", "--format", "json"],
        b"G a\tF a\nF a\tG a\n",
    );
    assert_eq!(out.status.code(), Some(1));
    let v = json_lines(&out);
    assert_eq!(v[0]["result"], "holds");
    assert_eq!(v[1]["result"], "fails");
}

#[test]
fn errors_name_line_and_column() {
    let out = btltl_stdin(&["entails", "-F", "-"], b"G a\tF a\nF a\tG (a U\n");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("-:2:11: expected a formula"), "{err}");
    let out = btltl(&["sat", "a &\n (b U"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("<formula>:2:6:"), "{err}");
}

#[test]
fn hostile_inputs_are_rejected_cleanly() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", b"".to_vec()),
        ("blank", b"\n\n  \n".to_vec()),
        (
            "deep parens",
            format!("{}a{}", "(".repeat(200_000), ")".repeat(200_000)).into_bytes(),
        ),
        ("deep X", format!("{}a", "X".repeat(200_000)).into_bytes()),
        ("deep U", vec!["a U b"; 100_000].join(" U ").into_bytes()),
        ("invalid utf-8", b"a & \xff\xfe".to_vec()),
        ("nul byte", b"a & \0".to_vec()),
    ];
    for (name, input) in cases {
        let out = btltl_stdin(&["sat", "-F", "-"], &input);
        assert_eq!(out.status.code(), Some(2), "{name}: {:?}", out);
        assert!(
            !String::from_utf8_lossy(&out.stderr).contains("panicked"),
            "{name}"
        );
    }
}

#[test]
fn a_ten_megabyte_formula_is_decided_or_refused_without_a_crash() {
    // 10 MB of distinct propositions: propositional, decided by BDD.
    let wide: Vec<String> = (0..1_000_000).map(|i| format!("p{i}")).collect();
    let text = wide.join(" | ");
    assert!(text.len() > 10_000_000 - 4_000_000);
    let out = btltl_stdin(&["sat", "-F", "-", "--quiet"], text.as_bytes());
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Temporal and wide: bounded by the resource limits, exit 0 or 3, never a crash.
    let wide: Vec<String> = (0..200_000).map(|i| format!("F p{i}")).collect();
    let text = wide.join(" & ");
    let out = btltl_stdin(
        &["sat", "-F", "-", "--quiet", "--timeout", "5"],
        text.as_bytes(),
    );
    assert!(matches!(out.status.code(), Some(0) | Some(3)), "{out:?}");
}

#[test]
fn timeout_is_exit_3() {
    let f = btltl::ltl::families::counter(16);
    let out = btltl(&["sat", "--timeout", "0.2", "--format", "json", &f]);
    assert_eq!(out.status.code(), Some(3), "{out:?}");
    assert_eq!(json_lines(&out)[0]["result"], "timeout");
}
