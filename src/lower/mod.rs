//! Lowering: a tree of the [`crate::tree`] model to its [`Behavior`], with the
//! sub-behavior of every node kept (its provenance).
//!
//! What each node becomes:
//! - `ReactiveSequence`/`ReactiveFallback`: the sequence/fallback of the
//!   children, folded left; `Inverter`: negation; `ForceSuccess`,
//!   `ForceFailure`, `KeepRunningUntilFailure`: the exact decorators;
//!   `AlwaysSuccess`/`AlwaysFailure` leaves: `(true, false, true)` /
//!   `(false, true, true)` (built-in semantics win over a contract of that name);
//! - a leaf: the contract keyed by its ID; without one, the sound default below
//!   (an error under [`Options::strict`]);
//! - `<SubTree ID="X">` (or a leaf whose ID names a tree, as BehaviorTree.CPP
//!   allows): the contract keyed `X` when there is one (the tree's interface),
//!   otherwise tree `X` inlined, from whichever file defines it. A tree that
//!   reaches itself through inlined SubTrees is an error naming the cycle;
//!   through an interface contract it is fine;
//! - every other node (`Sequence`, `Fallback`, `Parallel`, `Retry...`,
//!   `Repeat`, any unknown control or decorator) is refused with an error at
//!   its position: these keep state between ticks (or have unknown semantics)
//!   and are never treated as reactive.
//!
//! # The default for a leaf without a contract
//!
//! Nothing is known about the leaf, so its outcome is left to fresh
//! propositions named after the leaf's *path* (one instance, one pair: two
//! `<MoveTo>` with different ports are different nodes, and sharing
//! propositions between them would assume they always agree):
//! - an action (or a leaf of unknown role) `P` gets `"P@s"` and `"P@f"`:
//!   `(P@s, P@f & !P@s, true)`. Every one of SUCCESS, FAILURE and RUNNING is
//!   possible at every instant (RUNNING when both are false), success and
//!   failure are disjoint by construction, and the guarantee claims nothing;
//!   so the default models any leaf at all, which keeps verification sound;
//! - a condition (so declared by `<Condition ID=..>` or a `<TreeNodesModel>`)
//!   never returns RUNNING and gets one proposition: `(P@s, !P@s, true)`.
//!
//! The names contain `/` and `@`, which no bare proposition can, so they are
//! written quoted (`"MarsRover/ReactiveFallback/GetData@s"`) and cannot be
//! confused with the user's propositions. Every defaulted leaf is listed in
//! [`Lowered::defaulted`].
//!
//! SubTree port remapping does not rename propositions: contracts speak of
//! global propositions.

use crate::behavior::composition::{Composition, Operator, PartId, PartKind};
use crate::behavior::{self, Behavior};
use crate::ltl::{F, Store};
use crate::source::{InputError, InputErrors, SourcePos};
use crate::tree::{Forest, Kind, LeafRole, NodeId, Tree, escape_segment};
use std::collections::BTreeMap;

/// How deep trees may nest once SubTrees are inlined.
pub const MAX_DEPTH: usize = 1000;

/// Lowering options.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// A leaf without a contract is an error instead of getting the default.
    pub strict: bool,
}

/// Where a lowered node's behavior comes from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A leaf given the contract keyed `key`.
    Contract { key: String },
    /// A leaf without a contract, given the default (see the module docs).
    Default,
    /// `AlwaysSuccess`/`AlwaysFailure`.
    Builtin,
    /// A SubTree reference given its target tree's interface contract.
    Interface { tree: String },
    /// A SubTree reference whose target tree is inlined below it.
    Inlined { tree: String },
    /// A control node or decorator, composed from its children.
    Composed,
}

/// One node of the lowered tree: one part of [`Lowered::composition`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoweredNode {
    /// The node's path in the lowered tree (SubTrees inlined; see
    /// [`crate::tree`]).
    pub path: String,
    /// The tree that defines the node, and the node's id in it.
    pub tree: String,
    pub node: NodeId,
    /// The node's ID (XML tag or `ID` attribute; a SubTree's target tree).
    pub label: String,
    pub pos: SourcePos,
    pub origin: Origin,
    /// Its part in the composition (equal to its index in [`Lowered::nodes`]).
    pub part: PartId,
}

