//! Running several sound engines on one formula and taking the first answer.
//!
//! Small formulas dominate real workloads and the explicit engine answers them in
//! microseconds, so the portfolio first gives it a head start of 5 ms on the
//! calling thread. A formula that outlives it is raced: the last engine (symbolic, the one that wins on
//! large tree obligations) goes on deciding on the calling thread, and each
//! other engine gets a helper thread with a private copy of the formula, but
//! only while a core is free ([`super::cores`]): the engines of all
//! obligations together stay within `--jobs`. A helper is cancelled when the
//! calling thread answers or a new decision needs its core, and is left to
//! clean up on its own thread, so the answer is not held up by it. All engines
//! are sound, so two answers that disagree are an internal error, never a
//! verdict. A satisfiable formula's witness is always the symbolic engine's
//! (it is run for one when the explicit engine answered first): the same
//! formula gives the same counterexample however the race went.

use super::cores;
use super::limits::Budget;
use super::{DecideError, Engine, Stats};
use crate::ltl::{F, Lasso, Store};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The head start of each engine but the last, in order, on the calling
/// thread (the last decides on the calling thread in the race anyway).
const HEAD_STARTS: [Duration; 1] = [Duration::from_millis(5)];

/// How long the last engine may take to find the witness shown for a
/// formula another engine found satisfiable.
const CANONICAL_WITNESS: Duration = Duration::from_secs(2);

pub struct Portfolio {
    pub engines: Vec<Arc<dyn Engine + Send>>,
}

type Answer = (Result<Option<Lasso>, DecideError>, Stats);

/// A budget that ends at `head` from now (or earlier, with the outer deadline),
/// with a cancel flag of its own.
fn head_budget(budget: &Budget, head: Duration) -> Budget {
    let end = Instant::now() + head;
    Budget {
        deadline: Some(budget.deadline.map_or(end, |d| d.min(end))),
        cancel: Arc::new(AtomicBool::new(false)),
        ..budget.clone()
    }
}

/// Errors that end the whole decision: they are bugs, not resource limits.
fn is_fatal(e: &DecideError) -> bool {
    matches!(
        e,
        DecideError::WitnessRejected(_) | DecideError::Internal(_)
    )
}

impl Engine for Portfolio {
    fn name(&self) -> &'static str {
        "portfolio"
    }

    fn run(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError> {
        if self.engines.is_empty() {
            return Err(DecideError::Internal("a portfolio without engines".into()));
        }
        // Head starts: each engine but the last alone, briefly, on this
        // thread.
        let (_, others) = self.engines.split_last().expect("checked non-empty");
        for (engine, head) in others.iter().zip(HEAD_STARTS) {
            *stats = Stats {
                engine: engine.name(),
                ..Stats::default()
            };
            match engine.run(store, f, &head_budget(budget, head), stats) {
                Ok(None) => return Ok(None),
                Ok(Some(lasso)) => return self.canonical(store, f, budget, stats, lasso).map(Some),
                Err(e) if is_fatal(&e) => return Err(e),
                Err(_) => budget.check_time()?,
            }
        }
        match self.race(store, f, budget, stats)? {
            Some(lasso) => self.canonical(store, f, budget, stats, lasso).map(Some),
            None => Ok(None),
        }
    }
}

impl Portfolio {
    /// The witness a user is shown: the last engine's (symbolic), whichever
    /// engine answered first, so that the same formula gives the same
    /// counterexample however the race went (a head start that ended in
    /// time on one machine and not on another, a helper on a free core).
    /// The other engine's `lasso` stands when the last one cannot finish;
    /// the last one finding no witness at all is a disagreement.
    fn canonical(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
        lasso: Lasso,
    ) -> Result<Lasso, DecideError> {
        let last = self.engines.last().expect("checked non-empty");
        if stats.engine == last.name() {
            return Ok(lasso);
        }
        let mut own = Stats {
            engine: last.name(),
            ..Stats::default()
        };
        // Bounded: a witness is not worth a hook's minute.
        match last.run(store, f, &head_budget(budget, CANONICAL_WITNESS), &mut own) {
            Ok(Some(canonical)) => {
                *stats = own;
                Ok(canonical)
            }
            Ok(None) => Err(DecideError::Internal(format!(
                "engines disagree: {} says sat, {} says unsat",
                stats.engine,
                last.name()
            ))),
            Err(e) if is_fatal(&e) => Err(e),
            Err(_) => Ok(lasso),
        }
    }

