//! Planning memoised per unit (a spec, or an interface contract's refinement
//! check): a unit whose inputs did not change is not lowered again.
//!
//! Lowering a spec's tree is a pure function of a few things: the spec
//! (name, tree, formula, environment), the documents of the trees it reached,
//! the contracts and `<TreeNodesModel>` entries it looked up (found or not),
//! and the tool. `lower::Reads` records every lookup; a *plan record* keeps,
//! under a key naming the spec, the fingerprint of those inputs and what the
//! planning produced that a report needs (ids, cache keys, messages, notes).
//! When the fingerprint of the recorded reads is unchanged and every
//! obligation's verdict is in the store as a pass (`holds` or `vacuous`: no
//! counterexample to explain on a tree), the spec is answered from the record
//! and its tree is not lowered. Anything else plans the spec as usual. An
//! interface's check is the same with the contract (behavior, refinement kind,
//! environment) in place of the spec, and its subtree's body as the tree.

use crate::behavior::Behavior;
use crate::lower::Reads;
use crate::ltl::Store;
use crate::obligation::{Check, Expect, Kind, Obligation, Severity, Unit};
use crate::read::manifest::{Project, RefinementKind};
use crate::store::key::{Domain, KeyBuilder};
use crate::tree::Category;
use serde::{Deserialize, Serialize};

/// What the report needs of one planned obligation.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct LiteObligation {
    pub id: String,
    /// `spec` (`pre:` obligations are specs too).
    pub kind: String,
    pub key: [u8; 32],
    /// The checks' descriptions, in order.
    pub whats: Vec<String>,
    pub notes: Vec<String>,
    pub tree_notes: crate::obligation::TreeNotes,
    /// The `interface:` obligations its proof relies on.
    pub interfaces: Vec<String>,
    pub has_runs: bool,
}

/// A spec's planning, as remembered.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct PlanRecord {
    pub fingerprint: [u8; 32],
    pub reads: Reads,
    pub obligations: Vec<LiteObligation>,
}

fn behavior_bytes(h: &mut KeyBuilder, store: &Store, b: &Behavior) {
    for f in [b.success, b.failure, b.guarantee] {
        h.formula(store, f);
    }
}

/// The key of a unit's plan record: everything its planning used besides
/// what [`fingerprint`] covers (the spec, or the interface contract itself).
pub fn record_key(store: &Store, project: &Project, unit: &Unit, strict: bool) -> [u8; 32] {
    let m = &project.manifest;
    let mut h = KeyBuilder::new(Domain::PlanRecord);
    h.bytes(&[strict as u8]);
    h.bytes(&[project.manifest.tick as u8]);
    let environment = |h: &mut KeyBuilder, name: Option<&str>| match name {
        Some(e) => {
            h.text(e);
            match m.contracts.environments.get(e) {
                Some(env) => behavior_bytes(h, store, &env.behavior),
                None => {
                    h.bytes(b"no such environment");
                }
            }
        }
        None => {
            h.bytes(b"no environment");
        }
    };
    match unit {
        Unit::Spec(index) => {
            let spec = &m.specs[*index];
            h.text(&spec.name);
            h.text(&spec.tree.value);
            h.formula(store, spec.formula.formula);
            environment(&mut h, spec.environment.as_ref().map(|e| e.value.as_str()));
        }
        Unit::Interface(key) => {
            h.text("interface");
            h.text(key);
            match m.contracts.contracts.get(key) {
                Some(c) => {
                    behavior_bytes(&mut h, store, &c.behavior);
                    h.bytes(&[match c.refinement.as_ref().map(|k| k.value) {
                        None | Some(RefinementKind::Strong) => 1,
                        Some(RefinementKind::Weak) => 2,
                    }]);
                    environment(&mut h, c.environment.as_ref().map(|e| e.value.as_str()));
                }
                None => {
                    h.bytes(b"no such contract");
                }
            }
        }
    }
    h.finish()
}

