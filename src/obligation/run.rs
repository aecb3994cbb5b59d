//! Deciding obligations: independent ones in parallel, results in input order.
//!
//! Each check is decided in a store of its own (the formula is imported), so
//! obligations share nothing mutable and rayon can run them on every core. A
//! counterexample is mapped back to the project's store and replayed on the
//! lowered tree to say, step by step, which leaf the tick reaches.

use super::{Expect, Kind, Obligation, Severity};
use crate::decide::limits::Budget;
use crate::decide::{DecideError, Limits, Verdict, satisfiable};
use crate::ltl::{ContentHash, F, Lasso, Store};
use crate::report::exit;
use crate::simulate::{Status as Tick, Trace, running_paths, simulate};
use crate::source::SourcePos;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Status {
    Holds,
    Fails,
    Vacuous,
    Error,
    Timeout,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Holds => "holds",
            Status::Fails => "fails",
            Status::Vacuous => "vacuous",
            Status::Error => "error",
            Status::Timeout => "timeout",
        }
    }
}

/// Where a result's verdict comes from (INTERFACE.md's `cached`, and the
/// per-spec "re-proved / carried by refinement / from the cache" of the report).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    /// Decided by the LTL engine in this run.
    Decided,
    /// Taken from the content-addressed store: the same question was answered
    /// before.
    Cache,
    /// Not re-decided: carried over by a strong refinement that was proved in
    /// this run (the flexibility theorem); the string names that obligation.
    Refinement(String),
}

impl Source {
    pub fn name(&self) -> &'static str {
        match self {
            Source::Decided => "decided",
            Source::Cache => "cache",
            Source::Refinement(_) => "refinement",
        }
    }
}

/// A word that violates an obligation, explained on the tree when there is one.
#[derive(Clone, Debug)]
pub struct Counterexample {
    /// Over the project store's propositions.
    pub lasso: Lasso,
    /// The propositions of the spec, the contracts and the environment,
    /// sorted by name.
    pub shown: Vec<u32>,
    /// btltl's own propositions in the same formulas (`PATH@...`: the state
    /// and free choices of the lowering), sorted by name: listed with
    /// `--verbose` and apart in JSON.
    pub hidden: Vec<u32>,
    /// Per step (prefix then cycle): the leaves reached that return RUNNING.
    pub running: Vec<Vec<String>>,
    /// What the root returns at each step (when there is a tree).
    pub root: Vec<Option<Tick>>,
    /// Per step: every node the tick reached, by path, with what it returned.
    pub ticked: Vec<Vec<(String, Tick)>>,
    /// The paths of the tree's leaves.
    pub leaf_paths: Vec<String>,
    /// The tick-by-tick replay on the lowered tree.
    pub trace: Option<Trace>,
}

#[derive(Clone, Debug)]
pub struct Result {
    pub id: String,
    pub kind: Kind,
    pub pos: Option<SourcePos>,
    pub status: Status,
    /// The exit code this result asks for on its own.
    pub exit: i32,
    pub millis: f64,
    pub message: String,
    pub notes: Vec<String>,
    pub tree_notes: super::TreeNotes,
    pub counterexample: Option<Counterexample>,
    /// Decided now, from the cache, or carried by refinement.
    pub source: Source,
    /// The cache key of the question (hex), when the run used a store.
    pub key: Option<String>,
}

/// The formulas decided in one run, by content: obligations that ask the
/// same question share one decision. The specs on one tree and environment
/// share a vacuity question (`plan::share_vacuity`), and a leaf's contract
/// check recurs in every tree that uses it. Another thread asking for a formula being decided waits for that
/// decision instead of starting its own. One `Answers` serves one store:
/// its witnesses are over that store's propositions.
#[derive(Default)]
pub struct Answers {
    decided: Mutex<FxHashMap<ContentHash, Arc<Answer>>>,
}

type Answer = OnceLock<std::result::Result<Verdict, DecideError>>;

impl Answers {
    pub fn new() -> Self {
        Self::default()
    }

