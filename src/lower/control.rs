//! Control nodes, one function per family of the catalogue
//! ([`crate::tree::catalogue::Control`]): the reactive ones (the paper's
//! operators), the memory `Sequence`/`Fallback` family, Nav2's
//! `PipelineSequence`, `RoundRobin` and `RecoveryNode` where they are not
//! lowered exactly (`round_robin.rs`, `recovery.rs`), `IfThenElse`/
//! `WhileDoElse`, `Parallel`, `ParallelAll`, `Switch2..6` and
//! `ManualSelector`. Each cites the source file it follows
//! ([`Control::source`]).

use super::{
    Children, Lowerer, MAX_PARALLEL_SUBSETS, Made, Origin, binomial, kept_name, names_value, state,
    tick_name,
};
use crate::behavior::composition::{Operator, PartId, Recall};
use crate::ltl::F;
use crate::source::{InputError, InputErrors};
use crate::tree::catalogue::Control;
use crate::tree::{NodeId, Tree};

/// A memory node's children for [`Lowerer::exact_wake`]: as lowered, as
/// wrapped (wake-up, then memory), and their paths.
struct WakeParts<'a> {
    raw: &'a [PartId],
    wrapped: &'a [PartId],
    paths: &'a [String],
}

/// How an exact `RecoveryNode`, `RoundRobin`, memory node or Retry/Repeat was planned (decided before
/// the children are lowered, since it changes how they are).
pub(super) struct Plans {
    pub recovery: Option<super::recovery::RecoveryPlan>,
    pub round_robin: bool,
    /// A `SequenceWithMemory`/`Async*` whose wake-up is lowered exactly:
    /// its ticks are exact, and no child may answer SKIPPED.
    pub wake: bool,
    /// A `RetryUntilSuccessful`/`Repeat` lowered exactly, with its count.
    pub counted: Option<(super::retry::Count, super::retick::Rule)>,
    /// A `Parallel` lowered exactly: its ticks are exact, and no child may
    /// answer SKIPPED.
    pub parallel: bool,
}

