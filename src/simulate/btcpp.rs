//! A BehaviorTree.CPP-faithful physical simulator of the stateful nodes and
//! the soundness test of their lowering: on random trees and words, every
//! simulated physical run is a logical run of the lowered behavior, and at
//! every instant every node that was ticked returned what its lowered
//! behavior claims.
//!
//! The simulator follows BehaviorTree.CPP 4.x (`src/controls`,
//! `src/decorators`, `TreeNode::executeTick`) and Nav2's plugins
//! (`PipelineSequence`, `RoundRobin`, `RecoveryNode`, `RateController`):
//! node statuses (a child's status before its tick decides the wake-up
//! RUNNING of `SequenceWithMemory`, `Async*`, `Retry`, `Repeat`), memory
//! that survives a halt where BT.CPP keeps it (`SequenceWithMemory`,
//! `RunOnce`), halting only RUNNING children, SKIPPED from the v4
//! pre-condition attributes (`_skipIf`, `_successIf`, `_failureIf`,
//! `_while`, evaluated only on an IDLE node) and from `Precondition
//! else="SKIPPED"` and `RunOnce`. Time (timers, periods, script values) is
//! a random oracle. A Nav2 node that receives SKIPPED throws in Nav2
//! (`PipelineSequence`) or is not specified to take it: such runs are
//! dropped, as the real tree would stop.
//!
//! The simulator also produces the witness the soundness argument promises:
//! the value of every fresh proposition at every instant (the node's hidden
//! state at its last tick of that instant), so the check is exact.

use crate::behavior::Behavior;
use crate::lower::{Lowered, Options, Tick, lower};
use crate::ltl::lasso::{evaluate, evaluate_all};
use crate::ltl::{F, Lasso, Store, parse};
use crate::read::xml::parse_document;
use crate::testing::{self, Rng};
use crate::tree::catalogue::Builtin::{self, Control as Ctl, Decorator as Dec};
use crate::tree::catalogue::{Control, Decorator};
use crate::tree::{Forest, NodeId, Tree};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A node's status; `Idle` is never returned, `Skipped` never stored.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum St {
    Idle,
    Running,
    Success,
    Failure,
    Skipped,
}

impl St {
    fn completed(self) -> bool {
        matches!(self, St::Success | St::Failure)
    }
}

/// Per-node hidden state (each node type uses some fields).
#[derive(Clone, Default, PartialEq)]
struct State {
    idx: usize,
    count: usize,
    skipped: usize,
    started: bool,
    flag: bool,
    wait: usize,
    /// Parallel: the finished children and whether they succeeded.
    done: BTreeMap<usize, bool>,
    failures: usize,
    successes: usize,
    /// RunOnce: the remembered result.
    once: Option<St>,
}

struct Sim<'a> {
    tree: &'a Tree,
    /// Per leaf ID: success, failure, guarantee per word position.
    leaves: &'a BTreeMap<String, [Vec<bool>; 3]>,
    state: Vec<State>,
    status: Vec<St>,
    pos: usize,
    rng: Rng,
    /// Fresh proposition -> value at the current instant (last write wins:
    /// a node ticked twice in one instant is described by its last tick).
    witness: BTreeMap<String, bool>,
    /// Per node: what its last tick of the current instant returned.
    returned: Vec<Option<St>>,
    running_ok: bool,
    /// The real tree would throw (a Nav2 node got SKIPPED): drop the run.
    aborted: bool,
    /// A node emitted the wake-up signal in this tick of the root.
    woken: bool,
    /// Per node: whether its `tick()` ran in the current instant.
    ticked: Vec<bool>,
    /// Per node: whether it is lowered exactly (its state propositions are
    /// marked once, at the start of the instant, by `mark_state`).
    exact: Vec<bool>,
    /// Ticks of a RecoveryNode's first child after a successful recovery.
    reticks: usize,
    /// Per node: what its last `executeTick` of the current instant
    /// returned (kept when an ancestor is ticked again in the instant).
    last_returned: Vec<Option<St>>,
    /// The witness entries that `mark_state` set in this instant.
    state_marks: std::collections::BTreeSet<String>,
}

impl<'a> Sim<'a> {
    /// A tree before its first tick: every node IDLE, no state; `exact`
    /// per node, the oracle seeded with `seed`.
    fn new(
        tree: &'a Tree,
        leaves: &'a BTreeMap<String, [Vec<bool>; 3]>,
        exact: Vec<bool>,
        seed: u64,
    ) -> Self {
        let count = tree.nodes().len();
        Sim {
            tree,
            leaves,
            state: vec![State::default(); count],
            status: vec![St::Idle; count],
            pos: 0,
            rng: Rng::new(seed),
            witness: BTreeMap::new(),
            returned: vec![None; count],
            running_ok: true,
            aborted: false,
            woken: false,
            ticked: vec![false; count],
            exact,
            reticks: 0,
            last_returned: vec![None; count],
            state_marks: Default::default(),
        }
    }

    fn kids(&self, id: NodeId) -> Vec<NodeId> {
        self.tree.node(id).children.clone()
    }

    fn path(&self, id: NodeId) -> String {
        self.tree.node(id).path.clone()
    }

    fn tag(&self, id: NodeId) -> String {
        self.tree.node(id).kind.id().to_string()
    }

    fn attr(&self, id: NodeId, name: &str) -> Option<String> {
        self.tree.node(id).attribute(name).map(str::to_string)
    }

    fn int_attr(&self, id: NodeId, name: &str, default: i64) -> i64 {
        self.attr(id, name)
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(default)
    }

    fn mark(&mut self, name: String, value: bool) {
        // (A state proposition is its value at the start of the instant,
        // whatever a node's tick writes under that name: a ParallelAll's
        // `@done` of a second tick.)
        if !self.state_marks.contains(&name) {
            self.witness.insert(name, value);
        }
    }

    /// A state proposition's value at the start of the instant.
    fn mark_start(&mut self, name: String, value: bool) {
        self.state_marks.insert(name.clone());
        self.witness.insert(name, value);
    }

    /// The state propositions of an exactly lowered node: its member
    /// variables before this instant's tick.
    fn mark_state(&mut self, id: NodeId) {
        let kids = self.kids(id);
        let c = match self.tree.node(id).kind.builtin() {
            Some(Ctl(c)) => c,
            Some(Dec(Decorator::RunOnce)) => {
                let p = self.path(id);
                let once = self.state[id].once;
                self.mark_start(format!("{p}@once"), once.is_some());
                self.mark_start(format!("{p}@once.s"), once == Some(St::Success));
                return;
            }
            Some(Dec(d @ (Decorator::RetryUntilSuccessful | Decorator::Repeat))) => {
                let p = self.path(id);
                let name = if d == Decorator::Repeat {
                    "num_cycles"
                } else {
                    "num_attempts"
                };
                let max = self.int_attr(id, name, 1);
                let count = self.state[id].count;
                for k in 1..max.max(1) as usize {
                    self.mark_start(format!("{p}@tries>={k}"), count >= k);
                }
                let running = self.status[kids[0]] == St::Running;
                self.mark_start(format!("{p}@child-running"), running);
                return;
            }
            _ => panic!("no state propositions known for {}", self.tag(id)),
        };
        match c {
            // (Every node with a child index: a test may lower one in
            // another's place.)
            Control::Sequence
            | Control::Fallback
            | Control::SequenceWithMemory
            | Control::AsyncSequence
            | Control::AsyncFallback => {
                let k = self.state[id].idx;
                for (j, &c) in kids.iter().enumerate().take(kids.len().saturating_sub(1)) {
                    let p = self.path(c);
                    self.mark_start(format!("{p}@done"), j < k);
                    // (Read by the exact wake-up: a child RUNNING before
                    // the tick does not wake its parent when it completes.)
                    let was_running = self.status[c] == St::Running;
                    self.mark_start(format!("{p}@was-running"), was_running);
                }
            }
            Control::PipelineSequence => {
                let k = self.state[id].idx;
                for (j, &c) in kids.iter().enumerate().take(kids.len().saturating_sub(1)) {
                    let p = self.path(c);
                    self.mark_start(format!("{p}@pipe"), j < k);
                }
            }
            Control::RecoveryNode => {
                let p = self.path(id);
                let retries = self.int_attr(id, "number_of_retries", 1).max(0) as usize;
                let st = &self.state[id];
                let (recovering, count) = (st.idx == 1, st.count);
                self.mark_start(format!("{p}@recovering"), recovering);
                for k in 1..=retries {
                    self.mark_start(format!("{p}@retries>={k}"), count >= k);
                }
            }
            Control::RoundRobin => {
                let p = self.path(id);
                let (idx, count) = (self.state[id].idx, self.state[id].count);
                let active = self.status[id] == St::Running;
                for k in 1..kids.len() {
                    self.mark_start(format!("{p}@at{k}"), idx == k);
                    self.mark_start(format!("{p}@failed>={k}"), count >= k);
                }
                self.mark_start(format!("{p}@active"), active);
            }
            Control::IfThenElse => {
                let c = self.path(kids[0]);
                let k = self.state[id].idx;
                self.mark_start(format!("{c}@done"), k > 0);
                self.mark_start(format!("{c}@done.s"), k == 1);
            }
            Control::ParallelAll | Control::Parallel => {
                for (i, &c) in kids.iter().enumerate() {
                    let p = self.path(c);
                    let done = self.state[id].done.get(&i).copied();
                    self.mark_start(format!("{p}@done"), done.is_some());
                    self.mark_start(format!("{p}@done.s"), done == Some(true));
                }
            }
            Control::ReactiveSequence
            | Control::ReactiveFallback
            | Control::WhileDoElse
            | Control::Switch
            | Control::ManualSelector => panic!("no state propositions known for {c:?}"),
        }
    }

    /// `TreeNode::haltNode` on a RUNNING node: the node's own `halt()`.
    fn halt_node(&mut self, id: NodeId) {
        let builtin = self.tree.node(id).kind.builtin();
        let keep = std::mem::take(&mut self.state[id]);
        // What survives a halt; every other member is reset.
        match builtin {
            // BT.CPP keeps these across a halt; so does Nav2's
            // PipelineSequence, whose `halt()` only calls
            // `ControlNode::halt()` (`pipeline_sequence.cpp`).
            Some(Ctl(Control::SequenceWithMemory | Control::PipelineSequence)) => {
                self.state[id].idx = keep.idx;
            }
            Some(Dec(Decorator::RunOnce)) => self.state[id].once = keep.once,
            Some(Dec(Decorator::Precondition)) => self.state[id].started = keep.started,
            _ => {}
        }
        // `EntryUpdatedDecorator::halt()` only clears its flag: its child is
        // not halted (`updated_decorator.cpp`).
        let keeps_child = matches!(
            builtin,
            Some(Dec(
                Decorator::SkipUnlessUpdated | Decorator::WaitValueUpdate
            ))
        );
        for c in self.kids(id) {
            if !keeps_child {
                self.halt_child(c);
            }
        }
        self.status[id] = St::Idle;
    }

    /// `ControlNode::haltChild`: halt only a RUNNING child, reset its status.
    fn halt_child(&mut self, c: NodeId) {
        if self.status[c] == St::Running {
            self.halt_node(c);
        }
        self.status[c] = St::Idle;
    }

    fn reset_children(&mut self, id: NodeId) {
        for c in self.kids(id) {
            self.halt_child(c);
        }
    }

    /// A parent received SKIPPED from `c`: it continues as after SUCCESS
    /// (`as_success`) or FAILURE; the lowering's `c@skip` wrap says so.
    fn skipped(&mut self, c: NodeId, as_success: bool) {
        let p = self.path(c);
        self.mark(format!("{p}@skip"), true);
        self.mark(format!("{p}@skip.s"), as_success);
    }

    fn clear_returned(&mut self, id: NodeId) {
        for c in self.kids(id) {
            self.returned[c] = None;
            self.clear_returned(c);
        }
    }

    /// `TreeNode::executeTick`: pre-conditions, then `tick()`.
    fn execute_tick(&mut self, id: NodeId) -> St {
        self.clear_returned(id);
        let path = self.path(id);
        // This tick's hidden state replaces an earlier tick's (same instant).
        // (An exact node's own marks are its state before the instant, set
        // by `mark_state`: an exact RunOnce's `@once`.)
        for own in [
            "skip", "wait", "hold", "timeout", "else", "once", "last", "fail", "empty", "stale",
        ] {
            if !(self.exact[id] && own == "once") {
                self.mark(format!("{path}@{own}"), false);
            }
        }
        let st = match self.pre_condition(id) {
            Some(st) => {
                if st != St::Skipped {
                    self.mark(format!("{path}@skip"), true);
                    self.mark(format!("{path}@skip.s"), st == St::Success);
                }
                st
            }
            None => self.tick(id),
        };
        if st == St::Skipped {
            // Taken by the parent as it likes (it marks `@skip.s` after).
            self.mark(format!("{path}@skip"), true);
        } else {
            self.status[id] = st;
        }
        self.returned[id] = Some(st);
        self.last_returned[id] = Some(st);
        st
    }