    /// How many distinct formulas were asked.
    pub fn len(&self) -> usize {
        self.decided.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The verdict on `f` (a formula of `store`), decided at most once per
    /// run. Every obligation of a run is decided under the same limits, so
    /// the formula alone is the question.
    fn decide(
        &self,
        store: &Store,
        f: F,
        limits: &Limits,
    ) -> std::result::Result<Verdict, DecideError> {
        let answer = {
            let mut decided = self.decided.lock().unwrap_or_else(|e| e.into_inner());
            decided.entry(store.hash(f)).or_default().clone()
        };
        answer
            .get_or_init(|| decide_isolated(store, f, limits))
            .clone()
    }
}

/// Decide `f` in a fresh store; a witness comes back over `store`'s
/// propositions.
fn decide_isolated(
    store: &Store,
    f: F,
    limits: &Limits,
) -> std::result::Result<Verdict, DecideError> {
    // (An earlier decision of the obligation may have used its time: the
    // import alone takes a second on a tree of 40,000 leaves.)
    Budget::start(limits).check_time()?;
    let mut local = Store::new();
    let g = local.import(store, f);
    let outcome = satisfiable(&mut local, g, limits)?;
    Ok(match outcome.verdict {
        Verdict::Unsat => Verdict::Unsat,
        Verdict::Sat(lasso) => Verdict::Sat(lasso.translate(&local, store)),
    })
}

/// What a spec's counterexample rests on, and so which way out there is:
/// the over-approximations whose fresh propositions it sets (it may be
/// spurious there), else none (every node's hidden state is exact, so it is
/// a physical run under the leaf contracts and the environment).
fn resting_on(store: &Store, ob: &Obligation, lasso: &Lasso) -> String {
    let Some(tree) = &ob.tree else {
        return "; the counterexample is a logical run".into();
    };
    let set: std::collections::BTreeSet<&str> = lasso
        .prefix
        .iter()
        .chain(&lasso.cycle)
        .flatten()
        .map(|&ap| store.ap_name(ap))
        .collect();
    let used: Vec<&str> = tree
        .abstractions
        .iter()
        .filter(|a| a.propositions.iter().any(|p| set.contains(p.as_str())))
        .map(|a| a.path.as_str())
        .collect();
    let defaulted = tree.defaulted.len();
    let contracts = if defaulted == 0 {
        "a stronger leaf contract or environment".to_string()
    } else {
        format!(
            "a stronger leaf contract or environment (or a contract for the {defaulted} \
             leaves that have none)"
        )
    };
    let all: Vec<&str> = tree.abstractions.iter().map(|a| a.path.as_str()).collect();
    if all.is_empty() {
        format!(
            "; the counterexample is a physical run under the leaf contracts and the environment \
             (no node is over-approximated): {contracts} is the way out"
        )
    } else if used.is_empty() {
        format!(
            "; the counterexample sets none of the abstractions' fresh propositions, but may \
             rest on their being false ({}; listed with --verbose): {contracts} is the likely way \
             out",
            all.join(", ")
        )
    } else {
        format!(
            "; the counterexample is a logical run that rests on the abstraction of {} (listed \
             with --verbose): it may be spurious there; otherwise {contracts} is the way out",
            used.join(", ")
        )
    }
}

/// A proposition the lowering made (`PATH@what`), not one a user wrote:
/// user propositions are words or quoted status atoms `NODE:status`.
pub fn is_hidden(name: &str) -> bool {
    name.contains('@')
}

fn counterexample(store: &Store, ob: &Obligation, lasso: Lasso) -> Counterexample {
    let mut shown: Vec<u32> = ob.shown.iter().flat_map(|&f| store.aps_of(f)).collect();
    shown.sort_by(|a, b| store.ap_name(*a).cmp(store.ap_name(*b)));
    shown.dedup();
    let (hidden, shown): (Vec<u32>, Vec<u32>) = shown
        .into_iter()
        .partition(|&p| is_hidden(store.ap_name(p)));
    let (trace, running, root, ticked) = match &ob.tree {
        Some(t) => {
            let trace = simulate(store, &t.composition, &lasso);
            let running = running_paths(t, &trace);
            let root = trace.statuses_of(t.composition.root());
            let ticked = trace
                .steps
                .iter()
                .map(|step| {
                    t.nodes
                        .iter()
                        .filter_map(|n| {
                            // A copy of a node's behavior reports for the node.
                            let named = t.copy_of[n.part].map_or(n, |c| &t.nodes[c]);
                            step.status[n.part].map(|st| (named.path.clone(), st))
                        })
                        .collect()
                })
                .collect();
            (Some(trace), running, root, ticked)
        }
        None => (None, Vec::new(), Vec::new(), Vec::new()),
    };
    Counterexample {
        lasso,
        shown,
        hidden,
        running,
        root,
        ticked,
        leaf_paths: ob
            .tree
            .as_ref()
            .map(|t| {
                t.leaves()
                    .filter(|n| t.copy_of[n.part].is_none())
                    .map(|n| n.path.clone())
                    .collect()
            })
            .unwrap_or_default(),
        trace,
    }
}

/// What deciding an obligation found, before it is explained for a report.
/// This is what the content-addressed store keeps: it depends only on the
/// obligation's formulas, never on the tree it is explained on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Every check came out as expected, and the runs are not empty.
    Holds,
    /// Every check came out as expected, but there is no run at all.
    Vacuous,
    /// Check number `check` did not come out as expected; for a proof, the word
    /// that refutes it (over the project store's propositions).
    Violated {
        check: usize,
        witness: Option<Lasso>,
    },
    /// No verdict: a resource limit or an internal error.
    NoVerdict { timeout: bool, message: String },
    /// Planning already found the obligation ill-formed.
    IllFormed(String),
}

