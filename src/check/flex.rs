//! Carrying a proof across an edit: the flexibility theorem for subtrees that
//! have no interface contract, using the version the store has seen verified
//! in their place.
//!
//! When a spec held on a tree `T`, the store keeps a *proof record*: the shape
//! of `T`'s composition (per part: path, operator, behavior hash) under a key
//! naming the spec's question without the tree (spec name, formula,
//! environment), and every part's behavior, all in one shared formula graph
//! (linear in the tree's formulas; printed text, as before, was exponential
//! in the tree's depth). When the spec's
//! question changes because the tree did, the old and new shapes are compared:
//! if every difference lies inside one subtree `P`, and every ancestor of `P`
//! is an operator of the paper (sequence, fallback, both parallels, negation,
//! or an inlined SubTree), then `T' = T[P := P']`. If `P'` strongly refines the
//! old `P` (equal success and failure, guarantee entailment, runs contained),
//! Theorem 5.7 gives `Lg(T') ⊆ Lg(T)`, so every run of the new tree in its
//! environment satisfies the spec — without deciding the spec again. The
//! vacuity of the new tree is still decided (an empty set of runs is not a
//! proof of anything).

use crate::behavior::Behavior;
use crate::behavior::composition::{Operator, PartKind, Recall};
use crate::lower::Lowered;
use crate::ltl::Store;
use crate::ltl::portable::{Exporter, Portable};
use crate::obligation::{Check, Expect, Kind, Obligation, Severity, SpecQuestion};
use crate::store::key::{Domain, KeyBuilder};
use serde::{Deserialize, Serialize};

/// One part of a proved tree, as the proof record keeps it.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct ShapePart {
    pub path: String,
    pub op: [u8; 32],
    pub behavior: [u8; 32],
    pub children: u32,
}

/// The shape of a proved tree, with its parts' behaviors when it is a
/// record to keep.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
pub struct ProofRecord {
    pub parts: Vec<ShapePart>,
    /// The formulas of every part's behavior, one shared graph.
    pub formulas: Portable,
    /// Per part: the positions in `formulas` of its success, failure,
    /// guarantee and state constraint (empty in a shape made to compare).
    pub behaviors: Vec<[u32; 4]>,
}

/// The name of a behavior: the content hashes of its three formulas.
pub fn behavior_hash(store: &Store, b: &Behavior) -> [u8; 32] {
    let mut h = KeyBuilder::new(Domain::Behavior);
    for f in [b.success, b.failure, b.guarantee, b.state] {
        h.formula(store, f);
    }
    h.finish()
}

/// The name of what a part does with its children (store-independent: any
/// formula in it is named by content hash).
fn operator_hash(store: &Store, kind: &PartKind) -> [u8; 32] {
    let mut h = KeyBuilder::new(Domain::Operator);
    match kind {
        PartKind::Leaf => {
            h.bytes(b"leaf");
        }
        PartKind::Op(op) => {
            h.bytes(op.name().as_bytes());
            match *op {
                Operator::ParallelMOfN { m } => {
                    h.u64(m as u64);
                }
                Operator::ParallelAll { max_failures } => {
                    h.u64(max_failures as u64);
                }
                Operator::ParallelThresholds { m, failures } => {
                    h.u64(m as u64);
                    h.u64(failures as u64);
                }
                Operator::Wake {
                    was_running,
                    on_success,
                } => {
                    h.formula(store, was_running).bytes(&[u8::from(on_success)]);
                }
                Operator::Choose { guard } => {
                    h.formula(store, guard);
                }
                Operator::Recall { guard, recall } => {
                    h.formula(store, guard);
                    match recall {
                        Recall::Success => h.bytes(b"success"),
                        Recall::Failure => h.bytes(b"failure"),
                        Recall::Running => h.bytes(b"running"),
                        Recall::RunningAsSuccess => h.bytes(b"running-as-success"),
                        Recall::Outcome { success } => h.bytes(b"outcome").formula(store, success),
                        Recall::Any { success, failure } => h
                            .bytes(b"any")
                            .formula(store, success)
                            .formula(store, failure),
                    };
                }
                // (Nothing beyond the name.)
                Operator::Negation
                | Operator::Sequence
                | Operator::Fallback
                | Operator::ParallelSequence
                | Operator::ParallelFallback
                | Operator::ForceSuccess
                | Operator::ForceFailure
                | Operator::KeepRunningUntilFailure
                | Operator::Identity
                | Operator::IfThenElse => {}
            }
        }
    }
    h.finish()
}