    /// `TreeNode::checkPreConditions`, the scripts decided by the oracle.
    fn pre_condition(&mut self, id: NodeId) -> Option<St> {
        let idle = self.status[id] == St::Idle;
        for (attr, then) in [
            ("_failureIf", St::Failure),
            ("_successIf", St::Success),
            ("_skipIf", St::Skipped),
            ("_while", St::Skipped),
        ] {
            if self.attr(id, attr).is_none() {
                continue;
            }
            let value = self.rng.chance(1, 2);
            if idle {
                if attr != "_while" && value {
                    return Some(then);
                }
                if attr == "_while" && !value {
                    return Some(St::Skipped);
                }
            } else if self.status[id] == St::Running && attr == "_while" && !value {
                self.halt_node(id);
                return Some(St::Skipped);
            }
        }
        None
    }

    fn tick(&mut self, id: NodeId) -> St {
        self.ticked[id] = true;
        let kids = self.kids(id);
        let n = kids.len();
        let path = self.path(id);
        let builtin = self.tree.node(id).kind.builtin();
        match builtin {
            Some(Dec(
                d @ (Decorator::Inverter
                | Decorator::ForceSuccess
                | Decorator::ForceFailure
                | Decorator::GoalUpdater),
            )) => {
                let st = self.execute_tick(kids[0]);
                if st.completed() {
                    self.halt_child(kids[0]);
                }
                match (d, st) {
                    (_, St::Running | St::Skipped) | (Decorator::GoalUpdater, _) => st,
                    (Decorator::Inverter, St::Success) | (Decorator::ForceFailure, _) => {
                        St::Failure
                    }
                    _ => St::Success,
                }
            }
            Some(Dec(Decorator::KeepRunningUntilFailure)) => match self.execute_tick(kids[0]) {
                St::Failure => {
                    self.halt_child(kids[0]);
                    St::Failure
                }
                St::Success => {
                    self.halt_child(kids[0]);
                    St::Running
                }
                St::Skipped => {
                    // `return status()`: RUNNING, set on entry.
                    self.skipped(kids[0], true);
                    St::Running
                }
                st => st,
            },
            Some(Ctl(c @ (Control::ReactiveSequence | Control::ReactiveFallback))) => {
                let seq = c == Control::ReactiveSequence;
                let go = if seq { St::Success } else { St::Failure };
                let mut all_skipped = true;
                for (j, &c) in kids.iter().enumerate() {
                    let st = self.execute_tick(c);
                    all_skipped &= st == St::Skipped;
                    match st {
                        St::Running => {
                            for (i, &o) in kids.iter().enumerate() {
                                if i != j {
                                    self.halt_child(o);
                                }
                            }
                            return St::Running;
                        }
                        St::Skipped => {
                            self.skipped(c, seq);
                            self.halt_child(c);
                        }
                        st if st != go => {
                            self.reset_children(id);
                            return st;
                        }
                        _ => {}
                    }
                }
                self.reset_children(id);
                if all_skipped { St::Skipped } else { go }
            }
            Some(Ctl(
                c @ (Control::Sequence
                | Control::SequenceWithMemory
                | Control::AsyncSequence
                | Control::Fallback
                | Control::AsyncFallback),
            )) => self.memory(id, c, &path, &kids),
            Some(Ctl(Control::PipelineSequence)) => {
                let last = self.state[id].idx;
                for (j, &c) in kids.iter().enumerate().take(n - 1) {
                    let p = self.path(c);
                    if !self.exact[id] {
                        self.mark(format!("{p}@pipe"), j < last);
                    }
                }
                for (j, &c) in kids.iter().enumerate() {
                    match self.execute_tick(c) {
                        St::Failure => {
                            self.reset_children(id);
                            self.state[id].idx = 0;
                            return St::Failure;
                        }
                        St::Running if j >= self.state[id].idx => {
                            self.state[id].idx = j;
                            return St::Running;
                        }
                        St::Skipped => {
                            self.aborted = true;
                            return St::Failure;
                        }
                        _ => {}
                    }
                }
                self.reset_children(id);
                self.state[id].idx = 0;
                St::Success
            }
            Some(Ctl(Control::RoundRobin)) => {
                let mut last = None;
                let mut result = St::Failure;
                while self.state[id].count < n {
                    let j = self.state[id].idx;
                    let st = self.execute_tick(kids[j]);
                    if st != St::Running {
                        self.state[id].idx = (j + 1) % n;
                    }
                    match st {
                        St::Success | St::Running => {
                            if st == St::Success {
                                self.state[id].count = 0;
                                self.reset_children(id);
                            }
                            (last, result) = (Some(j), st);
                            break;
                        }
                        St::Failure => {
                            self.state[id].count += 1;
                            // The last child ticked decides a FAILURE.
                            last = Some(j);
                        }
                        _ => {
                            self.aborted = true;
                            break;
                        }
                    }
                }
                if result == St::Failure {
                    self.halt_node(id);
                }
                if !self.exact[id] {
                    for (j, &c) in kids.iter().enumerate() {
                        let p = self.path(c);
                        self.mark(format!("{p}@done"), last != Some(j));
                    }
                }
                result
            }
            Some(Ctl(Control::RecoveryNode)) => self.recovery(id, &path, &kids),
            Some(Ctl(Control::IfThenElse)) => {
                let c = self.path(kids[0]);
                let k = self.state[id].idx;
                self.mark(format!("{c}@done"), k > 0);
                self.mark(format!("{c}@done.s"), k == 1);
                if k == 0 {
                    match self.execute_tick(kids[0]) {
                        St::Running => return St::Running,
                        St::Success => self.state[id].idx = 1,
                        St::Failure if n == 3 => self.state[id].idx = 2,
                        St::Failure => return St::Failure,
                        _ => {
                            self.aborted = true;
                            return St::Failure;
                        }
                    }
                }
                let st = self.execute_tick(kids[self.state[id].idx]);
                if st == St::Running {
                    return St::Running;
                }
                self.reset_children(id);
                self.state[id].idx = 0;
                st
            }
            Some(Ctl(Control::WhileDoElse)) => {
                let st = match self.execute_tick(kids[0]) {
                    St::Running => return St::Running,
                    St::Success => {
                        if n == 3 {
                            self.halt_child(kids[2]);
                        }
                        self.execute_tick(kids[1])
                    }
                    St::Failure if n == 3 => {
                        self.halt_child(kids[1]);
                        self.execute_tick(kids[2])
                    }
                    St::Failure => St::Failure,
                    _ => {
                        self.aborted = true;
                        return St::Failure;
                    }
                };
                if st != St::Running {
                    self.reset_children(id);
                }
                st
            }
            Some(Ctl(Control::Parallel)) => self.parallel(id, &path, &kids),
            Some(Ctl(Control::ParallelAll)) => self.parallel_all(id, &kids),
            Some(Ctl(Control::Switch)) => self.switch(id, &path, &kids),
            Some(Ctl(Control::ManualSelector)) => panic!("ManualSelector is not simulated"),
            Some(Dec(d @ (Decorator::RetryUntilSuccessful | Decorator::Repeat))) => {
                self.counted(id, d == Decorator::RetryUntilSuccessful, &path, kids[0])
            }
            Some(Dec(Decorator::Timeout)) => {
                // The timer fires between ticks, only on a RUNNING child.
                if self.state[id].started
                    && self.status[kids[0]] == St::Running
                    && self.rng.chance(1, 3)
                {
                    self.halt_child(kids[0]);
                    self.state[id].flag = true;
                }
                self.state[id].started = true;
                if self.state[id].flag {
                    self.state[id].started = false;
                    self.state[id].flag = false;
                    self.mark(format!("{path}@timeout"), true);
                    return St::Failure;
                }
                let st = self.execute_tick(kids[0]);
                if st.completed() {
                    self.state[id].started = false;
                    self.halt_child(kids[0]);
                }
                st
            }
            Some(Dec(Decorator::Delay)) => {
                if !self.state[id].started {
                    self.state[id].started = true;
                    self.state[id].wait = self.rng.below(3);
                } else if self.state[id].wait > 0 && self.rng.chance(1, 2) {
                    self.state[id].wait -= 1;
                }
                if self.state[id].wait > 0 {
                    self.mark(format!("{path}@wait"), true);
                    return St::Running;
                }
                let st = self.execute_tick(kids[0]);
                if st.completed() {
                    self.state[id].started = false;
                    self.halt_child(kids[0]);
                }
                st
            }
            Some(Dec(Decorator::RunOnce)) => {
                let skip = self.attr(id, "then_skip").as_deref() != Some("false");
                if let Some(st) = self.state[id].once {
                    self.mark(format!("{path}@once"), true);
                    self.mark(format!("{path}@once.s"), st == St::Success);
                    return if skip { St::Skipped } else { st };
                }
                let st = self.execute_tick(kids[0]);
                if st.completed() {
                    self.state[id].once = Some(st);
                    self.halt_child(kids[0]);
                }
                st
            }
            Some(Dec(Decorator::Precondition)) => {
                // BT.CPP 4.6+ (`script_precondition.h`): the script is
                // evaluated only until the child starts running; a running
                // child is ticked until it completes (`_children_running`,
                // which `halt()` does not clear).
                let tick_children = self.state[id].started || {
                    let go = self.rng.chance(2, 3);
                    self.state[id].started = go;
                    go
                };
                if tick_children {
                    let st = self.execute_tick(kids[0]);
                    if st.completed() {
                        self.halt_child(kids[0]);
                        self.state[id].started = false;
                    }
                    return st;
                }
                let mark = format!("{path}@else");
                self.mark(mark.clone(), true);
                match self.attr(id, "else").as_deref() {
                    Some("SUCCESS") => St::Success,
                    Some("RUNNING") => St::Running,
                    Some("SKIPPED") => St::Skipped,
                    _ => St::Failure,
                }
            }
            Some(Dec(Decorator::RateController)) => {
                // Nav2: the child is ticked the first time, while it runs,
                // and when the period (the oracle) has elapsed; otherwise
                // `return status()`, which is RUNNING.
                if self.status[id] == St::Idle {
                    self.state[id].flag = true;
                }
                let first = std::mem::take(&mut self.state[id].flag);
                if first || self.status[kids[0]] == St::Running || self.rng.chance(1, 2) {
                    match self.execute_tick(kids[0]) {
                        St::Running => St::Running,
                        St::Success => {
                            self.status[kids[0]] = St::Idle;
                            St::Success
                        }
                        St::Skipped => {
                            self.skipped(kids[0], false);
                            St::Failure
                        }
                        _ => {
                            self.status[kids[0]] = St::Idle;
                            St::Failure
                        }
                    }
                } else {
                    self.mark(format!("{path}@hold"), true);
                    St::Running
                }
            }
            Some(Dec(Decorator::Loop)) => self.loop_node(id, &path, kids[0]),
            Some(Dec(d @ (Decorator::SkipUnlessUpdated | Decorator::WaitValueUpdate))) => {
                self.entry_updated(id, d, &path, kids[0])
            }
            Some(Dec(
                d @ (Decorator::ConsumeQueue
                | Decorator::BlackboardCheck
                | Decorator::DistanceController
                | Decorator::SpeedController
                | Decorator::GoalUpdatedController
                | Decorator::SingleTrigger
                | Decorator::PathLongerOnApproach),
            )) => panic!("{d:?} is not simulated"),
            Some(Builtin::Leaf(_)) | None => {
                let leaf = self.tag(id);
                let [s, f, g] = &self.leaves[&leaf];
                if s[self.pos] {
                    St::Success
                } else if f[self.pos] {
                    St::Failure
                } else {
                    self.running_ok &= g[self.pos];
                    St::Running
                }
            }
        }
    }

    /// `Sequence`, `SequenceWithMemory`, `AsyncSequence`, `Fallback`,
    /// `AsyncFallback`.
    fn memory(&mut self, id: NodeId, c: Control, path: &str, kids: &[NodeId]) -> St {
        let n = kids.len();
        let seq = matches!(
            c,
            Control::Sequence | Control::SequenceWithMemory | Control::AsyncSequence
        );
        let (go, stop) = if seq {
            (St::Success, St::Failure)
        } else {
            (St::Failure, St::Success)
        };
        let with_memory = c == Control::SequenceWithMemory;
        // Every tree node requires wake-up in a real tree (Tree::initialize).
        let wakes = c.wakes();
        if self.status[id] == St::Idle {
            self.state[id].skipped = 0;
        }
        let k = self.state[id].idx;
        for (j, &c) in kids.iter().enumerate().take(n - 1) {
            let p = self.path(c);
            if !self.exact[id] {
                self.mark(format!("{p}@done"), j < k);
            }
        }
        while self.state[id].idx < n {
            let j = self.state[id].idx;
            let prev = self.status[kids[j]];
            let st = self.execute_tick(kids[j]);
            match st {
                St::Running => return St::Running,
                St::Skipped => {
                    self.skipped(kids[j], seq);
                    self.state[id].idx += 1;
                    self.state[id].skipped += 1;
                }
                st if st == stop => {
                    if with_memory {
                        for &c in &kids[j..] {
                            self.halt_child(c);
                        }
                    } else {
                        self.reset_children(id);
                        self.state[id].idx = 0;
                    }
                    return st;
                }
                _ => {
                    self.state[id].idx += 1;
                    if wakes && prev == St::Idle && self.state[id].idx < n {
                        self.woken = true;
                        self.mark(format!("{path}@wait"), true);
                        return St::Running;
                    }
                }
            }
        }
        let all_skipped = self.state[id].skipped == n;
        self.reset_children(id);
        self.state[id].idx = 0;
        self.state[id].skipped = 0;
        if all_skipped { St::Skipped } else { go }
    }

