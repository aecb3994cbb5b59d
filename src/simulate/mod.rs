//! A tick-by-tick simulator of reactive trees on an ultimately periodic word.
//!
//! At every position of the word the tick starts at the root and goes down as
//! the classical (reactive) semantics says; a leaf returns SUCCESS if its
//! success formula holds in the current letter, FAILURE if its failure holds
//! (success wins if a bad contract makes both hold), RUNNING otherwise. The
//! result says what every node returned (or that it was not ticked) and which
//! leaves were reached and returned RUNNING: the explanation of a
//! counterexample, node by node.
//!
//! A word is a *physical run* of the tree (for the given leaf contracts) when,
//! at every position, every leaf that returns RUNNING has its guarantee true
//! from that position on. Theorem 5.1 says every physical run is a logical run
//! of the composed behavior; the tests check exactly that on random trees.
//!
//! The simulator works on a [`Composition`], whose operators are the reactive
//! ones, so it applies to anything `lower` produces.

use crate::behavior::composition::{Composition, Operator, PartId, PartKind, Recall};
use crate::lower::Lowered;
use crate::ltl::lasso::evaluate_all;
use crate::ltl::{F, Lasso, Store};

/// What a node returns when ticked.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    Success,
    Failure,
    Running,
}

/// One tick.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Step {
    /// Per part of the composition: what it returned, `None` if not ticked.
    pub status: Vec<Option<Status>>,
    /// The leaves reached that returned RUNNING, left to right.
    pub running: Vec<PartId>,
}

/// One [`Step`] per position of the word's finite representation (prefix,
/// then one pass of the cycle; the cycle repeats the same steps forever).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Trace {
    pub steps: Vec<Step>,
    /// Per position: whether every RUNNING leaf's guarantee holds there.
    pub guarantees_hold: Vec<bool>,
}

impl Trace {
    /// Whether the word is a physical run: at every position every leaf that
    /// returns RUNNING has its guarantee true.
    pub fn is_physical(&self) -> bool {
        self.guarantees_hold.iter().all(|&b| b)
    }

    /// What part `part` returned at each position (`None`: not ticked).
    pub fn statuses_of(&self, part: PartId) -> Vec<Option<Status>> {
        self.steps.iter().map(|s| s.status[part]).collect()
    }
}

/// Tick `comp` at every position of `word`.
pub fn simulate(store: &Store, comp: &Composition, word: &Lasso) -> Trace {
    let n = word.len();
    let eval = |f: F| evaluate_all(store, f, word);
    let mut leaf_values = vec![None; comp.len()];
    let mut guards = vec![None; comp.len()];
    let mut own: Vec<Option<Vec<Status>>> = vec![None; comp.len()];
    for (id, part) in comp.parts().iter().enumerate() {
        match part.kind {
            PartKind::Leaf => {
                let b = part.behavior;
                leaf_values[id] = Some((eval(b.success), eval(b.failure), eval(b.guarantee)));
            }
            PartKind::Op(Operator::Choose { guard }) => guards[id] = Some(eval(guard)),
            PartKind::Op(Operator::Recall { guard, .. }) => guards[id] = Some(eval(guard)),
            PartKind::Op(Operator::Wake { was_running, .. }) => {
                guards[id] = Some(eval(was_running))
            }
            PartKind::Op(_) => {}
        }
        // What an operator answers without a child (a recalled outcome, or
        // an unconstrained node's own propositions), per position.
        let st = |s: &[bool], f: &[bool]| -> Vec<Status> {
            (0..n)
                .map(|i| {
                    if s[i] {
                        Status::Success
                    } else if f[i] {
                        Status::Failure
                    } else {
                        Status::Running
                    }
                })
                .collect()
        };
        own[id] = match part.kind {
            PartKind::Op(Operator::Recall { recall, .. }) => match recall {
                Recall::Success => Some(vec![Status::Success; n]),
                Recall::Failure => Some(vec![Status::Failure; n]),
                Recall::Running => Some(vec![Status::Running; n]),
                Recall::Outcome { success } => Some(st(&eval(success), &vec![true; n])),
                Recall::Any { success, failure } => Some(st(&eval(success), &eval(failure))),
                Recall::RunningAsSuccess => None,
            },
            _ => None,
        };
    }
    let mut steps = Vec::with_capacity(n);
    let mut guarantees_hold = Vec::with_capacity(n);
    for i in 0..n {
        let mut t = Tick {
            comp,
            leaf_values: &leaf_values,
            guards: &guards,
            own: &own,
            i,
            status: vec![None; comp.len()],
            running: Vec::new(),
        };
        if !comp.is_empty() {
            t.tick(comp.root());
        }
        let ok = t.running.iter().all(|&l| {
            let (_, _, g) = leaf_values[l].as_ref().expect("a leaf");
            g[i]
        });
        guarantees_hold.push(ok);
        steps.push(Step {
            status: t.status,
            running: t.running,
        });
    }
    Trace {
        steps,
        guarantees_hold,
    }
}

