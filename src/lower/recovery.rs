//! Nav2's `RecoveryNode`, exactly: the current child and the retry count as
//! state, and the second tick of a child within one instant.
//!
//! The code modelled is `nav2_behavior_tree/plugins/control/recovery_node.cpp`
//! (the loop `while (current_child_idx_ < 2 && retry_count_ <=
//! number_of_retries_)`): a tick starts at the current child. The first
//! child's SUCCESS returns SUCCESS, its RUNNING returns RUNNING, its FAILURE
//! moves to the recovery child while `retry_count_ < number_of_retries_` and
//! returns FAILURE otherwise. The recovery's RUNNING returns RUNNING, its
//! FAILURE returns FAILURE, its SUCCESS counts one retry and ticks the first
//! child again *in the same tick*. Completion and `halt()` reset both the
//! index and the count.
//!
//! Ticking a child again in the same instant reads the state its first tick
//! left: each child is described by its first view and its last pass
//! ([`super::retick`]). A third tick of a child in the same instant repeats
//! the second exactly (same letter, same reset state), so the loop ends in
//! FAILURE once the count runs out.

use super::retick::{Place, Rule, Subtree};
use super::{ExactNode, Lowerer, Origin, kept_name, state, tick_name};
use crate::behavior::Behavior;
use crate::behavior::composition::{Operator, PartId, Recall};
use crate::ltl::{F, FALSE, TRUE};
use crate::tree::catalogue::{Builtin, Decorator};
use crate::tree::{Kind, NodeId, Tree};

/// Retry counts above this keep the per-instant abstraction (the count is
/// one proposition per retry).
pub const MAX_EXACT_RETRIES: usize = 32;

/// How a `RecoveryNode` is lowered exactly.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) struct RecoveryPlan {
    /// `number_of_retries`.
    pub retries: usize,
    /// How the first child's last pass reads the state its first tick left.
    pub main: Rule,
    /// How the recovery child's does; `None`: its second tick is not
    /// described, its subtree keeps the per-instant abstractions and its
    /// second tick answers FAILURE or RUNNING freely.
    pub recovery: Option<Rule>,
}

