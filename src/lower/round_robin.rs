//! Nav2's `RoundRobin`, exactly: the current child, the failure count and
//! whether the node is running, as state.
//!
//! The code modelled is `nav2_behavior_tree/plugins/control/round_robin_node.cpp`
//! (navigation2 09337b58): a tick starts at `current_child_idx_` and ticks
//! the children in turn, wrapping around, while `num_failed_children_` is
//! below the number of children `n`. A child's FAILURE moves the index on
//! and counts one failure; its SUCCESS moves the index on, clears the count,
//! halts the children and returns SUCCESS; its RUNNING returns RUNNING and
//! keeps both. Once `n` children failed since the count was last cleared,
//! `halt()` clears both and the node returns FAILURE. So, unlike a
//! `Sequence`, the index survives a completion (SUCCESS); only `halt()`
//! (while RUNNING: `ControlNode::haltChild`) and a FAILURE reset it. (Older
//! Nav2, e.g. 00639cf1, stays on the child that succeeded; the simulator
//! and this lowering follow 09337b58.)
//!
//! No child is ticked twice in one tick (at most `n - count` of them are),
//! so the node's ticks of its children are exact and its subtree keeps
//! exact state below it.
//!
//! The composition reads the rotated order without a copy of each rotation:
//! `Fallback(from_index, wrap_around)`, `from_index` the children in order,
//! child `j` masked as FAILURE unless `j >= idx` and within the window of
//! the count, `wrap_around` copies of the children (leaves with their
//! behaviors) masked unless `j < idx` and within the window.

use super::{ExactNode, Lowerer, Origin, kept_name, state, tick_name};
use crate::behavior::Behavior;
use crate::behavior::composition::{Operator, PartId, Recall};
use crate::ltl::{F, FALSE, TRUE};
use crate::tree::{NodeId, Tree};

/// RoundRobins with more children keep the per-instant abstraction (the
/// transitions grow with the cube of the number of children).
pub const MAX_EXACT_CHILDREN: usize = 16;

/// The state propositions of one `RoundRobin` and formulas over them.
struct Counter {
    /// `at[r]`: `current_child_idx_ == r` (`at[0]`: none of the others).
    at: Vec<F>,
    /// `at[r]`'s propositions, `r >= 1`.
    at_props: Vec<F>,
    /// `num_failed_children_ >= k`, `k = 1..n-1`.
    failed_props: Vec<F>,
    /// The node returned RUNNING at its last tick and was not halted since.
    active: F,
}

impl Counter {
    /// `num_failed_children_ >= k` (true for `k <= 0`; the count is below
    /// `n` between ticks).
    fn failed(&self, k: i64) -> F {
        if k <= 0 {
            TRUE
        } else {
            self.failed_props
                .get(k as usize - 1)
                .copied()
                .unwrap_or(FALSE)
        }
    }
}

