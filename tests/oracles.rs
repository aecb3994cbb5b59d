//! Self-validation of the SPIN and lbt oracles (`tests/common/oracle.rs`) against
//! Spot's verdicts in `../shared/ltl/labelled.tsv`, plus hand-made edge cases.
//!
//! A missing tool fails the test when `CI` is set (CI installs them, see
//! `.ci/run`); otherwise the test prints `SKIPPED: <tool> not installed` and
//! returns.

mod common;

use btltl::ltl::{Node, Store, parse};
use common::oracle::{
    Gba, lbt_available, lbt_notes, lbt_sat, lbt_stats, sccs_reachable_from, spin_available,
    spin_notes, spin_sat, spin_stats,
};
use std::io::Write;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const LABELLED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");

/// Per formula, for the whole pipeline, in the default tests. A timeout is no
/// answer, not a verdict.
const TIMEOUT: Duration = Duration::from_secs(20);

/// Per formula in the long (ignored) runs.
const LONG_TIMEOUT: Duration = Duration::from_secs(30);

/// SPIN is asked about X-free formulas of at most this tree size (its translator
/// blows up beyond).
const SPIN_MAX_SIZE: u32 = 15;

/// How many of those the default (non-ignored) SPIN test takes, evenly spread.
const SPIN_DEFAULT_SAMPLE: usize = 100;

/// The default lbt test takes every formula up to this tree size (beyond, lbt
/// starts to crash and to take seconds).
const LBT_DEFAULT_MAX_SIZE: u32 = 14;

type Oracle = fn(&str, Duration) -> Option<bool>;

struct Labelled {
    text: String,
    sat: bool,
    /// Tree size after our parser's normalisation.
    size: u32,
    has_next: bool,
}

fn labelled() -> Vec<Labelled> {
    let data = std::fs::read_to_string(LABELLED)
        .unwrap_or_else(|e| panic!("reading the reference verdicts {LABELLED}: {e}"));
    let mut out = Vec::new();
    for (n, line) in data.lines().enumerate() {
        let (verdict, text) = line
            .split_once('\t')
            .unwrap_or_else(|| panic!("{LABELLED}:{}: no tab", n + 1));
        let sat = match verdict {
            "sat" => true,
            "unsat" => false,
            v => panic!("{LABELLED}:{}: verdict {v:?}", n + 1),
        };
        let mut store = Store::new();
        let f = parse(&mut store, text).unwrap_or_else(|e| panic!("{LABELLED}:{}: {e}", n + 1));
        let has_next = store
            .subformulas(f)
            .iter()
            .any(|&g| matches!(store.node(g), Node::Next(_)));
        out.push(Labelled {
            text: text.to_string(),
            sat,
            size: store.size(f),
            has_next,
        });
    }
    assert!(
        out.len() > 1000,
        "{LABELLED} has only {} formulas",
        out.len()
    );
    out
}

/// Every `k`-th element, so that about `n` are taken from all over the list.
fn spread<T>(xs: Vec<T>, n: usize) -> Vec<T> {
    let k = xs.len().div_ceil(n.max(1)).max(1);
    xs.into_iter().step_by(k).collect()
}

fn spin_cases(limit: Option<usize>) -> Vec<Labelled> {
    let small: Vec<Labelled> = labelled()
        .into_iter()
        .filter(|l| !l.has_next && l.size <= SPIN_MAX_SIZE)
        .collect();
    match limit {
        Some(n) => spread(small, n),
        None => small,
    }
}

/// Whether the tool is there; fails under CI when it is not.
fn tool_present(name: &str, available: bool) -> bool {
    if available {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "{name} is not installed but CI is set: CI must install it (see .ci/run)"
    );
    loud(&format!(
        "\n******** SKIPPED: {name} not installed ********\n"
    ));
    false
}

/// Straight to the stderr stream, so that it shows in a plain `cargo test`:
/// libtest swallows the `eprintln!` output of passing tests.
fn loud(line: &str) {
    let _ = writeln!(std::io::stderr(), "{line}");
}

