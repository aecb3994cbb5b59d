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

    /// `!m` for the state propositions of `t`: the constructor's values, which
    /// the first tick at instant 0 reads.
    pub(super) fn initial_values(&mut self, t: &Subtree) -> Vec<F> {
        let props = self.state_props(t);
        props.into_iter().map(|m| self.store.not(m)).collect()
    }

    /// The substitution that turns the subtree at `root`'s formulas into its
    /// last pass (`again`: it is ticked a second time in this instant, by
    /// the node at `owner`):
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
    ///
    /// With [`Rule::Transition`] (a subtree that is not `retick_safe`), a
    /// state proposition is instead read as `again & first ? next1(m) : m`,
    /// `next1` its transition evaluated on the first tick (`first`: when
    /// that happens, given that the owner is ticked, as `again` implies):
    /// the state the first tick left, or the state at the start of the
    /// instant when the child had no first tick.
    pub(super) fn last_pass(
        &mut self,
        t: &Subtree,
        again: F,
        owner: &str,
        rule: Rule,
        first: F,
    ) -> Substitution {
        let paths: BTreeSet<String> = t
            .parts
            .iter()
            .map(|&p| self.nodes[p].path.clone())
            .collect();
        let from_start = state::mutant(state::Mutant::RetickFromStart);
        let not_again = self.store.not(again);
        let mut last = FxHashMap::default();
        let index = |store: &crate::ltl::Store, m: F| match *store.node(m) {
            Node::Ap(i) => i,
            _ => unreachable!("a state proposition is a proposition"),
        };
        let transitions: Vec<(F, F)> = self
            .exact
            .iter()
            .filter(|e| t.parts.contains(&e.part))
            .flat_map(|e| e.transitions.iter().copied())
            .collect();
        let reset_instead = state::mutant(state::Mutant::TransitionReadAsReset);
        let mut first_tick = match rule {
            Rule::Transition if !reset_instead => Some(self.first_pass_ticks(t, first)),
            Rule::Transition | Rule::Reset => None,
        };
        for (m, next) in transitions {
            let value = if from_start {
                m
            } else if let Some(ticks) = first_tick.as_mut() {
                // (A child whose first tick did not happen in this instant,
                // a first child resumed after the recovery, reads its state
                // at the start of the instant.)
                let after_first = ticks.apply(self.store, next);
                let moved = self.store.and2(again, first);
                state::ite(self.store, moved, after_first, m)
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

    /// The substitution that reads the tick and halt propositions of the
    /// subtree `t` as those of its first tick (`first`: when it happens,
    /// given that the owner is ticked): each part's tick is its parent's
    /// first tick and its tick condition, its `@kept` likewise. The child
    /// itself is not halted between its two ticks (a halt from above comes
    /// after the owner returned), so its `@kept` is true there. No tick or
    /// halt proposition is left: what a pass reads stays a function of the
    /// letter, the state and the per-tick choices.
    fn first_pass_ticks(&mut self, t: &Subtree, first: F) -> Substitution {
        let index = |store: &crate::ltl::Store, m: F| match *store.node(m) {
            Node::Ap(i) => i,
            _ => unreachable!("a tick is a proposition"),
        };
        let mut tick: FxHashMap<PartId, F> = FxHashMap::default();
        let mut kept: FxHashMap<PartId, F> = FxHashMap::default();
        tick.insert(t.root, first);
        kept.insert(t.root, crate::ltl::TRUE);
        let mut map = FxHashMap::default();
        let root_path = self.nodes[t.root].path.clone();
        let root_tick = self.store.ap(&super::tick_name(&root_path));
        let root_kept = self.store.ap(&super::kept_name(&root_path));
        map.insert(index(self.store, root_tick), first);
        map.insert(index(self.store, root_kept), crate::ltl::TRUE);
        // Parents are recorded after their children.
        for &p in t.parts.iter().rev() {
            if p == t.root {
                continue;
            }
            let parent = self.tick_parent[p].expect("a part below the child has a parent");
            let (up_tick, up_kept) = (tick[&parent], kept[&parent]);
            let local = self.tick_local_of(p);
            let own_tick = self.store.and2(up_tick, local);
            let own_kept = self.store.and2(up_kept, self.kept_local[p]);
            tick.insert(p, own_tick);
            kept.insert(p, own_kept);
            let path = self.nodes[p].path.clone();
            let t_ap = self.store.ap(&super::tick_name(&path));
            let k_ap = self.store.ap(&super::kept_name(&path));
            map.insert(index(self.store, t_ap), own_tick);
            map.insert(index(self.store, k_ap), own_kept);
        }
        Substitution::new(map, true)
    }

    /// Whether the subtree at `node` may be ticked twice in one instant with
    /// its last pass read by [`Rule::Transition`]: every node's semantics is
    /// known and stays inside the tree (no SubTree, no node of unknown
    /// semantics), and nothing in it answers SKIPPED.
    pub(super) fn transition_safe(&mut self, tree: &Tree, node: NodeId) -> bool {
        let n = tree.node(node);
        let own = match (&n.kind, n.kind.builtin()) {
            (Kind::Leaf { id, .. }, _) => !self.has_tree(id),
            (Kind::SubTree { .. }, _) => false,
            (_, Some(Builtin::Control(_) | Builtin::Decorator(_))) => true,
            (_, Some(Builtin::Leaf(_)) | None) => false,
        };
        own && n.children.iter().all(|&c| self.transition_safe(tree, c))
            && !self.may_skip(tree, node)
    }

    /// `b` as its last pass. Its state's top-level propositional conjuncts
    /// (initial values: they speak of instant 0, before any tick) are kept
    /// as they are; the rest, which holds at every instant, reads the last
    /// pass.
    pub(super) fn apply_behavior(&mut self, sub: &mut Substitution, b: Behavior) -> Behavior {
        let mut conjuncts = Vec::new();
        let mut stack = vec![b.state];
        while let Some(f) = stack.pop() {
            match self.store.node(f) {
                Node::And(v) => stack.extend(v.iter().copied()),
                _ if self.store.is_propositional(f) => conjuncts.push(f),
                _ => conjuncts.push(sub.apply(self.store, f)),
            }
        }
        Behavior {
            success: sub.apply(self.store, b.success),
            failure: sub.apply(self.store, b.failure),
            guarantee: sub.apply(self.store, b.guarantee),
            state: self.store.and(conjuncts),
        }
    }

    /// Rewrite what the lowering keeps about the subtree at `root` (views,
    /// tick and halt conditions, transitions) as its last pass; its ticks
    /// below `root` are then those of the last pass, not every tick of the
    /// instant, so they are no longer exact.
    pub(super) fn substitute_subtree(&mut self, t: &Subtree, sub: &mut Substitution) {
        for &p in &t.parts {
            if p != t.root && self.first_local[p].is_none() {
                self.first_local[p] = Some(self.tick_local_of(p));
            }
            if let Some(v) = self.views[p] {
                self.views[p] = Some(self.apply_behavior(sub, v));
            }
            // (The definition is built, where it was deferred, from the
            // condition before it is rewritten.)
            let (local, def) = (self.tick_local_of(p), self.tick_def_of(p));
            self.tick_local[p] = Some(sub.apply(self.store, local));
            self.kept_local[p] = sub.apply(self.store, self.kept_local[p]);
            self.tick_defs[p] = Some(sub.apply(self.store, def));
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
        self.note_nested_reticks(t);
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

impl Lowerer<'_> {
    /// A node inside `t` that itself ticks a child twice: when `t` is ticked
    /// twice, that node's own second-tick choice in `t`'s first tick is not
    /// constrained (only its last pass is), so a counterexample there may not
    /// be a physical run; noted as an abstraction of the inner node.
    /// The part recorded at `path`, if any.
    fn by_path_part(&self, path: &str) -> Option<PartId> {
        self.nodes.iter().position(|n| n.path == path)
    }

    fn note_nested_reticks(&mut self, t: &Subtree) {
        let inner: std::collections::BTreeMap<PartId, Vec<String>> = t
            .parts
            .iter()
            .filter(|&&p| self.retick[p].is_some_and(|r| r.root == p))
            .filter_map(|&p| {
                // The node that ticks `p` twice: its composition parent, or
                // that part's node (a RecoveryNode's `@resume`/`@recover`).
                let owner = self.composition.part(p).parent?;
                let inner = self.nodes[owner].path.split('@').next()?.to_string();
                let seconds: Vec<String> = ["@again", "@main-again", "@recovery-again"]
                    .iter()
                    .map(|s| format!("{inner}{s}"))
                    .collect();
                let props: Vec<String> = self
                    .pass_props
                    .iter()
                    .filter(|(at, name)| *at == inner && seconds.contains(name))
                    .map(|(_, name)| name.clone())
                    .collect();
                let owner_part = self.by_path_part(&inner)?;
                (!props.is_empty()).then_some((owner_part, props))
            })
            .collect();
        for (p, props) in inner {
            let (path, id, pos) = {
                let n = &self.nodes[p];
                (n.path.clone(), n.label.clone(), n.pos.clone())
            };
            self.abstractions.push(super::Abstraction {
                path: path.clone(),
                id,
                pos,
                how: format!(
                    "ticked twice in one instant inside a child that is itself ticked twice: \
                     in that child's first tick, whether {path} is ticked again is not \
                     constrained"
                ),
                propositions: props,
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

/// How the last pass of a child ticked twice reads the state its first tick
/// left.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum Rule {
    /// `m & !again`: the completion before the second tick reset every
    /// state proposition ([`Lowerer::retick_safe`] subtrees).
    Reset,
    /// `again ? next1(m) : m`: the transitions evaluated on the first tick.
    Transition,
}

/// Where a node sits in a child ticked twice in one instant.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum Place {
    ChildRoot,
    UnderRootPipeline,
    Inner,
}