/// Operators through which a strong refinement of a child is a strong
/// refinement of the whole (the paper's operators, Theorem 5.7; an inlined
/// SubTree is the identity). BehaviorTree.CPP extensions are left out: their
/// monotonicity is not proved.
fn monotone(kind: &PartKind) -> bool {
    matches!(
        kind,
        PartKind::Op(
            Operator::Sequence
                | Operator::Fallback
                | Operator::ParallelSequence
                | Operator::ParallelFallback
                | Operator::Negation
                | Operator::Identity
        )
    )
}

/// Each part's position: the child indices from the root (`r/0/2`). Unlike
/// node paths these do not name the nodes, so swapping one leaf for another
/// changes one position, not a leaf and its siblings' names.
fn positions(tree: &Lowered) -> Vec<String> {
    let parts = tree.composition.parts();
    let mut pos = vec![String::new(); parts.len()];
    if parts.is_empty() {
        return pos;
    }
    pos[tree.composition.root()] = "r".to_string();
    // Parents come after their children: walk backwards.
    for i in (0..parts.len()).rev() {
        for (j, &c) in parts[i].children.iter().enumerate() {
            pos[c] = format!("{}/{j}", pos[i]);
        }
    }
    pos
}

/// The shape of a lowered tree, in part order (children before parents),
/// without the behaviors: what a new tree is compared by.
pub fn shape(store: &Store, tree: &Lowered) -> ProofRecord {
    let parts = tree
        .composition
        .parts()
        .iter()
        .zip(positions(tree))
        .map(|(p, path)| ShapePart {
            path,
            op: operator_hash(store, &p.kind),
            behavior: behavior_hash(store, &p.behavior),
            children: p.children.len() as u32,
        })
        .collect();
    ProofRecord {
        parts,
        formulas: Portable::default(),
        behaviors: Vec::new(),
    }
}

/// The proof record of a tree: its shape and every part's behavior.
pub fn record(store: &Store, tree: &Lowered) -> ProofRecord {
    let mut record = shape(store, tree);
    let mut out = Exporter::new(store);
    record.behaviors = tree
        .composition
        .parts()
        .iter()
        .map(|p| {
            let b = p.behavior;
            [b.success, b.failure, b.guarantee, b.state].map(|f| out.export(f))
        })
        .collect();
    record.formulas = out.finish();
    record
}

/// The behavior of part `part` of a stored record, read into `store`, if the
/// record holds it and it is the behavior the shape names (a record that
/// does not decode to what it claims is no record).
pub fn read_behavior(store: &mut Store, record: &ProofRecord, part: usize) -> Option<Behavior> {
    let at = record.behaviors.get(part)?;
    let made = record.formulas.import(store)?;
    let [s, f, g, st] = at.map(|i| made.get(i as usize).copied());
    let b = Behavior {
        success: s?,
        failure: f?,
        guarantee: g?,
        state: st?,
    };
    (behavior_hash(store, &b) == record.parts.get(part)?.behavior).then_some(b)
}

fn is_within(path: &str, ancestor: &str) -> bool {
    path == ancestor
        || (path.len() > ancestor.len()
            && path.starts_with(ancestor)
            && path.as_bytes()[ancestor.len()] == b'/')
}