    /// Nav2's `RecoveryNode`.
    fn recovery(&mut self, id: NodeId, path: &str, kids: &[NodeId]) -> St {
        let retries = self.int_attr(id, "number_of_retries", 1).max(0) as usize;
        let mut last_first = self.state[id].idx == 0;
        let mut result = St::Failure;
        // Ticks of the recovery child, and whether the first child was
        // ticked after a successful recovery (its second tick, or its
        // only one when resuming the recovery).
        let mut recovery_ticks = 0;
        let mut main_again = false;
        // The marks of each child's first tick (the lowering's first view
        // reads them under their own names; a second tick's go to copies).
        let mut first_marks: [Option<BTreeMap<String, bool>>; 2] = [None, None];
        while self.state[id].idx < 2 && self.state[id].count <= retries {
            let j = self.state[id].idx;
            last_first = j == 0;
            recovery_ticks += usize::from(j == 1);
            let first = if j == 0 {
                !main_again
            } else {
                recovery_ticks == 1
            };
            if !first {
                // The last pass is described by what it marks alone: a
                // node it does not tick must not keep an earlier pass's
                // marks (its defined propositions are false then).
                for k in self.marks_under(kids[j]).into_keys() {
                    self.witness.remove(&k);
                }
            }
            let st = self.execute_tick(kids[j]);
            if first {
                first_marks[j] = Some(self.marks_under(kids[j]));
            }
            match (j, st) {
                (0, St::Skipped) => {
                    self.halt_node(id);
                    result = St::Skipped;
                    break;
                }
                (0, St::Success) => {
                    self.halt_node(id);
                    result = St::Success;
                    break;
                }
                (_, St::Running) => {
                    result = St::Running;
                    break;
                }
                (0, _) if self.state[id].count < retries => {
                    self.halt_child(kids[0]);
                    self.state[id].idx = 1;
                }
                (0, _) => {
                    self.halt_node(id);
                    break;
                }
                (_, St::Skipped) => {
                    self.skipped(kids[1], true);
                    self.state[id].idx = 0;
                    self.halt_child(kids[1]);
                    break;
                }
                (_, St::Success) => {
                    self.halt_child(kids[1]);
                    self.state[id].count += 1;
                    self.state[id].idx = 0;
                    main_again |= self.state[id].count <= retries;
                    self.reticks += usize::from(self.state[id].count <= retries);
                }
                _ => {
                    self.halt_node(id);
                    break;
                }
            }
        }
        self.mark(format!("{path}@last"), last_first);
        if self.exact[id] {
            let rec_again = recovery_ticks > 1;
            self.mark(format!("{path}@main-again"), main_again);
            self.mark(format!("{path}@recovery-again"), rec_again);
            let lasts: Vec<BTreeMap<String, bool>> = [(0, main_again), (1, rec_again)]
                .into_iter()
                .filter(|&(_, again)| again)
                .map(|(j, _)| self.marks_under(kids[j]))
                .collect();
            // The first tick's marks, exactly: what only a later tick marked
            // goes too (the first view reads the first tick).
            for (j, marks) in first_marks.into_iter().enumerate() {
                let Some(marks) = marks else { continue };
                for k in self.marks_under(kids[j]).into_keys() {
                    self.witness.remove(&k);
                }
                self.witness.extend(marks);
            }
            for last in lasts {
                self.witness.extend(
                    last.into_iter()
                        .map(|(k, v)| (format!("{k}@pass2:{path}"), v)),
                );
            }
        }
        // An exact lowering whose recovery child's second tick is free:
        // what that tick (and any after it) led to.
        if recovery_ticks > 1 {
            let rec = self.path(kids[1]);
            self.mark(format!("{rec}@second.f"), result == St::Failure);
            let count = self.state[id].count;
            for k in 1..=retries {
                self.mark(format!("{path}@second.{k}"), count >= k);
            }
        }
        result
    }

    /// `RetryNode::tick`, `RepeatNode::tick` (`retry_node.cpp`,
    /// `repeat_node.cpp`): loop while the count allows; the looping result
    /// (FAILURE, resp. SUCCESS) counts and resets the child, and returns
    /// RUNNING with the wake-up if the child was IDLE before its tick.
    fn counted(&mut self, id: NodeId, retry: bool, path: &str, child: NodeId) -> St {
        let (name, goal) = if retry {
            ("num_attempts", St::Failure)
        } else {
            ("num_cycles", St::Success)
        };
        let max = self.int_attr(id, name, 1);
        let more = |count: usize| max == -1 || (count as i64) < max;
        let mut do_loop = more(self.state[id].count);
        let mut ticks = 0;
        let mut first_marks = BTreeMap::new();
        let result = loop {
            if !do_loop {
                self.state[id].count = 0;
                break goal;
            }
            let prev = self.status[child];
            ticks += 1;
            if ticks > 1 {
                // The last pass is described by what it marks alone.
                for k in self.marks_under(child).into_keys() {
                    self.witness.remove(&k);
                }
            }
            let st = self.execute_tick(child);
            if ticks == 1 {
                first_marks = self.marks_under(child);
            }
            match st {
                St::Running => break St::Running,
                St::Skipped => {
                    self.halt_child(child);
                    break St::Skipped;
                }
                st if st == goal => {
                    self.state[id].count += 1;
                    do_loop = more(self.state[id].count);
                    self.halt_child(child);
                    // BT.CPP returns RUNNING to stay interruptible.
                    if prev == St::Idle && do_loop {
                        self.woken = true;
                        self.mark(format!("{path}@wait"), true);
                        break St::Running;
                    }
                }
                st => {
                    self.state[id].count = 0;
                    self.halt_child(child);
                    break st;
                }
            }
        };
        // A second tick starts from IDLE, so it ends the loop.
        assert!(ticks <= 2, "{path} ticked its child {ticks} times");
        if self.exact[id] {
            let again = ticks == 2;
            self.mark(format!("{path}@again"), again);
            if again {
                // The first view reads the first tick's marks; the last
                // pass's go to copies.
                let last = self.marks_under(child);
                for k in last.keys() {
                    self.witness.remove(k);
                }
                self.witness.extend(first_marks);
                self.witness.extend(
                    last.into_iter()
                        .map(|(k, v)| (format!("{k}@pass2:{path}"), v)),
                );
                self.reticks += 1;
            }
        }
        result
    }

    /// The witness entries of the subtree at `id` (its path, then `/` or `@`)
    /// that a tick marked: not the state propositions, marked once at the
    /// start of the instant by `mark_state` (a second tick of a child reads
    /// them as they were, through the lowering's last pass).
    fn marks_under(&self, id: NodeId) -> BTreeMap<String, bool> {
        let p = self.path(id);
        self.witness
            .iter()
            .filter(|(k, _)| !self.state_marks.contains(*k))
            .filter(|(k, _)| {
                k.strip_prefix(p.as_str())
                    .is_some_and(|rest| rest.starts_with('/') || rest.starts_with('@'))
            })
            .map(|(k, v)| (k.clone(), *v))
            .collect()
    }

    /// `ParallelAllNode::tick` (`parallel_all_node.cpp`).
    fn parallel_all(&mut self, id: NodeId, kids: &[NodeId]) -> St {
        let n = kids.len() as i64;
        let t = self.int_attr(id, "max_failures", 1);
        let k = if t < 0 { (n + t + 1).max(0) } else { t } as usize;
        let mut skipped = 0;
        for (i, &c) in kids.iter().enumerate() {
            let p = self.path(c);
            if let Some(&s) = self.state[id].done.get(&i) {
                self.mark(format!("{p}@done"), true);
                self.mark(format!("{p}@done.s"), s);
                continue;
            }
            self.mark(format!("{p}@done"), false);
            self.mark(format!("{p}@skipped"), false);
            match self.execute_tick(c) {
                St::Skipped => {
                    skipped += 1;
                    self.mark(format!("{p}@skipped"), true);
                }
                St::Success => {
                    self.state[id].done.insert(i, true);
                }
                St::Failure => {
                    self.state[id].done.insert(i, false);
                    self.state[id].failures += 1;
                }
                _ => {}
            }
        }
        if skipped == kids.len() {
            return St::Skipped;
        }
        if skipped + self.state[id].done.len() >= kids.len() {
            self.reset_children(id);
            let st = if self.state[id].failures >= k {
                St::Failure
            } else {
                St::Success
            };
            self.state[id].done.clear();
            self.state[id].failures = 0;
            return st;
        }
        St::Running
    }

    /// `SwitchNode::tick` (`switch_node.h`), the matching case from the
    /// oracle.
    fn switch(&mut self, id: NodeId, path: &str, kids: &[NodeId]) -> St {
        let n = kids.len();
        let picked = self.rng.below(n);
        for k in 0..n - 1 {
            self.mark(format!("{path}@case{}", k + 1), k == picked);
        }
        // The running child of another case is halted first.
        for (j, &c) in kids.iter().enumerate() {
            if j != picked && self.status[c] == St::Running {
                self.halt_child(c);
            }
        }
        match self.execute_tick(kids[picked]) {
            St::Skipped => St::Skipped,
            St::Running => St::Running,
            st => {
                self.reset_children(id);
                st
            }
        }
    }

    /// `LoopNode::tick` (`loop_node.h`), the queue's emptiness from the
    /// oracle.
    fn loop_node(&mut self, id: NodeId, path: &str, child: NodeId) -> St {
        let child_running = self.status[id] != St::Idle && self.status[child] == St::Running;
        let empty = !child_running && self.rng.chance(1, 3);
        self.mark(format!("{path}@empty"), empty);
        if empty {
            return match self.attr(id, "if_empty").as_deref() {
                Some("FAILURE") => St::Failure,
                Some("SKIPPED") => St::Skipped,
                _ => St::Success,
            };
        }
        let st = self.execute_tick(child);
        if st.completed() {
            self.halt_child(child);
        }
        match st {
            St::Failure => St::Failure,
            St::Skipped => {
                // Taken as the loop's continue: RUNNING.
                self.skipped(child, true);
                St::Running
            }
            _ => St::Running,
        }
    }

    /// `EntryUpdatedDecorator::tick` (`updated_decorator.cpp`), whether
    /// the entry was updated from the oracle.
    fn entry_updated(&mut self, id: NodeId, d: Decorator, path: &str, child: NodeId) -> St {
        let go = self.state[id].flag || self.rng.chance(1, 2);
        self.mark(format!("{path}@stale"), !go);
        if !go {
            return if d == Decorator::SkipUnlessUpdated {
                St::Skipped
            } else {
                St::Running
            };
        }
        let st = self.execute_tick(child);
        self.state[id].flag = st == St::Running;
        st
    }

    /// `ParallelNode::tick`.
    fn parallel(&mut self, id: NodeId, path: &str, kids: &[NodeId]) -> St {
        let n = kids.len() as i64;
        let norm = |t: i64| if t < 0 { (n + t + 1).max(0) } else { t } as usize;
        let raw_success = self.int_attr(id, "success_count", -1);
        let m = norm(raw_success);
        let ft = norm(self.int_attr(id, "failure_count", 1));
        let mut skipped = 0;
        let mut result = None;
        for (i, &c) in kids.iter().enumerate() {
            let p = self.path(c);
            // (Read by the exact lowering: reached, so not stopped.)
            self.mark(format!("{p}@stopped"), false);
            if let Some(&s) = self.state[id].done.get(&i) {
                self.mark(format!("{p}@done"), true);
                self.mark(format!("{p}@done.s"), s);
            } else {
                self.mark(format!("{p}@done"), false);
                self.mark(format!("{p}@skipped"), false);
                match self.execute_tick(c) {
                    St::Skipped => {
                        skipped += 1;
                        self.mark(format!("{p}@skipped"), true);
                    }
                    St::Success => {
                        self.state[id].done.insert(i, true);
                        self.state[id].successes += 1;
                    }
                    St::Failure => {
                        self.state[id].done.insert(i, false);
                        self.state[id].failures += 1;
                    }
                    _ => {}
                }
            }
            let (s, f) = (self.state[id].successes, self.state[id].failures);
            if s >= m || (raw_success < 0 && s + skipped >= m) {
                result = Some((i, St::Success));
                break;
            }
            if (n as usize - f) < m || f == ft {
                if (n as usize - f) >= m {
                    self.mark(format!("{path}@fail"), true);
                }
                result = Some((i, St::Failure));
                break;
            }
        }
        match result {
            Some((i, st)) => {
                // Children not reached: recalled with the winning result
                // (in the exact lowering: stopped).
                for &c in &kids[i + 1..] {
                    let p = self.path(c);
                    self.mark(format!("{p}@stopped"), true);
                    self.mark(format!("{p}@done"), true);
                    self.mark(format!("{p}@done.s"), st == St::Success);
                }
                self.state[id].done.clear();
                self.state[id].successes = 0;
                self.state[id].failures = 0;
                self.reset_children(id);
                st
            }
            None if skipped == kids.len() => St::Skipped,
            None => St::Running,
        }
    }
}

const CONTROLS: &[&str] = &[
    "ParallelAll",
    "Sequence",
    "SequenceWithMemory",
    "AsyncSequence",
    "Fallback",
    "AsyncFallback",
    "PipelineSequence",
    "RoundRobin",
    "ReactiveSequence",
    "ReactiveFallback",
    "Parallel",
];
const DECORATORS: &[&str] = &[
    "Inverter",
    "ForceSuccess",
    "ForceFailure",
    "KeepRunningUntilFailure",
    "GoalUpdater",
    "RetryUntilSuccessful",
    "Repeat",
    "Timeout",
    "Delay",
    "RunOnce",
    "Precondition",
    "RateController",
    "LoopInt",
    "SkipUnlessUpdated",
    "WaitValueUpdate",
];