impl Outcome {
    /// Only verdicts are worth keeping: a timeout may not recur with more time.
    pub fn is_verdict(&self) -> bool {
        matches!(
            self,
            Outcome::Holds | Outcome::Vacuous | Outcome::Violated { .. }
        )
    }
}

fn no_verdict(e: &DecideError, context: &str) -> Outcome {
    Outcome::NoVerdict {
        timeout: matches!(
            e,
            DecideError::Timeout
                | DecideError::StateLimit(_)
                | DecideError::NodeLimit
                | DecideError::MemoryLimit(_)
        ),
        message: format!("{context}: no verdict: {e}"),
    }
}

/// Decide one obligation: its checks in order, then (for specs) vacuity.
/// Questions already answered in `answers` are not decided again.
pub fn decide(store: &Store, ob: &Obligation, limits: &Limits, answers: &Answers) -> Outcome {
    // One timeout for all of the obligation's decisions, their import and
    // reductions included.
    let limits = &limits.from_now();
    if let Some(e) = &ob.planning_error {
        return Outcome::IllFormed(e.clone());
    }
    if let Some(m) = &ob.planning_timeout {
        return Outcome::NoVerdict {
            timeout: true,
            message: format!("no verdict: {m}"),
        };
    }
    for (i, check) in ob.checks.iter().enumerate() {
        match answers.decide(store, check.formula, limits) {
            Err(e) => return no_verdict(&e, &check.what),
            Ok(verdict) => {
                let violated = matches!(
                    (check.expect, &verdict),
                    (Expect::Unsat, Verdict::Sat(_)) | (Expect::Sat, Verdict::Unsat)
                );
                if violated {
                    let witness = match verdict {
                        Verdict::Sat(lasso) => Some(lasso),
                        Verdict::Unsat => None,
                    };
                    return Outcome::Violated { check: i, witness };
                }
            }
        }
    }
    if let Some(runs) = ob.runs {
        // (A satisfiable superset of its conjuncts shows that `runs` has a
        // run; anything else, and `runs` itself decides.)
        if let Some(shared) = ob.shared_runs
            && let Ok(Verdict::Sat(_)) = answers.decide(store, shared, limits)
        {
            return Outcome::Holds;
        }
        match answers.decide(store, runs, limits) {
            Err(e) => return no_verdict(&e, "vacuity check"),
            Ok(Verdict::Unsat) => return Outcome::Vacuous,
            Ok(Verdict::Sat(_)) => {}
        }
    }
    Outcome::Holds
}

