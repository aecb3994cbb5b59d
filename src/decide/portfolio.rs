//! Running several sound engines on one formula and taking the first answer.
//!
//! Small formulas dominate real workloads and the explicit engine answers them in
//! microseconds, so the portfolio first gives it a short head start on the
//! calling thread; only a formula that outlives the head start is raced on
//! threads of its own (each engine in a private store). All engines are sound,
//! so two answers that disagree are an internal error, never a verdict.

use super::limits::Budget;
use super::{DecideError, Engine, Stats};
use crate::ltl::{F, Lasso, Store};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The head start of the first engine, on the calling thread.
const HEAD_START: Duration = Duration::from_millis(20);

pub struct Portfolio {
    pub engines: Vec<Box<dyn Engine>>,
}

/// Decide `f` with `engine` in a private copy of the formula; a witness comes
/// back over `store`'s propositions.
fn run_isolated(
    engine: &dyn Engine,
    store: &Store,
    f: F,
    budget: &Budget,
) -> (Result<Option<Lasso>, DecideError>, Stats) {
    let mut local = Store::new();
    let g = local.import(store, f);
    let mut stats = Stats {
        engine: engine.name(),
        ..Stats::default()
    };
    let result = engine.run(&mut local, g, budget, &mut stats).map(|w| {
        w.map(|lasso| {
            let map = |letter: &Vec<u32>| -> Vec<u32> {
                let mut l: Vec<u32> = letter
                    .iter()
                    .filter_map(|&p| store.ap_lookup(local.ap_name(p)))
                    .collect();
                l.sort_unstable();
                l
            };
            Lasso {
                prefix: lasso.prefix.iter().map(map).collect(),
                cycle: lasso.cycle.iter().map(map).collect(),
            }
        })
    });
    (result, stats)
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
        let Some(first) = self.engines.first() else {
            return Err(DecideError::Internal("a portfolio without engines".into()));
        };
        // Head start: the first engine alone, briefly, on this thread.
        let head = Budget {
            deadline: Some(budget.deadline.map_or(Instant::now() + HEAD_START, |d| {
                d.min(Instant::now() + HEAD_START)
            })),
            cancel: Arc::new(AtomicBool::new(false)),
            ..budget.clone()
        };
        *stats = Stats {
            engine: first.name(),
            ..Stats::default()
        };
        match first.run(store, f, &head, stats) {
            Ok(answer) => return Ok(answer),
            Err(DecideError::WitnessRejected(m)) => return Err(DecideError::WitnessRejected(m)),
            Err(DecideError::Internal(m)) => return Err(DecideError::Internal(m)),
            Err(_) if self.engines.len() == 1 => {
                return first.run(store, f, budget, stats);
            }
            Err(_) => budget.check_time()?,
        }
        // The race: every engine on a thread of its own.
        let race = Budget {
            cancel: Arc::new(AtomicBool::new(false)),
            ..budget.clone()
        };
        let shared: &Store = store;
        let (tx, rx) = mpsc::channel();
        let results = std::thread::scope(|scope| {
            for engine in &self.engines {
                let tx = tx.clone();
                let race = &race;
                scope.spawn(move || {
                    let r = run_isolated(engine.as_ref(), shared, f, race);
                    let _ = tx.send(r);
                });
            }
            drop(tx);
            let mut results = Vec::new();
            for r in rx.iter() {
                let decided = r.0.is_ok();
                results.push(r);
                if decided {
                    race.cancel.store(true, Ordering::Relaxed);
                }
            }
            results
        });
        let decided: Vec<&(Result<Option<Lasso>, DecideError>, Stats)> =
            results.iter().filter(|(r, _)| r.is_ok()).collect();
        if let [a, b, ..] = decided[..] {
            let (ra, rb) = (a.0.as_ref().ok(), b.0.as_ref().ok());
            let sat_a = ra.is_some_and(|w| w.is_some());
            let sat_b = rb.is_some_and(|w| w.is_some());
            if sat_a != sat_b {
                return Err(DecideError::Internal(format!(
                    "engines disagree: {} says {}, {} says {}",
                    a.1.engine,
                    if sat_a { "sat" } else { "unsat" },
                    b.1.engine,
                    if sat_b { "sat" } else { "unsat" },
                )));
            }
        }
        if let Some((answer, s)) = decided.first() {
            *stats = s.clone();
            return answer.clone();
        }
        // No engine decided: report the most telling failure.
        let errors: Vec<DecideError> = results.into_iter().filter_map(|(r, _)| r.err()).collect();
        Err(errors
            .iter()
            .find(|e| {
                matches!(
                    e,
                    DecideError::Internal(_) | DecideError::WitnessRejected(_)
                )
            })
            .or_else(|| errors.iter().find(|e| **e != DecideError::Cancelled))
            .cloned()
            .unwrap_or(DecideError::Cancelled))
    }
}
