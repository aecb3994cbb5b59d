//! Cache keys: what a verdict depends on, hashed.
//!
//! An obligation's verdict is a function of its checks' formulas (in order,
//! with the answer each must get) and of the vacuity formula — nothing else:
//! lowering, contracts and environments are already inside those formulas,
//! and formulas are named by their Merkle content hash, which is independent
//! of the store and the process. So two obligations with equal keys are the
//! same question wherever they occur, and a key changes exactly when the
//! question does. The semantics version and the tool version are hashed in
//! too, so a change of the decision procedure never reuses old answers.

use crate::ltl::Store;
use crate::obligation::{Expect, Obligation, Severity};

/// Bump when a change could make the same formula get another verdict or
/// another meaning (the decision procedure, the stored value's layout).
pub const SEMANTICS_VERSION: u32 = 1;

/// A 32-byte blake3 digest naming one question.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Key(pub [u8; 32]);

impl Key {
    pub fn to_hex(&self) -> String {
        blake3::Hash::from_bytes(self.0).to_hex().to_string()
    }
}

/// The key of an obligation, or `None` when it is not a question at all (it
/// failed in planning).
pub fn obligation_key(store: &Store, ob: &Obligation) -> Option<Key> {
    if ob.planning_error.is_some() {
        return None;
    }
    let mut h = blake3::Hasher::new();
    h.update(b"btltl obligation\0");
    h.update(&SEMANTICS_VERSION.to_le_bytes());
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(b"\0");
    h.update(&(ob.checks.len() as u64).to_le_bytes());
    for check in &ob.checks {
        h.update(&store.hash(check.formula).0);
        h.update(&[
            match check.expect {
                Expect::Unsat => 0,
                Expect::Sat => 1,
            },
            match check.severity {
                Severity::Fails => 0,
                Severity::BadInput => 1,
            },
        ]);
    }
    match ob.runs {
        Some(runs) => {
            h.update(&[1]);
            h.update(&store.hash(runs).0);
        }
        None => {
            h.update(&[0]);
        }
    }
    Some(Key(*h.finalize().as_bytes()))
}