/// A leaf that got the default behavior.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DefaultedLeaf {
    pub path: String,
    /// The leaf's ID (what a contract would be keyed by).
    pub id: String,
    pub pos: SourcePos,
    /// Whether it was taken for a condition (one proposition) or not.
    pub condition: bool,
    /// The fresh propositions' names: `[P@s]` for a condition, `[P@s, P@f]`
    /// otherwise.
    pub propositions: Vec<String>,
}

/// A lowered tree.
#[derive(Clone, Debug)]
pub struct Lowered {
    /// The tree that was lowered.
    pub tree: String,
    /// The operator tree; its root is the tree's root.
    pub composition: Composition,
    /// Per part of the composition (same index), what tree node it is.
    pub nodes: Vec<LoweredNode>,
    /// Leaves that got the default behavior, in tree order.
    pub defaulted: Vec<DefaultedLeaf>,
    by_path: BTreeMap<String, usize>,
}

impl Lowered {
    /// The behavior of the whole tree.
    pub fn behavior(&self) -> Behavior {
        self.composition.behavior()
    }

    /// The node with path `path`.
    pub fn node(&self, path: &str) -> Option<&LoweredNode> {
        self.by_path.get(path).map(|&i| &self.nodes[i])
    }

    /// The behavior of the node with path `path`.
    pub fn behavior_of(&self, path: &str) -> Option<Behavior> {
        self.node(path)
            .map(|n| self.composition.part(n.part).behavior)
    }

    /// The precondition (Definition 5.6, corrected) of the node at `path`.
    pub fn pre(&self, store: &mut Store, path: &str) -> Option<F> {
        let n = self.node(path)?;
        Some(behavior::pre::pre(store, &self.composition, n.part))
    }

    /// The leaves of the lowered tree (contract, default, built-in and
    /// interface leaves), left to right.
    pub fn leaves(&self) -> impl Iterator<Item = &LoweredNode> {
        self.nodes
            .iter()
            .filter(|n| self.composition.part(n.part).kind == PartKind::Leaf)
    }
}

/// Lower tree `tree_id` of `forest`, leaves and interfaces taken from
/// `contracts` (keyed by node ID or tree ID), formulas built in `store`.
pub fn lower(
    store: &mut Store,
    forest: &Forest,
    contracts: &BTreeMap<String, Behavior>,
    tree_id: &str,
    options: &Options,
) -> Result<Lowered, InputErrors> {
    let Some(tree) = forest.tree(tree_id) else {
        let known: Vec<&str> = forest.tree_ids().collect();
        return Err(InputError::general(format!(
            "no BehaviorTree with ID \"{tree_id}\" (known trees: {})",
            known.join(", ")
        ))
        .into());
    };
    let mut l = Lowerer {
        store,
        forest,
        contracts,
        options,
        composition: Composition::new(),
        nodes: Vec::new(),
        defaulted: Vec::new(),
        strict_errors: InputErrors::default(),
        stack: vec![tree_id.to_string()],
    };
    let root = tree.root();
    let path = tree.node(root).path.clone();
    l.node(tree, root, path, 1)?;
    if !l.strict_errors.is_empty() {
        return Err(l.strict_errors);
    }
    let by_path = l
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (n.path.clone(), i))
        .collect::<BTreeMap<_, _>>();
    debug_assert_eq!(by_path.len(), l.nodes.len(), "lowered paths are unique");
    Ok(Lowered {
        tree: tree_id.to_string(),
        composition: l.composition,
        nodes: l.nodes,
        defaulted: l.defaulted,
        by_path,
    })
}

