//! Running several sound engines on one formula and taking the first answer.
//!
//! Small formulas dominate real workloads and the explicit engine answers them in
//! microseconds, so the portfolio first gives each engine in turn a short head
//! start on the calling thread (explicit, then symbolic); only a formula that
//! outlives both is raced on threads of their own, each engine on a private copy
//! of the formula. The loser is cancelled and left to clean up on its own thread,
//! so the answer is not held up by it. All engines are sound, so two answers
//! that disagree are an internal error, never a verdict.

use super::limits::Budget;
use super::{DecideError, Engine, Stats};
use crate::ltl::{F, Lasso, Store};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The head start of each engine, in order, on the calling thread.
const HEAD_STARTS: [Duration; 2] = [Duration::from_millis(5), Duration::from_millis(100)];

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
        // Head starts: each engine alone, briefly, on this thread.
        for (engine, head) in self.engines.iter().zip(HEAD_STARTS) {
            *stats = Stats {
                engine: engine.name(),
                ..Stats::default()
            };
            match engine.run(store, f, &head_budget(budget, head), stats) {
                Ok(answer) => return Ok(answer),
                Err(e) if is_fatal(&e) => return Err(e),
                Err(_) => budget.check_time()?,
            }
        }
        // The race: every engine on a thread of its own, on a private store.
        let cancel = Arc::new(AtomicBool::new(false));
        let race = Budget {
            cancel: cancel.clone(),
            ..budget.clone()
        };
        let (tx, rx) = mpsc::channel::<(Answer, Store)>();
        for engine in &self.engines {
            let mut local = Store::new();
            // The same proposition order as the caller's (the symbolic
            // engine's variable order follows it).
            let mut aps = store.aps_of(f);
            aps.sort_unstable();
            for ap in aps {
                local.ap(store.ap_name(ap));
            }
            let g = local.import(store, f);
            let (engine, race, tx) = (engine.clone(), race.clone(), tx.clone());
            std::thread::spawn(move || {
                let mut stats = Stats {
                    engine: engine.name(),
                    ..Stats::default()
                };
                let result = engine.run(&mut local, g, &race, &mut stats);
                let _ = tx.send(((result, stats), local));
            });
        }
        drop(tx);
        let mut failures: Vec<DecideError> = Vec::new();
        while let Ok(((result, s), local)) = rx.recv() {
            match result {
                Ok(answer) => {
                    cancel.store(true, Ordering::Relaxed);
                    let answer = answer.map(|l| l.translate(&local, store));
                    // Do not wait for the loser, but if it has already answered
                    // too, the two answers must agree.
                    while let Ok(((Ok(other), other_stats), _)) = rx.try_recv() {
                        if other.is_some() != answer.is_some() {
                            let word = |w: bool| if w { "sat" } else { "unsat" };
                            return Err(DecideError::Internal(format!(
                                "engines disagree: {} says {}, {} says {}",
                                s.engine,
                                word(answer.is_some()),
                                other_stats.engine,
                                word(other.is_some())
                            )));
                        }
                    }
                    *stats = s;
                    return Ok(answer);
                }
                Err(e) if is_fatal(&e) => return Err(e),
                Err(e) => failures.push(e),
            }
        }
        Err(failures
            .iter()
            .find(|e| **e != DecideError::Cancelled)
            .cloned()
            .unwrap_or(DecideError::Cancelled))
    }
}