/// Attributes of a random node: its parameters, and now and then a v4
/// pre-condition.
fn attributes(rng: &mut Rng, tag: &str, children: usize) -> String {
    let mut a = String::new();
    let mut push = |k: &str, v: String| a.push_str(&format!(" {k}=\"{v}\""));
    match tag {
        "RetryUntilSuccessful" => push("num_attempts", ["1", "2", "3", "-1"][rng.below(4)].into()),
        "Repeat" => push("num_cycles", ["1", "2", "3", "-1"][rng.below(4)].into()),
        "Timeout" => push("msec", "100".into()),
        "Delay" => push("delay_msec", "100".into()),
        "RunOnce" if rng.chance(1, 2) => push("then_skip", "false".into()),
        "Precondition" => {
            push("if", "x".into());
            let e = ["FAILURE", "SUCCESS", "RUNNING", "SKIPPED"][rng.below(4)];
            push("else", e.into());
        }
        "RecoveryNode" => push("number_of_retries", (rng.below(3)).to_string()),
        "RateController" => push("hz", "1.0".into()),
        "LoopInt" => {
            push("queue", "1;2".into());
            if rng.chance(2, 3) {
                let e = ["SUCCESS", "FAILURE", "SKIPPED"][rng.below(3)];
                push("if_empty", e.into());
            }
        }
        "SkipUnlessUpdated" | "WaitValueUpdate" => push("entry", "{x}".into()),
        "Switch2" | "Switch3" => push("variable", "{x}".into()),
        "ParallelAll" => {
            let f = if rng.chance(1, 4) {
                -1
            } else {
                rng.below(children + 1) as i64
            };
            push("max_failures", f.to_string());
        }
        "Parallel" => {
            let s = if rng.chance(1, 3) {
                -1
            } else {
                1 + rng.below(children) as i64
            };
            let f = if rng.chance(1, 4) {
                -1
            } else {
                1 + rng.below(children) as i64
            };
            push("success_count", s.to_string());
            push("failure_count", f.to_string());
        }
        _ => {}
    }
    if rng.chance(1, 10) {
        let p = ["_skipIf", "_successIf", "_failureIf", "_while"][rng.below(4)];
        push(p, "x".into());
    }
    a
}

fn random_xml(rng: &mut Rng, depth: usize, out: &mut String) {
    if depth == 0 || rng.chance(1, 3) {
        let leaf = ["A", "B", "C"][rng.below(3)];
        let attrs = attributes(rng, leaf, 0);
        out.push_str(&format!("<{leaf}{attrs}/>"));
        return;
    }
    let (tag, children) = if rng.chance(1, 3) {
        (DECORATORS[rng.below(DECORATORS.len())], 1)
    } else if rng.chance(1, 5) {
        match rng.below(5) {
            0 => ("RecoveryNode", 2),
            1 => ("IfThenElse", 2 + rng.below(2)),
            2 => ("WhileDoElse", 2 + rng.below(2)),
            3 => ("Switch2", 3),
            _ => ("Switch3", 4),
        }
    } else {
        (CONTROLS[rng.below(CONTROLS.len())], 2 + rng.below(2))
    };
    let attrs = attributes(rng, tag, children);
    out.push_str(&format!("<{tag}{attrs}>"));
    for _ in 0..children {
        random_xml(rng, depth - 1, out);
    }
    out.push_str(&format!("</{tag}>"));
}

/// The nodes that ticks are exact under (their children's tick
/// propositions are physical ticks), with their numbers of children.
const EXACT_TAGS: &[(&str, usize)] = &[
    ("Sequence", 2),
    ("Fallback", 2),
    ("Sequence", 3),
    ("Fallback", 3),
    ("ReactiveSequence", 2),
    ("ReactiveFallback", 2),
    ("PipelineSequence", 2),
    ("RoundRobin", 2),
    ("RoundRobin", 3),
    ("Inverter", 1),
    ("KeepRunningUntilFailure", 1),
    ("RateController", 1),
    ("Timeout", 1),
    ("Precondition", 1),
];

/// More nodes that ticks are exact under, read from the catalogue later:
/// kept apart so that the mutant tests keep the draws they were tuned on.
const MORE_EXACT_TAGS: &[(&str, usize)] = &[
    ("Switch2", 3),
    ("ParallelAll", 2),
    ("LoopInt", 1),
    ("IfThenElse", 2),
    ("IfThenElse", 3),
    ("RunOnce", 1),
    ("SequenceWithMemory", 2),
    ("SequenceWithMemory", 3),
    ("AsyncSequence", 2),
    ("AsyncFallback", 2),
];

/// A random tree of [`EXACT_TAGS`], so that exactly lowered nodes are
/// halted and resumed often.
fn random_exact_xml(rng: &mut Rng, depth: usize, out: &mut String) {
    random_exact_of(rng, depth, EXACT_TAGS, out);
}

fn random_exact_of(rng: &mut Rng, depth: usize, tags: &[(&str, usize)], out: &mut String) {
    if depth == 0 || rng.chance(1, 4) {
        let leaf = ["A", "B", "C"][rng.below(3)];
        let attrs = attributes(rng, leaf, 0);
        out.push_str(&format!("<{leaf}{attrs}/>"));
        return;
    }
    let (tag, children) = tags[rng.below(tags.len())];
    let attrs = attributes(rng, tag, children);
    out.push_str(&format!("<{tag}{attrs}>"));
    for _ in 0..children {
        random_exact_of(rng, depth - 1, tags, out);
    }
    out.push_str(&format!("</{tag}>"));
}

/// A random subtree that a `RecoveryNode` lowered exactly may tick twice in
/// one instant (`lower::recovery`), RecoveryNodes included; `child_root`:
/// the root of such a child (where a `PipelineSequence`, with a
/// `RateController` right below it, may stand).
fn random_safe_xml(rng: &mut Rng, depth: usize, child_root: bool, out: &mut String) {
    random_safe_of(rng, depth, child_root, SAFE_TAGS, out);
}

/// The nodes of [`random_safe_xml`].
const SAFE_TAGS: &[(&str, usize)] = &[
    ("Sequence", 2),
    ("Fallback", 2),
    ("Sequence", 3),
    ("Fallback", 3),
    ("ReactiveSequence", 2),
    ("ReactiveFallback", 2),
    ("Inverter", 1),
    ("ForceFailure", 1),
    ("KeepRunningUntilFailure", 1),
    ("RecoveryNode", 2),
    ("RecoveryNode", 2),
    ("PipelineSequence", 2),
    ("PipelineSequence", 3),
];

/// [`SAFE_TAGS`] with the counting decorators, which may be ticked twice
/// too (kept apart so that the recovery tests keep their draws).
const SAFE_TAGS_COUNTED: &[(&str, usize)] = &[
    ("Sequence", 2),
    ("Fallback", 2),
    ("Sequence", 3),
    ("ReactiveSequence", 2),
    ("ReactiveFallback", 2),
    ("Inverter", 1),
    ("ForceFailure", 1),
    ("RecoveryNode", 2),
    ("PipelineSequence", 2),
    ("RetryUntilSuccessful", 1),
    ("Repeat", 1),
];

fn random_safe_of(
    rng: &mut Rng,
    depth: usize,
    child_root: bool,
    tags: &[(&str, usize)],
    out: &mut String,
) {
    if depth == 0 || rng.chance(1, 4) {
        let leaf = ["A", "B", "C"][rng.below(3)];
        out.push_str(&format!("<{leaf}/>"));
        return;
    }
    let (tag, children) = loop {
        let t = tags[rng.below(tags.len())];
        if child_root || t.0 != "PipelineSequence" {
            break t;
        }
    };
    let attrs = attributes(rng, tag, children);
    out.push_str(&format!("<{tag}{attrs}>"));
    for _ in 0..children {
        match tag {
            "RecoveryNode" => random_safe_of(rng, depth - 1, true, tags, out),
            // (Its child is ticked again after completing, so it is the
            // root of a child ticked twice where the decorator is.)
            "RetryUntilSuccessful" | "Repeat" => {
                random_safe_of(rng, depth - 1, child_root, tags, out)
            }
            "PipelineSequence" if rng.chance(1, 3) => {
                out.push_str("<RateController hz=\"1\">");
                random_safe_of(rng, depth - 1, false, tags, out);
                out.push_str("</RateController>");
            }
            _ => random_safe_of(rng, depth - 1, false, tags, out),
        }
    }
    out.push_str(&format!("</{tag}>"));
}

/// A `RetryUntilSuccessful` or `Repeat` (any count, 0 and -1 included) over
/// a random child it can tick twice, now and then under a node that halts
/// it.
fn random_counted_xml(rng: &mut Rng, out: &mut String) {
    let wrap = ["", "Sequence", "ReactiveSequence", "PipelineSequence"][rng.below(4)];
    if !wrap.is_empty() {
        out.push_str(&format!("<{wrap}><A/>"));
    }
    let (tag, attr) = [
        ("RetryUntilSuccessful", "num_attempts"),
        ("Repeat", "num_cycles"),
    ][rng.below(2)];
    let count = ["0", "1", "2", "3", "4", "-1"][rng.below(6)];
    out.push_str(&format!("<{tag} {attr}=\"{count}\">"));
    random_safe_of(rng, 3, true, SAFE_TAGS_COUNTED, out);
    out.push_str(&format!("</{tag}>"));
    if !wrap.is_empty() {
        out.push_str(&format!("<B/></{wrap}>"));
    }
}

/// A RecoveryNode over random children it can tick twice, now and then
/// under a node that halts it; a quarter of the recovery children are of
/// any kind (their second tick is then over-approximated).
fn random_recovery_xml(rng: &mut Rng, out: &mut String) {
    let wrap = ["", "Sequence", "ReactiveSequence", "PipelineSequence"][rng.below(4)];
    if !wrap.is_empty() {
        out.push_str(&format!("<{wrap}><A/>"));
    }
    let retries = rng.below(4);
    out.push_str(&format!("<RecoveryNode number_of_retries=\"{retries}\">"));
    random_safe_xml(rng, 3, true, out);
    if rng.chance(1, 4) {
        random_xml(rng, 2, out);
    } else {
        random_safe_xml(rng, 2, true, out);
    }
    out.push_str("</RecoveryNode>");
    if !wrap.is_empty() {
        out.push_str(&format!("<B/></{wrap}>"));
    }
}

/// A Retry/Repeat over a random child of exactly lowered nodes of any kind,
/// or a RecoveryNode with at most two retries over two such children: the
/// child ticked twice is then not `retick_safe` (a RoundRobin, a memory
/// node that keeps its index, ...), and its last pass reads the transitions
/// of its first tick (`retick::Rule::Transition`). Now and then under a node
/// that halts it.
fn random_transition_xml(rng: &mut Rng, out: &mut String) {
    // (Nodes that tick a child twice inside the child, and under memory
    // nodes, too.)
    let tags: Vec<(&str, usize)> = EXACT_TAGS
        .iter()
        .chain(MORE_EXACT_TAGS)
        .copied()
        .chain([
            ("RetryUntilSuccessful", 1),
            ("Repeat", 1),
            ("RecoveryNode", 2),
        ])
        .collect();
    let wrap = ["", "Sequence", "ReactiveSequence", "PipelineSequence"][rng.below(4)];
    if !wrap.is_empty() {
        out.push_str(&format!("<{wrap}><A/>"));
    }
    let (open, close) = match rng.below(3) {
        0 => {
            let count = ["1", "2", "3", "-1"][rng.below(4)];
            (
                format!("<RetryUntilSuccessful num_attempts=\"{count}\">"),
                "</RetryUntilSuccessful>",
            )
        }
        1 => {
            let count = ["1", "2", "3", "-1"][rng.below(4)];
            (format!("<Repeat num_cycles=\"{count}\">"), "</Repeat>")
        }
        _ => {
            let retries = rng.below(3);
            (
                format!("<RecoveryNode number_of_retries=\"{retries}\">"),
                "</RecoveryNode>",
            )
        }
    };
    out.push_str(&open);
    random_exact_of(rng, 3, &tags, out);
    if close == "</RecoveryNode>" {
        random_exact_of(rng, 2, &tags, out);
    }
    out.push_str(close);
    if !wrap.is_empty() {
        out.push_str(&format!("<B/></{wrap}>"));
    }
}

