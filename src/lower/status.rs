//! Status atoms: propositions `"NODE:running"`, `"NODE:success"`,
//! `"NODE:failure"` and `"NODE:ticked"` that specs and environments may use
//! to speak of what a node of the tree does at each instant.
//!
//! `NODE` is, in this order of precedence: a node's full path; the tree's ID
//! (its root); a `name=` attribute (it must name one node); a node ID (the
//! tag, or `ID=`), which stands for every node with that ID ("any of them").
//!
//! An atom is defined, not assumed: `G(atom <-> ⋁ (K@tick & outcome(K)))`
//! over the nodes `K` it names, where `outcome` is the node's success,
//! failure or running formula and `K@tick` its tick proposition, defined
//! along the route from the root by each parent (`Lowered::tick_defs`).
//! Under a node whose lowering does not state when it ticks its children
//! (`Control::loose_ticks`, `Decorator::loose_ticks`), the child's tick is
//! only bounded by its parent's (`G(child@tick -> parent@tick)`): a sound
//! over-approximation, reported.
//! The outcome formulas are what the lowering claims the node returns at
//! its last tick of the instant, which the simulator checks.
//!
//! Below a child ticked twice in one instant (by an exact `RecoveryNode`,
//! `RetryUntilSuccessful` or `Repeat`, [`super::retick`]), `K@tick` is the
//! node's tick in the last pass, and its last tick of the instant may be in
//! the first: the atom reads the last pass where it ticks the node, else the
//! first pass (the child's first tick and the first-pass conditions below
//! it, `Lowered::first_local`) with the node's own behavior. A node below
//! two such children (an exact RecoveryNode inside another's first child)
//! may be ticked in four passes: its atoms are over-approximated (they may
//! hold whenever the outer child is ticked), and noted.

use super::{Lowered, Retick, state, tick_name};
use crate::behavior::composition::PartId;
use crate::ltl::{F, Store};
use std::collections::{BTreeMap, BTreeSet};

/// What a status atom says of its node at an instant.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Running,
    Success,
    Failure,
    Ticked,
}

/// `(NODE, status)` when `name` is a status atom.
pub fn parse_atom(name: &str) -> Option<(&str, Status)> {
    let (node, status) = name.rsplit_once(':')?;
    let status = match status {
        "running" => Status::Running,
        "success" => Status::Success,
        "failure" => Status::Failure,
        "ticked" => Status::Ticked,
        _ => return None,
    };
    (!node.is_empty()).then_some((node, status))
}

/// The definitions of every status atom among the propositions of
/// `formulas`, conjoined (`true` when there is none), with one note per
/// atom whose node's tick is over-approximated.
pub struct Definitions {
    pub formula: F,
    /// Whether any atom was found.
    pub any: bool,
    pub notes: Vec<String>,
}

impl Lowered {
    /// The parts a status atom's `NODE` names, or an error saying why it
    /// names none or too many.
    pub fn resolve_node(&self, node: &str) -> Result<Vec<PartId>, String> {
        if let Some(n) = self.node(node) {
            return Ok(vec![self.outermost(&n.path)]);
        }
        if node == self.tree {
            return Ok(vec![self.composition.root()]);
        }
        let real = |n: &&super::LoweredNode| n.origin != super::Origin::Synthetic;
        let named: Vec<&super::LoweredNode> = self
            .nodes
            .iter()
            .filter(real)
            .filter(|n| n.name.as_deref() == Some(node))
            .collect();
        match named.as_slice() {
            [one] => return Ok(vec![self.outermost(&one.path)]),
            [] => {}
            many => {
                let list: Vec<String> = many
                    .iter()
                    .map(|n| format!("{} ({})", n.path, n.pos))
                    .collect();
                return Err(format!(
                    "\"{node}\" is the name of {} nodes: {} (name one by its path)",
                    many.len(),
                    list.join(", ")
                ));
            }
        }
        let by_id: Vec<PartId> = self
            .nodes
            .iter()
            .filter(real)
            .filter(|n| n.label == node)
            .map(|n| self.outermost(&n.path))
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        if by_id.is_empty() {
            return Err(format!(
                "no node of tree {} has the path, name or ID \"{node}\"",
                self.tree
            ));
        }
        Ok(by_id)
    }