impl Lowerer<'_> {
    /// Whether the `RoundRobin` at `node` is lowered exactly: its ticks are
    /// exact here, it has 1 to [`MAX_EXACT_CHILDREN`] children, and none of
    /// them may answer SKIPPED (which Nav2's node does not take).
    pub(super) fn round_robin_exact(&mut self, tree: &Tree, node: NodeId) -> bool {
        let n = tree.node(node);
        self.exact_here()
            && (1..=MAX_EXACT_CHILDREN).contains(&n.children.len())
            && !n.children.iter().any(|&c| self.may_skip(tree, c))
    }

    /// The exact `RoundRobin` over its lowered children `kids`.
    pub(super) fn exact_round_robin(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        kids: Vec<PartId>,
    ) -> PartId {
        let n = kids.len();
        let names: Vec<String> = (1..n)
            .map(|k| format!("{path}@at{k}"))
            .chain((1..n).map(|k| format!("{path}@failed>={k}")))
            .chain([format!("{path}@active")])
            .collect();
        let props: Vec<F> = names.iter().map(|m| self.store.ap(m)).collect();
        let at_props = props[..n - 1].to_vec();
        let none: Vec<F> = at_props.iter().map(|&a| self.store.not(a)).collect();
        let mut at = vec![self.store.and(none)];
        at.extend(&at_props);
        let c = Counter {
            at,
            at_props,
            failed_props: props[n - 1..2 * n - 2].to_vec(),
            active: props[2 * n - 2],
        };

        // The children's first views; their states move up into the node's
        // (a copy is a leaf without state, and the composition's parts above
        // the children must not read their tick definitions from `pre`).
        let views: Vec<Behavior> = kids
            .iter()
            .map(|&k| self.composition.part(k).behavior)
            .collect();
        let mut own_state: Vec<F> = views.iter().map(|b| b.state).collect();
        for &k in &kids {
            self.composition.set_state(k, TRUE);
        }
        let child_nodes = tree.node(node).children.clone();
        let kid_paths: Vec<String> = kids.iter().map(|&k| self.nodes[k].path.clone()).collect();

        // Masked: another segment's child, or past the window (position
        // `p` is past it when the count is at least `n - p`).
        let masked = |c: &Counter, j: usize, ahead: bool, store: &mut crate::ltl::Store| {
            let terms: Vec<F> = (0..n)
                .map(|r| match position(n, j, r, ahead) {
                    None => c.at[r],
                    Some(pos) => {
                        let past = c.failed(n as i64 - pos);
                        store.and2(c.at[r], past)
                    }
                })
                .collect();
            store.or(terms)
        };
        let segment = |this: &mut Self, ahead: bool| -> Vec<PartId> {
            (0..n)
                .map(|j| {
                    let child = if ahead {
                        kids[j]
                    } else {
                        let copy = this.composition.leaf(Behavior {
                            state: TRUE,
                            ..views[j]
                        });
                        let name = format!("{}@wrap", kid_paths[j]);
                        this.record(tree, child_nodes[j], name, Origin::Synthetic, copy);
                        this.copy_of[copy] = Some(kids[j]);
                        copy
                    };
                    let guard = masked(&c, j, ahead, this.store);
                    let wrapped = this
                        .composition
                        .apply(
                            this.store,
                            Operator::Recall {
                                guard,
                                recall: Recall::Failure,
                            },
                            vec![child],
                        )
                        .expect("recall takes one child");
                    let suffix = if ahead { "window" } else { "wrap-window" };
                    let name = format!("{}@{suffix}", kid_paths[j]);
                    this.record(tree, child_nodes[j], name, Origin::Synthetic, wrapped);
                    wrapped
                })
                .collect()
        };
        let fallback = |this: &mut Self, members: Vec<PartId>| {
            this.composition
                .apply(this.store, Operator::Fallback, members)
                .expect("children")
        };
        let ahead = segment(self, true);
        let (r, behind) = if n == 1 {
            (fallback(self, ahead), Vec::new())
        } else {
            let first = fallback(self, ahead);
            self.record(
                tree,
                node,
                format!("{path}@from-index"),
                Origin::Synthetic,
                first,
            );
            let behind = segment(self, false);
            let second = fallback(self, behind.clone());
            self.record(
                tree,
                node,
                format!("{path}@wrap-around"),
                Origin::Synthetic,
                second,
            );
            (fallback(self, vec![first, second]), behind)
        };
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "round robin" },
            r,
        );

        // Each child is ticked from either segment: its tick reads both.
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let mut defs = Vec::new();
        // Per child: when it is ticked from the first segment, the second,
        // and at all.
        let mut ticked_from = Vec::with_capacity(n);
        let mut ticked = Vec::with_capacity(n);
        for (j, &kid) in kids.iter().enumerate() {
            let a = crate::behavior::pre::pre(self.store, &self.composition, kid);
            let b = match behind.get(j) {
                None => FALSE,
                Some(&wrapped) => {
                    let copy = self.composition.part(wrapped).children[0];
                    crate::behavior::pre::pre(self.store, &self.composition, copy)
                }
            };
            let local = self.store.or2(a, b);
            let tick_defs = self.define_child(&path, r, kid, local, TRUE);
            // (A stateless child's tick definition is for status atoms only,
            // as `record` does.)
            if views[j].is_stateful() {
                defs.extend(tick_defs);
            }
            ticked_from.push([a, b]);
            ticked.push(local);
        }
        let runs: Vec<F> = views.iter().map(|v| v.running(self.store)).collect();

        // The transitions.
        let running = self.composition.part(r).behavior.running(self.store);
        let live = self.store.and([tick, kept, running]);
        let mut transitions = Vec::new();
        let stays_on_success = state::mutant(state::Mutant::RoundRobinStaysOnSuccess);
        for k in 1..n {
            // Child k runs (and the node is not halted), or the child
            // before it succeeded.
            let running_k = self.store.and([ticked[k], runs[k], kept]);
            let before = if stays_on_success { k } else { k - 1 };
            let succeeded = self.store.and2(ticked[before], views[before].success);
            let moved = self.store.or2(running_k, succeeded);
            let idle = if state::mutant(state::Mutant::RoundRobinKeepsStateOnHalt) {
                c.at_props[k - 1]
            } else {
                let not_active = self.store.not(c.active);
                self.store.and2(not_active, c.at_props[k - 1])
            };
            let next = state::ite(self.store, tick, moved, idle);
            transitions.push((c.at_props[k - 1], next));
        }
        // The count after a tick that returned RUNNING: the count before it
        // plus the children that failed in it (the running child's position).
        for k in 1..n as i64 {
            let mut terms = Vec::new();
            for j in 0..n {
                for (from, ahead) in ticked_from[j].into_iter().zip([true, false]) {
                    for r in 0..n {
                        let Some(pos) = position(n, j, r, ahead) else {
                            continue;
                        };
                        let enough = c.failed(k - pos);
                        terms.push(self.store.and([c.at[r], from, runs[j], enough]));
                    }
                }
            }
            let reached = self.store.or(terms);
            let next = self.store.and2(live, reached);
            transitions.push((c.failed_props[k as usize - 1], next));
        }
        transitions.push((c.active, live));
        let constraint = state::machine(self.store, &transitions);
        own_state.push(constraint);
        own_state.extend(defs);
        let everything = self.store.and(own_state);
        self.composition.constrain(self.store, r, everything);
        self.exact.push(ExactNode {
            path,
            id: "RoundRobin".to_string(),
            how: format!(
                "current child (@at1..@at{}), failure count (@failed>=k) and running \
                 (@active): each tick starts at the current child and wraps around; SUCCESS \
                 moves on and clears the count, n failures or a halt reset both",
                n - 1
            ),
            propositions: names,
            constraint,
            part: r,
            transitions,
        });
        r
    }
}

/// Where child `j` stands in the rotation that starts at child `r`, when it
/// is in the segment `ahead` (`j >= r`: position `j - r`) or the other one
/// (`j < r`: position `n - r + j`); `None` when it is in the other segment.
fn position(n: usize, j: usize, r: usize, ahead: bool) -> Option<i64> {
    match (ahead, r <= j) {
        (true, true) => Some((j - r) as i64),
        (false, false) => Some((n - r + j) as i64),
        _ => None,
    }
}