/// Where the new tree differs from the proved one, if that is inside one
/// subtree that the theorem lets us swap: `(part index in the new tree,
/// part index of the old subtree at that path in the record)`. `None` when the trees are
/// equal, differ in more places, or the change is not under monotone
/// operators only.
pub fn changed_subtree(
    old: &ProofRecord,
    new: &Lowered,
    new_shape: &ProofRecord,
) -> Option<(usize, usize)> {
    use std::collections::BTreeMap;
    let old_by_path: BTreeMap<&str, &ShapePart> =
        old.parts.iter().map(|p| (p.path.as_str(), p)).collect();
    let new_by_path: BTreeMap<&str, &ShapePart> = new_shape
        .parts
        .iter()
        .map(|p| (p.path.as_str(), p))
        .collect();
    let differs = |a: &ShapePart, b: &ShapePart| {
        a.op != b.op || a.behavior != b.behavior || a.children != b.children
    };
    // Paths that changed, appeared or disappeared.
    let mut changed: Vec<&str> = Vec::new();
    for p in &new_shape.parts {
        match old_by_path.get(p.path.as_str()) {
            Some(o) if !differs(o, p) => {}
            _ => changed.push(&p.path),
        }
    }
    for p in &old.parts {
        if !new_by_path.contains_key(p.path.as_str()) {
            changed.push(&p.path);
        }
    }
    if changed.is_empty() {
        return None;
    }
    // The deepest part P of the new tree such that every change is within P
    // or is an ancestor of P (ancestors change when P does): walk up from the
    // first changed part (children come before parents).
    let part_at: BTreeMap<&str, usize> = new_shape
        .parts
        .iter()
        .enumerate()
        .map(|(i, p)| (p.path.as_str(), i))
        .collect();
    // Only removals have no part in the new tree; their parents changed too.
    let start = changed.iter().find_map(|c| part_at.get(c).copied())?;
    let comp = &new.composition;
    let mut candidate = Some(start);
    while let Some(part) = candidate {
        let path = new_shape.parts[part].path.as_str();
        if changed
            .iter()
            .all(|c| is_within(c, path) || is_within(path, c))
        {
            break;
        }
        candidate = comp.part(part).parent;
    }
    let p = candidate?;
    // Swapping the root gains nothing over deciding the spec.
    let route = comp.route(p);
    if route.len() < 2 {
        return None;
    }
    // Every ancestor: the same operator over the same number of children, and
    // one the theorem covers. (Its other children are unchanged: they are not
    // within P, so they are not in `changed`.)
    for &a in &route[..route.len() - 1] {
        let path = new_shape.parts[a].path.as_str();
        let o = old_by_path.get(path)?;
        let n = new_by_path.get(path)?;
        if o.op != n.op || o.children != n.children || !monotone(&comp.part(a).kind) {
            return None;
        }
    }
    let path = new_shape.parts[p].path.as_str();
    let old_p = old.parts.iter().position(|o| o.path == path)?;
    Some((p, old_p))
}

/// The obligation "the new subtree at `path` strongly refines the one the
/// spec was proved with", with the spec's runs for the vacuity check.
pub fn carry_obligation(
    store: &mut Store,
    spec: &Obligation,
    path: &str,
    new: Behavior,
    old: Behavior,
) -> Obligation {
    let mut checks = Vec::new();
    let s_differ = store.xor(new.success, old.success);
    let f_differ = store.xor(new.failure, old.failure);
    checks.push(Check {
        what: format!("{path}: the success condition is the proved version's"),
        formula: s_differ,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    checks.push(Check {
        what: format!("{path}: the failure condition is the proved version's"),
        formula: f_differ,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    let new_runs = new.logical_runs(store);
    let old_runs = old.logical_runs(store);
    let not_old = store.not(old_runs);
    let contained = store.and2(new_runs, not_old);
    checks.push(Check {
        what: format!("{path}: every logical run is one of the proved version"),
        formula: contained,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    let not_g = store.not(old.guarantee);
    let entail = store.and2(new.guarantee, not_g);
    checks.push(Check {
        what: format!("{path}: the guarantee entails the proved version's (strong)"),
        formula: entail,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    Obligation {
        id: format!("carry:{}:{path}", spec.id.trim_start_matches("spec:")),
        kind: Kind::Refinement,
        pos: spec.pos.clone(),
        checks,
        runs: spec.runs,
        shared_runs: None,
        runs_parts: None,
        tree: spec.tree.clone(),
        shown: vec![new.success, new.failure, new.guarantee],
        notes: Vec::new(),
        tree_notes: Default::default(),
        planning_error: None,
        planning_timeout: None,
        spec: None,
    }
}

/// The key of a spec's question without its tree: name, formula, environment.
pub fn proof_key(store: &Store, spec: &Obligation, q: &SpecQuestion) -> [u8; 32] {
    let mut h = KeyBuilder::new(Domain::ProofRecord);
    h.text(&spec.id)
        .formula(store, q.phi)
        .formula(store, q.env_runs);
    h.finish()
}
