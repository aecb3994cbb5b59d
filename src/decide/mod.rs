//! Deciding LTL: satisfiability and entailment, the one question every btltl
//! proof reduces to (SEMANTICS.md, "Verification").
//!
//! An [`Engine`] answers satisfiability of an NNF formula with an optional lasso
//! witness; [`satisfiable`] wraps any engine with the steps that make its answer
//! trustworthy: a propositional fast path, normalisation, and an independent check
//! of every witness by evaluating the original formula on the lasso. A witness
//! that fails the check is an internal error, never a verdict.

pub mod automaton;
pub mod cores;
pub mod definitions;
pub mod emptiness;
pub mod limits;
pub mod portfolio;
pub mod symbolic;
pub mod tableau;

pub use limits::{Budget, EngineChoice, Limits};
pub use symbolic::Symbolic;

use crate::bdd::{Bdd, Manager, NodeLimit};
use crate::ltl::{F, Lasso, Node, Store, evaluate};
use rustc_hash::FxHashMap;
use std::fmt;
use std::sync::Arc;
use std::time::Instant;

/// The stack of every thread that decides (the binary's main thread, rayon's
/// workers, a race's helpers): BDD operations recurse once per variable, and
/// a formula may have up to [`MAX_PROPOSITIONS`] of them. Only what is
/// touched is committed.
pub const DECISION_STACK: usize = 512 << 20;

/// The most propositions one decision takes (a formula of 16 MiB can name
/// three million): past it, no verdict, instead of a stack overflow.
pub const MAX_PROPOSITIONS: usize = 1_000_000;

/// Why no verdict was reached.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DecideError {
    Timeout,
    /// More than [`MAX_PROPOSITIONS`] propositions.
    TooManyPropositions(usize),
    StateLimit(usize),
    NodeLimit,
    /// The heap of the whole process passed the budget (bytes) that all
    /// decisions share.
    MemoryLimit(usize),
    /// Another engine answered first.
    Cancelled,
    /// A witness did not satisfy the formula: a bug, reported, never a verdict.
    WitnessRejected(String),
    Internal(String),
}

impl fmt::Display for DecideError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DecideError::Timeout => write!(f, "timeout"),
            DecideError::TooManyPropositions(n) => write!(
                f,
                "{n} propositions, more than the {MAX_PROPOSITIONS} one decision takes"
            ),
            DecideError::StateLimit(n) => write!(f, "state limit of {n} reached"),
            DecideError::NodeLimit => write!(f, "BDD node limit reached"),
            DecideError::MemoryLimit(n) => write!(
                f,
                "memory budget of {} MiB reached (the whole process's heap; --max-memory)",
                crate::memory::mib(*n)
            ),
            DecideError::Cancelled => write!(f, "cancelled"),
            DecideError::WitnessRejected(m) => {
                write!(
                    f,
                    "internal error: witness rejected by the lasso check: {m}"
                )
            }
            DecideError::Internal(m) => write!(f, "internal error: {m}"),
        }
    }
}

impl std::error::Error for DecideError {}

impl From<NodeLimit> for DecideError {
    fn from(_: NodeLimit) -> Self {
        DecideError::NodeLimit
    }
}

/// Satisfiable with a witness, or not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    Sat(Lasso),
    Unsat,
}

impl Verdict {
    pub fn is_sat(&self) -> bool {
        matches!(self, Verdict::Sat(_))
    }
}

/// What a decision cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub engine: &'static str,
    pub states: usize,
    pub edges: usize,
    pub bdd_nodes: usize,
    pub millis: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    pub verdict: Verdict,
    pub stats: Stats,
}

/// A decision procedure for satisfiability of formulas in negation normal form.
pub trait Engine: Sync {
    fn name(&self) -> &'static str;
    /// `Some(witness)` when `f` is satisfiable.
    fn run(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError>;
}

/// The explicit engine: on-the-fly tableau and Couvreur's emptiness check.
pub struct Explicit;

impl Engine for Explicit {
    fn name(&self) -> &'static str {
        "explicit"
    }