struct Lowerer<'a> {
    store: &'a mut Store,
    forest: &'a Forest,
    contracts: &'a BTreeMap<String, Behavior>,
    options: &'a Options,
    composition: Composition,
    nodes: Vec<LoweredNode>,
    defaulted: Vec<DefaultedLeaf>,
    strict_errors: InputErrors,
    /// The trees being inlined, outermost first.
    stack: Vec<String>,
}

impl Lowerer<'_> {
    fn record(&mut self, tree: &Tree, node: NodeId, path: String, origin: Origin, part: PartId) {
        debug_assert_eq!(part, self.nodes.len(), "one part per node, in order");
        let n = tree.node(node);
        self.nodes.push(LoweredNode {
            path,
            tree: tree.id.clone(),
            node,
            label: n.kind.id().to_string(),
            pos: n.pos.clone(),
            origin,
            part,
        });
    }

    fn leaf(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        b: Behavior,
        origin: Origin,
    ) -> PartId {
        let part = self.composition.leaf(b);
        self.record(tree, node, path, origin, part);
        part
    }

    fn node(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        depth: usize,
    ) -> Result<PartId, InputErrors> {
        let n = tree.node(node);
        if depth > MAX_DEPTH {
            return Err(InputError::at(
                n.pos.clone(),
                format!("tree nested deeper than {MAX_DEPTH} levels once SubTrees are inlined"),
            )
            .into());
        }
        let op = match &n.kind {
            Kind::ReactiveSequence => Operator::Sequence,
            Kind::ReactiveFallback => Operator::Fallback,
            Kind::Inverter => Operator::Negation,
            Kind::ForceSuccess => Operator::ForceSuccess,
            Kind::ForceFailure => Operator::ForceFailure,
            Kind::KeepRunningUntilFailure => Operator::KeepRunningUntilFailure,
            Kind::SubTree { id } => return self.subtree(tree, node, path, id, depth),
            Kind::Leaf { id, role } => {
                if self.forest.tree(id).is_some() {
                    return self.subtree(tree, node, path, id, depth);
                }
                return Ok(self.leaf_node(tree, node, path, id, *role));
            }
            Kind::Sequence | Kind::Fallback | Kind::Parallel { .. } => {
                return Err(unsupported(n.kind.id(), &path, &n.pos, "stateful"));
            }
            Kind::Control { id } | Kind::Decorator { id } => {
                let why = if is_known_stateful(id) {
                    "stateful"
                } else {
                    "unknown semantics"
                };
                return Err(unsupported(id, &path, &n.pos, why));
            }
        };
        let mut kids = Vec::with_capacity(n.children.len());
        for &c in &n.children {
            let child_path = format!("{path}{}", &tree.node(c).path[n.path.len()..]);
            kids.push(self.node(tree, c, child_path, depth + 1)?);
        }
        let count = kids.len();
        let part = self.composition.apply(self.store, op, kids).map_err(|_| {
            let need = match op {
                Operator::Sequence | Operator::Fallback => "at least one child",
                _ => "exactly one child",
            };
            InputError::at(
                n.pos.clone(),
                format!("{} needs {need}, and {path} has {count}", n.kind.id()),
            )
        })?;
        self.record(tree, node, path, Origin::Composed, part);
        Ok(part)
    }

    fn leaf_node(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        id: &str,
        role: LeafRole,
    ) -> PartId {
        match id {
            "AlwaysSuccess" => {
                return self.leaf(
                    tree,
                    node,
                    path,
                    behavior::always_success(),
                    Origin::Builtin,
                );
            }
            "AlwaysFailure" => {
                return self.leaf(
                    tree,
                    node,
                    path,
                    behavior::always_failure(),
                    Origin::Builtin,
                );
            }
            _ => {}
        }
        if let Some(&b) = self.contracts.get(id) {
            let origin = Origin::Contract {
                key: id.to_string(),
            };
            return self.leaf(tree, node, path, b, origin);
        }
        let pos = tree.node(node).pos.clone();
        if self.options.strict {
            self.strict_errors.push(InputError::at(
                pos.clone(),
                format!("leaf \"{id}\" at {path} has no contract (strict mode)"),
            ));
        }
        let condition = role == LeafRole::Condition
            || (role == LeafRole::Unknown
                && self
                    .forest
                    .model(id)
                    .is_some_and(|m| m.category == crate::tree::Category::Condition));
        let s_name = format!("{path}@s");
        let s = self.store.ap(&s_name);
        let (b, propositions) = if condition {
            (behavior::condition(self.store, s), vec![s_name])
        } else {
            let f_name = format!("{path}@f");
            let f = self.store.ap(&f_name);
            let ns = self.store.not(s);
            let failure = self.store.and([f, ns]);
            (
                Behavior::new(s, failure, crate::ltl::TRUE),
                vec![s_name, f_name],
            )
        };
        self.defaulted.push(DefaultedLeaf {
            path: path.clone(),
            id: id.to_string(),
            pos,
            condition,
            propositions,
        });
        self.leaf(tree, node, path, b, Origin::Default)
    }

    fn subtree(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        target: &str,
        depth: usize,
    ) -> Result<PartId, InputErrors> {
        if let Some(&b) = self.contracts.get(target) {
            let origin = Origin::Interface {
                tree: target.to_string(),
            };
            return Ok(self.leaf(tree, node, path, b, origin));
        }
        let pos = tree.node(node).pos.clone();
        let Some(inner) = self.forest.tree(target) else {
            let known: Vec<&str> = self.forest.tree_ids().collect();
            return Err(InputError::at(
                pos,
                format!(
                    "SubTree \"{target}\" at {path}: no BehaviorTree with that ID and no \
                     contract for it (known trees: {})",
                    known.join(", ")
                ),
            )
            .into());
        };
        if let Some(start) = self.stack.iter().position(|t| t == target) {
            let mut cycle: Vec<&str> = self.stack[start..].iter().map(String::as_str).collect();
            cycle.push(target);
            return Err(InputError::at(
                pos,
                format!(
                    "recursive SubTree: {} (give one of these trees an interface contract to \
                     break the cycle)",
                    cycle.join(" -> ")
                ),
            )
            .into());
        }
        self.stack.push(target.to_string());
        let root = inner.root();
        let prefix_len = escape_segment(&inner.id).len();
        let inner_path = format!("{path}{}", &inner.node(root).path[prefix_len..]);
        let result = self.node(inner, root, inner_path, depth + 1);
        self.stack.pop();
        let child = result?;
        let part = self
            .composition
            .apply(self.store, Operator::Identity, vec![child])
            .expect("identity takes one child");
        let origin = Origin::Inlined {
            tree: target.to_string(),
        };
        self.record(tree, node, path, origin, part);
        Ok(part)
    }
}

/// Control nodes and decorators known to keep state between ticks.
fn is_known_stateful(id: &str) -> bool {
    const STATEFUL: &[&str] = &[
        "SequenceWithMemory",
        "SequenceStar",
        "ParallelAll",
        "AsyncSequence",
        "AsyncFallback",
        "PipelineSequence",
        "RoundRobin",
        "RecoveryNode",
        "IfThenElse",
        "WhileDoElse",
        "ManualSelector",
        "RetryUntilSuccessful",
        "RetryUntilSuccesful",
        "Repeat",
        "Timeout",
        "Delay",
        "RunOnce",
        "RateController",
        "DistanceController",
        "SpeedController",
        "SingleTrigger",
        "LoopInt",
        "LoopDouble",
        "LoopString",
        "LoopBool",
        "ConsumeQueue",
        "SkipUnlessUpdated",
        "WaitValueUpdate",
    ];
    STATEFUL.contains(&id)
}

fn unsupported(id: &str, path: &str, pos: &SourcePos, why: &str) -> InputErrors {
    InputError::at(
        pos.clone(),
        format!("unsupported node type {id} at {pos} ({why}; not modelled yet), node {path}"),
    )
    .into()
}

#[cfg(test)]
mod tests;
