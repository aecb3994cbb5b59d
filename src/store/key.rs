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

/// What a key names: each kind of cached value has a domain of its own, so
/// keys of two kinds never collide, whatever their fields.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Domain {
    /// An obligation's verdict ([`obligation_key`]).
    Obligation,
    /// A unit's plan record (`check::memo::record_key`).
    PlanRecord,
    /// What a plan's lowering read, in the project as it is now
    /// (`check::memo::fingerprint`).
    PlanReads,
    /// A spec's proof record (`check::flex::proof_key`).
    ProofRecord,
    /// A behavior, by its formulas (`check::flex::behavior_hash`).
    Behavior,
    /// What a composition part does with its children.
    Operator,
    /// A contract file's parse (`read::memo::contracts_key`).
    ParsedContracts,
    /// A tree file's outline (`read::memo::outline_key`).
    Outline,
}

impl Domain {
    fn name(self) -> &'static str {
        match self {
            Domain::Obligation => "obligation",
            Domain::PlanRecord => "plan record",
            Domain::PlanReads => "plan reads",
            Domain::ProofRecord => "proof record",
            Domain::Behavior => "behavior",
            Domain::Operator => "operator",
            Domain::ParsedContracts => "parsed contracts",
            Domain::Outline => "outline",
        }
    }
}

/// The one way a cache key is made: the domain, the semantics version and
/// the build first, then the fields, each prefixed with its length, so that
/// two different lists of fields never feed the hash the same bytes.
pub struct KeyBuilder(blake3::Hasher);

impl KeyBuilder {
    pub fn new(domain: Domain) -> Self {
        let mut k = KeyBuilder(blake3::Hasher::new());
        k.text("btltl key")
            .text(domain.name())
            .u64(u64::from(SEMANTICS_VERSION))
            .text(BUILD_ID);
        k
    }

    /// A field of bytes.
    pub fn bytes(&mut self, b: &[u8]) -> &mut Self {
        self.0.update(&(b.len() as u64).to_le_bytes());
        self.0.update(b);
        self
    }

    /// A field of text.
    pub fn text(&mut self, s: &str) -> &mut Self {
        self.bytes(s.as_bytes())
    }

    /// A number.
    pub fn u64(&mut self, n: u64) -> &mut Self {
        self.bytes(&n.to_le_bytes())
    }

    /// A formula, by its content hash (independent of the store).
    pub fn formula(&mut self, store: &Store, f: crate::ltl::F) -> &mut Self {
        self.bytes(&store.hash(f).0)
    }

    /// The key.
    pub fn finish(&self) -> [u8; 32] {
        *self.0.finalize().as_bytes()
    }
}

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
    let mut h = KeyBuilder::new(Domain::Obligation);
    h.u64(ob.checks.len() as u64);
    for check in &ob.checks {
        h.formula(store, check.formula).bytes(&[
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
        Some(runs) => h.bytes(&[1]).formula(store, runs),
        None => h.bytes(&[0]),
    };
    Some(Key(h.finish()))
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
    fn one_key_builder_frames_every_field_and_separates_domains() {
        let key = |domain: Domain, fields: &[&str]| {
            let mut k = KeyBuilder::new(domain);
            for f in fields {
                k.text(f);
            }
            k.finish()
        };
        let ab_c = key(Domain::PlanRecord, &["ab", "c"]);
        assert_eq!(ab_c, key(Domain::PlanRecord, &["ab", "c"]));
        assert_ne!(ab_c, key(Domain::PlanRecord, &["a", "bc"]));
        assert_ne!(ab_c, key(Domain::PlanRecord, &["abc"]));
        assert_ne!(ab_c, key(Domain::PlanRecord, &["ab", "c", ""]));
        assert_ne!(ab_c, key(Domain::ProofRecord, &["ab", "c"]));
        // (A name that holds the old separator cannot pose as two fields.)
        assert_ne!(
            key(Domain::ProofRecord, &["a\0b"]),
            key(Domain::ProofRecord, &["a", "b"])
        );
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
