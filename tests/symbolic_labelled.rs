//! `--engine symbolic` on the labelled corpus: every verdict of
//! `../shared/ltl/labelled.tsv` (Spot 2.12) must be the symbolic engine's too,
//! and every witness passes the lasso check (`satisfiable_with` rejects one
//! that does not, which shows up here as an error).

use btltl::decide::{Limits, Stats};
use btltl::decide::{Symbolic, Verdict, satisfiable_with};
use btltl::ltl::{Store, evaluate, parse};
use std::time::{Duration, Instant};

const LABELLED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");

#[test]
fn symbolic_agrees_with_spot_on_the_labelled_corpus() {
    let text = std::fs::read_to_string(LABELLED).expect("../shared/ltl/labelled.tsv is readable");
    let start = Instant::now();
    let mut disagreements = Vec::new();
    let mut errors = Vec::new();
    let mut times: Vec<(Duration, usize)> = Vec::new();
    let (mut sat, mut unsat) = (0, 0);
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
        let t = Instant::now();
        let outcome = satisfiable_with(&Symbolic, &mut store, f, &Limits::default());
        times.push((t.elapsed(), n + 1));
        match outcome {
            Ok(outcome) => {
                if outcome.verdict.is_sat() != expected {
                    disagreements.push(format!("line {}: {label} {formula}", n + 1));
                }
                match &outcome.verdict {
                    Verdict::Sat(lasso) => {
                        sat += 1;
                        assert!(!lasso.cycle.is_empty());
                        // Checked once more here, independently of satisfiable_with.
                        assert!(evaluate(&store, f, lasso), "line {}", n + 1);
                    }
                    Verdict::Unsat => unsat += 1,
                }
                let Stats { engine, .. } = outcome.stats;
                assert!(engine == "symbolic" || engine == "propositional");
            }
            Err(e) => errors.push(format!("line {}: {e}: {formula}", n + 1)),
        }
    }
    let total = start.elapsed();
    times.sort();
    let count = times.len();
    let median = times[count / 2].0;
    let (slowest, slowest_line) = times[count - 1];
    eprintln!(
        "symbolic, labelled corpus: {count} formulas ({sat} sat, {unsat} unsat) in {total:.2?}, \
         median {median:.2?}, slowest {slowest:.2?} (line {slowest_line}); \
         {} disagreements, {} errors",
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