type LeafValues = (Vec<bool>, Vec<bool>, Vec<bool>);

struct Tick<'a> {
    comp: &'a Composition,
    leaf_values: &'a [Option<LeafValues>],
    guards: &'a [Option<Vec<bool>>],
    own: &'a [Option<Vec<Status>>],
    i: usize,
    status: Vec<Option<Status>>,
    running: Vec<PartId>,
}

impl Tick<'_> {
    fn tick(&mut self, id: PartId) -> Status {
        let part = self.comp.part(id);
        let st = match part.kind {
            PartKind::Leaf => {
                let (s, f, _) = self.leaf_values[id].as_ref().expect("a leaf");
                if s[self.i] {
                    Status::Success
                } else if f[self.i] {
                    Status::Failure
                } else {
                    self.running.push(id);
                    Status::Running
                }
            }
            PartKind::Op(op) => self.operator(op, id),
        };
        self.status[id] = Some(st);
        st
    }

    fn operator(&mut self, op: Operator, id: PartId) -> Status {
        let children = &self.comp.part(id).children;
        match op {
            Operator::Sequence => {
                for &c in children {
                    let st = self.tick(c);
                    if st != Status::Success {
                        return st;
                    }
                }
                Status::Success
            }
            Operator::Fallback => {
                for &c in children {
                    let st = self.tick(c);
                    if st != Status::Failure {
                        return st;
                    }
                }
                Status::Failure
            }
            Operator::Negation => match self.tick(children[0]) {
                Status::Success => Status::Failure,
                Status::Failure => Status::Success,
                Status::Running => Status::Running,
            },
            Operator::Identity => self.tick(children[0]),
            Operator::ForceSuccess => match self.tick(children[0]) {
                Status::Running => Status::Running,
                _ => Status::Success,
            },
            Operator::ForceFailure => match self.tick(children[0]) {
                Status::Running => Status::Running,
                _ => Status::Failure,
            },
            Operator::KeepRunningUntilFailure => match self.tick(children[0]) {
                Status::Failure => Status::Failure,
                _ => Status::Running,
            },
            Operator::ParallelSequence | Operator::ParallelFallback => {
                // Every child is ticked.
                let results: Vec<Status> = children.iter().map(|&c| self.tick(c)).collect();
                let (win, lose) = if op == Operator::ParallelSequence {
                    (Status::Success, Status::Failure)
                } else {
                    (Status::Failure, Status::Success)
                };
                if results.contains(&lose) {
                    lose
                } else if results.iter().all(|&r| r == win) {
                    win
                } else {
                    Status::Running
                }
            }
            Operator::ParallelMOfN { m } | Operator::ParallelThresholds { m, .. } => {
                let results: Vec<Status> = children.iter().map(|&c| self.tick(c)).collect();
                let n = results.len();
                let successes = results.iter().filter(|&&r| r == Status::Success).count();
                let failures = results.iter().filter(|&&r| r == Status::Failure).count();
                // (BT.CPP's failure threshold, compared with `==`.)
                let at_threshold = matches!(op, Operator::ParallelThresholds { failures: k, .. }
                    if failures == k);
                if successes >= m {
                    Status::Success
                } else if at_threshold || failures > n - m {
                    Status::Failure
                } else {
                    Status::Running
                }
            }
            Operator::ParallelAll { max_failures } => {
                let results: Vec<Status> = children.iter().map(|&c| self.tick(c)).collect();
                let failures = results.iter().filter(|&&r| r == Status::Failure).count();
                if results.contains(&Status::Running) {
                    Status::Running
                } else if failures >= max_failures {
                    Status::Failure
                } else {
                    Status::Success
                }
            }
            Operator::Wake { on_success, .. } => {
                let was_running = self.guards[id].as_ref().expect("a wake-up")[self.i];
                let go = if on_success {
                    Status::Success
                } else {
                    Status::Failure
                };
                match self.tick(children[0]) {
                    st if st == go && !was_running => Status::Running,
                    st => st,
                }
            }
            Operator::Choose { .. } => {
                let g = self.guards[id].as_ref().expect("a choice")[self.i];
                self.tick(if g { children[0] } else { children[1] })
            }
            Operator::Recall { recall, .. } => {
                let g = self.guards[id].as_ref().expect("a recall")[self.i];
                if !g {
                    return self.tick(children[0]);
                }
                if recall == Recall::RunningAsSuccess {
                    return match self.tick(children[0]) {
                        Status::Running => Status::Success,
                        st => st,
                    };
                }
                self.own[id].as_ref().expect("a recalled outcome")[self.i]
            }
            Operator::IfThenElse => match self.tick(children[0]) {
                Status::Running => Status::Running,
                Status::Success => self.tick(children[1]),
                Status::Failure => match children.get(2) {
                    Some(&e) => self.tick(e),
                    None => Status::Failure,
                },
            },
        }
    }
}

