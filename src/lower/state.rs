//! Hidden state as state: the transition constraints of BehaviorTree.CPP's
//! stateful nodes (SEMANTICS.md, "Beyond the paper").
//!
//! A state proposition `m` of a node holds at an instant when the node's
//! member variable has that value *before* the instant's tick (its value at
//! the end of the previous instant). Its constraint is an initial value,
//! `false` (the constructor's value), and `G (X m <-> next_m)` with `next_m`
//! a propositional function of the instant's letter, the state, the node's
//! tick proposition and its children's outcomes: exactly what the node's C++
//! code leaves in the member at the end of the instant. A node that is not
//! ticked is either left alone or, when it was RUNNING, halted by its parent
//! in that instant (`ControlNode::haltChild`), which runs its `halt()`.

use crate::ltl::{F, Store};

/// `!m` for every state proposition, initially, and `G ⋀ (X m <-> next_m)`.
pub fn machine(store: &mut Store, transitions: &[(F, F)]) -> F {
    let initial: Vec<F> = transitions.iter().map(|&(m, _)| store.not(m)).collect();
    let initially = store.and(initial);
    let steps: Vec<F> = transitions
        .iter()
        .map(|&(m, next)| {
            let xm = store.next(m);
            store.equiv(xm, next)
        })
        .collect();
    let step = store.and(steps);
    let always = store.globally(step);
    store.and2(initially, always)
}

/// `when ? then : otherwise`, for propositional formulas.
pub fn ite(store: &mut Store, when: F, then: F, otherwise: F) -> F {
    let a = store.and2(when, then);
    let nw = store.not(when);
    let b = store.and2(nw, otherwise);
    store.or2(a, b)
}

/// The transitions of a child index kept as bits `bits[i] = i < k`: after a
/// tick that returned RUNNING (`running`), bit `i` is whether the tick got
/// past child `i` (`passed[i]`); after one that completed, false; without a
/// tick, `idle(bit)`.
pub fn index_transitions(
    store: &mut Store,
    names: &[String],
    passed: &[F],
    tick: F,
    running: F,
    idle: impl Fn(F) -> F,
) -> Vec<(F, F)> {
    names
        .iter()
        .zip(passed)
        .map(|(name, &past)| {
            let m = store.ap(name);
            let ticked = store.and2(running, past);
            (m, ite(store, tick, ticked, idle(m)))
        })
        .collect()
}

/// The running prefix conjunctions `c1`, `c1 & c2`, ... of `conds`.
pub fn prefixes(store: &mut Store, conds: &[F]) -> Vec<F> {
    let mut acc = crate::ltl::TRUE;
    conds
        .iter()
        .map(|&c| {
            acc = store.and2(acc, c);
            acc
        })
        .collect()
}

/// A deliberately wrong transition, switched on by the simulator's tests to
/// show that they catch it (never in a release build).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Mutant {
    /// `Sequence`/`Fallback` keep their index when halted.
    SequenceKeepsIndexOnHalt,
    /// `PipelineSequence` resets its index when halted (it keeps it).
    PipelineResetsOnHalt,
    /// A node halted after its tick returned RUNNING is taken as still
    /// running (`@kept` ignored).
    IgnoreKept,
    /// `RecoveryNode` never runs out of retries.
    RecoveryIgnoresRetryBound,
    /// A second tick of a child within one instant (`RecoveryNode`,
    /// `RetryUntilSuccessful`, `Repeat`) reads the state at the start of the
    /// instant, not the one its first tick left.
    RetickFromStart,
    /// `RoundRobin` stays on the child that succeeded (older Nav2).
    RoundRobinStaysOnSuccess,
    /// `RoundRobin` keeps its index and count when halted.
    RoundRobinKeepsStateOnHalt,
    /// `IfThenElse` keeps its branch when halted.
    IfThenElseKeepsBranchOnHalt,
    /// `RunOnce` forgets that it ran at an instant it is not ticked.
    RunOnceForgetsUnticked,
    /// `ParallelAll` keeps its finished children when halted.
    ParallelAllKeepsOnHalt,
    /// `Parallel` ticks every unfinished child, past the one its result
    /// was decided at (no early return).
    ParallelTicksPastItsResult,
    /// `Parallel` keeps its finished children when halted.
    ParallelKeepsOnHalt,
    /// `SequenceWithMemory` resets its index on failure and halt (as the
    /// plain `Sequence` does).
    SequenceWithMemoryResetsOnFailure,
    /// A status atom below a child ticked twice reads only the last pass
    /// (a node the last pass does not tick is taken as not ticked).
    AtomReadsLastPassOnly,
    /// A child ticked twice that keeps state across a completion is read
    /// as if it reset (`m & !again` instead of its transitions).
    TransitionReadAsReset,
    /// `RetryUntilSuccessful`/`Repeat` never run out of attempts.
    CountIgnoresBound,
    /// `RetryUntilSuccessful`/`Repeat` tick their child again whatever its
    /// status before the tick (no wake-up RUNNING).
    CountWithoutWakeUp,
}

#[cfg(test)]
thread_local! {
    static MUTANT: std::cell::Cell<Option<Mutant>> = const { std::cell::Cell::new(None) };
}

/// Whether `m` is switched on (on this thread).
pub fn mutant(m: Mutant) -> bool {
    #[cfg(test)]
    {
        MUTANT.with(|c| c.get() == Some(m))
    }
    #[cfg(not(test))]
    {
        let _ = m;
        false
    }
}

/// Switch `m` on (or everything off) for the rest of this thread.
#[cfg(test)]
pub fn set_mutant(m: Option<Mutant>) {
    MUTANT.with(|c| c.set(m));
}
