//! From a manifest (or a one-off `verify`) to the list of obligations.

use super::{Check, Expect, Kind, Obligation, Severity};
use crate::behavior::Behavior;
use crate::lower::{self, LowerError, Lowered, Options, Origin};
use crate::ltl::{F, Store};
use crate::read::manifest::{Project, RefinementKind};
use crate::source::SourcePos;
use std::collections::BTreeMap;
use std::sync::Arc;

/// A part of the plan that is planned, or remembered, as a whole: one
/// spec (its own obligation and its `pre:` obligations), or one interface
/// contract's refinement check.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Unit {
    /// By manifest index.
    Spec(usize),
    /// By contract key (a tree ID).
    Interface(String),
}

/// The obligations of a project, in a deterministic order.
pub struct Plan {
    pub obligations: Vec<Obligation>,
    /// Units left out on request (`plan_project_skipping`): (the index in
    /// `obligations` where theirs would have started, the unit), in plan
    /// order.
    pub skipped: Vec<(usize, Unit)>,
    /// For each obligation, the unit it belongs to (contract and explicit
    /// refinement obligations belong to none).
    pub unit_of: Vec<Option<Unit>>,
}

/// `G(s | f | g)` of an optional environment (`true` when there is none).
fn environment_runs(store: &mut Store, env: Option<&Behavior>) -> F {
    match env {
        Some(e) => e.logical_runs(store),
        None => store.tt(),
    }
}