#[derive(Debug, Default)]
struct Tally {
    asked: usize,
    answered: usize,
    unanswered: usize,
    agreed: usize,
    answered_sat: usize,
    answered_unsat: usize,
    disagreements: Vec<String>,
    unanswered_formulas: Vec<String>,
}

/// Ask `oracle` about every case on two threads and compare with the labels.
fn differential(oracle: Oracle, cases: &[Labelled], timeout: Duration) -> Tally {
    let next = AtomicUsize::new(0);
    let answers: Mutex<Vec<(usize, Option<bool>)>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = cases.get(i) else { break };
                    let answer = oracle(&case.text, timeout);
                    answers.lock().unwrap().push((i, answer));
                }
            });
        }
    });
    let mut tally = Tally::default();
    for (i, answer) in answers.into_inner().unwrap() {
        let case = &cases[i];
        tally.asked += 1;
        match answer {
            None => {
                tally.unanswered += 1;
                tally.unanswered_formulas.push(case.text.clone());
            }
            Some(sat) => {
                tally.answered += 1;
                if sat {
                    tally.answered_sat += 1;
                } else {
                    tally.answered_unsat += 1;
                }
                if sat == case.sat {
                    tally.agreed += 1;
                } else {
                    tally.disagreements.push(format!(
                        "{}: oracle says {}, Spot says {}",
                        case.text,
                        verdict(sat),
                        verdict(case.sat)
                    ));
                }
            }
        }
    }
    tally
}

fn verdict(sat: bool) -> &'static str {
    if sat { "sat" } else { "unsat" }
}

/// Log the tally; fail on any disagreement, on too many unanswered formulas, and
/// on a sample that did not exercise both verdicts.
fn check(name: &str, tally: &Tally, started: Instant, max_unanswered_percent: usize) {
    loud(&format!(
        "{name}: {} formulas, {} answered ({} sat, {} unsat), {} unanswered, {} agreed, \
         {} disagreed, {:.1} s",
        tally.asked,
        tally.answered,
        tally.answered_sat,
        tally.answered_unsat,
        tally.unanswered,
        tally.agreed,
        tally.disagreements.len(),
        started.elapsed().as_secs_f64()
    ));
    for f in tally.unanswered_formulas.iter().take(10) {
        eprintln!("{name}: no answer on {f}");
    }
    assert!(
        tally.disagreements.is_empty(),
        "{name} disagrees with Spot on {} formulas:\n{}",
        tally.disagreements.len(),
        tally.disagreements.join("\n")
    );
    assert!(
        tally.answered_sat > 0 && tally.answered_unsat > 0,
        "{name}: the sample must exercise both verdicts"
    );
    assert!(
        tally.unanswered * 100 <= tally.asked * max_unanswered_percent,
        "{name}: {} of {} formulas unanswered (more than {max_unanswered_percent}%)",
        tally.unanswered,
        tally.asked
    );
}

fn report_stats() {
    eprintln!("spin oracle: {}", spin_stats());
    for n in spin_notes() {
        eprintln!("  spin: {n}");
    }
    eprintln!("lbt oracle: {}", lbt_stats());
    for n in lbt_notes() {
        eprintln!("  lbt: {n}");
    }
}

// ---- hand-made cases --------------------------------------------------------

