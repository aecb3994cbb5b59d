//! Every verdict of `../shared/ltl/labelled.tsv` (Spot 2.12) must be ours too,
//! for each engine, and every witness passes the lasso check once more here,
//! independently of `satisfiable`.

use btltl::decide::{EngineChoice, Limits, Verdict, satisfiable};
use btltl::ltl::{Store, evaluate, parse};
use std::time::Instant;

const LABELLED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");

#[test]
fn labelled_corpus_agrees_with_spot_explicit_engine() {
    agrees(EngineChoice::Explicit);
}

#[test]
fn labelled_corpus_agrees_with_spot_symbolic_engine() {
    agrees(EngineChoice::Symbolic);
}

#[test]
fn labelled_corpus_agrees_with_spot_portfolio() {
    agrees(EngineChoice::Portfolio);
}

fn agrees(engine: EngineChoice) {
    let limits = Limits {
        engine,
        ..Limits::default()
    };
    let text = std::fs::read_to_string(LABELLED).expect("../shared/ltl/labelled.tsv is readable");
    let start = Instant::now();
    let mut disagreements = Vec::new();
    let mut errors = Vec::new();
    let mut count = 0;
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let (label, formula) = line.split_once('\t').expect("label<TAB>formula");
        let expected = match label {
            "sat" => true,
            "unsat" => false,
            other => panic!("line {}: unknown label {other}", n + 1),
        };
        let mut store = Store::new();
        let f = parse(&mut store, formula).unwrap_or_else(|e| panic!("line {}: {e}", n + 1));
        count += 1;
        match satisfiable(&mut store, f, &limits) {
            Ok(outcome) => {
                if outcome.verdict.is_sat() != expected {
                    disagreements.push(format!("line {}: {label} {formula}", n + 1));
                }
                if let Verdict::Sat(lasso) = &outcome.verdict {
                    assert!(!lasso.cycle.is_empty());
                    assert!(evaluate(&store, f, lasso), "line {}", n + 1);
                }
            }
            Err(e) => errors.push(format!("line {}: {e}: {formula}", n + 1)),
        }
    }
    eprintln!(
        "labelled corpus ({engine:?}): {count} formulas in {:.2?}, {} disagreements, {} errors",
        start.elapsed(),
        disagreements.len(),
        errors.len()
    );
    assert!(count > 3000, "the corpus shrank to {count} formulas");
    assert!(
        disagreements.is_empty(),
        "disagreements:\n{}",
        disagreements.join("\n")
    );
    assert!(errors.is_empty(), "no verdict:\n{}", errors.join("\n"));
}