/// The report of an outcome: status, exit code, message, counterexample.
pub fn explain(store: &Store, ob: &Obligation, outcome: &Outcome, millis: f64) -> Result {
    let mut result = Result {
        id: ob.id.clone(),
        kind: ob.kind,
        pos: ob.pos.clone(),
        status: Status::Holds,
        exit: exit::HOLDS,
        millis,
        message: String::new(),
        notes: ob.notes.clone(),
        tree_notes: ob.tree_notes.clone(),
        counterexample: None,
        source: Source::Decided,
        key: None,
    };
    match outcome {
        Outcome::IllFormed(e) => {
            result.status = Status::Error;
            result.exit = exit::BAD_INPUT;
            result.message = e.clone();
        }
        Outcome::NoVerdict { timeout, message } => {
            result.status = if *timeout {
                Status::Timeout
            } else {
                Status::Error
            };
            result.exit = exit::NO_VERDICT;
            result.message = message.clone();
        }
        Outcome::Violated { check, witness } => {
            let check = &ob.checks[*check];
            (result.status, result.exit) = match check.severity {
                Severity::Fails => (Status::Fails, exit::FAILS),
                Severity::BadInput => (Status::Error, exit::BAD_INPUT),
            };
            result.message = format!("it is not the case that {}", check.what);
            if let Some(lasso) = witness {
                result.counterexample = Some(counterexample(store, ob, lasso.clone()));
                if ob.kind == Kind::Spec {
                    result.message.push_str(&resting_on(store, ob, lasso));
                }
            }
        }
        Outcome::Vacuous => {
            result.status = Status::Vacuous;
            result.message = "holds only because the tree and its environment admit no run at all: this proves nothing".into();
        }
        Outcome::Holds => {
            result.message = match ob.checks.as_slice() {
                [only] => only.what.clone(),
                checks => checks
                    .iter()
                    .map(|c| c.what.as_str())
                    .collect::<Vec<_>>()
                    .join("; "),
            };
        }
    }
    result
}

/// Decide one obligation and explain the outcome.
pub fn run_one(store: &Store, ob: &Obligation, limits: &Limits) -> Result {
    run_sharing(store, ob, limits, &Answers::new())
}

/// [`run_one`], sharing decisions with the other obligations of a run.
fn run_sharing(store: &Store, ob: &Obligation, limits: &Limits, answers: &Answers) -> Result {
    let start = Instant::now();
    let outcome = decide(store, ob, limits, answers);
    explain(store, ob, &outcome, start.elapsed().as_secs_f64() * 1e3)
}

/// Decide every obligation (in parallel) and return the results in order.
pub fn run_all(store: &Store, obligations: &[Obligation], limits: &Limits) -> Vec<Result> {
    run_all_with_progress(store, obligations, limits, &|| {})
}

