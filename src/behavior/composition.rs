//! A composition: the operator tree a behavior was built from, with the behavior
//! of every part kept.
//!
//! The lowering of a behavior tree produces one of these (one part per tree
//! node), so that later passes can ask about any subtree: its own behavior, its
//! precondition ([`super::pre`]), and what it returns at each step of a word (the
//! simulator). Parts are added bottom-up; children always come before parents.

use super::{
    Behavior, choose, fallback_all, force_failure, force_success, keep_running_until_failure,
    negation, parallel_fallback_all, parallel_m_of_n, parallel_sequence_all, sequence_all,
};
use crate::ltl::{F, Store};
use std::fmt;

/// An operator of the algebra, as applied to the ordered children of a part.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Operator {
    /// `~B` (Inverter); one child.
    Negation,
    /// `C1 -> ... -> Cn`, folded left; at least one child.
    Sequence,
    /// `C1 ? ... ? Cn`, folded left; at least one child.
    Fallback,
    /// `C1 => ... => Cn`, folded left; at least one child.
    ParallelSequence,
    /// `C1 ?? ... ?? Cn`, folded left; at least one child.
    ParallelFallback,
    /// A Parallel node with success threshold `m` (Lemma 4.17); `1 <= m <= n`.
    ParallelMOfN { m: usize },
    /// BehaviorTree.CPP's `ParallelAll`: done when every child is, FAILURE
    /// at `max_failures` failures; at least one child.
    ParallelAll { max_failures: usize },
    /// BehaviorTree.CPP's `Parallel` over children each ticked or recalled:
    /// SUCCESS at `m` successes, else FAILURE at `failures` failures or
    /// when success is out of reach; `1 <= m <= n`.
    ParallelThresholds { m: usize, failures: usize },
    /// BehaviorTree.CPP 4's wake-up in a memory sequence (`on_success`) or
    /// fallback: the child's SUCCESS (FAILURE) is the parent's "go on" only
    /// when `was_running` holds (the child was RUNNING before this tick);
    /// otherwise the parent returns RUNNING there (`emitWakeUpSignal()`),
    /// with the child's outcome as its guarantee; one child.
    Wake { was_running: F, on_success: bool },
    /// ForceSuccess; one child.
    ForceSuccess,
    /// ForceFailure; one child.
    ForceFailure,
    /// KeepRunningUntilFailure; one child.
    KeepRunningUntilFailure,
    /// `choose(guard, A, B)`: A when `guard` holds, B otherwise; two children.
    Choose { guard: F },
    /// The child unchanged (for example an inlined SubTree); one child.
    Identity,
    /// Hidden state of a BehaviorTree.CPP node: when the fresh proposition
    /// `guard` holds, the node does what `recall` says instead of (or, for
    /// [`Recall::RunningAsSuccess`], besides) deferring to its child; one child.
    Recall { guard: F, recall: Recall },
    /// BehaviorTree.CPP's `IfThenElse`/`WhileDoElse` on one tick: the
    /// condition (first child) running makes the node run; its success ticks
    /// the second child, its failure the third (FAILURE without one); two or
    /// three children.
    IfThenElse,
}

/// What a [`Operator::Recall`] node does when its guard holds.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Recall {
    /// Returns SUCCESS without ticking the child.
    Success,
    /// Returns FAILURE without ticking the child.
    Failure,
    /// Returns RUNNING without ticking the child (guarantee `true`).
    Running,
    /// Returns SUCCESS if `success` holds, FAILURE otherwise, without ticking
    /// the child.
    Outcome { success: F },
    /// Returns SUCCESS if `success` holds, else FAILURE if `failure` holds,
    /// else RUNNING (guarantee `true`), without ticking the child.
    Any { success: F, failure: F },
    /// Ticks the child and takes its RUNNING for SUCCESS.
    RunningAsSuccess,
}

impl Recall {
    /// Whether the child is left unticked when the guard holds.
    pub fn skips_child(&self) -> bool {
        !matches!(self, Recall::RunningAsSuccess)
    }
}

impl Operator {
    /// The behavior of this operator applied to `children`, or `None` when the
    /// number of children does not fit the operator.
    pub fn apply(&self, store: &mut Store, children: &[Behavior]) -> Option<Behavior> {
        let one = || match children {
            [b] => Some(*b),
            _ => None,
        };
        match *self {
            Operator::Negation => one().map(negation),
            Operator::Identity => one(),
            Operator::ForceSuccess => one().map(|b| force_success(store, b)),
            Operator::ForceFailure => one().map(|b| force_failure(store, b)),
            Operator::KeepRunningUntilFailure => {
                one().map(|b| keep_running_until_failure(store, b))
            }
            Operator::Sequence => sequence_all(store, children),
            Operator::Fallback => fallback_all(store, children),
            Operator::ParallelSequence => parallel_sequence_all(store, children),
            Operator::ParallelFallback => parallel_fallback_all(store, children),
            Operator::ParallelMOfN { m } => parallel_m_of_n(store, children, m),
            Operator::ParallelAll { max_failures } => {
                super::parallel_all(store, children, max_failures)
            }
            Operator::ParallelThresholds { m, failures } => {
                super::parallel_thresholds(store, children, m, failures)
            }
            Operator::Wake {
                was_running,
                on_success,
            } => one().map(|b| super::wake(store, b, was_running, on_success)),
            Operator::Choose { guard } => match children {
                [a, b] => Some(choose(store, guard, *a, *b)),
                _ => None,
            },
            Operator::Recall { guard, recall } => {
                one().map(|b| super::recall(store, guard, recall, b))
            }
            Operator::IfThenElse => match children {
                [c, t] => Some(super::if_then_else(store, *c, *t, super::always_failure())),
                [c, t, e] => Some(super::if_then_else(store, *c, *t, *e)),
                _ => None,
            },
        }
    }

