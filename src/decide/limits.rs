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
            max_states: 5_000_000,
            max_bdd_nodes: 10_000_000,
        }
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
            deadline: limits.timeout.map(|t| Instant::now() + t),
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