/// Figures of one [`check`] run.
#[derive(Debug, Default)]
struct Figures {
    /// Physical runs checked.
    checked: usize,
    /// Runs at some instant of which the root's claim does not hold (not a
    /// logical run).
    not_logical: usize,
    /// Runs at some instant of which a ticked node returned something its
    /// lowered behavior does not claim.
    mismatched: usize,
    /// Node types seen ticked in checked runs, with how often.
    ticked: BTreeMap<String, usize>,
    /// Per kind of fresh proposition (`@wait`, `@hold`, ...): at how many
    /// instants of checked runs some proposition of that kind was true.
    hidden: BTreeMap<String, usize>,
    /// Ticks that returned SKIPPED, in checked runs.
    skipped: usize,
    /// Random trees the lowering rejected (a SKIPPED child of IfThenElse).
    rejected: usize,
    /// Instants at which an exactly lowered node's tick proposition was not
    /// its physical tick.
    ticks_wrong: usize,
    /// Instants at which a node's tick proposition was compared with its
    /// physical tick.
    ticks_checked: usize,
    /// Runs that became lassos (hidden state periodic), checked whole.
    lassos: usize,
    /// Of those, runs that break the lowered state constraint.
    state_broken: usize,
    /// Instants at which a RecoveryNode ticked its first child again after
    /// a successful recovery.
    reticks: usize,
    /// Status atoms (`PATH:success|failure|running|ticked` of every node)
    /// defined exactly, checked on whole lassos, and the lassos on which
    /// some definition was false.
    atoms_checked: usize,
    atoms_broken: usize,
    /// Of the exact ones, atoms of nodes below a child ticked twice in one
    /// instant.
    atoms_retick_exact: usize,
    /// Atoms over-approximated because their node may be ticked twice in
    /// one instant.
    atoms_retick_loose: usize,
    /// Runs of trees with a child ticked twice whose second tick is read by
    /// the transitions of its first (`retick::Rule::Transition`), and their
    /// second ticks.
    transition_runs: usize,
    transition_reticks: usize,
    /// First mismatch, for the message.
    example: Option<String>,
}

impl Figures {
    /// Fail unless every run was logical and every claim, tick, state and
    /// exact status atom the simulator's (the first mismatch in the message).
    fn assert_sound(&self) {
        assert_eq!(self.not_logical, 0, "{:?}", self.example);
        assert_eq!(self.mismatched, 0, "{:?}", self.example);
        assert_eq!(self.ticks_wrong, 0, "{:?}", self.example);
        assert_eq!(self.state_broken, 0, "{:?}", self.example);
        assert_eq!(self.atoms_broken, 0, "{:?}", self.example);
    }

    /// Add the figures of another check to these (the first example kept).
    fn add(&mut self, other: Figures) {
        let Figures {
            checked,
            not_logical,
            mismatched,
            ticked,
            hidden,
            skipped,
            rejected,
            ticks_wrong,
            ticks_checked,
            lassos,
            state_broken,
            reticks,
            atoms_checked,
            atoms_broken,
            atoms_retick_exact,
            atoms_retick_loose,
            transition_runs,
            transition_reticks,
            example,
        } = other;
        self.checked += checked;
        self.not_logical += not_logical;
        self.mismatched += mismatched;
        for (k, v) in ticked {
            *self.ticked.entry(k).or_default() += v;
        }
        for (k, v) in hidden {
            *self.hidden.entry(k).or_default() += v;
        }
        self.skipped += skipped;
        self.rejected += rejected;
        self.ticks_wrong += ticks_wrong;
        self.ticks_checked += ticks_checked;
        self.lassos += lassos;
        self.state_broken += state_broken;
        self.reticks += reticks;
        self.atoms_checked += atoms_checked;
        self.atoms_broken += atoms_broken;
        self.atoms_retick_exact += atoms_retick_exact;
        self.atoms_retick_loose += atoms_retick_loose;
        self.transition_runs += transition_runs;
        self.transition_reticks += transition_reticks;
        if self.example.is_none() {
            self.example = example;
        }
    }

    /// Print what a whole-run check of children ticked twice saw, and fail
    /// unless every run was logical, every claim, tick, state and exact
    /// status atom the simulator's, on more than `lassos` lassos and
    /// `reticks` second ticks, with more than 10,000 exact atoms below a
    /// child ticked twice.
    fn assert_exact_reticks(&self, what: &str, lassos: usize, reticks: usize) {
        eprintln!(
            "{what}: {} runs, {} lassos, {} second ticks, {} not logical, {} mismatched, {} \
             breaking the state constraint, {} of {} ticks wrong; status atoms: {} exact ones \
             checked ({} below a child ticked twice), {} over-approximated below a child \
             ticked twice, {} lassos breaking a definition; hidden state used: {:?}",
            self.checked,
            self.lassos,
            self.reticks,
            self.not_logical,
            self.mismatched,
            self.state_broken,
            self.ticks_wrong,
            self.ticks_checked,
            self.atoms_checked,
            self.atoms_retick_exact,
            self.atoms_retick_loose,
            self.atoms_broken,
            self.hidden
        );
        self.assert_sound();
        assert!(self.lassos > lassos, "only {} lassos", self.lassos);
        assert!(self.reticks > reticks, "only {} second ticks", self.reticks);
        assert!(
            self.atoms_retick_exact > 10_000,
            "{}",
            self.atoms_retick_exact
        );
    }
}

/// Run `trials` random trees; `rename` maps a node tag to the tag lowered in
/// its place (to test a deliberately wrong lowering).
fn check(trials: usize, seed: u64, rename: &[(&str, &str)]) -> Figures {
    check_trees(trials, seed, rename, |rng, out| random_xml(rng, 3, out))
}

/// [`check`] on trees written by `generate`.
fn check_trees(
    trials: usize,
    seed: u64,
    rename: &[(&str, &str)],
    generate: impl Fn(&mut Rng, &mut String),
) -> Figures {
    let mut rng = Rng::new(seed);
    let mut fig = Figures::default();
    for _ in 0..trials {
        let mut body = String::new();
        generate(&mut rng, &mut body);
        let xml = |b: &str| {
            format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">{b}</BehaviorTree></root>")
        };
        let physical = parse_document(&xml(&body), &Arc::from("p.xml")).unwrap();
        // Keep the renaming injective on path segments.
        if rename.iter().any(|(_, to)| {
            [">", " "]
                .iter()
                .any(|e| body.contains(&format!("<{to}{e}")))
        }) {
            continue;
        }
        let mut lowered_body = body.clone();
        for (from, to) in rename {
            for (a, b) in [("<", "<"), ("</", "</")] {
                for end in [">", " "] {
                    lowered_body =
                        lowered_body.replace(&format!("{a}{from}{end}"), &format!("{b}{to}{end}"));
                }
            }
        }
        let mut store = Store::new();
        let mut contracts = BTreeMap::new();
        for (k, s, f, g) in [
            ("A", "a", "!a & x", "F a"),
            ("B", "b", "!b & y", "G(x | b)"),
            ("C", "c & x", "!c", "X c | y"),
        ] {
            let b = Behavior::new(
                parse(&mut store, s).unwrap(),
                parse(&mut store, f).unwrap(),
                parse(&mut store, g).unwrap(),
            );
            contracts.insert(k.to_string(), b);
        }
        let forest = Forest::new(vec![
            parse_document(&xml(&lowered_body), &Arc::from("l.xml")).unwrap(),
        ])
        .unwrap();
        for mode in [Tick::ExactlyOnce, Tick::Once] {
            let options = Options {
                tick: mode,
                ..Default::default()
            };
            let l = match lower(&mut store, &forest, &contracts, "T", &options) {
                Ok(l) => l,
                Err(e) => {
                    assert!(e.to_string().contains("SKIPPED"), "{body}: {e}");
                    fig.rejected += 1;
                    break;
                }
            };
            let tree = physical.tree("T").unwrap();
            for _ in 0..5 {
                run_word(
                    &mut store, &mut rng, &mut fig, &body, tree, &l, &contracts, rename, mode,
                );
            }
        }
    }
    fig
}

/// One instant of a simulated run: the word position, the witness, what
/// each node's last tick in the last pass returned, which nodes' `tick()`
/// ran, what each node's last `executeTick` returned.
type Step = (
    usize,
    BTreeMap<String, bool>,
    Vec<Option<St>>,
    Vec<bool>,
    Vec<Option<St>>,
);

/// Simulate `tree` on one random word under `mode` and check the run
/// against the lowering `l` (of the document with `rename` applied).
#[allow(clippy::too_many_arguments)]
fn run_word(
    store: &mut Store,
    rng: &mut Rng,
    fig: &mut Figures,
    body: &str,
    tree: &Tree,
    l: &Lowered,
    contracts: &BTreeMap<String, Behavior>,
    rename: &[(&str, &str)],
    mode: Tick,
) {
    let aps: Vec<u32> = ["a", "b", "c", "x", "y"]
        .iter()
        .map(|n| testing::ap_index(store, n))
        .collect();
    let word = testing::lasso(rng, &aps, 3, 3);
    let leaves: BTreeMap<String, [Vec<bool>; 3]> = contracts
        .iter()
        .map(|(k, b): (&String, &Behavior)| {
            let e = |f: F| evaluate_all(store, f, &word);
            (k.clone(), [e(b.success), e(b.failure), e(b.guarantee)])
        })
        .collect();
    let count = tree.nodes().len();
    let exact: std::collections::BTreeSet<&str> = l.exact.iter().map(|e| e.path.as_str()).collect();
    let exact_nodes: Vec<NodeId> = (0..count)
        .filter(|&id| exact.contains(renamed(&tree.node(id).path, rename).as_str()))
        .collect();
    let exact_flags = (0..count).map(|id| exact_nodes.contains(&id)).collect();
    let mut sim = Sim::new(tree, &leaves, exact_flags, rng.next_u64());
    let (np, nc) = (word.prefix.len(), word.cycle.len());
    // Instants until the hidden state repeats at the start of a cycle of
    // the word: then the run from there on is a lasso too.
    let mut steps: Vec<Step> = Vec::new();
    let mut seen: Vec<(Vec<State>, Vec<St>)> = Vec::new();
    let mut lasso_at = None;
    for i in 0..np + 12 * nc {
        if i >= np && (i - np) % nc == 0 {
            let snapshot = (sim.state.clone(), sim.status.clone());
            if let Some(k) = seen.iter().position(|x| *x == snapshot) {
                lasso_at = Some((np + k * nc, i));
                break;
            }
            seen.push(snapshot);
        }
        let p = if i < np { i } else { np + (i - np) % nc };
        sim.pos = p;
        sim.witness.clear();
        sim.state_marks.clear();
        sim.returned = vec![None; count];
        sim.last_returned = vec![None; count];
        sim.ticked = vec![false; count];
        for &id in &exact_nodes {
            sim.mark_state(id);
        }
        sim.woken = false;
        let mut st = sim.execute_tick(tree.root());
        // Tree::tickOnce: again, on the same letter, while woken up.
        let mut passes = 1;
        while mode == Tick::Once && st == St::Running && sim.woken && passes < 1000 {
            sim.woken = false;
            st = sim.execute_tick(tree.root());
            passes += 1;
        }
        if passes == 1000 {
            // The real tree never finishes this instant: no run to check.
            sim.aborted = true;
        }
        // Tree::tickRoot resets a completed root.
        if st.completed() {
            sim.status[tree.root()] = St::Idle;
        }
        steps.push((
            p,
            sim.witness.clone(),
            sim.returned.clone(),
            sim.ticked.clone(),
            sim.last_returned.clone(),
        ));
    }
    if !sim.running_ok || sim.aborted {
        return;
    }
    fig.checked += 1;
    fig.reticks += sim.reticks;
    if l.exact
        .iter()
        .any(|e| e.how.contains("by the transitions of its first tick"))
    {
        fig.transition_runs += 1;
        fig.transition_reticks += sim.reticks;
    }
    let (mut logical, mut matched) = (true, true);
    for (_, fresh, _, _, _) in &steps {
        let kinds: std::collections::BTreeSet<&str> = fresh
            .iter()
            .filter(|(_, v)| **v)
            .filter_map(|(n, _)| n.rsplit_once('@').map(|(_, k)| k))
            .collect();
        for k in kinds {
            *fig.hidden.entry(k.to_string()).or_default() += 1;
        }
        // A RateController holding under a PipelineSequence.
        let on = |n: &String| fresh.get(n).copied().unwrap_or(false);
        if fresh.keys().any(|n| {
            n.strip_suffix("@hold")
                .is_some_and(|p| on(n) && on(&format!("{p}@pipe")))
        }) {
            *fig.hidden.entry("hold+pipe".into()).or_default() += 1;
        }
    }
    let mut letters = Vec::new();
    for (p, fresh, returned, ticked, _) in &steps {
        let w = shifted(store, &word, *p, fresh, rename);
        let root = l.behavior();
        let any = store.or([root.success, root.failure, root.guarantee]);
        logical &= evaluate(store, any, &w);
        for (id, st) in returned.iter().enumerate() {
            let Some(st) = st else { continue };
            let node = tree.node(id);
            *fig.ticked.entry(node.kind.id().to_string()).or_default() += 1;
            fig.skipped += usize::from(*st == St::Skipped);
            let Some(b) = claim(l, &renamed(&node.path, rename)) else {
                continue;
            };
            if !claims(store, b, *st, &w) {
                matched = false;
                fig.example.get_or_insert_with(|| {
                    format!(
                        "{body}\n  at position {p}, {} returned {st:?}; witness {:?}; word {:?}",
                        node.path,
                        fresh.iter().filter(|(_, v)| **v).collect::<Vec<_>>(),
                        [&word.prefix, &word.cycle].map(|part| part
                            .iter()
                            .map(|l| l
                                .iter()
                                .map(|&i| store.ap_name(i))
                                .collect::<Vec<_>>()
                                .join(""))
                            .collect::<Vec<_>>()
                            .join(" "))
                    )
                });
            }
        }
        // The tick propositions, from their definitions; wherever they are
        // said to be exact (every node on the way from the root states when
        // it ticks its children), they must be the physical ticks.
        let (letter, ticks) = with_ticks(store, l, &w.prefix[0]);
        for (id, &was_ticked) in ticked.iter().enumerate() {
            let path = renamed(&tree.node(id).path, rename);
            let Some(part) = l.node(&path).map(|n| n.part) else {
                continue;
            };
            if !l.composition.route(part).iter().all(|&p| l.tick_exact[p]) {
                continue;
            }
            fig.ticks_checked += 1;
            if ticks[part] != was_ticked {
                fig.ticks_wrong += 1;
                fig.example.get_or_insert_with(|| {
                    format!(
                        "{body} ({mode:?})\n  at position {p}, {path} was ticked: {}, its tick \
                         proposition says {}; witness {:?}",
                        was_ticked,
                        ticks[part],
                        fresh.iter().filter(|(_, v)| **v).collect::<Vec<_>>()
                    )
                });
            }
        }
        letters.push(letter);
    }
    // The whole run, hidden state included, is a logical run.
    if let Some((from, to)) = lasso_at {
        fig.lassos += 1;
        let run = Lasso {
            prefix: letters[..from].to_vec(),
            cycle: letters[from..to].to_vec(),
        };
        let runs = l.behavior().logical_runs(store);
        if !evaluate(store, runs, &run) {
            fig.state_broken += 1;
            let culprit = l
                .exact
                .iter()
                .find(|e| !evaluate(store, e.constraint, &run))
                .map_or_else(
                    || {
                        // The first conjunct of the state that fails.
                        let state = l.behavior().state;
                        let parts = match store.node(state) {
                            crate::ltl::Node::And(v) => v.to_vec(),
                            _ => vec![state],
                        };
                        let bad = parts
                            .into_iter()
                            .find(|&c| !evaluate(store, c, &run))
                            .map(|c| store.to_text(c))
                            .unwrap_or_default();
                        let mut bad = bad;
                        bad.truncate(600);
                        format!("the tick definitions ({bad})")
                    },
                    |e| e.path.clone(),
                );
            let names: Vec<Vec<String>> = letters
                .iter()
                .map(|l| {
                    l.iter()
                        .map(|&i| store.ap_name(i).to_string())
                        .filter(|n| !n.ends_with("@tick") || n.contains(culprit.as_str()))
                        .collect()
                })
                .collect();
            fig.example.get_or_insert_with(|| {
                format!(
                    "{body} ({mode:?}): the run breaks the state constraint of {culprit}; \
                     lasso from {from} to {to}: {names:?}"
                )
            });
        }
    }
    if let Some((from, to)) = lasso_at {
        check_atoms(
            store,
            fig,
            body,
            tree,
            l,
            rename,
            &steps,
            &letters,
            (from, to),
        );
    }
    if !logical {
        fig.example
            .get_or_insert_with(|| format!("{body}: not a logical run"));
    }
    fig.not_logical += usize::from(!logical);
    fig.mismatched += usize::from(!matched);
}