impl Lowerer<'_> {
    /// Whether the `RecoveryNode` at `node` is lowered exactly, and how: its
    /// ticks are exact here, `number_of_retries` is a literal from 0 to
    /// [`MAX_EXACT_RETRIES`], and its first child's subtree is
    /// [`Self::retick_safe`].
    pub(super) fn recovery_plan(&mut self, tree: &Tree, node: NodeId) -> Option<RecoveryPlan> {
        let n = tree.node(node);
        if !self.exact_here() || n.children.len() != 2 {
            return None;
        }
        let retries = match n.attribute("number_of_retries").map(str::trim) {
            None => 1,
            Some(v) => v.parse::<usize>().ok()?,
        };
        if retries > MAX_EXACT_RETRIES {
            return None;
        }
        // The first child is ticked up to `retries + 1` times in one tick,
        // the recovery up to `retries` times. The composition describes a
        // first tick and a last pass and takes every later tick for the
        // last pass again, which holds under `Rule::Reset` (each tick
        // starts from the reset state) and, under `Rule::Transition`, only
        // for a child ticked at most twice.
        let rule = |this: &mut Self, child: NodeId, most: usize| {
            if this.retick_safe(tree, child, Place::ChildRoot) {
                Some(Rule::Reset)
            } else if most <= 2 && this.transition_safe(tree, child) {
                Some(Rule::Transition)
            } else {
                None
            }
        };
        let main = rule(self, n.children[0], retries + 1)?;
        let recovery = rule(self, n.children[1], retries);
        // A recovery that may answer SKIPPED: Nav2 then returns FAILURE but
        // keeps the retry count, which the reset on completion does not say.
        if recovery.is_none() && self.may_skip(tree, n.children[1]) {
            return None;
        }
        Some(RecoveryPlan {
            retries,
            main,
            recovery,
        })
    }

    /// Whether some node of the subtree at `node` might answer SKIPPED (by
    /// its pre-conditions, or as a node whose lowering may skip: `RunOnce`,
    /// `Precondition`, SubTrees and nodes of unknown semantics).
    pub(super) fn may_skip(&mut self, tree: &Tree, node: NodeId) -> bool {
        let n = tree.node(node);
        if ["_skipIf", "_while"]
            .iter()
            .any(|a| n.attribute(a).is_some())
        {
            return true;
        }
        let own = match (&n.kind, n.kind.builtin()) {
            (Kind::Leaf { id, .. }, _) => self.has_tree(id),
            (Kind::SubTree { .. }, _) => true,
            // (Over-approximated: `RunOnce` with `then_skip="false"`, a
            // `Precondition` or `Loop*` with a literal status do not.)
            (_, Some(Builtin::Decorator(d))) => matches!(
                d,
                Decorator::RunOnce
                    | Decorator::Precondition
                    | Decorator::SkipUnlessUpdated
                    | Decorator::Loop
            ),
            (_, Some(Builtin::Control(_))) => false,
            // Unknown semantics.
            (_, Some(Builtin::Leaf(_)) | None) => true,
        };
        own || n.children.iter().any(|&c| self.may_skip(tree, c))
    }

    /// The exact `RecoveryNode` over its lowered children `[main, recovery]`.
    ///
    /// Composition (`idx` = in recovery, `full0` = no retry left, `full1` =
    /// none left after one more):
    /// `Fallback(Recall[idx → FAILURE](main), Recall[!idx & full0 →
    /// FAILURE](Sequence(recovery, Fallback(main', Recall[full1 → FAILURE](
    /// ForceFailure(recovery'))))))`, with `main'`/`recovery'` the children's
    /// last passes.
    pub(super) fn exact_recovery(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        [main, rec]: [PartId; 2],
        plan: RecoveryPlan,
    ) -> PartId {
        let n_retries = plan.retries;
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let idx_name = format!("{path}@recovering");
        let idx = self.store.ap(&idx_name);
        let count_names: Vec<String> = (1..=n_retries)
            .map(|k| format!("{path}@retries>={k}"))
            .collect();
        // at_least[k]: retry_count_ >= k (at_least[0] = true).
        let mut at_least = vec![TRUE];
        for name in &count_names {
            at_least.push(self.store.ap(name));
        }
        let unbounded = state::mutant(state::Mutant::RecoveryIgnoresRetryBound);
        let full0 = if unbounded {
            FALSE
        } else if n_retries == 0 {
            TRUE
        } else {
            at_least[n_retries]
        };
        let full1 = if unbounded {
            FALSE
        } else if n_retries <= 1 {
            TRUE
        } else {
            at_least[n_retries - 1]
        };
        let a = self.composition.part(main).behavior;
        let b = self.composition.part(rec).behavior;
        let not_idx = self.store.not(idx);
        // The recovery is ticked: resuming it, or after the first child
        // failed with a retry left.
        let stop = self.store.and2(not_idx, full0);
        let not_stop = self.store.not(stop);
        let resume_or_failed = self.store.or2(idx, a.failure);
        let to_rec = self.store.and2(resume_or_failed, not_stop);
        // The first child's second tick (its last pass) happens after the
        // recovery succeeded.
        // (Both read as "when the node is ticked": outcomes are only read
        // then, and without a tick the subtree's transitions are idle ones,
        // which give the same state whether read after a pass or not.)
        let to_rec_ok = self.store.and2(to_rec, b.success);
        let main_again_name = format!("{path}@main-again");
        let main_again = self.store.ap(&main_again_name);
        let main_tree = Subtree::of(self, main);
        let rec_tree = Subtree::of(self, rec);
        let mut last_main = self.last_pass(&main_tree, main_again, &path, plan.main, not_idx);
        // The last passes' states go into the node's own (their leaves stay
        // stateless, so that no synthetic part needs a tick definition).
        let mut a2 = self.apply_behavior(&mut last_main, a);
        let mut children_states = vec![std::mem::replace(&mut a2.state, TRUE)];
        self.substitute_subtree(&main_tree, &mut last_main);
        // The recovery's second tick: after the first child's last pass
        // failed with a retry left.
        let not_full1 = self.store.not(full1);
        let main2_failed = self.store.and2(a2.failure, not_full1);
        let again_rec = self.store.and2(to_rec_ok, main2_failed);
        let rec_again_name = format!("{path}@recovery-again");
        let rec_again = self.store.ap(&rec_again_name);
        let mut initial = self.initial_values(&main_tree);
        let b2 = if let Some(rule) = plan.recovery {
            let mut last_rec = self.last_pass(&rec_tree, rec_again, &path, rule, to_rec);
            let mut b2 = self.apply_behavior(&mut last_rec, b);
            children_states.push(std::mem::replace(&mut b2.state, TRUE));
            self.substitute_subtree(&rec_tree, &mut last_rec);
            initial.extend(self.initial_values(&rec_tree));
            self.composition.set_state(rec, TRUE);
            b2
        } else {
            // Its subtree has no state propositions (lowered with the
            // per-instant abstractions), but its choices may differ on a
            // second tick: that tick, and any after it, answers FAILURE or
            // RUNNING (its SUCCESS would tick the failing first child again).
            // (Named after the tree node: `rec` may be its pre-condition
            // wrap.)
            let child = tree.node(node).children[1];
            let rec_node = format!(
                "{path}{}",
                &tree.node(child).path[tree.node(node).path.len()..]
            );
            let name = format!("{rec_node}@second.f");
            let f = self.store.ap(&name);
            for &p in &rec_tree.parts {
                self.views[p] = None;
                self.tick_exact[p] = p == rec;
            }
            let mut props = vec![name.clone()];
            props.extend((1..=n_retries).map(|k| format!("{path}@second.{k}")));
            self.note(
                tree,
                node,
                &path,
                format!(
                    "a second tick of the recovery child in one instant is not modelled: it \
                     answers FAILURE, or RUNNING with guarantee true, when {name} does not \
                     hold, and the retry count it leaves is free"
                ),
                props,
            );
            // Its state (its abstractions' constraints) moves up too.
            let rec_state = self.composition.part(rec).behavior.state;
            children_states.push(rec_state);
            self.composition.set_state(rec, TRUE);
            Behavior::new(FALSE, f, TRUE)
        };
        self.composition.set_state(main, TRUE);

        // The operator tree.
        let fail = |guard: F| Operator::Recall {
            guard,
            recall: Recall::Failure,
        };
        let main_path = self.nodes[main].path.clone();
        let rec_path = self.nodes[rec].path.clone();
        let resume = self.apply(fail(idx), vec![main]);
        self.record(
            tree,
            node,
            format!("{path}@resume"),
            Origin::Synthetic,
            resume,
        );
        let main2 = self.composition.leaf(a2);
        self.record(
            tree,
            node,
            format!("{main_path}@second"),
            Origin::Synthetic,
            main2,
        );
        self.copy_of[main2] = Some(main);
        let rec2 = self.composition.leaf(b2);
        self.record(
            tree,
            node,
            format!("{rec_path}@second"),
            Origin::Synthetic,
            rec2,
        );
        self.copy_of[rec2] = Some(rec);
        let rec2_fails = self.apply(Operator::ForceFailure, vec![rec2]);
        self.record(
            tree,
            node,
            format!("{path}@recovery-fails"),
            Origin::Synthetic,
            rec2_fails,
        );
        let limit1 = self.apply(fail(full1), vec![rec2_fails]);
        self.record(
            tree,
            node,
            format!("{path}@limit1"),
            Origin::Synthetic,
            limit1,
        );
        let retick = self.apply(Operator::Fallback, vec![main2, limit1]);
        self.record(
            tree,
            node,
            format!("{path}@retick"),
            Origin::Synthetic,
            retick,
        );
        let recover = self.apply(Operator::Sequence, vec![rec, retick]);
        self.record(
            tree,
            node,
            format!("{path}@recover"),
            Origin::Synthetic,
            recover,
        );
        let limit0 = self.apply(fail(stop), vec![recover]);
        self.record(
            tree,
            node,
            format!("{path}@limit0"),
            Origin::Synthetic,
            limit0,
        );
        let r = self.apply(Operator::Fallback, vec![resume, limit0]);
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "recovery" },
            r,
        );

        // The children's ticks: the first child on its first tick or its
        // last pass, the recovery whenever the node gets to it.
        let main_local = self.store.or2(not_idx, to_rec_ok);
        let mut defs = initial;
        defs.extend(children_states);
        // The second ticks, named: what a second tick reads is then small.
        for (prop, when) in [(main_again, to_rec_ok), (rec_again, again_rec)] {
            let ticked = self.store.and2(tick, when);
            let iff = self.store.equiv(prop, ticked);
            defs.push(self.store.globally(iff));
        }
        for name in [main_again_name, rec_again_name] {
            self.pass_props.push((path.clone(), name));
        }
        for (child, local) in [(main, main_local), (rec, to_rec)] {
            defs.extend(self.define_child(&path, r, child, local, TRUE));
        }
        // The first child's first tick is the node's own unless it resumes
        // the recovery; the recovery's first tick is whenever it is ticked.
        let main_first = self.store.and2(tick, not_idx);
        let rec_first = self.store.and2(tick, to_rec);
        self.mark_reticked(&main_tree, main_first, main_again, true);
        let rec_exact = plan.recovery.is_some();
        self.mark_reticked(&rec_tree, rec_first, rec_again, rec_exact);

        // The node's own state: after a tick that returned RUNNING and was
        // not halted, the branch that ran; otherwise reset (completion and
        // `halt()` both clear the index and the count).
        let behavior = self.composition.part(r).behavior;
        let running = behavior.running(self.store);
        let live = self.store.and([tick, running, kept]);
        let b_running = b.running(self.store);
        let a2_running = a2.running(self.store);
        let b2_running = b2.running(self.store);
        let rec2_runs = self.store.and([a2.failure, not_full1, b2_running]);
        let rec_runs = self.store.or2(b_running, rec2_runs);
        let idx_next = self.store.and2(to_rec, rec_runs);
        let main2_or_rec2 = self.store.or2(a2_running, rec2_runs);
        let counted = self.store.and2(to_rec_ok, main2_or_rec2);
        let mut transitions = vec![(idx, self.store.and2(live, idx_next))];
        for k in 1..=n_retries {
            let stays = at_least[k];
            let up = self.store.and2(counted, at_least[k - 1]);
            let mut next = self.store.or2(stays, up);
            if plan.recovery.is_none() {
                // Retries after the free second tick: any count.
                let free = self.store.ap(&format!("{path}@second.{k}"));
                let later = self.store.and([to_rec_ok, rec2_runs, free]);
                next = self.store.or2(next, later);
            }
            transitions.push((at_least[k], self.store.and2(live, next)));
        }
        let constraint = state::machine(self.store, &transitions);
        let defs = self.store.and(defs);
        let everything = self.store.and2(constraint, defs);
        self.composition.constrain(self.store, r, everything);
        let mut propositions = vec![idx_name];
        propositions.extend(count_names);
        self.exact.push(ExactNode {
            path,
            id: "RecoveryNode".to_string(),
            how: format!(
                "current child (@recovering) and retry count (@retries>=k, at most \
                 {n_retries}): the first child is ticked again in the same tick after a \
                 successful recovery, from the state its failure left; reset on completion \
                 and on halt{}",
                if plan.main == Rule::Transition || plan.recovery == Some(Rule::Transition) {
                    "; a second tick reads the state by the transitions of its first tick"
                } else {
                    ""
                }
            ),
            propositions,
            constraint,
            part: r,
            transitions,
        });
        r
    }

    pub(super) fn apply(&mut self, op: Operator, kids: Vec<PartId>) -> PartId {
        self.composition
            .apply(self.store, op, kids)
            .expect("the operators of an exact lowering fit their children")
    }
}