    /// A short name: `sequence`, `fallback`, `negation`, ...
    pub fn name(&self) -> &'static str {
        match self {
            Operator::Negation => "negation",
            Operator::Sequence => "sequence",
            Operator::Fallback => "fallback",
            Operator::ParallelSequence => "parallel sequence",
            Operator::ParallelFallback => "parallel fallback",
            Operator::ParallelMOfN { .. } => "parallel M-of-N",
            Operator::ParallelAll { .. } => "parallel all",
            Operator::ParallelThresholds { .. } => "parallel thresholds",
            Operator::Wake { .. } => "wake-up",
            Operator::ForceSuccess => "force success",
            Operator::ForceFailure => "force failure",
            Operator::KeepRunningUntilFailure => "keep running until failure",
            Operator::Choose { .. } => "choose",
            Operator::Identity => "identity",
            Operator::Recall { .. } => "recall",
            Operator::IfThenElse => "if-then-else",
        }
    }
}

/// The index of a part in its [`Composition`].
pub type PartId = usize;

/// What a part is: a leaf with a given behavior, or an operator over children.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PartKind {
    Leaf,
    Op(Operator),
}

/// One node of the operator tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Part {
    pub kind: PartKind,
    /// Children in order (empty for leaves).
    pub children: Vec<PartId>,
    /// The part this one is a child of; `None` for the root (and for parts not
    /// yet given a parent).
    pub parent: Option<PartId>,
    /// The behavior of this part: given for a leaf, composed for an operator.
    pub behavior: Behavior,
}

/// An operator whose children do not fit it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArityError {
    pub operator: Operator,
    pub children: usize,
}

impl fmt::Display for ArityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} cannot take {} child{}",
            self.operator.name(),
            self.children,
            if self.children == 1 { "" } else { "ren" }
        )
    }
}

impl std::error::Error for ArityError {}

/// An operator tree over behaviors, built bottom-up. The root is the last part
/// added (see [`Composition::root`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Composition {
    parts: Vec<Part>,
}

impl Composition {
    /// An empty composition.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a leaf with behavior `b`.
    pub fn leaf(&mut self, b: Behavior) -> PartId {
        self.parts.push(Part {
            kind: PartKind::Leaf,
            children: Vec::new(),
            parent: None,
            behavior: b,
        });
        self.parts.len() - 1
    }

    /// Add `op` over `children` (parts already added, each without a parent),
    /// computing its behavior in `store`.
    pub fn apply(
        &mut self,
        store: &mut Store,
        op: Operator,
        children: Vec<PartId>,
    ) -> Result<PartId, ArityError> {
        for &c in &children {
            assert!(c < self.parts.len(), "child part {c} does not exist");
            assert!(
                self.parts[c].parent.is_none(),
                "part {c} already has a parent"
            );
        }
        let kids: Vec<Behavior> = children.iter().map(|&c| self.parts[c].behavior).collect();
        let behavior = op.apply(store, &kids).ok_or(ArityError {
            operator: op,
            children: children.len(),
        })?;
        let id = self.parts.len();
        for &c in &children {
            self.parts[c].parent = Some(id);
        }
        self.parts.push(Part {
            kind: PartKind::Op(op),
            children,
            parent: None,
            behavior,
        });
        Ok(id)
    }

    /// Conjoin `state` to the state constraint of part `id`, which must not
    /// have a parent yet (its ancestors' behaviors were built from the old
    /// one).
    pub fn constrain(&mut self, store: &mut Store, id: PartId, state: F) {
        let part = &mut self.parts[id];
        assert!(part.parent.is_none(), "part {id} already has a parent");
        part.behavior = part.behavior.constrained(store, state);
    }

    /// Replace the state constraint of part `id`, which must not have a
    /// parent yet. The lowering of a node that ticks a child twice in one
    /// instant states the child's state itself (the child's own constraint
    /// speaks of one tick).
    pub fn set_state(&mut self, id: PartId, state: F) {
        let part = &mut self.parts[id];
        assert!(part.parent.is_none(), "part {id} already has a parent");
        part.behavior.state = state;
    }

    /// Part `id` and every part below it, parents before children.
    pub fn subtree(&self, id: PartId) -> Vec<PartId> {
        let mut out = Vec::new();
        let mut stack = vec![id];
        while let Some(p) = stack.pop() {
            out.push(p);
            stack.extend(self.parts[p].children.iter().rev());
        }
        out
    }

    /// The number of parts.
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// Whether no part was added.
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// Part `id`.
    pub fn part(&self, id: PartId) -> &Part {
        &self.parts[id]
    }

    /// Every part, children before parents.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// The root: the last part added. Panics on an empty composition.
    pub fn root(&self) -> PartId {
        assert!(!self.parts.is_empty(), "an empty composition has no root");
        self.parts.len() - 1
    }

    /// The behavior of the whole composition.
    pub fn behavior(&self) -> Behavior {
        self.parts[self.root()].behavior
    }

    /// The leaves, in increasing id order (left to right for a tree built by a
    /// left-to-right post-order walk).
    pub fn leaves(&self) -> impl Iterator<Item = PartId> + '_ {
        (0..self.parts.len()).filter(|&i| self.parts[i].kind == PartKind::Leaf)
    }

    /// The parts from the root down to `id`, both included.
    pub fn route(&self, id: PartId) -> Vec<PartId> {
        let mut route = vec![id];
        let mut at = id;
        while let Some(p) = self.parts[at].parent {
            route.push(p);
            at = p;
        }
        route.reverse();
        route
    }
}