/// The status atoms of every node hold on the lasso `letters[from..to]`
/// with their physical values: `PATH:ticked` when the node's
/// `executeTick` ran in the instant, `PATH:success` (`failure`, `running`)
/// when its last one returned that.
#[allow(clippy::too_many_arguments)]
fn check_atoms(
    store: &mut Store,
    fig: &mut Figures,
    body: &str,
    tree: &Tree,
    l: &Lowered,
    rename: &[(&str, &str)],
    steps: &[Step],
    letters: &[Vec<u32>],
    (from, to): (usize, usize),
) {
    let paths: Vec<(NodeId, String)> = (0..tree.nodes().len())
        .map(|id| (id, renamed(&tree.node(id).path, rename)))
        .filter(|(_, path)| l.node(path).is_some())
        .collect();
    let statuses = [
        ("success", Some(St::Success)),
        ("failure", Some(St::Failure)),
        ("running", Some(St::Running)),
        ("ticked", None),
    ];
    // The atoms the lowering claims to define exactly (no note): the
    // others rest on tick propositions left free, which the letters here
    // fix to the definitions' values.
    let mut exact = Vec::new();
    for (_, path) in &paths {
        let atoms: Vec<F> = statuses
            .iter()
            .map(|(status, _)| store.ap(&format!("{path}:{status}")))
            .collect();
        let all = store.and(atoms);
        let defs = l
            .status_definitions(store, &[all])
            .expect("every path names its node");
        if defs.notes.is_empty() {
            fig.atoms_checked += statuses.len();
            let part = l.node(path).expect("filtered above").part;
            if l.retick[part].is_some() {
                fig.atoms_retick_exact += statuses.len();
            }
            exact.push(defs.formula);
        } else if defs.notes.iter().any(|n| n.contains("ticked twice")) {
            fig.atoms_retick_loose += statuses.len();
        }
    }
    let formula = store.and(exact);
    let with_atoms: Vec<Vec<u32>> = letters
        .iter()
        .zip(steps)
        .map(|(letter, step)| {
            let mut out = letter.clone();
            for (id, path) in &paths {
                let last = step.4[*id];
                for (status, st) in statuses {
                    let on = match st {
                        Some(st) => last == Some(st),
                        None => last.is_some(),
                    };
                    if on {
                        out.push(testing::ap_index(store, &format!("{path}:{status}")));
                    }
                }
            }
            // (Letters are sorted sets of propositions.)
            out.sort_unstable();
            out.dedup();
            out
        })
        .collect();
    let run = Lasso {
        prefix: with_atoms[..from].to_vec(),
        cycle: with_atoms[from..to].to_vec(),
    };
    if !evaluate(store, formula, &run) {
        fig.atoms_broken += 1;
        let bad = match store.node(formula) {
            crate::ltl::Node::And(v) => v.to_vec(),
            _ => vec![formula],
        }
        .into_iter()
        .find(|&c| !evaluate(store, c, &run))
        .map(|c| {
            let mut t = store.to_text(c);
            t.truncate(400);
            t
        })
        .unwrap_or_default();
        fig.example.get_or_insert_with(|| {
            let names: Vec<Vec<String>> = run
                .prefix
                .iter()
                .chain(&run.cycle)
                .map(|l| {
                    l.iter()
                        .map(|&i| store.ap_name(i).to_string())
                        .filter(|n| !n.ends_with("@tick") && !n.ends_with("@kept"))
                        .collect()
                })
                .collect();
            format!(
                "{body}: a status atom's definition breaks: {bad}; lasso from {from}: {names:?}"
            )
        });
    }
}

/// `letter` with the tick proposition of every part of `l` set as its
/// definition gives, and those values per part.
fn with_ticks(store: &mut Store, l: &Lowered, letter: &[u32]) -> (Vec<u32>, Vec<bool>) {
    let parts = l.composition.parts();
    let mut ticks = vec![false; parts.len()];
    let mut out = letter.to_vec();
    // (A last pass read by its transitions mentions the ticks and halts of
    // the parts above it, already computed: conditions are read on the
    // letter with them.)
    let at = |out: &[u32]| {
        let mut letter = out.to_vec();
        letter.sort_unstable();
        letter.dedup();
        Lasso {
            prefix: Vec::new(),
            cycle: vec![letter],
        }
    };
    let mut kept = vec![false; parts.len()];
    // Parents come after their children.
    for i in (0..parts.len()).rev() {
        let parent = l.tick_parent[i].is_none_or(|p| ticks[p]);
        ticks[i] = parent && {
            let local = l.tick_local(store, i);
            evaluate(store, local, &at(&out))
        };
        if ticks[i] {
            out.push(testing::ap_index(
                store,
                &crate::lower::tick_name(&l.nodes[i].path),
            ));
        }
        let parent_kept = parts[i].parent.is_none_or(|p| kept[p]);
        kept[i] = parent_kept && evaluate(store, l.kept_local[i], &at(&out));
        if kept[i] {
            out.push(testing::ap_index(
                store,
                &crate::lower::kept_name(&l.nodes[i].path),
            ));
        }
    }
    out.sort_unstable();
    out.dedup();
    (out, ticks)
}

/// The outermost lowered part standing for the node at `path`: its skip
/// wrap, else its `@wait`/`@fail` wrap, else its own part.
/// Its last pass where a RecoveryNode may tick it twice in one instant
/// (`None` where that pass is not described).
fn claim(l: &Lowered, path: &str) -> Option<Behavior> {
    for suffix in ["@skip", "@wait", "@fail", ""] {
        if let Some(n) = l.node(&format!("{path}{suffix}")) {
            return l.views[n.part];
        }
    }
    panic!("no lowered node at {path}")
}

/// Whether behavior `b` claims status `st` at the start of `w`.
fn claims(store: &mut Store, b: Behavior, st: St, w: &Lasso) -> bool {
    let f = match st {
        St::Success => b.success,
        St::Failure => b.failure,
        St::Skipped => store.or([b.success, b.failure]),
        _ => {
            let r = b.running(store);
            store.and([r, b.guarantee])
        }
    };
    evaluate(store, f, w)
}

/// The word from position `p`, the fresh propositions in `fresh` true at
/// its first letter.
fn shifted(
    store: &mut Store,
    word: &Lasso,
    p: usize,
    fresh: &BTreeMap<String, bool>,
    rename: &[(&str, &str)],
) -> Lasso {
    let np = word.prefix.len();
    let mut letter = if p < np {
        word.prefix[p].clone()
    } else {
        word.cycle[p - np].clone()
    };
    letter.extend(
        fresh
            .iter()
            .filter(|(_, v)| **v)
            .map(|(n, _)| testing::ap_index(store, &renamed(n, rename))),
    );
    letter.sort_unstable();
    letter.dedup();
    let mut prefix = vec![letter];
    if p < np {
        prefix.extend(word.prefix[p + 1..].iter().cloned());
        Lasso {
            prefix,
            cycle: word.cycle.clone(),
        }
    } else {
        let c = p - np;
        Lasso {
            prefix,
            cycle: word.cycle[c + 1..]
                .iter()
                .chain(word.cycle[..=c].iter())
                .cloned()
                .collect(),
        }
    }
}

/// A witness name with its path segments renamed like the lowered document.
fn renamed(name: &str, rename: &[(&str, &str)]) -> String {
    name.split('/')
        .map(|seg| {
            for (from, to) in rename {
                if seg == *from {
                    return to.to_string();
                }
                if let Some(rest) = seg.strip_prefix(from).filter(|r| r.starts_with(['[', '@'])) {
                    return format!("{to}{rest}");
                }
            }
            seg.to_string()
        })
        .collect::<Vec<_>>()
        .join("/")
}

/// Nav2's RecoveryNode over children it can tick twice in one instant:
/// every whole run is a logical run, and the state the constraint forces is
/// the simulator's, second ticks of the first child included.
#[test]
fn exact_recovery_holds_on_whole_runs() {
    let fig = check_trees(600, 23, &[], random_recovery_xml);
    fig.assert_exact_reticks("exact RecoveryNode", 1000, 500);
    for kind in ["recovering", "retries>=1", "retries>=2", "done", "pipe"] {
        assert!(
            fig.hidden.get(kind).copied().unwrap_or(0) > 10,
            "{kind}: {:?}",
            fig.hidden
        );
    }
}

/// The RecoveryNode mutants are caught: one that never runs out of retries,
/// and one whose second tick of its first child reads the state at the
/// start of the instant.
#[test]
fn recovery_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [Mutant::RecoveryIgnoresRetryBound, Mutant::RetickFromStart] {
        set_mutant(Some(m));
        // A memory Sequence under the RecoveryNode, so that the first
        // child fails while resuming a running child and its second tick
        // starts afresh.
        let fig = check_trees(300, 29, &[], |rng, out| {
            let leaf = |rng: &mut Rng| {
                let l = ["A", "B", "C"][rng.below(3)];
                if rng.chance(1, 2) {
                    format!("<Inverter><{l}/></Inverter>")
                } else {
                    format!("<{l}/>")
                }
            };
            let retries = 1 + rng.below(3);
            let (x, y, z) = (leaf(rng), leaf(rng), leaf(rng));
            out.push_str(&format!(
                "<RecoveryNode number_of_retries=\"{retries}\"><Sequence>{x}{y}</Sequence>{z}\
                 </RecoveryNode>"
            ));
        });
        set_mutant(None);
        let caught = fig.state_broken + fig.mismatched + fig.not_logical;
        eprintln!("{m:?}: caught in {caught} of {} runs", fig.checked);
        assert!(caught > 0, "{m:?} unnoticed over {} runs", fig.checked);
    }
}

/// `RetryUntilSuccessful` and `Repeat` over children they can tick twice in
/// one tick: every whole run is a logical run, and the state the constraint
/// forces is the simulator's, second ticks included.
#[test]
fn exact_retry_and_repeat_hold_on_whole_runs() {
    let fig = check_trees(600, 41, &[], random_counted_xml);
    fig.assert_exact_reticks("exact Retry/Repeat", 1000, 300);
    for kind in ["child-running", "tries>=1", "tries>=2", "again", "done"] {
        assert!(
            fig.hidden.get(kind).copied().unwrap_or(0) > 10,
            "{kind}: {:?}",
            fig.hidden
        );
    }
}