/// Cases both oracles must decide: constants, formulas without propositions,
/// propositions that occur once (the initial state of SPIN's model is fixed), a
/// model that needs several propositions to change in one step, W, M, xor.
const X_FREE_CASES: &[(&str, bool)] = &[
    ("true", true),
    ("false", false),
    ("a", true),
    ("!a", true),
    ("a & !a", false),
    ("F a", true),
    ("G !a", true),
    ("a U b", true),
    ("G a & F !a", false),
    ("GF a & FG !a", false),
    ("GF a & GF !a", true),
    ("G(a <-> !b) & GF a & GF b", true),
    (
        "G(a <-> b) & a & F(!a & !b) & G(a -> c) & G(b -> !c)",
        false,
    ),
    ("a xor b", true),
    ("G(a xor b) & G(a xor c) & G(b xor c)", false),
    ("(a W b) & G !b", true),
    ("(a W b) & G !b & F !a", false),
    ("(a M b) & G !a", false),
    ("(a M b) & !b", false),
    ("a M b", true),
    // W and M with compound operands on either side.
    ("((a U c) W b) & G !b", true),
    ("((a U c) W b) & G !b & FG !c", false),
    ("(a W (b & c)) & G !a & G !b", false),
    ("((c & d) M b) & G !c", false),
    ("((c & d) M b) & !b", false),
    ("(c & d) M b", true),
    ("(a M (b & c)) & G !a", false),
    ("(a M (b & c)) & !c", false),
    ("(a M (b & c)) & G(a -> !b)", false),
    ("(a M (b & c)) & G(b <-> c)", true),
    ("!(a R b) & G b", false),
    ("(a R b) & !b", false),
    ("(a R b) & G !a & F !b", false),
    ("(a R b) & G !a", true),
    ("(a -> b) & a & !b", false),
    ("(a <-> G b) & a & F !b", false),
];

/// Cases with X, for lbt only.
const NEXT_CASES: &[(&str, bool)] = &[
    ("X a & X !a", false),
    ("X a & !a", true),
    ("a & XG !a", true),
    ("G(a <-> X !a) & GF a", true),
    ("G(a -> X !a) & G a", false),
    ("XXX false", false),
    ("X(a U b) & X G !b", false),
];

fn handmade(name: &str, oracle: Oracle, cases: &[(&str, bool)]) {
    let mut wrong = Vec::new();
    for &(text, expected) in cases {
        match oracle(text, TIMEOUT) {
            Some(sat) if sat == expected => {}
            got => wrong.push(format!(
                "{text}: got {got:?}, expected {}",
                verdict(expected)
            )),
        }
    }
    report_stats();
    assert!(wrong.is_empty(), "{name}:\n{}", wrong.join("\n"));
}

#[test]
fn spin_decides_handmade_cases() {
    if tool_present("spin", spin_available()) {
        handmade("spin", spin_sat, X_FREE_CASES);
        assert_eq!(spin_sat("X a", TIMEOUT), None, "SPIN has no X here");
    }
}

#[test]
fn lbt_decides_handmade_cases() {
    if tool_present("lbt", lbt_available()) {
        handmade("lbt", lbt_sat, X_FREE_CASES);
        handmade("lbt", lbt_sat, NEXT_CASES);
    }
}

/// lbt's automaton for this unsatisfiable formula (labelled.tsv line 2361)
/// accepts a word that is no model: the oracle must not say "sat".
#[test]
fn lbt_sat_needs_a_model() {
    const WRONG_IN_LBT: &str = "((!(b & c) xor (a M 1)) xor ((a <-> Xb) W (a & Xa))) & \
        !(((((a & X!b) | (!a & Xb)) M (!a | X!a)) & (((!b | !c) & G!a) | (b & c & Fa))) | \
        ((((a & Xb) | (!a & X!b)) W (a & Xa)) & (((!b | !c) & Fa) | (b & c & G!a))))";
    if tool_present("lbt", lbt_available()) {
        let before = lbt_stats().failed;
        assert_ne!(lbt_sat(WRONG_IN_LBT, TIMEOUT), Some(true));
        assert!(lbt_stats().failed > before, "{:?}", lbt_notes());
    }
}