    /// The part that stands for the node at `path` towards its parent: its
    /// pre-condition wrap, else its wake-up or early-failure wrap, else its
    /// own part.
    fn outermost(&self, path: &str) -> PartId {
        ["@skip", "@wait", "@fail", ""]
            .iter()
            .find_map(|suffix| self.node(&format!("{path}{suffix}")))
            .map(|n| n.part)
            .expect("the node itself is lowered")
    }

    /// Below the pre-condition wrap `k` (path `...@skip`), the part whose
    /// outcome is the node's own answer; `k` itself for any other part. A
    /// node the wrap answers for may have returned SKIPPED, which is no
    /// status of the node's (`"NODE:success"` is false then), or a
    /// pre-condition's SUCCESS or FAILURE: the wrap's outcome cannot tell
    /// which.
    fn answered(&self, k: PartId) -> PartId {
        match self.nodes[k].path.strip_suffix("@skip") {
            Some(path) => ["@wait", "@fail", ""]
                .iter()
                .find_map(|suffix| self.node(&format!("{path}{suffix}")))
                .map_or(k, |n| n.part),
            None => k,
        }
    }

    /// When `status` holds of part `k`, below the child `rt.root` ticked
    /// twice in one instant, at its last tick of the instant: in the last
    /// pass (its tick proposition, which the last pass defines, and its
    /// last-pass outcome, [`Lowered::views`]), or, when the last pass does
    /// not tick it, in the first (the child's first tick and the first-pass
    /// conditions below it, and its own behavior). `None` when that cannot
    /// be said exactly: the last pass is over-approximated, or a tick on the
    /// way is not exact.
    fn reticked_case(&self, store: &mut Store, k: PartId, rt: Retick, status: Status) -> Option<F> {
        if !rt.exact || self.answered(k) != k {
            return None;
        }
        let route = self.composition.route(k);
        let at = route.iter().position(|&p| p == rt.root)?;
        let below = &route[at + 1..];
        if !below.iter().all(|&p| self.tick_last[p]) {
            return None;
        }
        let last_view = self.views[k]?;
        let first_view = self.composition.part(k).behavior;
        let mut first_tick = rt.first;
        for &p in below {
            first_tick = store.and2(first_tick, self.first_local[p]?);
        }
        let outcome = |store: &mut Store, b: crate::behavior::Behavior| match status {
            Status::Success => b.success,
            Status::Failure => b.failure,
            Status::Running => b.running(store),
            Status::Ticked => crate::ltl::TRUE,
        };
        let tick = store.ap(&tick_name(&self.nodes[k].path));
        let last_outcome = outcome(store, last_view);
        let in_last = store.and2(tick, last_outcome);
        let first_outcome = if state::mutant(state::Mutant::AtomReadsLastPassOnly) {
            crate::ltl::FALSE
        } else {
            outcome(store, first_view)
        };
        let not_tick = store.not(tick);
        let in_first = store.and([rt.again, not_tick, first_tick, first_outcome]);
        Some(store.or2(in_last, in_first))
    }