/// The Retry/Repeat mutants are caught: one that never runs out of
/// attempts, one that ticks its child again whatever its status before the
/// tick (no wake-up), one whose second tick reads the state at the start of
/// the instant.
#[test]
fn retry_and_repeat_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [
        Mutant::CountIgnoresBound,
        Mutant::CountWithoutWakeUp,
        Mutant::RetickFromStart,
    ] {
        set_mutant(Some(m));
        // A Sequence below, so that the child fails while resuming a
        // running child and its second tick starts afresh.
        let fig = check_trees(300, 43, &[], |rng, out| {
            let leaf = |rng: &mut Rng| ["A", "B", "C"][rng.below(3)];
            let (tag, attr) = [
                ("RetryUntilSuccessful", "num_attempts"),
                ("Repeat", "num_cycles"),
            ][rng.below(2)];
            let count = 1 + rng.below(3);
            let (x, y) = (leaf(rng), leaf(rng));
            out.push_str(&format!(
                "<{tag} {attr}=\"{count}\"><Sequence><{x}/><{y}/></Sequence></{tag}>"
            ));
        });
        set_mutant(None);
        let caught = fig.state_broken + fig.mismatched + fig.not_logical;
        eprintln!("{m:?}: caught in {caught} of {} runs", fig.checked);
        assert!(caught > 0, "{m:?} unnoticed over {} runs", fig.checked);
    }
}

/// Children ticked twice that reset nothing on completion (RoundRobins,
/// memory nodes that keep their index, ...): the last pass reads
/// the state the first tick's transitions give; every whole run is a
/// logical run, and its state and status atoms are the simulator's.
#[test]
fn transition_rule_holds_on_whole_runs() {
    let fig = check_trees(700, 53, &[], random_transition_xml);
    fig.assert_exact_reticks("transition rule", 1000, 300);
    eprintln!(
        "of which {} runs with the transition rule, {} of their second ticks",
        fig.transition_runs, fig.transition_reticks
    );
    assert!(fig.transition_runs > 300, "{}", fig.transition_runs);
    assert!(fig.transition_reticks > 100, "{}", fig.transition_reticks);
}

/// On those children, a last pass that reads the state at the start of the
/// instant is caught, and so is one that reads them as if they reset on
/// completion (the rule for `retick_safe` children, wrong here).
#[test]
fn transition_rule_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [Mutant::RetickFromStart, Mutant::TransitionReadAsReset] {
        set_mutant(Some(m));
        let fig = check_trees(400, 59, &[], random_transition_xml);
        set_mutant(None);
        let caught = fig.state_broken + fig.mismatched + fig.not_logical + fig.atoms_broken;
        eprintln!(
            "{m:?} (transition rule): caught in {caught} of {} runs",
            fig.checked
        );
        assert!(caught > 0, "{m:?} unnoticed over {} runs", fig.checked);
    }
}

/// Status atoms below a child ticked twice that read only the last pass (a
/// node ticked in the first pass alone taken as not ticked) are caught.
#[test]
fn status_atoms_reading_the_last_pass_only_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    set_mutant(Some(Mutant::AtomReadsLastPassOnly));
    // A Sequence that a second tick may stop before the child the first
    // one resumed.
    let fig = check_trees(300, 47, &[], |rng, out| {
        let leaf = |rng: &mut Rng| {
            let l = ["A", "B", "C"][rng.below(3)];
            if rng.chance(1, 2) {
                format!("<Inverter><{l}/></Inverter>")
            } else {
                format!("<{l}/>")
            }
        };
        let (x, y, z) = (leaf(rng), leaf(rng), leaf(rng));
        if rng.chance(1, 2) {
            let retries = 1 + rng.below(3);
            out.push_str(&format!(
                "<RecoveryNode number_of_retries=\"{retries}\"><Sequence>{x}{y}</Sequence>{z}\
                 </RecoveryNode>"
            ));
        } else {
            let count = 2 + rng.below(2);
            out.push_str(&format!(
                "<RetryUntilSuccessful num_attempts=\"{count}\"><Sequence>{x}{y}</Sequence>\
                 </RetryUntilSuccessful>"
            ));
        }
    });
    set_mutant(None);
    eprintln!(
        "AtomReadsLastPassOnly: {} of {} lassos break a definition",
        fig.atoms_broken, fig.lassos
    );
    assert!(fig.atoms_broken > 0, "unnoticed over {} lassos", fig.lassos);
}

#[test]
fn physical_runs_of_stateful_nodes_are_logical_runs() {
    let fig = check(1500, 7, &[]);
    eprintln!(
        "stateful lowering: {} physical runs checked, {} not logical, {} with a node claim \
         broken; {} SKIPPED answers; {} trees rejected by the lowering; ticked: {:?}",
        fig.checked, fig.not_logical, fig.mismatched, fig.skipped, fig.rejected, fig.ticked
    );
    assert!(fig.skipped > 100, "only {} SKIPPED answers", fig.skipped);
    eprintln!("hidden state used (instants): {:?}", fig.hidden);
    for kind in [
        "done", "done.s", "pipe", "last", "wait", "timeout", "once", "once.s", "else", "skip",
        "skip.s", "skipped", "fail",
    ] {
        assert!(
            fig.hidden.get(kind).copied().unwrap_or(0) > 20,
            "@{kind} hardly ever used: {:?}",
            fig.hidden
        );
    }
    assert!(fig.checked > 2000, "only {} physical runs", fig.checked);
    for t in CONTROLS
        .iter()
        .chain(DECORATORS)
        .chain(&["RecoveryNode", "IfThenElse", "WhileDoElse"])
    {
        assert!(
            fig.ticked.get(*t).copied().unwrap_or(0) > 20,
            "{t} is hardly ever ticked: {:?}",
            fig.ticked
        );
    }
    assert_eq!(fig.not_logical, 0, "{:?}", fig.example);
    assert_eq!(fig.mismatched, 0, "{:?}", fig.example);
    eprintln!(
        "whole runs checked with their hidden state: {} lassos, {} breaking the state \
         constraint; {} of {} tick propositions wrong",
        fig.lassos, fig.state_broken, fig.ticks_wrong, fig.ticks_checked
    );
    assert!(fig.lassos > 1000, "only {} runs became lassos", fig.lassos);
    assert!(
        fig.ticks_checked > 10_000,
        "{} ticks checked",
        fig.ticks_checked
    );
    assert_eq!(fig.ticks_wrong, 0, "{:?}", fig.example);
    assert_eq!(fig.state_broken, 0, "{:?}", fig.example);
    assert_eq!(fig.atoms_broken, 0, "{:?}", fig.example);
}

/// The state check can fail: a `Sequence`/`Fallback` that keeps its index
/// when halted is caught on whole runs.
#[test]
fn sequence_keeping_its_index_on_halt_is_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    set_mutant(Some(Mutant::SequenceKeepsIndexOnHalt));
    let fig = check_trees(800, 13, &[], |rng, out| random_exact_xml(rng, 4, out));
    set_mutant(None);
    eprintln!(
        "Sequence keeping its index on halt: {} lassos, {} breaking the state constraint",
        fig.lassos, fig.state_broken
    );
    assert!(
        fig.state_broken > 10,
        "unnoticed over {} lassos",
        fig.lassos
    );
}

/// More mutants the whole-run check catches: a `PipelineSequence` that
/// resets its index on halt, and children of a pipeline taken as still
/// running after the pipeline halted them in the same tick.
#[test]
fn pipeline_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [
        None,
        Some(Mutant::PipelineResetsOnHalt),
        Some(Mutant::IgnoreKept),
    ] {
        set_mutant(m);
        // Memory nodes under a pipeline, which halts them after their tick
        // when a later child completes it.
        let fig = check_trees(400, 17, &[], |rng, out| {
            out.push_str("<PipelineSequence><Sequence>");
            random_exact_xml(rng, 1, out);
            random_exact_xml(rng, 1, out);
            out.push_str("</Sequence>");
            random_exact_xml(rng, 2, out);
            random_exact_xml(rng, 1, out);
            out.push_str("</PipelineSequence>");
        });
        set_mutant(None);
        eprintln!(
            "{m:?}: {} lassos, {} breaking the state constraint",
            fig.lassos, fig.state_broken
        );
        if m.is_none() {
            assert_eq!(fig.state_broken + fig.ticks_wrong, 0, "{:?}", fig.example);
            assert_eq!(fig.not_logical + fig.mismatched, 0, "{:?}", fig.example);
        } else {
            assert!(
                fig.state_broken > 0,
                "{m:?} unnoticed over {} lassos",
                fig.lassos
            );
        }
    }
}

/// Trees of the nodes whose children's ticks are exact: every whole run,
/// hidden state included, is a logical run, and every exactly lowered
/// node's tick proposition is its physical tick.
#[test]
fn exact_state_holds_on_whole_runs() {
    let fig = check_trees(800, 13, &[], |rng, out| random_exact_xml(rng, 4, out));
    eprintln!(
        "exact nodes: {} runs, {} lassos, {} not logical, {} mismatched, {} breaking the \
         state constraint, {} wrong ticks; hidden state used: {:?}",
        fig.checked,
        fig.lassos,
        fig.not_logical,
        fig.mismatched,
        fig.state_broken,
        fig.ticks_wrong,
        fig.hidden
    );
    assert!(fig.lassos > 2000, "only {} lassos", fig.lassos);
    for (kind, floor) in [
        ("done", 1000),
        ("at1", 200),
        ("at2", 50),
        ("failed>=1", 100),
        ("failed>=2", 20),
        ("active", 200),
    ] {
        assert!(
            fig.hidden.get(kind).copied().unwrap_or(0) > floor,
            "{kind}: {:?}",
            fig.hidden
        );
    }
    fig.assert_sound();
}

/// `Switch2`, `ParallelAll` and `Loop*` (their children's ticks are
/// exact) among the exact nodes: whole runs are logical runs, with every
/// exact node's state and tick as the simulator's; `SkipUnlessUpdated` and
/// `WaitValueUpdate` are in the general generator.
#[test]
fn catalogue_nodes_hold_on_whole_runs() {
    let tags: Vec<(&str, usize)> = EXACT_TAGS.iter().chain(MORE_EXACT_TAGS).copied().collect();
    let fig = check_trees(800, 29, &[], |rng, out| random_exact_of(rng, 4, &tags, out));
    eprintln!(
        "exact nodes with Switch, ParallelAll, Loop: {} runs, {} lassos, {} not logical, {} \
         mismatched, {} breaking the state constraint, {} of {} ticks wrong; ticked: {:?}; \
         hidden state used: {:?}",
        fig.checked,
        fig.lassos,
        fig.not_logical,
        fig.mismatched,
        fig.state_broken,
        fig.ticks_wrong,
        fig.ticks_checked,
        fig.ticked,
        fig.hidden
    );
    assert!(fig.lassos > 2000, "only {} lassos", fig.lassos);
    for (id, floor) in [
        ("Switch2", 1000),
        ("ParallelAll", 1000),
        ("LoopInt", 500),
        ("IfThenElse", 1000),
        ("RunOnce", 500),
        ("SequenceWithMemory", 1000),
        ("AsyncSequence", 500),
        ("AsyncFallback", 500),
    ] {
        let n = fig.ticked.get(id).copied().unwrap_or(0);
        assert!(n > floor, "{id} ticked {n} times");
    }
    for (kind, floor) in [
        ("case1", 300),
        ("case2", 300),
        ("empty", 200),
        ("done", 1000),
    ] {
        assert!(
            fig.hidden.get(kind).copied().unwrap_or(0) > floor,
            "{kind}: {:?}",
            fig.hidden
        );
    }
    fig.assert_sound();
}

/// The nodes of [`exact_parallel_holds_on_whole_runs`]: `Parallel`
/// (thresholds drawn by [`attributes`]) over and under the exact nodes.
const PARALLEL_TAGS: &[(&str, usize)] = &[
    ("Parallel", 2),
    ("Parallel", 3),
    ("Parallel", 3),
    ("Sequence", 2),
    ("Fallback", 2),
    ("ReactiveSequence", 2),
    ("ReactiveFallback", 2),
    ("Inverter", 1),
    ("KeepRunningUntilFailure", 1),
    ("PipelineSequence", 2),
    ("RoundRobin", 2),
    ("IfThenElse", 2),
    ("ParallelAll", 2),
];

/// The exact `Parallel`: whole runs are logical runs, with its finished
/// children, its early return (the children it leaves unticked) and every
/// status atom as the simulator's; the failure threshold 0 (FAILURE right
/// after the first child, unless it already made the success threshold)
/// too.
#[test]
fn exact_parallel_holds_on_whole_runs() {
    let mut fig = check_trees(700, 43, &[], |rng, out| {
        random_exact_of(rng, 4, PARALLEL_TAGS, out)
    });
    for body in [
        "<Parallel success_count=\"1\" failure_count=\"0\"><A/><B/></Parallel>",
        "<Parallel success_count=\"2\" failure_count=\"0\"><A/><B/><C/></Parallel>",
        "<Sequence><Parallel success_count=\"-2\" failure_count=\"-4\"><A/><B/><C/>\
         </Parallel><B/></Sequence>",
    ] {
        let f = check_trees(100, 47, &[], |_, out| out.push_str(body));
        assert!(f.lassos > 200, "{body}: only {} lassos", f.lassos);
        fig.add(f);
    }
    let exact = fig.ticked.get("Parallel").copied().unwrap_or(0);
    eprintln!(
        "exact Parallel: {} runs, {} lassos, {} not logical, {} mismatched, {} breaking the \
         state constraint, {} of {} ticks wrong, {} Parallel ticks, {} instants with a child \
         stopped, {} with a finished child remembered; atoms {} exact",
        fig.checked,
        fig.lassos,
        fig.not_logical,
        fig.mismatched,
        fig.state_broken,
        fig.ticks_wrong,
        fig.ticks_checked,
        exact,
        fig.hidden.get("stopped").copied().unwrap_or(0),
        fig.hidden.get("done").copied().unwrap_or(0),
        fig.atoms_checked,
    );
    assert!(fig.lassos > 2000, "only {} lassos", fig.lassos);
    assert!(exact > 3000, "Parallel ticked {exact} times");
    for (kind, floor) in [("stopped", 500), ("done", 1000)] {
        let n = fig.hidden.get(kind).copied().unwrap_or(0);
        assert!(n > floor, "{kind}: {n}");
    }
    fig.assert_sound();
}

