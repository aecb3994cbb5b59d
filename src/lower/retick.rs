//! A child ticked again within one instant, and its *last pass*.
//!
//! Nav2's `RecoveryNode` ticks its first child again after a successful
//! recovery, and BehaviorTree.CPP 4's `RetryUntilSuccessful` and `Repeat`
//! tick their child again after it completed from RUNNING, all in the same
//! tick (`recovery_node.cpp`, `retry_node.cpp`, `repeat_node.cpp`). The
//! second tick reads the state the first one left, on the same letter. The
//! lowering describes the child twice: its *first view*, its own behavior
//! (state as at the start of the instant), and its *last pass*, the same
//! formulas with every state proposition `m` of its subtree read as
//! `m & !again` (`again`: the second tick happens) and every per-tick choice
//! `p` as `again ? p@pass2:OWNER : p`. The child completed before it is
//! ticked again, and in the subtrees [`Lowerer::retick_safe`] allows a
//! completion resets every state proposition; so the last pass is exact.
//! The subtree's transitions, ticks and halts then read the last pass.

use super::recovery::MAX_EXACT_RETRIES;
use super::{Lowerer, state};
use crate::behavior::Behavior;
use crate::behavior::composition::PartId;
use crate::ltl::substitute::Substitution;
use crate::ltl::{F, Node};
use crate::tree::catalogue::{Builtin, Control, Decorator};
use crate::tree::{Kind, NodeId, Tree};
use rustc_hash::FxHashMap;
use std::collections::BTreeSet;