    /// The definitions of the status atoms among the propositions of
    /// `formulas` (see the module docs).
    pub fn status_definitions(
        &self,
        store: &mut Store,
        formulas: &[F],
    ) -> Result<Definitions, String> {
        let mut atoms: BTreeMap<String, (String, Status)> = BTreeMap::new();
        for &f in formulas {
            for ap in store.aps_of(f) {
                let name = store.ap_name(ap);
                if let Some((node, status)) = parse_atom(name) {
                    atoms.insert(name.to_string(), (node.to_string(), status));
                }
            }
        }
        let mut conjuncts = Vec::new();
        let mut routes: BTreeSet<PartId> = BTreeSet::new();
        let mut notes = Vec::new();
        for (name, (node, status)) in &atoms {
            let parts = self
                .resolve_node(node)
                .map_err(|e| format!("\"{name}\": {e}"))?;
            let mut cases = Vec::new();
            // Parts below a child ticked twice in one instant whose last pass
            // is not exact: the atom may hold only while that child is
            // ticked.
            let mut loose = Vec::new();
            for &k in &parts {
                if let Some(rt) = self.retick[k] {
                    if let Some(case) = self.reticked_case(store, k, rt, *status) {
                        cases.push(case);
                        routes.extend(self.composition.route(k));
                        let above = self.composition.route(rt.root);
                        if above.iter().any(|&p| !self.tick_exact[p]) {
                            notes.push(format!(
                                "status atom \"{name}\": when {} is ticked is \
                                 over-approximated (an ancestor's lowering does not say exactly \
                                 when it ticks its children)",
                                self.nodes[k].path
                            ));
                        }
                        continue;
                    }
                    let c = rt.root;
                    loose.push(store.ap(&tick_name(&self.nodes[c].path)));
                    notes.push(format!(
                        "status atom \"{name}\": {} may be ticked twice in one instant (below \
                         {}), so the atom is over-approximated: it may hold whenever {} is ticked",
                        self.nodes[k].path, self.nodes[c].path, self.nodes[c].path
                    ));
                    routes.extend(self.composition.route(c));
                    continue;
                }
                // The atom holds when the node's own part answered so, and
                // may hold when its pre-condition wrap did (see
                // `answered`); "ticked" is the wrap's tick.
                let outcome_of = |store: &mut Store, part: PartId| {
                    let b = self.composition.part(part).behavior;
                    let outcome = match status {
                        Status::Success => b.success,
                        Status::Failure => b.failure,
                        Status::Running => b.running(store),
                        Status::Ticked => crate::ltl::TRUE,
                    };
                    let tick = store.ap(&tick_name(&self.nodes[part].path));
                    store.and2(tick, outcome)
                };
                let own = if *status == Status::Ticked {
                    k
                } else {
                    self.answered(k)
                };
                let certain = outcome_of(store, own);
                cases.push(certain);
                if own != k {
                    let wrapped = outcome_of(store, k);
                    loose.push(wrapped);
                    routes.extend(self.composition.route(own));
                }
                let route = self.composition.route(k);
                if route.iter().any(|&p| !self.tick_exact[p]) {
                    notes.push(format!(
                        "status atom \"{name}\": when {} is ticked is over-approximated (an \
                         ancestor's lowering does not say exactly when it ticks its children)",
                        self.nodes[k].path
                    ));
                }
                routes.extend(route);
            }
            let atom = store.ap(name);
            let exact = store.or(cases.iter().copied());
            let possible = store.or(cases.into_iter().chain(loose));
            let only_if = store.implies(atom, possible);
            let when = store.implies(exact, atom);
            let both = store.and2(only_if, when);
            conjuncts.push(store.globally(both));
        }
        for p in routes {
            // (Below a child ticked twice, the definition is of the tick in
            // the last pass, which `reticked_case` reads.)
            if self.tick_exact[p] || self.tick_last[p] {
                conjuncts.push(self.tick_def(store, p));
            } else {
                let parent = self
                    .composition
                    .part(p)
                    .parent
                    .expect("the root's tick is exact");
                let own = store.ap(&tick_name(&self.nodes[p].path));
                let up = store.ap(&tick_name(&self.nodes[parent].path));
                let within = store.implies(own, up);
                conjuncts.push(store.globally(within));
            }
        }
        Ok(Definitions {
            formula: store.and(conjuncts),
            any: !atoms.is_empty(),
            notes,
        })
    }
}