/// The exact `Parallel` mutants are caught on whole runs: one that ticks
/// every unfinished child past the one its result was decided at, and one
/// that keeps its finished children when halted.
#[test]
fn exact_parallel_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [
        Mutant::ParallelTicksPastItsResult,
        Mutant::ParallelKeepsOnHalt,
    ] {
        set_mutant(Some(m));
        let fig = check_trees(300, 53, &[], |rng, out| {
            random_exact_of(rng, 4, PARALLEL_TAGS, out)
        });
        set_mutant(None);
        let caught = fig.state_broken + fig.mismatched + fig.ticks_wrong + fig.not_logical;
        eprintln!(
            "{m:?}: {} runs, {} lassos, {} breaking the state constraint, {} mismatched, {} \
             ticks wrong",
            fig.checked, fig.lassos, fig.state_broken, fig.mismatched, fig.ticks_wrong
        );
        assert!(caught > 0, "{m:?} unnoticed over {} runs", fig.checked);
    }
}

/// The `RoundRobin` mutants are caught on whole runs: one that stays on
/// the child that succeeded (older Nav2's rule), and one that keeps its
/// index and count when halted.
#[test]
fn round_robin_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    for m in [
        None,
        Some(Mutant::RoundRobinStaysOnSuccess),
        Some(Mutant::RoundRobinKeepsStateOnHalt),
    ] {
        set_mutant(m);
        // Under a ReactiveSequence whose first child may fail, so that a
        // running RoundRobin is halted now and then.
        let fig = check_trees(300, 31, &[], |rng, out| {
            let n = 2 + rng.below(3);
            out.push_str("<ReactiveSequence><C/><RoundRobin>");
            for _ in 0..n {
                random_exact_xml(rng, 1, out);
            }
            out.push_str("</RoundRobin></ReactiveSequence>");
        });
        set_mutant(None);
        let caught = fig.state_broken + fig.mismatched + fig.not_logical + fig.ticks_wrong;
        eprintln!("{m:?}: caught in {caught} of {} runs", fig.checked);
        if m.is_none() {
            assert_eq!(caught, 0, "{:?}", fig.example);
            assert!(fig.lassos > 500, "only {} lassos", fig.lassos);
        } else {
            assert!(caught > 0, "{m:?} unnoticed over {} runs", fig.checked);
        }
    }
}

/// Nav2's shape, `PipelineSequence(.., RateController(..), ..)`, so that the
/// controller holds under the pipeline often: the lowering's claim that it
/// holds only when its `@pipe` is true is checked on those instants.
#[test]
fn rate_controller_under_pipeline_holds_only_when_passed() {
    let fig = check_trees(600, 11, &[], |rng, out| {
        out.push_str("<PipelineSequence>");
        random_xml(rng, 2, out);
        out.push_str("<RateController hz=\"1\">");
        random_xml(rng, 2, out);
        out.push_str("</RateController>");
        random_xml(rng, 2, out);
        out.push_str("</PipelineSequence>");
    });
    eprintln!(
        "RateController under PipelineSequence: {} runs, {} not logical, {} mismatched, \
         hidden state used: {:?}",
        fig.checked, fig.not_logical, fig.mismatched, fig.hidden
    );
    let holds = fig.hidden.get("hold+pipe").copied().unwrap_or(0);
    assert!(
        holds > 100,
        "the controller held under the pipeline only {holds} times"
    );
    assert_eq!(fig.not_logical, 0, "{:?}", fig.example);
    assert_eq!(fig.mismatched, 0, "{:?}", fig.example);
}

/// The test can fail: lowering the memory `Sequence`/`Fallback` as if they
/// were reactive is caught.
#[test]
fn reactive_reading_of_memory_nodes_is_caught() {
    let fig = check(
        1000,
        7,
        &[
            ("Sequence", "ReactiveSequence"),
            ("Fallback", "ReactiveFallback"),
        ],
    );
    eprintln!(
        "reactive-treated Sequence/Fallback: {} runs, {} not logical, {} mismatched",
        fig.checked, fig.not_logical, fig.mismatched
    );
    assert!(
        fig.not_logical > 0,
        "the wrong lowering went unnoticed over {} runs",
        fig.checked
    );
}

/// The exact `IfThenElse`, `RunOnce` and `ParallelAll` mutants are caught
/// on whole runs: an `IfThenElse` that keeps its branch when halted, a
/// `RunOnce` that forgets it ran when it is not ticked, a `ParallelAll`
/// that keeps its finished children when halted.
#[test]
fn exact_branch_once_and_parallel_all_mutants_are_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    // (Without the wake-up emitters, whose trees have no exact node under
    // `tickOnce`: more exact nodes per run.)
    let tags: Vec<(&str, usize)> = EXACT_TAGS
        .iter()
        .chain(MORE_EXACT_TAGS)
        .copied()
        .filter(|(t, _)| !matches!(*t, "SequenceWithMemory" | "AsyncSequence" | "AsyncFallback"))
        .collect();
    for m in [
        Mutant::IfThenElseKeepsBranchOnHalt,
        Mutant::RunOnceForgetsUnticked,
        Mutant::ParallelAllKeepsOnHalt,
    ] {
        set_mutant(Some(m));
        let fig = check_trees(400, 31, &[], |rng, out| random_exact_of(rng, 4, &tags, out));
        set_mutant(None);
        eprintln!(
            "{m:?}: {} lassos, {} breaking the state constraint",
            fig.lassos, fig.state_broken
        );
        assert!(
            fig.state_broken > 0,
            "{m:?} unnoticed over {} lassos",
            fig.lassos
        );
    }
}

/// The exact `SequenceWithMemory` mutant is caught on whole runs: one that
/// resets its index on failure and halt, as the plain `Sequence` does.
#[test]
fn sequence_with_memory_resetting_on_failure_is_caught() {
    use crate::lower::state::{Mutant, set_mutant};
    const TAGS: &[(&str, usize)] = &[
        ("SequenceWithMemory", 2),
        ("SequenceWithMemory", 3),
        ("ReactiveSequence", 2),
        ("ReactiveFallback", 2),
        ("Fallback", 2),
        ("Inverter", 1),
    ];
    set_mutant(Some(Mutant::SequenceWithMemoryResetsOnFailure));
    let fig = check_trees(400, 37, &[], |rng, out| random_exact_of(rng, 3, TAGS, out));
    set_mutant(None);
    eprintln!(
        "SequenceWithMemory resetting on failure: {} lassos, {} breaking the state constraint",
        fig.lassos, fig.state_broken
    );
    assert!(fig.state_broken > 0, "unnoticed over {} lassos", fig.lassos);
}

/// A child that `WaitValueUpdate`/`SkipUnlessUpdated` never resets keeps
/// its SUCCESS or FAILURE status between runs, so a `Sequence` under it
/// counts skipped children across runs and may answer SKIPPED although only
/// one of its children can be skipped (found in review: 100 of 2,152 runs
/// broke a node claim before the lowering allowed it).
#[test]
fn a_child_never_reset_may_answer_skipped() {
    for body in [
        "<Fallback><WaitValueUpdate entry=\"{x}\"><Sequence><RunOnce><C/></RunOnce><A/>\
         </Sequence></WaitValueUpdate><B/></Fallback>",
        "<ReactiveFallback><WaitValueUpdate entry=\"{x}\"><Sequence><RunOnce><C/></RunOnce>\
         <A/></Sequence></WaitValueUpdate><B/></ReactiveFallback>",
        "<ReactiveSequence><SkipUnlessUpdated entry=\"{x}\"><Sequence><RunOnce><C/></RunOnce>\
         <A/></Sequence></SkipUnlessUpdated><B/></ReactiveSequence>",
    ] {
        let fig = check_trees(400, 41, &[], |_, out| out.push_str(body));
        eprintln!(
            "{body}: {} runs, {} lassos, {} SKIPPED answers",
            fig.checked, fig.lassos, fig.skipped
        );
        assert!(fig.checked > 1000, "only {} runs", fig.checked);
        fig.assert_sound();
    }
}

/// The test can fail on the catalogue's newer rows: a `Loop*` lowered as
/// `KeepRunningUntilFailure` (no empty queue), a `ParallelAll` as a
/// `Parallel` (early failure) and a `WaitValueUpdate` as a
/// `SkipUnlessUpdated` (SKIPPED for RUNNING) are each caught.
#[test]
fn catalogue_nodes_lowered_as_others_are_caught() {
    for rename in [
        ("LoopInt", "KeepRunningUntilFailure"),
        ("ParallelAll", "Parallel"),
        ("WaitValueUpdate", "SkipUnlessUpdated"),
    ] {
        let fig = check(600, 7, &[rename]);
        eprintln!(
            "{} lowered as {}: {} runs, {} not logical, {} mismatched",
            rename.0, rename.1, fig.checked, fig.not_logical, fig.mismatched
        );
        assert!(
            fig.not_logical + fig.mismatched > 0,
            "{rename:?} went unnoticed over {} runs",
            fig.checked
        );
    }
}

/// The bug this simulator found: BehaviorTree.CPP 4's `SequenceWithMemory`
/// returns RUNNING after a child that succeeded within the tick (wake-up),
/// which a lowering without `@wait` (the plain `Sequence`'s) does not allow.
#[test]
fn sequence_with_memory_without_wake_up_is_caught() {
    let fig = check(1500, 7, &[("SequenceWithMemory", "Sequence")]);
    eprintln!(
        "SequenceWithMemory lowered as Sequence: {} runs, {} not logical, {} mismatched",
        fig.checked, fig.not_logical, fig.mismatched
    );
    assert!(fig.mismatched > 0, "unnoticed over {} runs", fig.checked);
}

/// Item 6 of the exact-state work: on Nav2's NavigateToPose tree
/// (`fixtures/nav2_navigator`), "the goal is eventually reached" fails
/// without an environment, and its counterexample is a physical run: the
/// BT.CPP simulator, ticking the real tree on the counterexample's word
/// (the Nav2 nodes' free choices drawn at random), runs into a lasso of its
/// hidden state on which the root never returns SUCCESS and every RUNNING
/// leaf keeps its guarantee.
#[test]
fn nav2_navigator_counterexample_is_a_physical_run() {
    use crate::decide::{Limits, Verdict, satisfiable};
    use crate::read::manifest::Project;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/nav2_navigator");
    let mut store = Store::new();
    let project = Project::load(&dir.join("btltl.toml"), &mut store).unwrap();
    let contracts = project.manifest.contracts.behaviors();
    let id = "NavigateToPoseWReplanningAndRecovery";
    let l = lower(
        &mut store,
        &project.forest,
        &contracts,
        id,
        &Options::default(),
    )
    .unwrap();
    let b = l.behavior();
    let runs = b.logical_runs(&mut store);
    let never = store.not(b.success);
    let never = store.globally(never);
    let query = store.and2(runs, never);
    // (Decided in a store of its own, as `check` does: its proposition
    // order is the formula's.)
    let mut local = Store::new();
    let q = local.import(&store, query);
    let Verdict::Sat(word) = satisfiable(&mut local, q, &Limits::default())
        .unwrap()
        .verdict
    else {
        panic!("the goal is always reached?")
    };
    let word = word.translate(&local, &store);
    let tree = project.forest.tree(id).unwrap();
    let leaves: BTreeMap<String, [Vec<bool>; 3]> = contracts
        .iter()
        .map(|(k, c)| {
            let e = |f: F| evaluate_all(&store, f, &word);
            (k.clone(), [e(c.success), e(c.failure), e(c.guarantee)])
        })
        .collect();
    let count = tree.nodes().len();
    let exact: std::collections::BTreeSet<&str> = l.exact.iter().map(|e| e.path.as_str()).collect();
    let mut physical = 0;
    for seed in 0..20 {
        let exact_flags = (0..count)
            .map(|n| exact.contains(tree.node(n).path.as_str()))
            .collect();
        let mut sim = Sim::new(tree, &leaves, exact_flags, seed);
        let (np, nc) = (word.prefix.len(), word.cycle.len());
        let mut seen: Vec<(Vec<State>, Vec<St>)> = Vec::new();
        let mut succeeded = false;
        let mut lasso = false;
        for i in 0..np + 40 * nc {
            if i >= np && (i - np) % nc == 0 {
                let snapshot = (sim.state.clone(), sim.status.clone());
                if seen.contains(&snapshot) {
                    lasso = true;
                    break;
                }
                seen.push(snapshot);
            }
            sim.pos = if i < np { i } else { np + (i - np) % nc };
            let st = sim.execute_tick(tree.root());
            succeeded |= st == St::Success;
            if st.completed() {
                sim.status[tree.root()] = St::Idle;
            }
        }
        physical += usize::from(lasso && !succeeded && sim.running_ok && !sim.aborted);
    }
    eprintln!("the counterexample replays as a physical run in {physical} of 20 draws");
    assert!(physical > 0, "never a physical run of the real tree");
}
