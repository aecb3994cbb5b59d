//! BehaviorTree.CPP 4's `RetryUntilSuccessful` and `Repeat`, exactly where
//! their ticks are exact: the attempt count and the child's RUNNING status as
//! state, and the child's second tick within one tick.
//!
//! The code modelled is `src/decorators/retry_node.cpp` and
//! `src/decorators/repeat_node.cpp` (BehaviorTree.CPP 4). A tick loops while
//! `count < N` (or `N == -1`): it reads the child's status before ticking it
//! (`prev_status`), ticks it, and on the *looping* result (FAILURE for Retry,
//! SUCCESS for Repeat) counts one, resets the child and, if the loop goes on
//! and the child was IDLE, emits the wake-up and returns RUNNING. So the
//! child is ticked at most twice per tick: a second time only when it was
//! RUNNING before the tick, gave the looping result and attempts remain, and
//! that second tick starts from IDLE, so it always ends the loop. The other
//! completion (Retry's SUCCESS, Repeat's FAILURE) resets the count and is
//! returned; RUNNING is returned with the count kept; the count running out
//! returns the looping result and resets it; `halt()` resets it. `N` below 1
//! (other than -1) returns the looping result without ticking the child.
//!
//! State: `@tries>=k` (k = 1..N-1, unary: the count never reaches N while the
//! node runs) and `@child-running` (the child was RUNNING before the tick).
//! The child's second tick is its last pass ([`super::retick`]), after the
//! defined `@again` (`G(@again <-> tick & looping & attempts left & child was
//! running)`). For Retry, with `full1`/`full2` "one more / two more
//! failures exhaust the count":
//! `Fallback(C, Recall[full1 → FAILURE](Recall[!running → RUNNING](
//! Fallback(C', (false, full2, true)))))`; Repeat is the dual.

use super::recovery::MAX_EXACT_RETRIES;
use super::retick::{Place, Rule, Subtree};
use super::{ExactNode, Lowerer, Origin, kept_name, state, tick_name};
use crate::behavior::Behavior;
use crate::behavior::composition::{Operator, PartId, Recall};
use crate::ltl::{FALSE, TRUE};
use crate::tree::catalogue::Decorator;
use crate::tree::{NodeId, Tree};

/// `num_attempts` / `num_cycles`, as BehaviorTree.CPP reads it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(super) enum Count {
    /// -1: loop for ever.
    Unbounded,
    /// A literal from 1 to [`MAX_EXACT_RETRIES`] + 1.
    Bounded(usize),
    /// A literal below 1 (not -1): the node answers its looping result
    /// without ticking the child.
    Never,
    /// A blackboard entry, or a literal too large to count exactly.
    Other,
}

/// The count attribute of the Retry/Repeat at `node` (`num_attempts`,
/// `num_cycles`; BehaviorTree.CPP requires it, the reader defaults it to 1
/// like the simulator).
pub(super) fn count(tree: &Tree, node: NodeId, d: Decorator) -> Count {
    let name = match d {
        Decorator::RetryUntilSuccessful => "num_attempts",
        _ => "num_cycles",
    };
    let Some(text) = tree.node(node).attribute(name) else {
        return Count::Bounded(1);
    };
    match text.trim().parse::<i64>() {
        Ok(-1) => Count::Unbounded,
        Ok(n) if n < 1 => Count::Never,
        Ok(n) if n as u64 <= MAX_EXACT_RETRIES as u64 + 1 => Count::Bounded(n as usize),
        _ => Count::Other,
    }
}