/// [`run_all`], calling `on_done` (from whichever thread decided it) each
/// time an obligation is decided: for progress bars.
pub fn run_all_with_progress(
    store: &Store,
    obligations: &[Obligation],
    limits: &Limits,
    on_done: &(dyn Fn() + Sync),
) -> Vec<Result> {
    let answers = Answers::new();
    obligations
        .par_iter()
        .map(|ob| {
            let r = run_sharing(store, ob, limits, &answers);
            on_done();
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;
    use crate::obligation::plan::share_vacuity;
    use crate::obligation::{Check, Expect, Kind, Obligation, Severity};

    fn spec(store: &mut Store, query: &str, base: &str, atoms: &str) -> Obligation {
        let mut ob = Obligation::new("spec:s".into(), Kind::Spec, None);
        let formula = parse(store, query).unwrap();
        ob.checks.push(Check {
            what: "the spec".into(),
            formula,
            expect: Expect::Unsat,
            severity: Severity::Fails,
        });
        let (base, atoms) = (parse(store, base).unwrap(), parse(store, atoms).unwrap());
        ob.runs = Some(store.and2(base, atoms));
        ob.runs_parts = Some((base, atoms));
        ob
    }

    #[test]
    fn a_shared_vacuity_question_decides_only_when_it_has_runs() {
        let mut store = Store::new();
        let limits = Limits::default();
        let decide_it =
            |store: &Store, ob: &Obligation| decide(store, ob, &limits, &Answers::new());
        // Runs, and a shared question with none: the spec's own runs decide.
        let mut ob = spec(&mut store, "G a & F !a", "G a", "true");
        ob.shared_runs = Some(parse(&mut store, "G a & G !a").unwrap());
        assert!(matches!(decide_it(&store, &ob), Outcome::Holds));
        // No runs: vacuous (the shared question, a superset of the spec's
        // conjuncts, has none either).
        let mut ob = spec(&mut store, "G a & F !a", "G a & F !a", "true");
        ob.shared_runs = Some(parse(&mut store, "G a & F !a & G b").unwrap());
        assert!(matches!(decide_it(&store, &ob), Outcome::Vacuous));
        // A shared question with runs answers for the spec.
        let mut ob = spec(&mut store, "G a & F !a", "G a", "G b");
        ob.shared_runs = Some(parse(&mut store, "G a & G b & G c").unwrap());
        assert!(matches!(decide_it(&store, &ob), Outcome::Holds));
    }

    /// Equal questions are decided once, different ones each get their own
    /// verdict.
    #[test]
    fn answers_share_equal_questions_only() {
        let mut store = Store::new();
        let limits = Limits::default();
        let answers = Answers::new();
        let holds = spec(&mut store, "G a & F !a", "G a", "true");
        let fails = spec(&mut store, "G a", "G a", "true");
        assert!(matches!(
            decide(&store, &holds, &limits, &answers),
            Outcome::Holds
        ));
        // (The spec's check and its runs: two questions.)
        assert_eq!(answers.len(), 2);
        assert!(matches!(
            decide(&store, &holds, &limits, &answers),
            Outcome::Holds
        ));
        assert_eq!(answers.len(), 2, "asked again, decided once");
        let outcome = decide(&store, &fails, &limits, &answers);
        assert!(
            matches!(
                outcome,
                Outcome::Violated {
                    witness: Some(_),
                    ..
                }
            ),
            "{outcome:?}"
        );
        // `G a` is also the first spec's runs: no new question.
        assert_eq!(answers.len(), 2);
    }

    #[test]
    fn specs_share_vacuity_only_on_equal_runs_and_only_with_more_conjuncts() {
        let mut store = Store::new();
        let mut obs = vec![
            spec(&mut store, "false", "G a", "G(x <-> a)"),
            spec(&mut store, "false", "G a", "G(y <-> !a)"),
            spec(&mut store, "false", "G a", "true"),
            // Another tree or environment: a group of its own, with one
            // kind of atoms (equal runs share through `Answers` instead).
            spec(&mut store, "false", "F a", "G(x <-> a)"),
            spec(&mut store, "false", "F a", "G(x <-> a)"),
        ];
        share_vacuity(&mut store, &mut obs);
        let limits = Limits::default();
        for ob in &obs[..3] {
            let shared = ob.shared_runs.expect("a group of three kinds of runs");
            // Every conjunct of the spec's runs is one of the shared
            // question's: its runs are the spec's runs, and more.
            let runs = ob.runs.unwrap();
            let entailed = crate::decide::entails(&mut store, shared, runs, &limits).unwrap();
            assert!(
                matches!(entailed.verdict, Verdict::Unsat),
                "{}",
                store.to_text(shared)
            );
            let text = store.to_text(shared);
            assert!(text.contains('x') && text.contains('y'), "{text}");
        }
        assert!(obs[3].shared_runs.is_none() && obs[4].shared_runs.is_none());
    }
}