/// The spec obligation: `G(Bs|Bf|Bg) & G(Es|Ef|Eg) & !φ` must be unsatisfiable.
#[allow(clippy::too_many_arguments)]
fn spec_obligation(
    store: &mut Store,
    id: String,
    pos: Option<SourcePos>,
    lowered: Arc<Lowered>,
    env: Option<&Behavior>,
    env_name: Option<&str>,
    phi: F,
    interfaces: &BTreeMap<String, RefinementKind>,
) -> Obligation {
    let mut ob = Obligation::new(id, Kind::Spec, pos);
    let b = lowered.behavior();
    let tree_runs = b.logical_runs(store);
    let env_runs = environment_runs(store, env);
    // Status atoms ("NODE:running", ...) in the spec or the environment are
    // defined over the tree's nodes.
    let atoms = match lowered.status_definitions(store, &[phi, env_runs]) {
        Ok(d) => d,
        Err(e) => {
            ob.planning_error = Some(e);
            return ob;
        }
    };
    let base = store.and2(tree_runs, env_runs);
    let runs = store.and2(base, atoms.formula);
    let not_phi = store.not(phi);
    let query = store.and2(runs, not_phi);
    ob.checks.push(Check {
        what: "every logical run of the tree in its environment satisfies the spec".into(),
        formula: query,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    ob.runs = Some(runs);
    ob.runs_parts = Some((base, atoms.formula));
    // A proof carried across an edit (Theorem 5.7) says nothing of the
    // statuses of nodes inside the edited subtree: specs over status atoms
    // are always decided.
    if !atoms.any {
        ob.spec = Some(super::SpecQuestion { phi, env_runs });
    }
    ob.notes.extend(atoms.notes);
    ob.shown = vec![phi, b.success, b.failure, b.guarantee];
    if let Some(e) = env {
        ob.shown.extend([e.success, e.failure, e.guarantee]);
    }
    if let Some(name) = env_name {
        ob.notes.push(format!("environment: {name}"));
    }
    let mut lines = Vec::new();
    for leaf in &lowered.defaulted {
        lines.push(super::TreeNote {
            text: format!(
                "leaf {} has no contract: default behavior over fresh propositions {} ({})",
                leaf.path,
                leaf.propositions.join(", "),
                leaf.pos
            ),
            path: leaf.path.clone(),
            pos: leaf.pos.clone(),
        });
    }
    for a in &lowered.abstractions {
        lines.push(super::TreeNote {
            text: format!(
                "abstraction: {} {} ({}): {}; fresh propositions {}",
                a.id,
                a.path,
                a.pos,
                a.how,
                a.propositions.join(", ")
            ),
            path: a.path.clone(),
            pos: a.pos.clone(),
        });
    }
    ob.tree_notes = super::TreeNotes {
        tree: lowered.tree.clone(),
        summary: tree_summary(&lowered),
        lines,
        display: lowered.display_paths(),
    };
    for node in &lowered.nodes {
        if let Origin::Interface { tree } = &node.origin {
            let kind = interfaces
                .get(tree)
                .copied()
                .unwrap_or(RefinementKind::Strong);
            let proved = format!("refinement proved by interface:{tree}");
            match kind {
                RefinementKind::Strong => ob.notes.push(format!(
                    "{} is abstracted by the interface contract of {tree} ({proved}; strong, so the spec carries over to the implementation)",
                    node.path
                )),
                RefinementKind::Weak => ob.notes.push(format!(
                    "{} is abstracted by the interface contract of {tree} ({proved}; weak: for the implementation only F(spec) follows, on runs where F G pre holds — see pre:{}:{})",
                    node.path, ob.id.trim_start_matches("spec:"), node.path
                )),
            }
        }
    }
    ob.tree = Some(lowered);
    ob
}

/// One line for what a tree rests on: its abstractions counted by node
/// type (most first), and its leaves without a contract.
fn tree_summary(lowered: &Lowered) -> String {
    let mut by_type: BTreeMap<&str, usize> = BTreeMap::new();
    for a in &lowered.abstractions {
        *by_type.entry(a.id.as_str()).or_default() += 1;
    }
    let mut counts: Vec<(&str, usize)> = by_type.into_iter().collect();
    counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    let mut parts = Vec::new();
    let n = lowered.abstractions.len();
    if n > 0 {
        let list: Vec<String> = counts.iter().map(|(id, k)| format!("{id} {k}")).collect();
        let s = if n == 1 { "" } else { "s" };
        parts.push(format!("{n} abstraction{s} ({})", list.join(", ")));
    }
    let d = lowered.defaulted.len();
    if d > 0 {
        let leaves = if d == 1 { "leaf" } else { "leaves" };
        parts.push(format!("{d} {leaves} without a contract"));
    }
    parts.join(", ")
}

/// `F G pre(K)` on the logical runs: what Theorem 5.7 needs for a weak
/// refinement of `K`.
fn pre_obligation(store: &mut Store, spec: &Obligation, path: &str) -> Option<Obligation> {
    let lowered = spec.tree.clone()?;
    let runs = spec.runs?;
    let pre = lowered.pre(store, path)?;
    let gp = store.globally(pre);
    let fgp = store.finally(gp);
    let not_fgp = store.not(fgp);
    let query = store.and2(runs, not_fgp);
    let mut ob = Obligation::new(
        format!("pre:{}:{path}", spec.id.trim_start_matches("spec:")),
        Kind::Spec,
        spec.pos.clone(),
    );
    ob.checks.push(Check {
        what: format!(
            "every logical run eventually satisfies pre({path}) = {} forever",
            store.to_text(pre)
        ),
        formula: query,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    ob.runs = Some(runs);
    ob.shown = vec![pre];
    ob.shown.extend(spec.shown.iter().copied());
    ob.tree = Some(lowered);
    Some(ob)
}

/// Refinement (SEMANTICS.md): equal success and failure, containment of logical
/// runs within the environment, and for strong refinement entailment of
/// guarantees.
#[allow(clippy::too_many_arguments)]
fn refinement_obligation(
    store: &mut Store,
    id: String,
    pos: Option<SourcePos>,
    implementation: Arc<Lowered>,
    abstract_key: &str,
    abstract_behavior: Behavior,
    env: Option<&Behavior>,
    kind: RefinementKind,
) -> Obligation {
    let mut ob = Obligation::new(id, Kind::Refinement, pos);
    let a = implementation.behavior();
    let b = abstract_behavior;
    let s_differ = store.xor(a.success, b.success);
    let f_differ = store.xor(a.failure, b.failure);
    ob.checks.push(Check {
        what: format!("the success condition equals {abstract_key}'s"),
        formula: s_differ,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    ob.checks.push(Check {
        what: format!("the failure condition equals {abstract_key}'s"),
        formula: f_differ,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    let impl_runs = a.logical_runs(store);
    let env_runs = environment_runs(store, env);
    let abstract_runs = b.logical_runs(store);
    let lhs = store.and2(impl_runs, env_runs);
    let not_abstract = store.not(abstract_runs);
    let contained = store.and2(lhs, not_abstract);
    ob.checks.push(Check {
        what: format!(
            "every logical run of the implementation{} is a logical run of {abstract_key}",
            if env.is_some() {
                " in the environment"
            } else {
                ""
            }
        ),
        formula: contained,
        expect: Expect::Unsat,
        severity: Severity::Fails,
    });
    if kind == RefinementKind::Strong {
        let not_g = store.not(b.guarantee);
        let with_env = store.and2(a.guarantee, env_runs);
        let entail = store.and2(with_env, not_g);
        ob.checks.push(Check {
            what: format!("the implementation's guarantee entails {abstract_key}'s (strong)"),
            formula: entail,
            expect: Expect::Unsat,
            severity: Severity::Fails,
        });
    }
    ob.shown = vec![
        a.success,
        a.failure,
        a.guarantee,
        b.success,
        b.failure,
        b.guarantee,
    ];
    ob.notes.push(format!(
        "{} refinement",
        match kind {
            RefinementKind::Strong => "strong",
            RefinementKind::Weak => "weak",
        }
    ));
    ob.tree = Some(implementation);
    ob
}

fn contract_obligation(store: &mut Store, key: &str, pos: SourcePos, b: Behavior) -> Obligation {
    let mut ob = Obligation::new(format!("contract:{key}"), Kind::Contract, Some(pos));
    let overlap = store.and2(b.success, b.failure);
    ob.checks.push(Check {
        what: "success and failure are disjoint".into(),
        formula: overlap,
        expect: Expect::Unsat,
        severity: Severity::BadInput,
    });
    ob.checks.push(Check {
        what: "the guarantee is satisfiable (otherwise the node can never return RUNNING)".into(),
        formula: b.guarantee,
        expect: Expect::Sat,
        severity: Severity::Fails,
    });
    ob.shown = vec![b.success, b.failure, b.guarantee];
    ob
}

fn planning_error(id: String, kind: Kind, pos: Option<SourcePos>, message: String) -> Obligation {
    let mut ob = Obligation::new(id, kind, pos);
    ob.planning_error = Some(message);
    ob
}

/// The obligation of a tree that was not lowered: ill-formed on bad input,
/// no verdict when lowering ran out of time.
fn lowering_failed(id: String, kind: Kind, pos: Option<SourcePos>, e: LowerError) -> Obligation {
    match e {
        LowerError::Input(e) => planning_error(id, kind, pos, e.to_string()),
        LowerError::Timeout(_) | LowerError::MemoryLimit(_) => {
            Obligation::timed_out(id, kind, pos, e.to_string())
        }
    }
}

/// Every obligation a manifest declares: contract sanity, interface
/// refinements, explicit refinements, specs, and the `F G pre` obligations of
/// weak interfaces.
pub fn plan_project(project: &Project, store: &mut Store, options: &Options) -> Plan {
    plan_project_skipping(project, store, options, &|_| false)
}

/// [`plan_project`], leaving out the units that `skip` names (a spec with its
/// `pre:` obligations, an interface's refinement check): the caller answers
/// them otherwise.
pub fn plan_project_skipping(
    project: &Project,
    store: &mut Store,
    options: &Options,
    skip: &dyn Fn(&Unit) -> bool,
) -> Plan {
    let mut skipped = Vec::new();
    let m = &project.manifest;
    let mut behaviors: BTreeMap<String, Behavior> = m.contracts.behaviors();
    let mut obligations = Vec::new();
    let mut unit_of: Vec<Option<Unit>> = Vec::new();
    let mut interfaces: BTreeMap<String, RefinementKind> = BTreeMap::new();

    for (key, c) in &m.contracts.contracts {
        obligations.push(contract_obligation(store, key, c.pos.clone(), c.behavior));
    }
    // Interface contracts: the tree must refine the contract it is used as.
    for (key, c) in &m.contracts.contracts {
        // (Several files defining the ID: the lowering says so, an error.)
        if !project.forest.defines(key) {
            continue;
        }
        let kind = c
            .refinement
            .as_ref()
            .map(|k| k.value)
            .unwrap_or(RefinementKind::Strong);
        interfaces.insert(key.clone(), kind);
        let unit = Unit::Interface(key.clone());
        if skip(&unit) {
            skipped.push((obligations.len(), unit));
            continue;
        }
        unit_of.resize(obligations.len(), None);
        let id = format!("interface:{key}");
        let env = c
            .environment
            .as_ref()
            .and_then(|e| m.contracts.environments.get(&e.value))
            .map(|e| e.behavior);
        // The implementation is the tree's own body, lowered without using its
        // own interface for itself (taken out for the moment, not copied).
        let own = behaviors.remove(key);
        let lowered = lower::lower(store, &project.forest, &behaviors, key, options);
        if let Some(b) = own {
            behaviors.insert(key.clone(), b);
        }
        match lowered {
            Ok(l) => obligations.push(refinement_obligation(
                store,
                id,
                Some(c.pos.clone()),
                Arc::new(l),
                key,
                c.behavior,
                env.as_ref(),
                kind,
            )),
            Err(e) => obligations.push(lowering_failed(
                id,
                Kind::Refinement,
                Some(c.pos.clone()),
                e,
            )),
        }
        unit_of.resize(obligations.len(), Some(unit));
    }
    for r in &m.refinements {
        let id = format!("refinement:{}", r.name);
        let Some(abs) = m.contracts.contracts.get(&r.abstract_contract.value) else {
            obligations.push(planning_error(
                id,
                Kind::Refinement,
                Some(r.pos.clone()),
                format!("no contract \"{}\"", r.abstract_contract.value),
            ));
            continue;
        };
        let env = r
            .environment
            .as_ref()
            .and_then(|e| m.contracts.environments.get(&e.value))
            .map(|e| e.behavior);
        let own = behaviors.remove(&r.implementation.value);
        let lowered = lower::lower(
            store,
            &project.forest,
            &behaviors,
            &r.implementation.value,
            options,
        );
        if let Some(b) = own {
            behaviors.insert(r.implementation.value.clone(), b);
        }
        match lowered {
            Ok(l) => obligations.push(refinement_obligation(
                store,
                id,
                Some(r.pos.clone()),
                Arc::new(l),
                &r.abstract_contract.value,
                abs.behavior,
                env.as_ref(),
                r.kind,
            )),
            Err(e) => obligations.push(lowering_failed(
                id,
                Kind::Refinement,
                Some(r.pos.clone()),
                e,
            )),
        }
    }
    unit_of.resize(obligations.len(), None);
    for (index, spec) in m.specs.iter().enumerate() {
        if skip(&Unit::Spec(index)) {
            skipped.push((obligations.len(), Unit::Spec(index)));
            continue;
        }
        let id = format!("spec:{}", spec.name);
        let env_name = spec.environment.as_ref().map(|e| e.value.as_str());
        let env = env_name
            .and_then(|n| m.contracts.environments.get(n))
            .map(|e| e.behavior);
        match lower::lower(
            store,
            &project.forest,
            &behaviors,
            &spec.tree.value,
            options,
        ) {
            Ok(l) => {
                let ob = spec_obligation(
                    store,
                    id,
                    Some(spec.pos.clone()),
                    Arc::new(l),
                    env.as_ref(),
                    env_name,
                    spec.formula.formula,
                    &interfaces,
                );
                let weak: Vec<String> = ob
                    .tree
                    .as_ref()
                    .map(|t| {
                        t.nodes
                            .iter()
                            .filter(|n| {
                                matches!(&n.origin, Origin::Interface { tree }
                                    if interfaces.get(tree) == Some(&RefinementKind::Weak))
                            })
                            .map(|n| n.path.clone())
                            .collect()
                    })
                    .unwrap_or_default();
                let pres: Vec<Obligation> = weak
                    .iter()
                    .filter_map(|p| pre_obligation(store, &ob, p))
                    .collect();
                obligations.push(ob);
                obligations.extend(pres);
            }
            Err(e) => obligations.push(lowering_failed(id, Kind::Spec, Some(spec.pos.clone()), e)),
        }
        unit_of.resize(obligations.len(), Some(Unit::Spec(index)));
    }
    share_vacuity(store, &mut obligations);
    Plan {
        obligations,
        skipped,
        unit_of,
    }
}

/// Give the specs on one tree and environment one vacuity question: their
/// runs differ only in the definitions of the status atoms each spec names,
/// so the runs with all those definitions (`shared_runs`) have a run when
/// any spec's do, unless the definitions of different specs' atoms
/// contradict each other, and then each spec's own check decides. On Nav2's
/// navigator five specs under `nominal` named nine atoms between them: one
/// decision instead of five, each about 0.3 s.
pub fn share_vacuity(store: &mut Store, obligations: &mut [Obligation]) {
    let mut groups: BTreeMap<F, Vec<usize>> = BTreeMap::new();
    for (i, ob) in obligations.iter().enumerate() {
        if let Some((base, _)) = ob.runs_parts {
            groups.entry(base).or_default().push(i);
        }
    }
    for (base, members) in groups {
        let mut atoms: Vec<F> = members
            .iter()
            .filter_map(|&i| obligations[i].runs_parts.map(|(_, a)| a))
            .collect();
        atoms.sort_unstable();
        atoms.dedup();
        if atoms.len() < 2 {
            // (Equal runs: the run's shared answers already decide them once.)
            continue;
        }
        let all = store.and(atoms);
        let shared = store.and2(base, all);
        for i in members {
            if obligations[i].runs != Some(shared) {
                obligations[i].shared_runs = Some(shared);
            }
        }
    }
}

/// The one obligation of `btltl verify`.
pub fn plan_verify(store: &mut Store, lowered: Lowered, phi: F, env: Option<Behavior>) -> Plan {
    let ob = spec_obligation(
        store,
        "spec:verify".into(),
        None,
        Arc::new(lowered),
        env.as_ref(),
        env.as_ref().map(|_| "--env"),
        phi,
        &BTreeMap::new(),
    );
    Plan {
        obligations: vec![ob],
        skipped: Vec::new(),
        unit_of: vec![None],
    }
}