/// The fingerprint of what `reads` looked up, in the project as it is now.
pub fn fingerprint(store: &Store, project: &Project, reads: &Reads) -> [u8; 32] {
    let m = &project.manifest;
    let forest = &project.forest;
    let mut h = KeyBuilder::new(Domain::PlanReads);
    // Every file defining the ID: which of them a name resolves to depends
    // on all of them.
    let tree_doc = |h: &mut KeyBuilder, id: &str| {
        let defining = forest.defining(id);
        if defining.is_empty() {
            h.bytes(b"-");
        }
        for (name, d) in defining {
            h.bytes(b"T");
            h.text(name);
            h.bytes(&d.content);
        }
    };
    h.u64(reads.contracts.len() as u64);
    for key in &reads.contracts {
        h.text(key);
        // `ID[`: the instance contracts of the ID, whichever there are.
        if key.ends_with('[') {
            for (k, c) in m.contracts.contracts.range(key.clone()..) {
                if !k.starts_with(key.as_str()) {
                    break;
                }
                h.text(k);
                behavior_bytes(&mut h, store, &c.behavior);
            }
            continue;
        }
        match m.contracts.contracts.get(key) {
            Some(c) => {
                h.bytes(b"C");
                behavior_bytes(&mut h, store, &c.behavior);
                // An interface's kind decides its notes and `pre:` obligations.
                h.bytes(&[match c.refinement.as_ref().map(|k| k.value) {
                    None => 0,
                    Some(RefinementKind::Strong) => 1,
                    Some(RefinementKind::Weak) => 2,
                }]);
                h.text(c.environment.as_ref().map_or("", |e| e.value.as_str()));
            }
            None => {
                h.bytes(b"-");
            }
        }
        // Whether the key also names a tree makes it an interface.
        tree_doc(&mut h, key);
    }
    h.u64(reads.trees.len() as u64);
    for id in &reads.trees {
        h.text(id);
        tree_doc(&mut h, id);
    }
    h.u64(reads.models.len() as u64);
    for id in &reads.models {
        h.text(id);
        match forest.model(id) {
            Some(model) => h.text(match model.category {
                Category::Action => "Action",
                Category::Condition => "Condition",
                Category::Control => "Control",
                Category::Decorator => "Decorator",
                Category::SubTree => "SubTree",
            }),
            None => h.bytes(b"-"),
        };
    }
    h.finish()
}

/// The record of a planned spec: its obligations (the spec and its `pre:`
/// obligations) with their keys.
pub fn record(
    store: &Store,
    project: &Project,
    reads: &Reads,
    planned: &[(&Obligation, [u8; 32], Vec<String>)],
) -> PlanRecord {
    PlanRecord {
        fingerprint: fingerprint(store, project, reads),
        reads: reads.clone(),
        obligations: planned
            .iter()
            .map(|(ob, key, interfaces)| LiteObligation {
                id: ob.id.clone(),
                kind: ob.kind.name().to_string(),
                key: *key,
                whats: ob.checks.iter().map(|c| c.what.clone()).collect(),
                notes: ob.notes.clone(),
                tree_notes: ob.tree_notes.clone(),
                interfaces: interfaces.clone(),
                has_runs: ob.runs.is_some(),
            })
            .collect(),
    }
}

/// An obligation standing for a remembered one, good for explaining a pass
/// (its checks' formulas are placeholders and are never decided).
pub fn stand_in(
    store: &Store,
    lite: &LiteObligation,
    project: &Project,
    unit: &Unit,
) -> Obligation {
    let m = &project.manifest;
    let (kind, pos) = match unit {
        Unit::Spec(index) => (Kind::Spec, Some(m.specs[*index].pos.clone())),
        Unit::Interface(key) => (
            Kind::Refinement,
            m.contracts.contracts.get(key).map(|c| c.pos.clone()),
        ),
    };
    let mut ob = Obligation::new(lite.id.clone(), kind, pos);
    ob.checks = lite
        .whats
        .iter()
        .map(|w| Check {
            what: w.clone(),
            formula: store.tt(),
            expect: Expect::Unsat,
            severity: Severity::Fails,
        })
        .collect();
    ob.notes = lite.notes.clone();
    ob.tree_notes = lite.tree_notes.clone();
    ob
}