#[test]
fn a_timeout_is_no_answer() {
    // No budget at all: nothing is started. A short one: the pipeline is killed
    // (gcc alone takes longer than 50 ms on pan.c; lbt runs for seconds on this
    // formula).
    const SLOW_FOR_LBT: &str = "(Fa W F!a) W ((G(Gc W a) R c) xor (!((c R b) W b) R Gc))";
    if tool_present("spin", spin_available()) {
        let before = spin_stats().timed_out;
        assert_eq!(spin_sat("GF a & GF b", Duration::ZERO), None);
        assert_eq!(spin_sat("GF a & GF b", Duration::from_millis(50)), None);
        assert!(spin_stats().timed_out >= before + 2);
    }
    if tool_present("lbt", lbt_available()) {
        let before = lbt_stats().timed_out;
        assert_eq!(lbt_sat("GF a & GF b", Duration::ZERO), None);
        let started = Instant::now();
        assert_eq!(lbt_sat(SLOW_FOR_LBT, Duration::from_millis(200)), None);
        assert!(started.elapsed() < Duration::from_secs(5));
        assert!(lbt_stats().timed_out >= before + 2);
    }
}

/// The harness itself: a sample with every label flipped must disagree on every
/// answered formula, so a wrong verdict cannot slip through `check`.
#[test]
fn flipped_labels_are_caught() {
    let flip = |cases: Vec<Labelled>| -> Vec<Labelled> {
        cases
            .into_iter()
            .map(|l| Labelled { sat: !l.sat, ..l })
            .collect()
    };
    if tool_present("spin", spin_available()) {
        let cases = flip(spin_cases(Some(6)));
        let tally = differential(spin_sat, &cases, TIMEOUT);
        assert!(tally.answered > 0);
        assert_eq!(tally.disagreements.len(), tally.answered, "{tally:?}");
    }
    if tool_present("lbt", lbt_available()) {
        let small = labelled()
            .into_iter()
            .filter(|l| l.size <= LBT_DEFAULT_MAX_SIZE)
            .collect();
        let cases = flip(spread(small, 60));
        let tally = differential(lbt_sat, &cases, TIMEOUT);
        assert!(tally.answered > 0);
        assert_eq!(tally.disagreements.len(), tally.answered, "{tally:?}");
    }
}

// ---- against Spot -----------------------------------------------------------

#[test]
fn spin_agrees_with_spot_on_a_sample() {
    if tool_present("spin", spin_available()) {
        let started = Instant::now();
        let cases = spin_cases(Some(SPIN_DEFAULT_SAMPLE));
        let tally = differential(spin_sat, &cases, TIMEOUT);
        report_stats();
        // SPIN's translator needs more than 20 s on about 3% of these formulas,
        // more on a loaded machine.
        check("spin (sample)", &tally, started, 10);
    }
}

#[test]
#[ignore = "all X-free formulas of size <= 15: several minutes"]
fn spin_agrees_with_spot_on_all_small_formulas() {
    if tool_present("spin", spin_available()) {
        let started = Instant::now();
        let cases = spin_cases(None);
        let tally = differential(spin_sat, &cases, LONG_TIMEOUT);
        report_stats();
        check("spin (all small)", &tally, started, 5);
    }
}

#[test]
fn lbt_agrees_with_spot_on_a_sample() {
    if tool_present("lbt", lbt_available()) {
        let started = Instant::now();
        let cases: Vec<Labelled> = labelled()
            .into_iter()
            .filter(|l| l.size <= LBT_DEFAULT_MAX_SIZE)
            .collect();
        let tally = differential(lbt_sat, &cases, TIMEOUT);
        report_stats();
        check("lbt (sample)", &tally, started, 1);
    }
}

#[test]
#[ignore = "every labelled formula: about 20 minutes on 2 cores"]
fn lbt_agrees_with_spot_on_all_formulas() {
    if tool_present("lbt", lbt_available()) {
        let started = Instant::now();
        // lbt segfaults on about 4% of these and blows up on the largest: more
        // of them go unanswered than in the small sample.
        let tally = differential(lbt_sat, &labelled(), TIMEOUT);
        report_stats();
        check("lbt (all)", &tally, started, 15);
    }
}

// ---- the lbt-output reader and emptiness check, without lbt ------------------

