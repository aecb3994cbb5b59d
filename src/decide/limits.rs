//! Resource limits: wall-clock deadline, state and BDD-node ceilings, and
//! cancellation (so a portfolio can stop the engine that lost the race).

use super::DecideError;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Which engine decides.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum EngineChoice {
    Explicit,
    Symbolic,
    /// Both, first answer wins (the explicit one gets a short head start).
    #[default]
    Portfolio,
}

/// What a caller allows one decision to use, and which engine it uses.
#[derive(Clone, Debug)]
pub struct Limits {
    pub engine: EngineChoice,
    pub timeout: Option<Duration>,
    /// A moment no decision under these limits runs past, whatever its
    /// timeout: an obligation's several decisions share one timeout
    /// ([`Limits::from_now`]).
    pub deadline: Option<Instant>,
    /// Most automaton states an explicit engine may create.
    pub max_states: usize,
    /// Most BDD nodes any one engine may allocate.
    pub max_bdd_nodes: usize,
}

impl Default for Limits {
    /// Sane for a pre-commit hook: bounded memory (a few GiB at most), no timeout
    /// unless one is asked for.
    fn default() -> Self {
        Limits {
            engine: EngineChoice::Portfolio,
            timeout: None,
            deadline: None,
            max_states: 5_000_000,
            max_bdd_nodes: 10_000_000,
        }
    }
}

impl Limits {
    /// These limits with the timeout counted from now: every decision made
    /// under the result ends by `now + timeout` (or the earlier deadline).
    pub fn from_now(&self) -> Limits {
        let mut limits = self.clone();
        if let Some(t) = self.timeout {
            let end = Instant::now() + t;
            limits.deadline = Some(self.deadline.map_or(end, |d| d.min(end)));
        }
        limits
    }
}

/// The running form of [`Limits`]: an absolute deadline and a cancel flag.
#[derive(Clone, Debug)]
pub struct Budget {
    pub deadline: Option<Instant>,
    pub max_states: usize,
    pub max_bdd_nodes: usize,
    pub cancel: Arc<AtomicBool>,
}

impl Budget {
    pub fn start(limits: &Limits) -> Self {
        Budget {
            deadline: limits.from_now().deadline,
            max_states: limits.max_states,
            max_bdd_nodes: limits.max_bdd_nodes,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Timeout, cancellation or the process's memory budget
    /// ([`crate::memory`]), checked by engines at regular points.
    pub fn check_time(&self) -> Result<(), DecideError> {
        if self.cancel.load(Ordering::Relaxed) {
            return Err(DecideError::Cancelled);
        }
        if let Some(bytes) = crate::memory::over_budget() {
            return Err(DecideError::MemoryLimit(bytes));
        }
        match self.deadline {
            Some(d) if Instant::now() >= d => Err(DecideError::Timeout),
            _ => Ok(()),
        }
    }

    pub fn check_states(&self, states: usize) -> Result<(), DecideError> {
        if states > self.max_states {
            Err(DecideError::StateLimit(self.max_states))
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_from_now_share_one_timeout_between_decisions() {
        let limits = Limits {
            timeout: Some(Duration::from_millis(50)),
            ..Limits::default()
        };
        let shared = limits.from_now();
        std::thread::sleep(Duration::from_millis(60));
        // A decision started now gets the whole timeout of its own ...
        assert_eq!(Budget::start(&limits).check_time(), Ok(()));
        // ... but not under the obligation's limits, whose time has passed.
        assert_eq!(
            Budget::start(&shared).check_time(),
            Err(DecideError::Timeout)
        );
        // The earlier of two deadlines holds.
        let later = Limits {
            timeout: Some(Duration::from_secs(60)),
            ..shared.clone()
        };
        assert_eq!(later.from_now().deadline, shared.deadline);
        // No timeout, no deadline.
        assert_eq!(Limits::default().from_now().deadline, None);
    }
}