    fn run(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError> {
        crate::memory::take_trip();
        let mut tableau = tableau::Tableau::new(store, f, budget)?;
        let mut result = emptiness::check(&mut tableau);
        if matches!(result, Err(DecideError::NodeLimit)) && tableau.interrupted() {
            result = Err(match crate::memory::take_trip() {
                Some(bytes) => DecideError::MemoryLimit(bytes),
                None => budget.check_time().err().unwrap_or(DecideError::Timeout),
            });
        }
        stats.states = automaton::OnTheFly::state_count(&tableau);
        stats.edges = tableau.edges_seen();
        stats.bdd_nodes = tableau.bdd_nodes();
        match result? {
            emptiness::Emptiness::Empty => Ok(None),
            emptiness::Emptiness::Accepting(lasso) => Ok(Some(lasso)),
        }
    }
}

/// Is `f` satisfiable? Uses the engine `limits` names (by default the
/// portfolio of both engines).
pub fn satisfiable(store: &mut Store, f: F, limits: &Limits) -> Result<Outcome, DecideError> {
    match limits.engine {
        EngineChoice::Explicit => satisfiable_with(&Explicit, store, f, limits),
        EngineChoice::Symbolic => satisfiable_with(&Symbolic, store, f, limits),
        EngineChoice::Portfolio => {
            let portfolio = portfolio::Portfolio {
                engines: vec![Arc::new(Explicit), Arc::new(Symbolic)],
            };
            satisfiable_with(&portfolio, store, f, limits)
        }
    }
}

/// Is `f` satisfiable, by `engine`? Every witness is checked against `f`.
pub fn satisfiable_with(
    engine: &dyn Engine,
    store: &mut Store,
    f: F,
    limits: &Limits,
) -> Result<Outcome, DecideError> {
    let start = Instant::now();
    // The decision holds a core while it runs (a race's helpers only get
    // the free ones).
    let _core = cores::enter();
    let propositions = store.aps_of(f).len();
    if propositions > MAX_PROPOSITIONS {
        return Err(DecideError::TooManyPropositions(propositions));
    }
    let budget = Budget::start(limits);
    let mut stats = Stats {
        engine: engine.name(),
        ..Stats::default()
    };
    // Defined propositions out (equisatisfiable; a witness gets them back).
    let (reduced, defs) = definitions::eliminate(store, f);
    let witness = if store.is_propositional(reduced) {
        stats.engine = "propositional";
        propositional_model(store, reduced, &budget)?.map(|letter| Lasso {
            prefix: vec![],
            cycle: vec![letter],
        })
    } else {
        // Simplify, then NNF: both are equivalences, and the witness is checked
        // against `f` itself below.
        let simple = store.simplify_until(reduced, budget.deadline);
        // (Past the deadline, not even the normal form: it is linear, but
        // on a large composed formula it takes seconds.)
        budget.check_time()?;
        let g = store.nnf(simple);
        engine.run(store, g, &budget, &mut stats)?
    };
    let witness = witness.map(|lasso| defs.extend(store, lasso));
    stats.millis = start.elapsed().as_secs_f64() * 1e3;
    let verdict = match witness {
        None => Verdict::Unsat,
        Some(lasso) => {
            if !evaluate(store, f, &lasso) {
                return Err(DecideError::WitnessRejected(format!(
                    "{} on {}",
                    store.to_text(f),
                    lasso_text(store, &lasso)
                )));
            }
            Verdict::Sat(lasso)
        }
    };
    Ok(Outcome { verdict, stats })
}

/// Does every word of `lhs` satisfy `rhs`? `Verdict::Sat` carries a
/// counterexample: a word of `lhs & !rhs`.
pub fn entails(store: &mut Store, lhs: F, rhs: F, limits: &Limits) -> Result<Outcome, DecideError> {
    let not_rhs = store.not(rhs);
    let query = store.and2(lhs, not_rhs);
    satisfiable(store, query, limits)
}

/// A lasso in Spot-like text, for messages: `a & !b; cycle{b}`.
pub fn lasso_text(store: &Store, lasso: &Lasso) -> String {
    let letter = |l: &Vec<u32>| {
        if l.is_empty() {
            "{}".to_string()
        } else {
            let names: Vec<&str> = l.iter().map(|&p| store.ap_name(p)).collect();
            format!("{{{}}}", names.join(","))
        }
    };
    let prefix: Vec<String> = lasso.prefix.iter().map(letter).collect();
    let cycle: Vec<String> = lasso.cycle.iter().map(letter).collect();
    format!(
        "{}cycle[{}]",
        prefix.iter().map(|p| format!("{p}; ")).collect::<String>(),
        cycle.join("; ")
    )
}

/// Propositional satisfiability by BDD: a satisfying letter, or `None`.
pub fn propositional_model(
    store: &Store,
    f: F,
    budget: &Budget,
) -> Result<Option<Vec<u32>>, DecideError> {
    let mut mgr = Manager::new(budget.max_bdd_nodes);
    let aps = aps_in_order(store, f);
    let var_of: FxHashMap<u32, u32> = aps
        .iter()
        .enumerate()
        .map(|(i, &p)| (p, i as u32))
        .collect();
    crate::memory::take_trip();
    let b = match (
        propositional_bdd(store, f, &mut mgr, &var_of),
        crate::memory::take_trip(),
    ) {
        (Err(DecideError::NodeLimit), Some(bytes)) => return Err(DecideError::MemoryLimit(bytes)),
        (b, _) => b?,
    };
    Ok(mgr.sat_one(b).map(|path| {
        let mut letter: Vec<u32> = path
            .into_iter()
            .filter(|&(_, v)| v)
            .map(|(v, _)| aps[v as usize])
            .collect();
        letter.sort_unstable();
        letter
    }))
}

/// The atomic propositions of `f` in order of first occurrence (left to right):
/// a variable order that keeps related propositions together.
pub fn aps_in_order(store: &Store, f: F) -> Vec<u32> {
    let mut seen = rustc_hash::FxHashSet::default();
    store
        .subformulas(f)
        .into_iter()
        .filter_map(|g| match store.node(g) {
            Node::Ap(p) if seen.insert(*p) => Some(*p),
            _ => None,
        })
        .collect()
}

/// The BDD of a propositional formula, with atomic proposition `p` as variable
/// `var_of[p]`.
pub fn propositional_bdd(
    store: &Store,
    f: F,
    mgr: &mut Manager,
    var_of: &FxHashMap<u32, u32>,
) -> Result<Bdd, DecideError> {
    let mut memo: FxHashMap<F, Bdd> = FxHashMap::default();
    for g in store.subformulas(f) {
        let kid = |memo: &FxHashMap<F, Bdd>, x: &F| memo[x];
        let b = match store.node(g) {
            Node::True => Bdd::TRUE,
            Node::False => Bdd::FALSE,
            Node::Ap(p) => mgr.var(var_of[p])?,
            Node::Not(a) => mgr.not(kid(&memo, a))?,
            // (Joined deepest variable first: wide formulas build in linear
            // time.)
            Node::And(xs) => mgr.and_all(xs.iter().map(|x| kid(&memo, x)).collect())?,
            Node::Or(xs) => mgr.or_all(xs.iter().map(|x| kid(&memo, x)).collect())?,
            Node::Xor(a, b) => mgr.xor(kid(&memo, a), kid(&memo, b))?,
            Node::Equiv(a, b) => mgr.equiv(kid(&memo, a), kid(&memo, b))?,
            Node::Implies(a, b) => mgr.implies(kid(&memo, a), kid(&memo, b))?,
            _ => {
                return Err(DecideError::Internal(
                    "temporal operator in a propositional formula".into(),
                ));
            }
        };
        memo.insert(g, b);
    }
    Ok(memo[&f])
}
