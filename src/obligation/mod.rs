//! Obligations: what must be proved, as values.
//!
//! Every question btltl asks the LTL engine is an [`Obligation`]: an id, where it
//! comes from, and a list of [`Check`]s — formulas with the answer they must get
//! (unsatisfiable for a proof, satisfiable for a sanity check). Planning turns a
//! manifest into obligations; [`run`] decides them. Keeping them as plain values
//! is what lets them be hashed, cached and run in parallel.

pub mod plan;
pub mod run;

pub use plan::{Plan, Unit, plan_project, plan_project_skipping, plan_verify};
pub use run::{
    Answers, Counterexample, Outcome, Result as ObligationResult, Source, Status, decide, explain,
    run_all,
};

use crate::lower::Lowered;
use crate::ltl::F;
use crate::source::SourcePos;
use std::sync::Arc;

/// The three kinds of INTERFACE.md.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Kind {
    Spec,
    Refinement,
    Contract,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Spec => "spec",
            Kind::Refinement => "refinement",
            Kind::Contract => "contract",
        }
    }
}

/// What a check's formula must be for the obligation to hold.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Expect {
    /// A proof: no word satisfies the formula. A model is a counterexample.
    Unsat,
    /// A sanity condition: some word satisfies the formula.
    Sat,
}

/// How a violated check is reported.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Severity {
    /// The obligation fails (exit 1).
    Fails,
    /// The input is wrong (exit 2), e.g. overlapping success and failure.
    BadInput,
}

/// One satisfiability question.
#[derive(Clone, Debug)]
pub struct Check {
    /// What the check establishes, for messages ("success conditions are
    /// equivalent").
    pub what: String,
    pub formula: F,
    pub expect: Expect,
    pub severity: Severity,
}

/// Something to prove.
#[derive(Clone, Debug)]
pub struct Obligation {
    /// `spec:NAME`, `refinement:NAME`, `contract:KEY`, `interface:TREE`, ...
    pub id: String,
    pub kind: Kind,
    /// Where the obligation is declared.
    pub pos: Option<SourcePos>,
    /// All must come out as expected for the obligation to hold.
    pub checks: Vec<Check>,
    /// For specs: the logical runs of tree and environment. When the proof holds
    /// and this is unsatisfiable, the spec is *vacuous*.
    pub runs: Option<F>,
    /// For specs: `runs` and the status-atom definitions of the other specs
    /// on the same tree and environment (`plan::share_vacuity`). It has every
    /// conjunct of `runs`, so when it is satisfiable so is `runs`: one
    /// decision answers the vacuity check of every spec of the group.
    pub shared_runs: Option<F>,
    /// For specs: `runs` without the status-atom definitions, and those
    /// definitions (what `plan::share_vacuity` groups by and conjoins).
    pub runs_parts: Option<(F, F)>,
    /// The lowered tree a counterexample is explained on.
    pub tree: Option<Arc<Lowered>>,
    /// Formulas whose propositions a counterexample shows (spec, behaviors).
    pub shown: Vec<F>,
    /// Notes for the report about this obligation (environment, status
    /// atoms, interfaces).
    pub notes: Vec<String>,
    /// Notes about its tree, the same for every obligation on it: the
    /// abstractions and the leaves without a contract. Text output
    /// summarises them once per tree (`TreeNotes::summary`).
    pub tree_notes: TreeNotes,
    /// Set when planning already found the obligation ill-formed: reported as
    /// an error without running anything.
    pub planning_error: Option<String>,
    /// Set when planning ran out of time (lowering the tree took longer than
    /// the timeout): reported as no verdict, never cached.
    pub planning_timeout: Option<String>,
    /// For a spec: its formula and the environment's runs, the parts of the
    /// question that do not depend on the tree.
    pub spec: Option<SpecQuestion>,
}

/// A spec's question without its tree: `runs(tree) & env_runs & !phi`.
#[derive(Copy, Clone, Debug)]
pub struct SpecQuestion {
    pub phi: F,
    pub env_runs: F,
}

impl Obligation {
    pub(crate) fn new(id: String, kind: Kind, pos: Option<SourcePos>) -> Self {
        Obligation {
            id,
            kind,
            pos,
            checks: Vec::new(),
            runs: None,
            shared_runs: None,
            runs_parts: None,
            tree: None,
            shown: Vec::new(),
            notes: Vec::new(),
            tree_notes: TreeNotes::default(),
            planning_error: None,
            planning_timeout: None,
            spec: None,
        }
    }

    /// An obligation whose planning ran out of time (`message` says how).
    pub fn timed_out(id: String, kind: Kind, pos: Option<SourcePos>, message: String) -> Self {
        let mut ob = Obligation::new(id, kind, pos);
        ob.planning_timeout = Some(message);
        ob
    }
}

/// One line about a node an obligation's tree rests on: an abstraction or a
/// leaf without a contract, with the node's path and where it is written.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TreeNote {
    pub text: String,
    pub path: String,
    pub pos: crate::source::SourcePos,
}

/// What an obligation's tree rests on, in one place for the report.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TreeNotes {
    /// The tree's name (empty when the obligation has no tree).
    pub tree: String,
    /// One line per abstraction and per leaf without a contract.
    pub lines: Vec<TreeNote>,
    /// One line for all of them: `57 abstractions (Sequence 30, ...), 3
    /// leaves without a contract`.
    pub summary: String,
    /// Node paths as text output shows them (`name=` segments), where they
    /// differ (`Lowered::display_paths`): kept with the notes, so that a
    /// run answered from plan records prints the same text.
    pub display: std::collections::BTreeMap<String, String>,
}
