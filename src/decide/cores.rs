//! How many engine threads may run at once, over every decision of the
//! process: no more than the jobs (`--jobs`, the size of rayon's global
//! pool).
//!
//! Every decision holds a core for as long as it runs, on the thread that
//! asked for it. A portfolio race adds a helper thread for a second engine
//! only when a core is free, and gives that core back the moment a new
//! decision needs it: the helper is cancelled (its engine polls the flag and
//! stops within milliseconds). A pre-commit hook on a busy laptop then runs
//! as many engines as it was given jobs, and the losing engine of a race
//! never slows down the other obligations.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// Who holds the cores.
struct Ledger {
    busy: usize,
    /// Cancel flags of the running helpers, oldest first.
    helpers: Vec<(u64, Arc<AtomicBool>)>,
    next_id: u64,
}

impl Ledger {
    const fn new() -> Self {
        Ledger {
            busy: 0,
            helpers: Vec::new(),
            next_id: 0,
        }
    }

    /// A decision takes a core; when none is free, the youngest helper is
    /// told to give its core back.
    fn enter(&mut self, total: usize) {
        self.busy += 1;
        if self.busy > total {
            // The youngest helper still running (one already told to stop,
            // its race over, gives its core back on its own).
            while let Some((_, cancel)) = self.helpers.pop() {
                if !cancel.swap(true, Ordering::Relaxed) {
                    break;
                }
            }
        }
    }

    /// A helper takes a free core, if there is one.
    fn try_help(&mut self, total: usize, cancel: &Arc<AtomicBool>) -> Option<u64> {
        if self.busy >= total {
            return None;
        }
        self.busy += 1;
        let id = self.next_id;
        self.next_id += 1;
        self.helpers.push((id, cancel.clone()));
        Some(id)
    }

    fn leave(&mut self, helper: Option<u64>) {
        self.busy = self.busy.saturating_sub(1);
        if let Some(id) = helper {
            self.helpers.retain(|(h, _)| *h != id);
        }
    }
}

static LEDGER: Mutex<Ledger> = Mutex::new(Ledger::new());

fn ledger() -> std::sync::MutexGuard<'static, Ledger> {
    // A panic while the lock is held leaves counts that are still usable.
    LEDGER.lock().unwrap_or_else(|e| e.into_inner())
}

/// The number of cores: the size of rayon's global pool.
pub fn total() -> usize {
    rayon::current_num_threads().max(1)
}

/// A core held by a decision or a helper; given back on drop.
pub struct Held {
    helper: Option<u64>,
}

impl Drop for Held {
    fn drop(&mut self) {
        ledger().leave(self.helper);
    }
}

/// Take a core for a decision on the calling thread. Always granted: when
/// every core is busy, the youngest helper is cancelled to make room.
pub fn enter() -> Held {
    ledger().enter(total());
    Held { helper: None }
}

/// A core for a helper thread, if one is free; `cancel` is set when a
/// decision needs the core back.
pub fn try_help(cancel: &Arc<AtomicBool>) -> Option<Held> {
    let helper = ledger().try_help(total(), cancel)?;
    Some(Held {
        helper: Some(helper),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers_get_free_cores_only_and_yield_them_to_decisions() {
        let mut l = Ledger::new();
        let (a, b) = (
            Arc::new(AtomicBool::new(false)),
            Arc::new(AtomicBool::new(false)),
        );
        l.enter(3);
        let first = l.try_help(3, &a).expect("a free core");
        let second = l.try_help(3, &b).expect("the last free core");
        assert!(l.try_help(3, &a).is_none(), "no core is free");
        // A new decision takes the youngest helper's core.
        l.enter(3);
        assert!(b.load(Ordering::Relaxed) && !a.load(Ordering::Relaxed));
        l.leave(Some(second));
        // With every core held by decisions, the older helper goes too.
        l.enter(3);
        assert!(a.load(Ordering::Relaxed));
        l.leave(Some(first));
        for _ in 0..3 {
            l.leave(None);
        }
        assert_eq!(l.busy, 0);
        assert!(l.helpers.is_empty());
        let c = Arc::new(AtomicBool::new(false));
        assert!(l.try_help(3, &c).is_some(), "cores come back");
    }
}