impl Lowerer<'_> {
    /// Whether the Retry/Repeat at `node` is lowered exactly, and how its
    /// child's last pass is read: its ticks are exact, its count is -1 or a
    /// literal up to [`MAX_EXACT_RETRIES`] + 1, and its child may be ticked
    /// twice ([`Self::retick_safe`], else [`Self::transition_safe`]) and
    /// never answers SKIPPED (which keeps the count without a reset).
    pub(super) fn counted_plan(
        &mut self,
        tree: &Tree,
        node: NodeId,
        d: Decorator,
    ) -> Option<(Count, Rule)> {
        let n = tree.node(node);
        if !self.exact_here() || n.children.len() != 1 {
            return None;
        }
        let c = count(tree, node, d);
        if !matches!(c, Count::Unbounded | Count::Bounded(_)) {
            return None;
        }
        let child = n.children[0];
        if self.may_skip(tree, child) {
            return None;
        }
        // At most two ticks of the child per tick: either rule describes
        // the second exactly.
        let rule = if self.retick_safe(tree, child, Place::ChildRoot) {
            Rule::Reset
        } else if self.transition_safe(tree, child) {
            Rule::Transition
        } else {
            return None;
        };
        Some((c, rule))
    }

    /// The exact Retry/Repeat at `node` over its lowered `child`.
    pub(super) fn exact_counted(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        child: PartId,
        d: Decorator,
        (count, rule): (Count, Rule),
    ) -> PartId {
        let retry = d == Decorator::RetryUntilSuccessful;
        let bound = match count {
            Count::Bounded(n) => Some(n),
            _ => None,
        };
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let running_name = format!("{path}@child-running");
        let was_running = self.store.ap(&running_name);
        let count_names: Vec<String> = (1..bound.unwrap_or(1))
            .map(|k| format!("{path}@tries>={k}"))
            .collect();
        // at_least[k]: count >= k; at_least[0] = true.
        let mut at_least = vec![TRUE];
        for name in &count_names {
            at_least.push(self.store.ap(name));
        }
        // `full(j)`: j more looping results exhaust the count (count >= N - j).
        let unbounded = state::mutant(state::Mutant::CountIgnoresBound);
        let full = |j: usize| match bound {
            _ if unbounded => FALSE,
            None => FALSE,
            Some(n) if n <= j => TRUE,
            Some(n) => at_least[n - j],
        };
        let (full1, full2) = (full(1), full(2));
        let c = self.composition.part(child).behavior;
        let looped = if retry { c.failure } else { c.success };
        // The second tick: the child gave the looping result from RUNNING
        // with an attempt left.
        let not_full1 = self.store.not(full1);
        let counted1 = self.store.and2(looped, not_full1);
        let mut reticks_when = was_running;
        if state::mutant(state::Mutant::CountWithoutWakeUp) {
            reticks_when = TRUE;
        }
        let again_now = self.store.and2(counted1, reticks_when);
        let again_name = format!("{path}@again");
        let again = self.store.ap(&again_name);
        let sub_tree = Subtree::of(self, child);
        let mut last = self.last_pass(&sub_tree, again, &path, rule, TRUE);
        let mut c2 = self.apply_behavior(&mut last, c);
        let child_state = std::mem::replace(&mut c2.state, TRUE);
        self.substitute_subtree(&sub_tree, &mut last);
        let initial = self.initial_values(&sub_tree);
        self.composition.set_state(child, TRUE);

        // The operator tree.
        let (outer, looping_recall, end) = if retry {
            (
                Operator::Fallback,
                Recall::Failure,
                Behavior::new(FALSE, full2, TRUE),
            )
        } else {
            (
                Operator::Sequence,
                Recall::Success,
                Behavior::new(full2, FALSE, TRUE),
            )
        };
        let child_path = self.nodes[child].path.clone();
        let second = self.composition.leaf(c2);
        self.record(
            tree,
            node,
            format!("{child_path}@second"),
            Origin::Synthetic,
            second,
        );
        self.copy_of[second] = Some(child);
        let end_part = self.composition.leaf(end);
        self.record(
            tree,
            node,
            format!("{path}@count-end"),
            Origin::Synthetic,
            end_part,
        );
        let retick = self.apply(outer, vec![second, end_part]);
        self.record(
            tree,
            node,
            format!("{path}@count-retick"),
            Origin::Synthetic,
            retick,
        );
        let not_running = self.store.not(reticks_when);
        let wake = self.apply(
            Operator::Recall {
                guard: not_running,
                recall: Recall::Running,
            },
            vec![retick],
        );
        self.record(
            tree,
            node,
            format!("{path}@count-wake"),
            Origin::Synthetic,
            wake,
        );
        let limit = self.apply(
            Operator::Recall {
                guard: full1,
                recall: looping_recall,
            },
            vec![wake],
        );
        self.record(
            tree,
            node,
            format!("{path}@count-limit"),
            Origin::Synthetic,
            limit,
        );
        let r = self.apply(outer, vec![child, limit]);
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "counted" },
            r,
        );

        // The child is ticked whenever the node is (on its first tick or
        // its last pass); the second tick is named.
        let mut defs = initial;
        defs.push(child_state);
        let ticked_again = self.store.and2(tick, again_now);
        let iff = self.store.equiv(again, ticked_again);
        defs.push(self.store.globally(iff));
        self.pass_props.push((path.clone(), again_name));
        defs.extend(self.define_child(&path, r, child, TRUE, TRUE));
        self.mark_reticked(&sub_tree, tick, again, true);

        // The node's own state, after a tick that was not halted: the child
        // still RUNNING (its last pass), and the count after this tick
        // (kept on RUNNING, one or two more after looping results, reset on
        // completion); a halt or no tick resets both.
        let live = self.store.and2(tick, kept);
        let c_running = c.running(self.store);
        let c2_running = c2.running(self.store);
        let looped2 = if retry { c2.failure } else { c2.success };
        let not_again = self.store.not(reticks_when);
        let wake_or_runs = self.store.or2(not_again, c2_running);
        let inc1 = self.store.and2(counted1, wake_or_runs);
        let not_full2 = self.store.not(full2);
        let inc2 = self.store.and([again_now, looped2, not_full2]);
        let mut transitions = vec![(was_running, self.store.and2(live, c2_running))];
        for k in 1..at_least.len() {
            let below = |j: usize| if k >= j { at_least[k - j] } else { TRUE };
            let stays = self.store.and2(c_running, at_least[k]);
            let one = self.store.and2(inc1, below(1));
            let two = self.store.and2(inc2, below(2));
            let next = self.store.or([stays, one, two]);
            transitions.push((at_least[k], self.store.and2(live, next)));
        }
        let constraint = state::machine(self.store, &transitions);
        let defs = self.store.and(defs);
        let everything = self.store.and2(constraint, defs);
        self.composition.constrain(self.store, r, everything);
        let mut propositions = vec![running_name];
        propositions.extend(count_names);
        let (looping, limit_text) = if retry {
            ("failure", "attempts")
        } else {
            ("success", "cycles")
        };
        let bound_text = bound.map_or("unbounded".to_string(), |n| format!("at most {n}"));
        let rule_text = match rule {
            Rule::Reset => "",
            Rule::Transition => {
                "; the second tick reads the state by the transitions of its first tick"
            }
        };
        self.exact.push(ExactNode {
            path,
            id: tree.node(node).kind.id().to_string(),
            how: format!(
                "the child's RUNNING (@child-running) and the count of {limit_text} (@tries>=k, \
                 {bound_text}): a {looping} of a child that was RUNNING ticks it again in the \
                 same tick; one of an IDLE child returns RUNNING (wake-up); reset on \
                 completion and on halt{rule_text}"
            ),
            propositions,
            constraint,
            part: r,
            transitions,
        });
        r
    }
}
