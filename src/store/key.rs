//! Cache keys: what a verdict depends on, hashed.
//!
//! An obligation's verdict is a function of its checks' formulas (in order,
//! with the answer each must get) and of the vacuity formula — nothing else:
//! lowering, contracts and environments are already inside those formulas,
//! and formulas are named by their Merkle content hash, which is independent
//! of the store and the process. So two obligations with equal keys are the
//! same question wherever they occur, and a key changes exactly when the
//! question does. The semantics version and the build ([`BUILD_ID`], a hash
//! of the tool's sources) are hashed in too, so a change of the decision
//! procedure never reuses old answers, even between two builds of one version.

use crate::ltl::Store;
use crate::obligation::{Expect, Obligation, Severity};

/// Bump when a change could make the same formula get another verdict or
/// another meaning (the decision procedure, the stored value's layout).
pub const SEMANTICS_VERSION: u32 = 1;

pub use crate::BUILD_ID;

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
    if ob.planning_error.is_some() || ob.planning_timeout.is_some() {
        return None;
    }
    let mut h = blake3::Hasher::new();
    h.update(b"btltl obligation\0");
    h.update(&SEMANTICS_VERSION.to_le_bytes());
    h.update(BUILD_ID.as_bytes());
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;
    use crate::obligation::{Check, Kind, Obligation};

    fn obligation(store: &mut Store, text: &str, expect: Expect) -> Obligation {
        let f = parse(store, text).unwrap();
        let mut ob = Obligation::new("spec:x".into(), Kind::Spec, None);
        ob.checks.push(Check {
            what: "w".into(),
            formula: f,
            expect,
            severity: Severity::Fails,
        });
        ob
    }

    #[test]
    fn keys_name_the_question_not_the_store_or_the_name() {
        let mut a = Store::new();
        let mut b = Store::new();
        // Different interning order, operands written the other way round.
        parse(&mut b, "z & q").unwrap();
        let oa = obligation(&mut a, "G(p -> F q) & r", Expect::Unsat);
        let ka = obligation_key(&a, &oa);
        let mut ob = obligation(&mut b, "r & G(p -> F q)", Expect::Unsat);
        ob.id = "spec:another-name".into();
        let kb = obligation_key(&b, &ob);
        assert_eq!(ka, kb);
        let oc = obligation(&mut a, "G(p -> F q) & r", Expect::Sat);
        let kc = obligation_key(&a, &oc);
        assert_ne!(ka, kc, "the expected answer is part of the question");
        let od = obligation(&mut a, "G(p -> F q) & s", Expect::Unsat);
        let kd = obligation_key(&a, &od);
        assert_ne!(ka, kd);
        let mut with_runs = obligation(&mut a, "G(p -> F q) & r", Expect::Unsat);
        with_runs.runs = Some(a.tt());
        assert_ne!(ka, obligation_key(&a, &with_runs), "vacuity is part of it");
        let mut ill = obligation(&mut a, "p", Expect::Unsat);
        ill.planning_error = Some("bad".into());
        assert_eq!(obligation_key(&a, &ill), None);
    }
}