    /// The race after the head starts: the last engine here, the others on
    /// helper threads where a core is free.
    fn race(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError> {
        let (primary, others) = self.engines.split_last().expect("checked non-empty");
        let primary_cancel = Arc::new(AtomicBool::new(false));
        let (tx, rx) = mpsc::channel::<(Answer, Store)>();
        let mut helpers: Vec<Arc<AtomicBool>> = Vec::new();
        for engine in others {
            let cancel = Arc::new(AtomicBool::new(false));
            let Some(core) = cores::try_help(&cancel) else {
                continue;
            };
            let mut local = Store::new();
            // The same proposition order as the caller's (the symbolic
            // engine's variable order follows it).
            let mut aps = store.aps_of(f);
            aps.sort_unstable();
            for ap in aps {
                local.ap(store.ap_name(ap));
            }
            let g = local.import(store, f);
            let helper_budget = Budget {
                cancel: cancel.clone(),
                ..budget.clone()
            };
            let (engine, tx, primary_cancel) = (engine.clone(), tx.clone(), primary_cancel.clone());
            let spawned = std::thread::Builder::new()
                .stack_size(super::DECISION_STACK)
                .spawn(move || {
                    let _core = core;
                    let mut stats = Stats {
                        engine: engine.name(),
                        ..Stats::default()
                    };
                    let result = engine.run(&mut local, g, &helper_budget, &mut stats);
                    let answered = result.is_ok();
                    // The answer is sent before the calling thread is stopped, so
                    // it finds the answer once its engine returns.
                    let _ = tx.send(((result, stats), local));
                    if answered {
                        primary_cancel.store(true, Ordering::Relaxed);
                    }
                });
            // No thread (the system is out of them): no helper.
            if spawned.is_ok() {
                helpers.push(cancel);
            }
        }
        drop(tx);
        let stop_helpers = || {
            for h in &helpers {
                h.store(true, Ordering::Relaxed);
            }
        };
        *stats = Stats {
            engine: primary.name(),
            ..Stats::default()
        };
        let own = Budget {
            cancel: primary_cancel,
            ..budget.clone()
        };
        let mut failures: Vec<DecideError> = Vec::new();
        match primary.run(store, f, &own, stats) {
            Ok(answer) => {
                stop_helpers();
                // Do not wait for a helper, but one that has answered too
                // must agree.
                while let Ok(((Ok(other), other_stats), _)) = rx.try_recv() {
                    disagreement(stats.engine, &answer, other_stats.engine, &other)?;
                }
                return Ok(answer);
            }
            Err(e) if is_fatal(&e) => {
                stop_helpers();
                return Err(e);
            }
            Err(e) => failures.push(e),
        }
        // No core was free for the others: they run here, one after
        // another, with what is left of the budget (as when the race had
        // them all on threads of their own).
        if helpers.is_empty() {
            for engine in others {
                *stats = Stats {
                    engine: engine.name(),
                    ..Stats::default()
                };
                match engine.run(store, f, budget, stats) {
                    Ok(answer) => return Ok(answer),
                    Err(e) if is_fatal(&e) => return Err(e),
                    Err(e) => failures.push(e),
                }
            }
        }
        // The calling thread's engine gave up or was stopped by a helper's
        // answer: wait for the helpers.
        while let Ok(((result, s), local)) = rx.recv() {
            match result {
                Ok(answer) => {
                    stop_helpers();
                    *stats = s;
                    return Ok(answer.map(|l| l.translate(&local, store)));
                }
                Err(e) if is_fatal(&e) => {
                    stop_helpers();
                    return Err(e);
                }
                Err(e) => failures.push(e),
            }
        }
        budget.check_time()?;
        Err(failures
            .iter()
            .find(|e| **e != DecideError::Cancelled)
            .cloned()
            .unwrap_or(DecideError::Cancelled))
    }
}

/// Two sound engines that disagree are a bug.
fn disagreement(
    one: &str,
    answer: &Option<Lasso>,
    other: &str,
    other_answer: &Option<Lasso>,
) -> Result<(), DecideError> {
    if answer.is_some() == other_answer.is_some() {
        return Ok(());
    }
    let word = |w: bool| if w { "sat" } else { "unsat" };
    Err(DecideError::Internal(format!(
        "engines disagree: {one} says {}, {other} says {}",
        word(answer.is_some()),
        word(other_answer.is_some())
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decide::{Explicit, Limits, Symbolic, Verdict, satisfiable_with};
    use crate::ltl::parse;

    /// The portfolio shows the symbolic engine's witness whichever engine
    /// answered first (here the explicit one, within its head start), so
    /// the same formula gives the same counterexample on every run.
    #[test]
    fn witnesses_are_the_symbolic_engines_however_the_race_goes() {
        let formulas = [
            "F a & G F b",
            "G(a -> X b) & F a & G F !b",
            "a U (b & X c) & G F(a | c)",
            "F G a | G F(b & !a)",
            "X X a & G(a -> F !a)",
        ];
        let portfolio = Portfolio {
            engines: vec![Arc::new(Explicit), Arc::new(Symbolic)],
        };
        let limits = Limits::default();
        let mut differ = 0;
        for src in formulas {
            let witness = |engine: &dyn Engine| {
                let mut s = Store::new();
                let f = parse(&mut s, src).unwrap();
                match satisfiable_with(engine, &mut s, f, &limits)
                    .unwrap()
                    .verdict
                {
                    Verdict::Sat(lasso) => lasso,
                    Verdict::Unsat => panic!("{src} is satisfiable"),
                }
            };
            let (shown, symbolic, explicit) =
                (witness(&portfolio), witness(&Symbolic), witness(&Explicit));
            assert_eq!(shown, symbolic, "{src}");
            differ += usize::from(explicit != symbolic);
        }
        // Otherwise the test could not tell the engines' witnesses apart.
        assert!(differ > 0, "the engines give the same witnesses");
    }
}