/// For each step of `trace` (a simulation of `lowered`), the paths of the
/// leaves that were reached and returned RUNNING: the `running` field of a
/// counterexample.
pub fn running_paths(lowered: &Lowered, trace: &Trace) -> Vec<Vec<String>> {
    trace
        .steps
        .iter()
        .map(|s| {
            s.running
                .iter()
                .map(|&p| {
                    // A copy of a node's behavior runs for the node.
                    let p = lowered.copy_of[p].unwrap_or(p);
                    lowered.nodes[p].path.clone()
                })
                .collect()
        })
        .collect()
}

/// The propositions (store indices) that the leaves and choices of `comp`
/// mention: the alphabet a word over the tree needs.
pub fn alphabet(store: &Store, comp: &Composition) -> Vec<u32> {
    let mut aps = Vec::new();
    for part in comp.parts() {
        match part.kind {
            PartKind::Leaf => {
                let b = part.behavior;
                for f in [b.success, b.failure, b.guarantee] {
                    aps.extend(store.aps_of(f));
                }
            }
            PartKind::Op(Operator::Choose { guard }) => aps.extend(store.aps_of(guard)),
            PartKind::Op(Operator::Wake { was_running, .. }) => {
                aps.extend(store.aps_of(was_running))
            }
            PartKind::Op(Operator::Recall { guard, recall }) => {
                aps.extend(store.aps_of(guard));
                match recall {
                    Recall::Outcome { success } => aps.extend(store.aps_of(success)),
                    Recall::Any { success, failure } => {
                        aps.extend(store.aps_of(success));
                        aps.extend(store.aps_of(failure));
                    }
                    _ => {}
                }
            }
            PartKind::Op(_) => {}
        }
    }
    aps.sort_unstable();
    aps.dedup();
    aps
}

#[cfg(test)]
mod btcpp;
#[cfg(test)]
mod tests;