impl Lowerer<'_> {
    /// Whether the subtree at `node` may be ticked a second time in one
    /// instant with its last pass described exactly: its nodes are leaves,
    /// reactive and combinational nodes, exact `Sequence`/`Fallback`,
    /// `RecoveryNode`s, `RetryUntilSuccessful`s and `Repeat`s (which reset on
    /// completion and on halt), a
    /// `PipelineSequence` only at the child's root (it keeps its index across
    /// a halt, but not across its completion) with a `RateController` right
    /// below it (it can hold only when its `@pipe` is set, which the last
    /// pass clears); no SubTree, no pre-condition attribute (SKIPPED), no
    /// other abstraction (its fresh choice could differ between the passes).
    pub(super) fn retick_safe(&mut self, tree: &Tree, node: NodeId, place: Place) -> bool {
        let n = tree.node(node);
        if super::PRECONDITIONS
            .iter()
            .any(|a| n.attribute(a).is_some())
        {
            return false;
        }
        let kids_safe = |this: &mut Self, place: Place| {
            n.children.iter().all(|&c| this.retick_safe(tree, c, place))
        };
        match (&n.kind, n.kind.builtin()) {
            (Kind::Leaf { id, .. }, _) => !self.has_tree(id),
            (Kind::SubTree { .. }, _) => false,
            (_, Some(Builtin::Control(c))) => match c {
                Control::ReactiveSequence
                | Control::ReactiveFallback
                | Control::Sequence
                | Control::Fallback => kids_safe(self, Place::Inner),
                Control::PipelineSequence => {
                    place == Place::ChildRoot && kids_safe(self, Place::UnderRootPipeline)
                }
                Control::RecoveryNode => {
                    // Lowered exactly itself (the same test, one level down).
                    let retries_ok = match n.attribute("number_of_retries").map(str::trim) {
                        None => true,
                        Some(v) => v.parse::<usize>().is_ok_and(|r| r <= MAX_EXACT_RETRIES),
                    };
                    n.children.len() == 2 && retries_ok && kids_safe(self, Place::ChildRoot)
                }
                Control::SequenceWithMemory
                | Control::AsyncSequence
                | Control::AsyncFallback
                | Control::Parallel
                | Control::ParallelAll
                | Control::IfThenElse
                | Control::WhileDoElse
                | Control::Switch
                | Control::ManualSelector
                | Control::RoundRobin => false,
            },
            (_, Some(Builtin::Decorator(d))) => match d {
                Decorator::Inverter
                | Decorator::ForceSuccess
                | Decorator::ForceFailure
                | Decorator::KeepRunningUntilFailure => kids_safe(self, Place::Inner),
                Decorator::RateController => {
                    place == Place::UnderRootPipeline && kids_safe(self, Place::Inner)
                }
                // Lowered exactly itself (the same test, one level down): it
                // resets its count and its child on completion and on halt.
                // A PipelineSequence may stand right below it only where it
                // is the root of the child ticked again (so that the
                // pipeline completed, not halted, before the second tick).
                Decorator::RetryUntilSuccessful | Decorator::Repeat => {
                    let below = match place {
                        Place::ChildRoot => Place::ChildRoot,
                        _ => Place::Inner,
                    };
                    matches!(
                        super::retry::count(tree, node, d),
                        super::retry::Count::Unbounded | super::retry::Count::Bounded(_)
                    ) && n.children.len() == 1
                        && !self.may_skip(tree, n.children[0])
                        && kids_safe(self, below)
                }
                Decorator::Timeout
                | Decorator::Delay
                | Decorator::RunOnce
                | Decorator::Precondition
                | Decorator::Loop
                | Decorator::SkipUnlessUpdated
                | Decorator::WaitValueUpdate
                | Decorator::ConsumeQueue
                | Decorator::BlackboardCheck
                | Decorator::DistanceController
                | Decorator::SpeedController
                | Decorator::GoalUpdatedController
                | Decorator::SingleTrigger
                | Decorator::PathLongerOnApproach
                | Decorator::GoalUpdater => false,
            },
            // A control or decorator of unknown semantics.
            (_, Some(Builtin::Leaf(_)) | None) => false,
        }
    }

    /// The state propositions of the exact nodes of `t`.
    pub(super) fn state_props(&self, t: &Subtree) -> Vec<F> {
        self.exact
            .iter()
            .filter(|e| t.parts.contains(&e.part))
            .flat_map(|e| e.transitions.iter().map(|&(m, _)| m))
            .collect()
    }

    /// `!m` for the state propositions of `t`: the subtree's own initial
    /// values read the last pass, but the first tick at instant 0 reads the
    /// constructor's values.
    pub(super) fn initial_values(&mut self, t: &Subtree) -> Vec<F> {
        let props = self.state_props(t);
        props.into_iter().map(|m| self.store.not(m)).collect()
    }

    /// The substitution that turns the subtree at `root`'s formulas into its
    /// last pass (`again`: it is ticked a second time in this instant, by
    /// the RecoveryNode at `owner`):
    /// - `m := m & !again` for each state proposition. A child is ticked
    ///   again only after it completed (the first child failed, the recovery
    ///   succeeded), and in the subtrees [`Self::retick_safe`] allows, a
    ///   completion leaves every state proposition false: each node resets
    ///   on completion and on halt, a completing node halts its running
    ///   children, and the one node that keeps state across a halt (a
    ///   `PipelineSequence`) stands only at the root, which completed;
    /// - `p := again ? p' : p` for each proposition of one tick of a node in
    ///   the subtree (a choice of an abstraction, a nested RecoveryNode's
    ///   own second ticks), `p'` a copy for the second tick.
    pub(super) fn last_pass(&mut self, t: &Subtree, again: F, owner: &str) -> Substitution {
        let paths: BTreeSet<&str> = t
            .parts
            .iter()
            .map(|&p| self.nodes[p].path.as_str())
            .collect();
        let props = self.state_props(t);
        let from_start = state::mutant(state::Mutant::RetickFromStart);
        let not_again = self.store.not(again);
        let mut last = FxHashMap::default();
        let index = |store: &crate::ltl::Store, m: F| match *store.node(m) {
            Node::Ap(i) => i,
            _ => unreachable!("a state proposition is a proposition"),
        };
        for m in props {
            let value = if from_start {
                m
            } else {
                self.store.and2(m, not_again)
            };
            last.insert(index(self.store, m), value);
        }
        let choices: Vec<(String, String)> = self
            .pass_props
            .iter()
            .filter(|(at, _)| paths.contains(at.as_str()))
            .cloned()
            .collect();
        for (at, name) in choices {
            let copy = format!("{name}@pass2:{owner}");
            let p = self.store.ap(&name);
            let p2 = self.store.ap(&copy);
            let value = state::ite(self.store, again, p2, p);
            last.insert(index(self.store, p), value);
            self.pass_props.push((at, copy));
        }
        Substitution::new(last, true)
    }

    pub(super) fn apply_behavior(&mut self, sub: &mut Substitution, b: Behavior) -> Behavior {
        Behavior {
            success: sub.apply(self.store, b.success),
            failure: sub.apply(self.store, b.failure),
            guarantee: sub.apply(self.store, b.guarantee),
            state: sub.apply(self.store, b.state),
        }
    }

    /// Rewrite what the lowering keeps about the subtree at `root` (views,
    /// tick and halt conditions, transitions) as its last pass; its ticks
    /// below `root` are then those of the last pass, not every tick of the
    /// instant, so they are no longer exact.
    pub(super) fn substitute_subtree(&mut self, t: &Subtree, sub: &mut Substitution) {
        for &p in &t.parts {
            if p != t.root && self.first_local[p].is_none() {
                self.first_local[p] = Some(self.tick_local[p]);
            }
            if let Some(v) = self.views[p] {
                self.views[p] = Some(self.apply_behavior(sub, v));
            }
            self.tick_local[p] = sub.apply(self.store, self.tick_local[p]);
            self.kept_local[p] = sub.apply(self.store, self.kept_local[p]);
            self.tick_defs[p] = sub.apply(self.store, self.tick_defs[p]);
            if p != t.root {
                self.tick_last[p] = self.tick_exact[p];
                self.tick_exact[p] = false;
            }
        }
        for i in 0..self.exact.len() {
            if !t.parts.contains(&self.exact[i].part) {
                continue;
            }
            let transitions: Vec<(F, F)> = self.exact[i]
                .transitions
                .clone()
                .into_iter()
                .map(|(m, next)| (m, sub.apply(self.store, next)))
                .collect();
            self.exact[i].constraint = state::machine(self.store, &transitions);
            self.exact[i].transitions = transitions;
        }
    }

    /// Record that the child `t` is ticked first when `first` holds and
    /// again (its last pass) when `again` does; `exact`: its last pass is
    /// exact. A part already below another child ticked twice is nested:
    /// its status atoms stay over-approximated.
    pub(super) fn mark_reticked(&mut self, t: &Subtree, first: F, again: F, exact: bool) {
        for &p in &t.parts {
            let nested = self.retick[p].is_some();
            self.retick[p] = Some(super::Retick {
                root: t.root,
                first,
                again,
                exact: exact && !nested,
            });
        }
    }
}

/// A child ticked twice in one instant and every part below it.
pub(super) struct Subtree {
    pub root: PartId,
    pub parts: BTreeSet<PartId>,
}

impl Subtree {
    pub fn of(l: &Lowerer<'_>, root: PartId) -> Self {
        Subtree {
            root,
            parts: l.composition.subtree(root).into_iter().collect(),
        }
    }
}

/// Where a node sits in a child ticked twice in one instant.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum Place {
    ChildRoot,
    UnderRootPipeline,
    Inner,
}