impl Lowerer<'_> {
    /// The control node `c` at `node` over its lowered children.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn control(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        c: Control,
        kids: Children,
        plans: Plans,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let all_skip = kids.all_skip();
        // The families that take any number of children but none (the
        // reactive ones get this error from the composition; the others
        // check their own counts).
        let any_number = matches!(
            c,
            Control::Sequence
                | Control::Fallback
                | Control::SequenceWithMemory
                | Control::AsyncSequence
                | Control::AsyncFallback
                | Control::PipelineSequence
                | Control::RoundRobin
                | Control::Parallel
                | Control::ParallelAll
        );
        if any_number && kids.len() == 0 {
            return Err(self.arity(tree, node, path, "at least one child", 0));
        }
        match c {
            Control::ReactiveSequence => {
                self.combinational(tree, node, path, Operator::Sequence, kids, all_skip)
            }
            Control::ReactiveFallback => {
                self.combinational(tree, node, path, Operator::Fallback, kids, all_skip)
            }
            Control::Sequence
            | Control::Fallback
            | Control::SequenceWithMemory
            | Control::AsyncSequence
            | Control::AsyncFallback => self.memory(tree, node, path, c, kids, plans.wake, fresh),
            Control::PipelineSequence => self.pipeline(tree, node, path, kids, fresh),
            Control::RoundRobin => {
                self.round_robin(tree, node, path, kids, plans.round_robin, fresh)
            }
            Control::RecoveryNode => self.recovery(tree, node, path, kids, plans.recovery, fresh),
            Control::IfThenElse | Control::WhileDoElse => {
                self.branch(tree, node, path, c, kids, fresh)
            }
            Control::Parallel => self.parallel(tree, node, path, kids, plans.parallel, fresh),
            Control::ParallelAll => self.parallel_all(tree, node, path, kids, fresh),
            Control::Switch => self.switch(tree, node, path, kids, fresh),
            Control::ManualSelector => self.manual_selector(tree, node, path, kids, fresh),
        }
    }

    /// A node that the paper's operators describe exactly (reactive
    /// controls, combinational decorators): `op` over the children.
    pub(super) fn combinational(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        op: Operator,
        kids: Children,
        skips: bool,
    ) -> Result<Made, InputErrors> {
        let need = match op {
            Operator::Sequence | Operator::Fallback => "at least one child",
            _ => "exactly one child",
        };
        let count = kids.len();
        let part = self
            .composition
            .apply(self.store, op, kids.parts)
            .map_err(|_| self.arity(tree, node, path, need, count))?;
        self.record(tree, node, path.to_string(), Origin::Composed, part);
        Ok(Made::plain(part, skips))
    }

    /// `Sequence`, `Fallback`, `SequenceWithMemory`, `AsyncSequence`,
    /// `AsyncFallback` (`sequence_node.cpp`, `fallback_node.cpp`,
    /// `sequence_with_memory_node.cpp`): resume at the remembered child.
    /// Exact (`exact_memory`) for `Sequence`/`Fallback` where ticks are
    /// exact; elsewhere the index is a hidden choice (`child@done`).
    #[allow(clippy::too_many_arguments)]
    fn memory(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        c: Control,
        mut kids: Children,
        exact_wake: bool,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let count = kids.len();
        let all_skip = kids.all_skip();
        let seq = matches!(
            c,
            Control::Sequence | Control::SequenceWithMemory | Control::AsyncSequence
        );
        let (op, recall, word) = if seq {
            (Operator::Sequence, Recall::Success, "SUCCESS")
        } else {
            (Operator::Fallback, Recall::Failure, "FAILURE")
        };
        // The wake-up, exactly (planned with the children: `Plans::wake`).
        let raw = kids.parts.clone();
        if exact_wake {
            for j in 0..count - 1 {
                let was_running = self.store.ap(&format!("{}@was-running", kids.paths[j]));
                let op = Operator::Wake {
                    was_running,
                    on_success: seq,
                };
                let w = self
                    .composition
                    .apply(self.store, op, vec![kids.parts[j]])
                    .expect("one child");
                let at = format!("{}@wake", kids.paths[j]);
                self.record(tree, tree.node(node).children[j], at, Origin::Synthetic, w);
                kids.parts[j] = w;
            }
        }
        self.remember(
            tree,
            node,
            &mut kids,
            0..count - 1,
            "done",
            false,
            recall,
            fresh,
        );
        let wrapped = kids.parts.clone();
        let p = self
            .composition
            .apply(self.store, op, kids.parts)
            .expect("children");
        if matches!(c, Control::Sequence | Control::Fallback) && self.exact_here() {
            let done = kids.paths[..count - 1]
                .iter()
                .map(|k| format!("{k}@done"))
                .collect();
            self.exact_memory(tree, node, path.to_string(), p, &wrapped, done, seq);
            return Ok(Made::plain(p, all_skip));
        }
        if exact_wake {
            let parts = WakeParts {
                raw: &raw,
                wrapped: &wrapped,
                paths: &kids.paths,
            };
            self.exact_wake(tree, node, path.to_string(), p, c, parts);
            return Ok(Made::plain(p, false));
        }
        let memory = if c == Control::SequenceWithMemory {
            "memory of the current child, kept across failures"
        } else {
            "memory of the running child"
        };
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "memory" },
            p,
        );
        let mut how = format!(
            "{memory}: on each tick the children before a hidden index are skipped as {word} \
             (child@done)"
        );
        let mut p = p;
        // BT.CPP 4 returns RUNNING after a child that succeeded within the
        // tick when more children remain (to stay interruptible), in
        // AsyncSequence/AsyncFallback and in SequenceWithMemory (every node
        // of a real tree requires wake-up).
        if c.wakes() {
            let name = format!("{path}@wait");
            p = self.wrap(tree, node, p, &name, Recall::Running);
            fresh.push(name);
            how.push_str("; may return RUNNING between children (@wait, guarantee true)");
        }
        Ok(Made::noted(p, all_skip, how))
    }

    /// Nav2's `PipelineSequence` (`pipeline_sequence.cpp`): exact
    /// (`exact_pipeline`) where ticks are exact, else the furthest child
    /// ticked is a hidden choice (`child@pipe`).
    fn pipeline(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        mut kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let count = kids.len();
        let all_skip = kids.all_skip();
        let recall = Recall::RunningAsSuccess;
        self.remember(
            tree,
            node,
            &mut kids,
            0..count - 1,
            "pipe",
            false,
            recall,
            fresh,
        );
        let wrapped = kids.parts.clone();
        let p = self
            .composition
            .apply(self.store, Operator::Sequence, kids.parts)
            .expect("children");
        if self.exact_here() {
            let pipe = kids.paths[..count - 1]
                .iter()
                .map(|k| format!("{k}@pipe"))
                .collect();
            self.exact_pipeline(tree, node, path.to_string(), p, &wrapped, pipe);
            return Ok(Made::plain(p, all_skip));
        }
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "pipeline" },
            p,
        );
        let how = "remembers the furthest child ticked: a RUNNING child before it counts as \
                   SUCCESS (child@pipe)"
            .to_string();
        Ok(Made::noted(p, all_skip, how))
    }

    /// Nav2's `RoundRobin` (`round_robin_node.cpp`): exact where planned
    /// (`round_robin.rs`), else a fallback over hidden `child@done`.
    fn round_robin(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        mut kids: Children,
        exact: bool,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let count = kids.len();
        if exact {
            debug_assert!(!kids.any_skip(), "may_skip covers the children's SKIPPED");
            let p = self.exact_round_robin(tree, node, path.to_string(), kids.parts);
            return Ok(Made::plain(p, false));
        }
        self.remember(
            tree,
            node,
            &mut kids,
            0..count,
            "done",
            false,
            Recall::Failure,
            fresh,
        );
        let p = self
            .composition
            .apply(self.store, Operator::Fallback, kids.parts)
            .expect("children");
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "round robin" },
            p,
        );
        // Nav2 ticks at least one child on every tick (its failure count is
        // below the number of children whenever it is ticked): the child
        // that decided (its SUCCESS, RUNNING or the last FAILURE) is never
        // masked.
        let unmasked: Vec<F> = kids
            .paths
            .iter()
            .map(|k| {
                let d = self.store.ap(&format!("{k}@done"));
                self.store.not(d)
            })
            .collect();
        let one = self.store.or(unmasked);
        let always = self.store.globally(one);
        self.composition.constrain(self.store, p, always);
        let how = "hidden start index and failure count: the result is one child's SUCCESS, \
                   RUNNING or FAILURE; every other child is skipped as FAILURE (child@done, \
                   never all of them)"
            .to_string();
        Ok(Made::noted(p, false, how))
    }

    /// Nav2's `RecoveryNode` (`recovery_node.cpp`): exact where planned
    /// (`recovery.rs`), else `choose(@last, Main, ForceFailure(Recovery))`.
    fn recovery(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        kids: Children,
        plan: Option<super::recovery::RecoveryPlan>,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        if kids.len() != 2 {
            return Err(self.arity(tree, node, path, "exactly two children", kids.len()));
        }
        let n = tree.node(node);
        if let Some(plan) = plan {
            let parts = [kids.parts[0], kids.parts[1]];
            let p = self.exact_recovery(tree, node, path.to_string(), parts, plan);
            return Ok(Made::plain(p, false));
        }
        // `number_of_retries="0"`: Nav2 since jazzy (`while (... retry_count_
        // < number_of_retries_)`) returns FAILURE without ticking a child;
        // humble's loop (`retry_count_ <= number_of_retries_`) ticks the
        // first child once and never the recovery. Both are covered by
        // choosing between the first child and a FAILURE that ticks nothing.
        let never = n.attribute("number_of_retries").map(str::trim) == Some("0");
        let (name, op) = if never {
            let guard = crate::ltl::TRUE;
            let op = Operator::Recall {
                guard,
                recall: Recall::Failure,
            };
            (format!("{}@never", kids.paths[1]), op)
        } else {
            (
                format!("{}@recovery", kids.paths[1]),
                Operator::ForceFailure,
            )
        };
        let ff = self
            .composition
            .apply(self.store, op, vec![kids.parts[1]])
            .expect("one child");
        self.record(tree, n.children[1], name, Origin::Synthetic, ff);
        let last = format!("{path}@last");
        let guard = self.store.ap(&last);
        let p = self
            .composition
            .apply(
                self.store,
                Operator::Choose { guard },
                vec![kids.parts[0], ff],
            )
            .expect("two children");
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "recovery" },
            p,
        );
        fresh.push(last);
        let how = if never {
            "no retries: the first child's result (when @last), or FAILURE without ticking a \
             child"
        } else {
            "retries within a tick: the result is the last child ticked, the first (when \
             @last) or the recovery with its SUCCESS turned to FAILURE"
        };
        Ok(Made::noted(p, kids.skips[0], how.to_string()))
    }

    /// `IfThenElse` (`if_then_else_node.cpp`: the branch is remembered while
    /// it runs) and `WhileDoElse` (`while_do_else_node.cpp`: the condition
    /// every tick).
    fn branch(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        c: Control,
        mut kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let count = kids.len();
        let id = tree.node(node).kind.id();
        if count != 2 && count != 3 {
            return Err(self.arity(tree, node, path, "two or three children", count));
        }
        if kids.any_skip() {
            return Err(InputError::at(
                tree.node(node).pos.clone(),
                format!(
                    "{id} at {path}: a child may return SKIPPED, which is not modelled here \
                     (give that child a contract)"
                ),
            )
            .into());
        }
        let memory = c == Control::IfThenElse;
        if memory {
            self.remember(
                tree,
                node,
                &mut kids,
                0..1,
                "done",
                true,
                Recall::Success,
                fresh,
            );
        }
        let condition = kids.parts[0];
        let mut p = self
            .composition
            .apply(self.store, Operator::IfThenElse, kids.parts)
            .expect("two or three children");
        if memory && self.exact_here() {
            let cond = &kids.paths[0];
            let names = [format!("{cond}@done"), format!("{cond}@done.s")];
            self.exact_if_then_else(tree, node, path.to_string(), p, condition, names);
            return Ok(Made::plain(p, false));
        }
        let mut how = if memory {
            "remembers the branch taken: the condition's result may be recalled (cond@done, \
             cond@done.s) instead of ticked"
                .to_string()
        } else {
            "condition re-evaluated every tick (exact)".to_string()
        };
        let how_id = "if-then-else";
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: how_id },
            p,
        );
        if !memory && count == 2 {
            let name = format!("{path}@else");
            let s_name = format!("{name}.s");
            let success = self.store.ap(&s_name);
            p = self.wrap(tree, node, p, &name, Recall::Outcome { success });
            fresh.extend([name, s_name]);
            how =
                "without an else branch, the result on a false condition is left free".to_string();
        }
        Ok(Made::noted(p, false, how))
    }

    /// BehaviorTree.CPP's Parallel: thresholds as integer literals (negative
    /// counts from the number of children; defaults: all must succeed, one
    /// failure fails), finished children remembered; exactly
    /// ([`Self::exact_parallel`]) where `exact`, else with the remembered
    /// results and the early return left free.
    pub(super) fn parallel(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        kids: Children,
        exact: bool,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let all_skip = kids.all_skip();
        let Children {
            parts: mut kids,
            skips: kid_skips,
            paths: kid_paths,
        } = kids;
        let n = tree.node(node);
        let count = kids.len() as i64;
        let err = |msg: String| -> InputErrors { InputError::at(n.pos.clone(), msg).into() };
        let threshold = |names: &[&str], default: i64| -> Result<i64, InputErrors> {
            let t = match names.iter().find_map(|a| n.attribute(a).map(|v| (a, v))) {
                None => default,
                Some((a, v)) => v.trim().parse().map_err(|_| {
                    err(format!(
                        "Parallel at {path}: {a}=\"{v}\" is not an integer literal (a \
                         blackboard threshold is not modelled; give the node a literal)"
                    ))
                })?,
            };
            // (The default success threshold, -1, is "all of them" too;
            // `successThreshold()`/`failureThreshold()` clamp at 0.)
            Ok(if t < 0 { (count + t + 1).max(0) } else { t })
        };
        let m = threshold(&["success_count", "success_threshold", "threshold"], -1)?;
        let ft = threshold(&["failure_count", "failure_threshold"], 1)?;
        if m < 1 || m > count {
            return Err(err(format!(
                "Parallel at {path}: success threshold {m} is outside 1..={count}"
            )));
        }
        if ft > count {
            return Err(err(format!(
                "Parallel at {path}: failure threshold {ft} is more than its {count} children \
                 (BehaviorTree.CPP throws: it could never fail)"
            )));
        }
        if exact {
            let (m, ft) = (m as usize, ft as usize);
            self.exact_parallel(
                tree,
                node,
                path.to_string(),
                kids,
                &kid_paths,
                (m, ft),
                fresh,
            );
            return Ok(Made::plain(self.nodes.len() - 1, false));
        }
        let subsets = binomial(count as u64, m as u64);
        if subsets > MAX_PARALLEL_SUBSETS {
            return Err(err(format!(
                "Parallel at {path}: {count} children with threshold {m} make {subsets} \
                 subsets (limit {MAX_PARALLEL_SUBSETS})"
            )));
        }
        // A SKIPPED child is neither a success nor a failure, except that
        // with a negative success threshold BT.CPP counts it as a success.
        let counts_skip = names_value(n, &["success_count", "success_threshold", "threshold"])
            .is_none_or(|v| v.trim().starts_with('-'));
        for (j, kp) in kid_paths.iter().enumerate() {
            if kid_skips[j] {
                let name = format!("{kp}@skipped");
                let r = if counts_skip {
                    Recall::Success
                } else {
                    Recall::Running
                };
                kids[j] = self.wrap(tree, n.children[j], kids[j], &name, r);
                fresh.push(name);
            }
            let name = format!("{kp}@done");
            let s_name = format!("{name}.s");
            let success = self.store.ap(&s_name);
            kids[j] = self.wrap(
                tree,
                n.children[j],
                kids[j],
                &name,
                Recall::Outcome { success },
            );
            fresh.extend([name, s_name]);
        }
        let m = m as usize;
        let p = self
            .composition
            .apply(self.store, Operator::ParallelMOfN { m }, kids)
            .expect("1 <= m <= n");
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "parallel" },
            p,
        );
        let mut how = format!(
            "remembers finished children: each may be recalled with its result (child@done, \
             child@done.s) instead of ticked; SUCCESS at {m} successes"
        );
        let mut p = p;
        if ft < count - m as i64 + 1 {
            let name = format!("{path}@fail");
            p = self.wrap(tree, node, p, &name, Recall::Failure);
            fresh.push(name);
            how.push_str(&format!(
                "; FAILURE at {ft} failures, before success is impossible, is left free (@fail)"
            ));
        }
        if kid_skips.iter().any(|&x| x) {
            how.push_str("; a child that may be SKIPPED is recalled as such (child@skipped)");
        }
        Ok(Made::noted(p, all_skip, how))
    }

    /// BehaviorTree.CPP's `ParallelAll` (`parallel_all_node.cpp`): ticks
    /// the children that have not finished, remembers the finished ones and
    /// the failure count, and completes once every child has (a SKIPPED
    /// child counts as finished, not failed): FAILURE at `max_failures`
    /// failures (negative: counted from N + 1; default 1), else SUCCESS.
    /// `halt()` clears both. The finished children are a hidden choice
    /// (`child@done`, `child@done.s`).
    fn parallel_all(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        mut kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let count = kids.len();
        let n = tree.node(node);
        let err = |msg: String| -> InputErrors { InputError::at(n.pos.clone(), msg).into() };
        let max_failures = match n.attribute("max_failures") {
            None => 1,
            Some(v) => {
                let t: i64 = v.trim().parse().map_err(|_| {
                    err(format!(
                        "ParallelAll at {path}: max_failures=\"{v}\" is not an integer literal \
                         (a blackboard threshold is not modelled; give the node a literal)"
                    ))
                })?;
                if t < 0 {
                    (count as i64 + t + 1).max(0)
                } else {
                    t
                }
            }
        };
        if max_failures > count as i64 {
            return Err(err(format!(
                "ParallelAll at {path}: max_failures {max_failures} is more than its {count} \
                 children (BehaviorTree.CPP throws: it could never fail)"
            )));
        }
        for j in 0..count {
            if kids.skips[j] {
                // Counted as finished and not failed, and not remembered.
                let name = format!("{}@skipped", kids.paths[j]);
                kids.parts[j] =
                    self.wrap(tree, n.children[j], kids.parts[j], &name, Recall::Success);
                fresh.push(name);
            }
        }
        let unwrapped = kids.parts.clone();
        self.remember(
            tree,
            node,
            &mut kids,
            0..count,
            "done",
            true,
            Recall::Success,
            fresh,
        );
        let all_skip = kids.all_skip();
        let op = Operator::ParallelAll {
            max_failures: max_failures as usize,
        };
        let p = self
            .composition
            .apply(self.store, op, kids.parts)
            .expect("at least one child");
        if self.exact_here() && !kids.skips.iter().any(|&x| x) {
            self.exact_parallel_all(tree, node, path.to_string(), p, &unwrapped, &kids.paths);
            return Ok(Made::plain(p, false));
        }
        let origin = Origin::Abstracted {
            how: "parallel all",
        };
        self.record(tree, node, path.to_string(), origin, p);
        let mut how = format!(
            "remembers finished children: each may be recalled with its result (child@done, \
             child@done.s) instead of ticked; done when every child is, FAILURE at \
             {max_failures} failures"
        );
        if kids.skips.iter().any(|&x| x) {
            how.push_str("; a child that may be SKIPPED counts as finished (child@skipped)");
        }
        Ok(Made::noted(p, all_skip, how))
    }

    /// `Switch2`..`Switch6` (`switch_node.h`): on every tick the blackboard
    /// `variable` picks one case (the default, last, when none matches); a
    /// RUNNING child of another case is halted first, and the picked
    /// child's result is the node's (SKIPPED too). Which case matches is a
    /// fresh choice per instant (`@case1`..): the ticks are exact, so the
    /// children keep exact state.
    fn switch(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let id = tree.node(node).kind.id();
        let cases: usize = id
            .strip_prefix("Switch")
            .and_then(|k| k.parse().ok())
            .unwrap_or(0);
        if kids.len() != cases + 1 {
            let need = format!("{} children ({cases} cases and the default)", cases + 1);
            return Err(self.arity(tree, node, path, &need, kids.len()));
        }
        let skips = kids.any_skip();
        let origin = Origin::Abstracted { how: "switch" };
        let guards = format!("{path}@case");
        let p = self.cases(
            tree,
            node,
            path.to_string(),
            origin,
            &guards,
            &kids.parts,
            fresh,
        );
        let how = format!(
            "the case that matches the blackboard variable is chosen freely at each instant \
             ({path}@case1..{cases}; none: the default)"
        );
        Ok(Made::noted(p, skips, how))
    }

    /// `choose(G1, C1, choose(G2, C2, ... Cn))` over `parts`, with fresh
    /// guards `{guards}1`, `{guards}2`, ...: the outermost part recorded at
    /// `at` with `origin`, the inner ones as synthetic parts named by their
    /// guard.
    #[allow(clippy::too_many_arguments)]
    fn cases(
        &mut self,
        tree: &Tree,
        node: NodeId,
        at: String,
        origin: Origin,
        guards: &str,
        parts: &[PartId],
        fresh: &mut Vec<String>,
    ) -> PartId {
        let last = parts.len() - 1;
        if last == 0 {
            // One child: the node is that child.
            let p = self
                .composition
                .apply(self.store, Operator::Identity, vec![parts[0]])
                .expect("one child");
            self.record(tree, node, at, origin, p);
            return p;
        }
        let mut p = parts[last];
        for k in (0..last).rev() {
            let name = format!("{guards}{}", k + 1);
            let guard = self.store.ap(&name);
            p = self
                .composition
                .apply(self.store, Operator::Choose { guard }, vec![parts[k], p])
                .expect("two children");
            if k == 0 {
                self.record(tree, node, at.clone(), origin.clone(), p);
            } else {
                self.record(tree, node, name.clone(), Origin::Synthetic, p);
            }
            fresh.push(name);
        }
        p
    }

    /// `ManualSelector` (`manual_node.cpp`): a person picks, at each tick, a
    /// child to tick or a status to return. Switching to another child does
    /// not halt the running one (only `halt()` does), so its ticks are
    /// loose. The pick is a fresh choice: `@manual` (a status, any) over a
    /// choice of child (`@pick1`..).
    fn manual_selector(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        kids: Children,
        fresh: &mut Vec<String>,
    ) -> Result<Made, InputErrors> {
        let name = format!("{path}@manual");
        let names = [format!("{name}.s"), format!("{name}.f")];
        let success = self.store.ap(&names[0]);
        let failure = self.store.ap(&names[1]);
        let how = "a person picks a child to tick (@pick1..) or a status to return (@manual, \
                   guarantee true) at each tick"
            .to_string();
        if kids.len() == 0 {
            // `selectStatus()`: a status only.
            let b = crate::behavior::unconstrained(self.store, success, failure);
            let p = self.leaf(tree, node, path.to_string(), b, Origin::Unconstrained);
            fresh.extend(names);
            return Ok(Made::noted(p, false, how));
        }
        let skips = kids.any_skip();
        let at = format!("{path}@picked");
        let guards = format!("{path}@pick");
        let parts = &kids.parts;
        let picked = self.cases(tree, node, at, Origin::Synthetic, &guards, parts, fresh);
        // The node: a status picked over the picked child.
        let guard = self.store.ap(&name);
        let recall = Recall::Any { success, failure };
        let p = self
            .composition
            .apply(self.store, Operator::Recall { guard, recall }, vec![picked])
            .expect("one child");
        self.record(
            tree,
            node,
            path.to_string(),
            Origin::Abstracted { how: "manual" },
            p,
        );
        fresh.push(name);
        fresh.extend(names);
        Ok(Made::noted(p, skips, how))
    }

    /// BehaviorTree.CPP 4's `Sequence` (`seq`) or `Fallback`, exactly, over
    /// the composition `p` of `wrapped` (every child but the last wrapped in
    /// `done[i] ? SUCCESS : child`, resp. FAILURE).
    ///
    /// `current_child_idx_` is `k`, kept as `done[i] = i < k`. The code
    /// (`src/controls/sequence_node.cpp`, `fallback_node.cpp`): a tick starts
    /// at child `k`; a child's SUCCESS (FAILURE for the fallback) or SKIPPED
    /// moves on; RUNNING returns RUNNING and keeps the index; the other
    /// result, or the end of the children, resets the children and the index
    /// to 0. `halt()` sets the index to 0. So after an instant the index is
    /// the running child's when the node was ticked and returned RUNNING,
    /// and 0 otherwise, unless its parent halted it after that tick:
    /// `X done[i] <-> tick & running & kept & passed(0..=i)`.
    #[allow(clippy::too_many_arguments)]
    fn exact_memory(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        wrapped: &[PartId],
        done: Vec<String>,
        seq: bool,
    ) {
        let id = if seq { "Sequence" } else { "Fallback" };
        self.record(tree, node, path.clone(), Origin::Exact { how: "memory" }, p);
        let tick = self.store.ap(&tick_name(&path));
        let kept = if state::mutant(state::Mutant::IgnoreKept) {
            crate::ltl::TRUE
        } else {
            self.store.ap(&kept_name(&path))
        };
        let running = self.composition.part(p).behavior.running(self.store);
        let running = self.store.and2(running, kept);
        let go: Vec<F> = wrapped
            .iter()
            .map(|&c| {
                let b = self.composition.part(c).behavior;
                if seq { b.success } else { b.failure }
            })
            .collect();
        let passed = state::prefixes(self.store, &go);
        // Reset on halt (or, for the mutant, kept).
        let keeps = state::mutant(state::Mutant::SequenceKeepsIndexOnHalt);
        let transitions =
            state::index_transitions(self.store, &done, &passed, tick, running, |m| {
                if keeps { m } else { crate::ltl::FALSE }
            });
        let word = if seq { "SUCCESS" } else { "FAILURE" };
        self.exact_node(
            path,
            id,
            format!(
                "current child index: the children before it are skipped as {word} \
                 (child@done = the child completed earlier in this run of the node); reset \
                 on completion and on halt"
            ),
            done,
            p,
            transitions,
        );
    }

    /// `SequenceWithMemory`, `AsyncSequence` and `AsyncFallback`, exactly,
    /// over the composition `p` of `wrapped` (child `i` but the last:
    /// `d_i ? SUCCESS : Wake[w_i](Ci)`, FAILURE for the fallback).
    ///
    /// The index is kept as `d_i = i < k` as for `Sequence`; `w_i` (`child@
    /// was-running`) is whether child `i` was RUNNING before this tick. The
    /// code (`sequence_with_memory_node.cpp`, `sequence_node.cpp` and
    /// `fallback_node.cpp` with `asynch_`): from child `k`, a child's
    /// SUCCESS (FAILURE) moves the index on, and returns RUNNING at once
    /// (the wake-up) if that child was IDLE and more children remain;
    /// RUNNING returns RUNNING; the other result returns it, and resets the
    /// index except in `SequenceWithMemory`, which keeps it across failures
    /// and in `halt()` (`AsyncSequence`/`AsyncFallback` reset in `halt()`);
    /// completion resets it. A child is RUNNING before a tick exactly when
    /// its last tick returned RUNNING and it was not halted since, and one
    /// its parent stops ticking is halted. So, with `adv_i = d_i | Ci go`
    /// (the index moves past `i`) and `cont_i` the wrapped child's go (the
    /// tick goes on past `i`): `passed_i = cont_0 & ... & cont_(i-1) &
    /// adv_i`; `X d_i <-> (tick ? !success & passed_i : d_i)` for
    /// `SequenceWithMemory` (`!failure` for none: it has no fallback form),
    /// `X d_i <-> tick & running & kept & passed_i` for the others; and
    /// `X w_i <-> tick & kept & pre_i & Ci running`.
    fn exact_wake(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        c: Control,
        parts: WakeParts,
    ) {
        let seq = c != Control::AsyncFallback;
        let origin = Origin::Exact { how: "memory" };
        self.record(tree, node, path.clone(), origin, p);
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let b = self.composition.part(p).behavior;
        let running = b.running(self.store);
        let go = |x: crate::behavior::Behavior| if seq { x.success } else { x.failure };
        let n = parts.wrapped.len();
        let mut transitions = Vec::new();
        let mut propositions = Vec::new();
        let mut cont = crate::ltl::TRUE;
        for i in 0..n - 1 {
            let kp = &parts.paths[i];
            let done_name = format!("{kp}@done");
            let done = self.store.ap(&done_name);
            let raw = self.composition.part(parts.raw[i]).behavior;
            let adv = self.store.or2(done, go(raw));
            let passed = self.store.and2(cont, adv);
            let keeps = !state::mutant(state::Mutant::SequenceWithMemoryResetsOnFailure);
            let next = if c == Control::SequenceWithMemory && keeps {
                let not_success = self.store.not(b.success);
                let ticked = self.store.and2(not_success, passed);
                state::ite(self.store, tick, ticked, done)
            } else {
                self.store.and([tick, running, kept, passed])
            };
            transitions.push((done, next));
            propositions.push(done_name);
            let wrapped = self.composition.part(parts.wrapped[i]).behavior;
            cont = self.store.and2(cont, go(wrapped));
        }
        for i in 0..n - 1 {
            let kp = &parts.paths[i];
            let name = format!("{kp}@was-running");
            let w = self.store.ap(&name);
            let pre = crate::behavior::pre::pre(self.store, &self.composition, parts.raw[i]);
            let child_running = self.composition.part(parts.raw[i]).behavior;
            let child_running = child_running.running(self.store);
            let next = self.store.and([tick, kept, pre, child_running]);
            transitions.push((w, next));
            propositions.push(name);
        }
        let memory = if c == Control::SequenceWithMemory {
            "kept across failures and halts"
        } else {
            "reset on completion and on halt"
        };
        self.exact_node(
            path,
            tree.node(node).kind.id(),
            format!(
                "current child index (child@done), {memory}; the wake-up RUNNING after a \
                 child that was not running (child@was-running) completed"
            ),
            propositions,
            p,
            transitions,
        );
    }

    /// BehaviorTree.CPP 4's `ParallelAll`, exactly, over the composition
    /// `p` of the children `Ci` (`unwrapped`) each wrapped in `done_i ?
    /// (done_i.s ? SUCCESS : FAILURE) : Ci`.
    ///
    /// `completed_list_` is `{i | done_i}`, and a finished child's result is
    /// `done_i.s` (the failure count is the number of finished children
    /// that failed). The code (`parallel_all_node.cpp`): a tick ticks every
    /// unfinished child and adds the ones that completed; when all have,
    /// the list and count are cleared and the node completes; `halt()`
    /// clears them too. So `X done_i <-> tick & running & kept & (done_i |
    /// Cs_i | Cf_i)` and `X done_i.s <-> tick & running & kept & (done_i ?
    /// done_i.s : Cs_i)`. (No child may answer SKIPPED: that one is not
    /// remembered, and is ticked though the composition says it is not.)
    fn exact_parallel_all(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        unwrapped: &[PartId],
        kid_paths: &[String],
    ) {
        let origin = Origin::Exact {
            how: "parallel all",
        };
        self.record(tree, node, path.clone(), origin, p);
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let running = self.composition.part(p).behavior.running(self.store);
        let on = self.store.and([tick, running, kept]);
        let mut transitions = Vec::new();
        let mut propositions = Vec::new();
        for (&c, kp) in unwrapped.iter().zip(kid_paths) {
            let names = [format!("{kp}@done"), format!("{kp}@done.s")];
            let done = self.store.ap(&names[0]);
            let success = self.store.ap(&names[1]);
            let b = self.composition.part(c).behavior;
            let finished = self.store.or([done, b.success, b.failure]);
            let mut done_next = self.store.and2(on, finished);
            if state::mutant(state::Mutant::ParallelAllKeepsOnHalt) {
                let not_ticked = self.store.not(tick);
                let kept_done = self.store.and2(not_ticked, done);
                done_next = self.store.or2(done_next, kept_done);
            }
            let result = state::ite(self.store, done, success, b.success);
            let success_next = self.store.and2(on, result);
            transitions.extend([(done, done_next), (success, success_next)]);
            propositions.extend(names);
        }
        self.exact_node(
            path,
            "ParallelAll",
            "finished children and their results (child@done, child@done.s); cleared on \
                  completion and on halt"
                .to_string(),
            propositions,
            p,
            transitions,
        );
    }

    /// BehaviorTree.CPP 4's `Parallel`, exactly (`src/controls/parallel_node.cpp`).
    ///
    /// The code: a tick goes through the children in order; one not in
    /// `completed_list_` is ticked, and its SUCCESS or FAILURE adds it to
    /// the list and counts it. After every child, ticked or not, the node
    /// returns SUCCESS if `success_count_ >= M`, else FAILURE if
    /// `N - failure_count_ < M` or `failure_count_ == FT`, clearing the
    /// list and the counts and halting its running children; the children
    /// after it are not ticked. Past the last child it returns RUNNING.
    /// `halt()` clears the list and the counts.
    ///
    /// So child `i` is `Wi = done_i ? (done_i.s ? SUCCESS : FAILURE) : Vi`,
    /// `Vi = stopped_i ? RUNNING : Ci` (unticked), with `stopped_i` defined
    /// as "ticked, and a check before child `i` returned": after child `j` the
    /// successes are `Ws_k` for `k <= j` and `done_k & done_k.s` for `k >
    /// j` (likewise failures). The children after the check that returned
    /// are RUNNING, so the counts over all the `Wi` are the counts at that
    /// check, and the result is [`Operator::ParallelThresholds`] of the
    /// `Wi`. (`failure_count_ == FT` is read as written: with FT = 0 a
    /// first child that fails disables the rule.) The state:
    /// `X done_i <-> tick & running & kept & (Ws_i | Wf_i)`, `X done_i.s
    /// <-> tick & running & kept & Ws_i`; a child is kept running only
    /// while the node returns RUNNING (`resetChildren`).
    #[allow(clippy::too_many_arguments)]
    fn exact_parallel(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        mut kids: Vec<PartId>,
        kid_paths: &[String],
        (m, ft): (usize, usize),
        fresh: &mut Vec<String>,
    ) {
        let n = kids.len();
        let children = tree.node(node).children.clone();
        let early = !state::mutant(state::Mutant::ParallelTicksPastItsResult);
        let mut stopped = Vec::new();
        for i in (1..n).filter(|_| early) {
            let name = format!("{}@stopped", kid_paths[i]);
            kids[i] = self.wrap(tree, children[i], kids[i], &name, Recall::Running);
            stopped.push(self.store.ap(&name));
            fresh.push(name);
        }
        let mut dones = Vec::new();
        let mut propositions = Vec::new();
        for i in 0..n {
            let name = format!("{}@done", kid_paths[i]);
            let s_name = format!("{name}.s");
            let success = self.store.ap(&s_name);
            kids[i] = self.wrap(
                tree,
                children[i],
                kids[i],
                &name,
                Recall::Outcome { success },
            );
            dones.push((self.store.ap(&name), success));
            propositions.extend([name, s_name]);
        }
        let op = Operator::ParallelThresholds { m, failures: ft };
        let p = self
            .composition
            .apply(self.store, op, kids.clone())
            .expect("1 <= m <= n");
        let running = self.composition.part(p).behavior.running(self.store);
        for &w in &kids {
            self.custom_kept.insert(w, running);
        }
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "parallel" },
            p,
        );
        let ws: Vec<crate::behavior::Behavior> = kids
            .iter()
            .map(|&w| self.composition.part(w).behavior)
            .collect();
        // Whether the check after child `j` returns, from the counts then.
        let mut fires = Vec::new();
        for j in 0..stopped.len() {
            if self.out_of_time() {
                break;
            }
            let (mut successes, mut failures) = (Vec::new(), Vec::new());
            for (k, w) in ws.iter().enumerate() {
                if k <= j {
                    successes.push(w.success);
                    failures.push(w.failure);
                } else {
                    let (done, s) = dones[k];
                    let f = self.store.not(s);
                    successes.push(self.store.and2(done, s));
                    failures.push(self.store.and2(done, f));
                }
            }
            let won = crate::behavior::at_least(self.store, m, &successes);
            let threshold = crate::behavior::exactly(self.store, ft, &failures);
            let hopeless = crate::behavior::at_least(self.store, n - m + 1, &failures);
            fires.push(self.store.or([won, threshold, hopeless]));
        }
        // `stopped` of child i + 1: the node is ticked and a check at 0..=i
        // returned (false when it is not ticked, so that it is defined at
        // every instant by what the code does).
        let tick = self.store.ap(&tick_name(&path));
        let mut definitions = Vec::new();
        // (Fewer fires than children only past the deadline: then the
        // lowering is thrown away.)
        for (i, &stop) in stopped.iter().enumerate().take(fires.len()) {
            let fired = self.store.or(fires[..=i].to_vec());
            let before = self.store.and2(tick, fired);
            let iff = self.store.equiv(stop, before);
            definitions.push(self.store.globally(iff));
        }
        let defined = self.store.and(definitions);
        self.composition.constrain(self.store, p, defined);
        let kept = self.store.ap(&kept_name(&path));
        let on = self.store.and([tick, running, kept]);
        let mut transitions = Vec::new();
        for (w, &(done, success)) in ws.iter().zip(&dones) {
            let finished = self.store.or2(w.success, w.failure);
            let mut done_next = self.store.and2(on, finished);
            let mut success_next = self.store.and2(on, w.success);
            if state::mutant(state::Mutant::ParallelKeepsOnHalt) {
                let not_ticked = self.store.not(tick);
                let kept_done = self.store.and2(not_ticked, done);
                let kept_success = self.store.and2(not_ticked, success);
                done_next = self.store.or2(done_next, kept_done);
                success_next = self.store.or2(success_next, kept_success);
            }
            transitions.extend([(done, done_next), (success, success_next)]);
        }
        self.exact_node(
            path,
            "Parallel",
            format!(
                "finished children and their results (child@done, child@done.s), cleared on \
                 completion and on halt; the children after the one its result was decided at \
                 are not ticked (child@stopped); SUCCESS at {m} successes, FAILURE at {ft} \
                 failures or when success is out of reach"
            ),
            propositions,
            p,
            transitions,
        );
    }

    /// BehaviorTree.CPP 4's `IfThenElse`, exactly, over the composition `p`
    /// whose condition `wrapped` is `done ? (done.s ? SUCCESS : FAILURE) :
    /// condition`.
    ///
    /// `child_idx_` is 0 (condition), 1 (then) or 2 (else), kept as `done
    /// = idx > 0` and `done.s = idx == 1`. The code
    /// (`src/controls/if_then_else_node.cpp`): at index 0 the condition is
    /// ticked; its RUNNING returns RUNNING, its SUCCESS sets 1, its FAILURE
    /// 2 (or, with two children, returns FAILURE); then the branch is
    /// ticked: RUNNING returns RUNNING, anything else resets the children and
    /// the index. `halt()` sets 0. So after an instant the index is non-zero
    /// exactly when the node was ticked, returned RUNNING, was not halted
    /// after, and its (recalled) condition completed:
    /// `X done <-> tick & running & kept & (Ws | Wf)`,
    /// `X done.s <-> tick & running & kept & Ws`.
    pub(super) fn exact_if_then_else(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        wrapped: PartId,
        names: [String; 2],
    ) {
        let origin = Origin::Exact {
            how: "if-then-else",
        };
        self.record(tree, node, path.clone(), origin, p);
        let tick = self.store.ap(&tick_name(&path));
        let kept = self.store.ap(&kept_name(&path));
        let running = self.composition.part(p).behavior.running(self.store);
        let on = self.store.and([tick, running, kept]);
        let w = self.composition.part(wrapped).behavior;
        let completed = self.store.or([w.success, w.failure]);
        let mut done_next = self.store.and2(on, completed);
        let mut success_next = self.store.and2(on, w.success);
        let done = self.store.ap(&names[0]);
        let success = self.store.ap(&names[1]);
        if state::mutant(state::Mutant::IfThenElseKeepsBranchOnHalt) {
            let not_ticked = self.store.not(tick);
            let kept_done = self.store.and2(not_ticked, done);
            let kept_success = self.store.and2(not_ticked, success);
            done_next = self.store.or2(done_next, kept_done);
            success_next = self.store.or2(success_next, kept_success);
        }
        let transitions = vec![(done, done_next), (success, success_next)];
        self.exact_node(
            path,
            "IfThenElse",
            "branch taken: the condition's result is remembered while a branch runs \
                  (cond@done, cond@done.s); reset on completion and on halt"
                .to_string(),
            names.to_vec(),
            p,
            transitions,
        );
    }

    /// Nav2's `PipelineSequence`, exactly, over the composition `p` of
    /// `wrapped` (every child but the last wrapped in `pipe[i] ?
    /// RunningAsSuccess(child) : child`).
    ///
    /// `last_child_ticked_` is `k`, kept as `pipe[i] = i < k`. The code
    /// (`nav2_behavior_tree/plugins/control/pipeline_sequence.cpp`): a tick
    /// ticks the children from the first; SUCCESS moves on, and so does
    /// RUNNING before child `k`; RUNNING at `i >= k` sets `k = i` and returns
    /// RUNNING; FAILURE, or the end of the children, halts the children and
    /// sets `k = 0`. `halt()` only calls `ControlNode::halt()`: `k` survives
    /// it. So `X pipe[i] <-> (tick ? running & passed(0..=i) : pipe[i])`, and
    /// a child whose tick returned RUNNING is kept running only if the
    /// pipeline returned RUNNING too (`@kept`).
    fn exact_pipeline(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        wrapped: &[PartId],
        pipe: Vec<String>,
    ) {
        let running = self.composition.part(p).behavior.running(self.store);
        for &c in wrapped {
            self.custom_kept.insert(c, running);
        }
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "pipeline" },
            p,
        );
        let tick = self.store.ap(&tick_name(&path));
        let go: Vec<F> = wrapped
            .iter()
            .map(|&c| self.composition.part(c).behavior.success)
            .collect();
        let passed = state::prefixes(self.store, &go);
        // Kept across a halt (or, for the mutant, reset).
        let resets = state::mutant(state::Mutant::PipelineResetsOnHalt);
        let transitions =
            state::index_transitions(self.store, &pipe, &passed, tick, running, |m| {
                if resets { crate::ltl::FALSE } else { m }
            });
        self.exact_node(
            path,
            "PipelineSequence",
            "last child ticked: the children before it count their RUNNING as SUCCESS \
                  (child@pipe); reset on completion, kept across a halt"
                .to_string(),
            pipe,
            p,
            transitions,
        );
    }
}