fn nonempty(text: &str) -> bool {
    Gba::parse(text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
        .nonempty()
        .unwrap()
}

#[test]
fn gba_emptiness() {
    // No state at all (lbt's answer for `f`).
    assert!(!nonempty("0 0"));
    // Initial state only, no cycle.
    assert!(!nonempty("1 0 0 1 -1 -1"));
    // A self-loop, no acceptance sets: every infinite run accepts.
    assert!(nonempty("2 0  0 1 -1 1 t -1  1 0 -1 1 t -1"));
    // The same loop, but its guard is contradictory.
    assert!(!nonempty("2 0  0 1 -1 1 t -1  1 0 -1 1 & p0 ! p0 -1"));
    // ... or false, or reachable only over a contradictory guard.
    assert!(!nonempty("2 0  0 1 -1 1 t -1  1 0 -1 1 f -1"));
    assert!(!nonempty("2 0  0 1 -1 1 & p1 ! p1 -1  1 0 -1 1 t -1"));
    // Two sets; the cycle 1 <-> 2 meets both, a lone self-loop on 3 meets one.
    let two = "4 2  0 1 -1 1 p0 3 t -1  1 0 0 -1 2 ! p0 -1  2 0 1 -1 1 | p0 p1 -1  \
               3 0 0 -1 3 t -1";
    assert!(nonempty(two));
    let without_back_edge = "4 2  0 1 -1 1 p0 3 t -1  1 0 0 -1 2 ! p0 -1  2 0 1 -1 -1  \
                             3 0 0 -1 3 t -1";
    assert!(!nonempty(without_back_edge));
    // Arbitrary state ids.
    assert!(nonempty("2 1  7 1 -1 42 t -1  42 0 0 -1 42 p3 -1"));
    // Malformed output is an error, never a verdict.
    for bad in [
        "",
        "2 0  0 1 -1 1 t -1",
        "1 0 0 1 -1 5 t -1",
        "1 1 0 1 3 -1 -1",
        "1 0 0 1 -1 0 q -1",
        "2 0 0 1 -1 -1 1 1 -1 -1",
        "1 0 0 0 -1 -1",
    ] {
        assert!(Gba::parse(bad).is_err(), "{bad:?} parsed");
    }
}

#[test]
fn gba_accepted_words() {
    let word = |text: &str| Gba::parse(text).unwrap().accepted_word().unwrap();
    // 0 --t--> 1, 1 --p0--> 1: the word {} ({p0})^w.
    let w = word("2 0  0 1 -1 1 t -1  1 0 -1 1 p0 -1").expect("nonempty");
    assert_eq!((w.prefix, w.cycle), (vec![vec![]], vec![vec![0]]));
    // Two sets met by states 1 and 2 only: the cycle must pass both.
    let w = word(
        "4 2  0 1 -1 1 p0 3 t -1  1 0 0 -1 2 ! p0 -1  2 0 1 -1 1 & p0 p1 -1  \
         3 0 0 -1 3 t -1",
    )
    .expect("nonempty");
    // Whatever state the cycle starts from, the word unrolls to {p0} then
    // {} and {p0, p1} alternately.
    let unrolled: Vec<Vec<u32>> = w
        .prefix
        .iter()
        .chain(w.cycle.iter().cycle())
        .take(7)
        .cloned()
        .collect();
    let (e, pp) = (vec![], vec![0, 1]);
    assert_eq!(
        unrolled,
        vec![vec![0], e.clone(), pp.clone(), e.clone(), pp.clone(), e, pp]
    );
    assert_eq!(word("2 1  0 1 -1 1 t -1  1 0 -1 1 t -1"), None);
}

#[test]
fn tarjan_components() {
    // 0 -> 1 -> 2 -> 1, 2 -> 3, 4 unreachable
    let succ = vec![vec![1], vec![2], vec![1, 3], vec![], vec![4]];
    let mut sccs: Vec<Vec<usize>> = sccs_reachable_from(0, &succ)
        .into_iter()
        .map(|mut c| {
            c.sort();
            c
        })
        .collect();
    sccs.sort();
    assert_eq!(sccs, vec![vec![0], vec![1, 2], vec![3]]);
}
