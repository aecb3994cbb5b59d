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
//! - nodes that keep state between ticks (`Sequence`, `Fallback`,
//!   `Parallel`, `Retry...`, `Repeat`, Nav2's `PipelineSequence` and
//!   `RecoveryNode`, ...) are never treated as reactive: where their ticks
//!   are exact, `Sequence`, `Fallback`, `PipelineSequence` (`state`),
//!   `RecoveryNode` (`recovery`) and `RoundRobin` (`round_robin`) get state
//!   propositions with transitions
//!   (listed in [`Lowered::exact`]); elsewhere, and for the others, their
//!   hidden state becomes fresh propositions (a sound over-approximation,
//!   listed in [`Lowered::abstractions`]); unknown controls and decorators take the
//!   contract keyed by their ID or an unconstrained behavior. The table and
//!   the soundness argument are in ARCHITECTURE.md, "Lowering
//!   BehaviorTree.CPP".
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

use crate::behavior::composition::{Composition, Operator, PartId, PartKind, Recall};
use crate::behavior::{self, Behavior};
use crate::ltl::{F, Store};
use crate::source::{InputError, InputErrors, SourcePos};
use crate::tree::{Forest, Kind, LeafRole, NodeId, Tree, escape_segment};
use std::collections::{BTreeMap, BTreeSet};

/// How deep trees may nest once SubTrees are inlined.
pub const MAX_DEPTH: usize = 1000;

/// Trees larger than this once SubTrees are inlined are refused (the largest
/// tree of the shared corpus has under 600 nodes inlined).
pub const MAX_NODES: usize = 100_000;

/// Lowering options.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Options {
    /// A leaf without a contract is an error instead of getting the default.
    pub strict: bool,
    /// What one instant is (SEMANTICS.md, "Time").
    pub tick: Tick,
}

/// What one instant of a run is.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash)]
pub enum Tick {
    /// `Tree::tickOnce()`: the root is ticked again, on the same letter, for
    /// as long as it returns RUNNING after a node emitted the wake-up signal.
    #[default]
    Once,
    /// `Tree::tickExactlyOnce()`: one tick of the root.
    ExactlyOnce,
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
    /// A control node or decorator, composed from its children exactly.
    Composed,
    /// A BehaviorTree.CPP node that keeps state between ticks,
    /// over-approximated with fresh propositions; listed in
    /// [`Lowered::abstractions`].
    Abstracted { how: &'static str },
    /// A part added by an abstraction around a child or node (path
    /// `...@suffix`); not a tree node of its own.
    Synthetic,
    /// A control node or decorator of unknown semantics without a contract:
    /// fresh propositions, children never consulted.
    Unconstrained,
    /// A BehaviorTree.CPP node that keeps state between ticks, lowered
    /// exactly: its hidden state is state propositions with an initial value
    /// and a transition constraint (listed in [`Lowered::exact`]).
    Exact { how: &'static str },
}

/// An over-approximation used for one node: what was assumed, over which
/// fresh propositions. Reported with every obligation of the tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Abstraction {
    pub path: String,
    /// The node's ID (`Sequence`, `RateController`, ...).
    pub id: String,
    pub pos: SourcePos,
    /// One line: what the lowering assumes.
    pub how: String,
    /// The fresh propositions it introduced.
    pub propositions: Vec<String>,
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
    /// Its `name=` attribute.
    pub name: Option<String>,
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

/// Everything a lowering looked up in the project, found or not: what its
/// result depends on besides the tree's own document (see `check::memo`).
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Reads {
    /// Contract keys consulted.
    pub contracts: BTreeSet<String>,
    /// Tree IDs looked up (the lowered tree and every SubTree inlined or
    /// probed).
    pub trees: BTreeSet<String>,
    /// Node IDs whose `<TreeNodesModel>` entry was consulted.
    pub models: BTreeSet<String>,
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
    /// Every over-approximation used, in the order the nodes were lowered.
    pub abstractions: Vec<Abstraction>,
    by_path: BTreeMap<String, usize>,
    /// What the lowering read from the project.
    pub reads: Reads,
    /// Per part (same index): `G(P@tick <-> Q@tick & c)`, the definition of
    /// its tick proposition by its parent `Q` (`G(P@tick)` for the root).
    /// Conjoined into the parent's state where the part is stateful; the
    /// others are there for status atoms.
    pub tick_defs: Vec<F>,
    /// Per part: the condition, over the instant's letter and state, under
    /// which its parent, when ticked, ticks it (`true` for the root).
    pub tick_local: Vec<F>,
    /// Per part: the condition under which its parent, having ticked it,
    /// does not halt it later in the instant (`true` but under a
    /// `PipelineSequence`); see [`kept_name`].
    pub kept_local: Vec<F>,
    /// Per part: whether its tick proposition, given its parent's, is its
    /// physical tick (false under the nodes of [`LOOSE_TICKS`]).
    pub tick_exact: Vec<bool>,
    /// Per part: the part whose tick its tick definition reads (`None` for
    /// the root). Its parent in the composition, except below an exact
    /// `RoundRobin` or `RecoveryNode`, whose children are ticked from more
    /// than one place of the node's composition.
    pub tick_parent: Vec<Option<PartId>>,
    /// Per part: the tree node's part that it is a copy of (a leaf with that
    /// part's behavior, where a node's composition needs a child in two
    /// places), for reports.
    pub copy_of: Vec<Option<PartId>>,
    /// The nodes lowered exactly with state propositions, in lowering order.
    pub exact: Vec<ExactNode>,
    /// Per part: what its last tick in an instant answers. Its behavior,
    /// except below a `RecoveryNode` lowered exactly, which may tick a child
    /// again in the same instant from the state the first tick left; `None`
    /// where that second tick is over-approximated as a whole.
    pub views: Vec<Option<Behavior>>,
    /// Per part: the outermost child of an exactly lowered `RecoveryNode`
    /// whose subtree holds the part (that child may be ticked twice in one
    /// instant, so the part's status atoms are over-approximated).
    pub retick_child: Vec<Option<PartId>>,
}

/// A node whose hidden state is modelled exactly (no over-approximation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExactNode {
    pub path: String,
    /// The node's ID (`Sequence`, `RecoveryNode`, ...).
    pub id: String,
    /// One line: what the state propositions stand for.
    pub how: String,
    /// Its state propositions.
    pub propositions: Vec<String>,
    /// Its own state constraint (initial values and transitions).
    pub constraint: F,
    /// Its part in the composition.
    pub part: PartId,
    /// `(m, next_m)` per state proposition: `X m <-> next_m`.
    pub transitions: Vec<(F, F)>,
}

/// The name of the tick proposition of the part at `path`: true at the
/// instants at which the part is ticked.
pub fn tick_name(path: &str) -> String {
    format!("{path}@tick")
}

/// The name of the proposition "the part at `path`, if its last tick
/// returned RUNNING, is not halted later in the same instant" (Nav2's
/// `PipelineSequence` halts children that returned RUNNING when it
/// completes in the same tick).
pub fn kept_name(path: &str) -> String {
    format!("{path}@kept")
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

/// Lower tree `tree_id` of `forest` (a name [`Forest::resolve`] takes; the
/// result carries the tree's own name), leaves and interfaces taken from
/// `contracts` (keyed by node ID or tree ID), formulas built in `store`.
pub fn lower(
    store: &mut Store,
    forest: &Forest,
    contracts: &BTreeMap<String, Behavior>,
    tree_id: &str,
    options: &Options,
) -> Result<Lowered, InputErrors> {
    let general = |e: String| InputErrors::from(InputError::general(e));
    let name = forest.resolve(tree_id).map_err(general)?;
    let tree_id = name.as_str();
    let tree = forest
        .tree(tree_id)
        .ok_or_else(|| general(format!("tree \"{tree_id}\" could not be read")))?;
    // Under `tickOnce()`, a node that emits the wake-up signal makes the
    // root be ticked again within the instant, re-ticking nodes that already
    // completed in it; the exact transitions assume one tick per instant, so
    // such a tree is lowered with the per-instant abstractions throughout,
    // and no tick proposition below its root is its physical tick.
    let first = lower_with(store, forest, contracts, tree, tree_id, options, true)?;
    if options.tick == Tick::Once && first.1 {
        return Ok(lower_with(store, forest, contracts, tree, tree_id, options, false)?.0);
    }
    Ok(first.0)
}

/// [`lower`], exactly where `exact_allowed`; also whether a wake-up emitter
/// was lowered.
fn lower_with(
    store: &mut Store,
    forest: &Forest,
    contracts: &BTreeMap<String, Behavior>,
    tree: &Tree,
    tree_id: &str,
    options: &Options,
    exact_allowed: bool,
) -> Result<(Lowered, bool), InputErrors> {
    let mut l = Lowerer {
        store,
        forest,
        contracts,
        options,
        composition: Composition::new(),
        nodes: Vec::new(),
        defaulted: Vec::new(),
        abstractions: Vec::new(),
        deferred_errors: InputErrors::default(),
        stack: vec![tree_id.to_string()],
        reads: Reads::default(),
        exact_allowed,
        loose_ticks: 0,
        saw_wake: false,
        custom_kept: BTreeMap::new(),
        tick_defs: Vec::new(),
        tick_local: Vec::new(),
        kept_local: Vec::new(),
        tick_exact: Vec::new(),
        tick_parent: Vec::new(),
        copy_of: Vec::new(),
        multi_pass: !exact_allowed,
        loose_node: false,
        exact: Vec::new(),
        views: Vec::new(),
        retick_child: Vec::new(),
        pass_props: Vec::new(),
    };
    l.reads.trees.insert(tree_id.to_string());
    let root = tree.root();
    let path = tree.node(root).path.clone();
    let (top, _) = l.node(tree, root, path, 1)?;
    if !l.deferred_errors.is_empty() {
        return Err(l.deferred_errors);
    }
    // The root is ticked at every instant.
    let root_tick = l.store.ap(&tick_name(&l.nodes[top].path));
    let always = l.store.globally(root_tick);
    l.tick_defs[top] = always;
    if l.composition.part(top).behavior.is_stateful() {
        l.composition.constrain(l.store, top, always);
        // Nothing halts the root.
        let kept = l.store.ap(&kept_name(&l.nodes[top].path));
        let kept_always = l.store.globally(kept);
        l.composition.constrain(l.store, top, kept_always);
    }
    let by_path = l
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| (n.path.clone(), i))
        .collect::<BTreeMap<_, _>>();
    debug_assert_eq!(by_path.len(), l.nodes.len(), "lowered paths are unique");
    let saw_wake = l.saw_wake;
    Ok((
        Lowered {
            tree: tree_id.to_string(),
            composition: l.composition,
            nodes: l.nodes,
            defaulted: l.defaulted,
            abstractions: l.abstractions,
            by_path,
            reads: l.reads,
            tick_defs: l.tick_defs,
            tick_local: l.tick_local,
            kept_local: l.kept_local,
            tick_exact: l.tick_exact,
            tick_parent: l.tick_parent,
            copy_of: l.copy_of,
            exact: l.exact,
            views: l.views,
            retick_child: l.retick_child,
        },
        saw_wake,
    ))
}

struct Lowerer<'a> {
    store: &'a mut Store,
    forest: &'a Forest,
    contracts: &'a BTreeMap<String, Behavior>,
    options: &'a Options,
    composition: Composition,
    nodes: Vec<LoweredNode>,
    defaulted: Vec<DefaultedLeaf>,
    abstractions: Vec<Abstraction>,
    deferred_errors: InputErrors,
    /// The trees being inlined, outermost first.
    stack: Vec<String>,
    reads: Reads,
    /// Whether stateful nodes may be lowered exactly at all (see
    /// [`lower`]: not under `tickOnce()` with a wake-up emitter).
    exact_allowed: bool,
    /// How many ancestors of the node being lowered do not state exactly
    /// when it is ticked ([`LOOSE_TICKS`]).
    loose_ticks: usize,
    /// Whether a node that may emit the wake-up signal was lowered.
    saw_wake: bool,
    /// Children that their parent may halt after their tick returned
    /// RUNNING, with the condition under which it does not.
    custom_kept: BTreeMap<PartId, F>,
    tick_defs: Vec<F>,
    tick_local: Vec<F>,
    kept_local: Vec<F>,
    tick_exact: Vec<bool>,
    tick_parent: Vec<Option<PartId>>,
    copy_of: Vec<Option<PartId>>,
    /// Whether the root may be ticked more than once per instant
    /// (`tickOnce()` with a wake-up emitter): no tick proposition is then
    /// exact below the root.
    multi_pass: bool,
    /// Whether the parts being recorded belong to a node of
    /// [`LOOSE_TICKS`] (its own part and the wrappers around its children).
    loose_node: bool,
    exact: Vec<ExactNode>,
    views: Vec<Option<Behavior>>,
    retick_child: Vec<Option<PartId>>,
    /// Fresh propositions that stand for a choice or a fact of one tick of
    /// their node (`owner path`, name): a node ticked twice in one instant
    /// gets a copy of them for its second tick.
    pass_props: Vec<(String, String)>,
}

impl Lowerer<'_> {
    /// A contract lookup, recorded.
    fn contract(&mut self, key: &str) -> Option<Behavior> {
        self.reads.contracts.insert(key.to_string());
        self.contracts.get(key).copied()
    }

    /// The contract of leaf `n` with ID `id`, and its key: the instance
    /// contract (`ID[attribute=value, ...]`) whose attributes all match
    /// and that names the most of them, else the contract keyed `ID`; an
    /// error when two instance contracts match with as many attributes.
    fn leaf_contract(
        &mut self,
        n: &crate::tree::Node,
        id: &str,
    ) -> Result<Option<(String, Behavior)>, String> {
        use crate::tree::selector::{Selector, instance_prefix};
        let prefix = instance_prefix(id);
        // (Recorded as looked up: a cached lowering depends on every
        // instance contract of the ID, present or not.)
        self.reads.contracts.insert(prefix.clone());
        let mut best: Vec<(usize, &String, Behavior)> = Vec::new();
        for (key, b) in self
            .contracts
            .range(prefix.clone()..)
            .take_while(|(k, _)| k.starts_with(&prefix))
        {
            let Ok(s) = Selector::parse(key) else {
                continue;
            };
            if s.id != id || !s.matches(n) {
                continue;
            }
            let count = s.attributes.len();
            match best.first().map(|&(c, _, _)| c) {
                Some(c) if c > count => {}
                Some(c) if c == count => best.push((count, key, *b)),
                _ => best = vec![(count, key, *b)],
            }
        }
        match &best[..] {
            [] => Ok(self.contract(id).map(|b| (id.to_string(), b))),
            [(_, key, b)] => {
                let key = (*key).clone();
                self.reads.contracts.insert(key.clone());
                Ok(Some((key, *b)))
            }
            _ => {
                let keys: Vec<&str> = best.iter().map(|(_, k, _)| k.as_str()).collect();
                Err(format!(
                    "leaf \"{id}\" matches the contracts {} equally: make one more specific",
                    keys.join(", ")
                ))
            }
        }
    }

    /// Whether some file defines a tree with this ID, recorded.
    fn has_tree(&mut self, id: &str) -> bool {
        self.reads.trees.insert(id.to_string());
        self.forest.defines(id)
    }

    fn record(&mut self, tree: &Tree, node: NodeId, path: String, origin: Origin, part: PartId) {
        debug_assert_eq!(part, self.nodes.len(), "one part per node, in order");
        // Each child is ticked when this part is and its precondition within
        // this part holds.
        // A stateful child's transitions read its tick, so the definition
        // becomes part of this part's state.
        for c in self.composition.part(part).children.clone() {
            let local = crate::behavior::pre::pre(self.store, &self.composition, c);
            let kept_local = self.custom_kept.remove(&c).unwrap_or(crate::ltl::TRUE);
            let [tick, kept] = self.define_child(&path, part, c, local, kept_local);
            self.tick_exact[c] = !self.loose_node && !self.multi_pass;
            if self.composition.part(c).behavior.is_stateful() {
                self.composition.constrain(self.store, part, tick);
                self.composition.constrain(self.store, part, kept);
            }
        }
        self.tick_defs.push(crate::ltl::TRUE);
        self.tick_local.push(crate::ltl::TRUE);
        self.kept_local.push(crate::ltl::TRUE);
        self.tick_exact.push(true);
        self.tick_parent.push(None);
        self.copy_of.push(None);
        self.views.push(Some(self.composition.part(part).behavior));
        self.retick_child.push(None);
        let n = tree.node(node);
        self.nodes.push(LoweredNode {
            path,
            tree: tree.id.clone(),
            node,
            label: n.kind.id().to_string(),
            pos: n.pos.clone(),
            origin,
            part,
            name: n.attribute("name").map(str::to_string),
        });
    }

    /// Child `c` of the part `owner` at `path` is ticked when the part is
    /// and `local` holds, and kept (not halted later in the instant) when
    /// the part is and `kept_local` holds: recorded, and returned as
    /// `[G(c@tick <-> P@tick & local), G(c@kept <-> P@kept & kept_local)]`.
    fn define_child(
        &mut self,
        path: &str,
        owner: PartId,
        c: PartId,
        local: F,
        kept_local: F,
    ) -> [F; 2] {
        self.tick_local[c] = local;
        self.tick_parent[c] = Some(owner);
        self.kept_local[c] = kept_local;
        let child = self.nodes[c].path.clone();
        let defs = [
            (tick_name(path), tick_name(&child), local),
            (kept_name(path), kept_name(&child), kept_local),
        ]
        .map(|(own, of_child, when)| {
            let own = self.store.ap(&own);
            let of_child = self.store.ap(&of_child);
            let when = self.store.and2(own, when);
            let iff = self.store.equiv(of_child, when);
            self.store.globally(iff)
        });
        self.tick_defs[c] = defs[0];
        defs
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
    ) -> Result<(PartId, bool), InputErrors> {
        let n = tree.node(node);
        // Ten SubTree references per tree, ten trees deep, would inline 10^10
        // nodes from a file of a few hundred bytes: the count is bounded too.
        if self.nodes.len() >= MAX_NODES {
            return Err(InputError::at(
                n.pos.clone(),
                format!("tree larger than {MAX_NODES} nodes once SubTrees are inlined"),
            )
            .into());
        }
        if depth > MAX_DEPTH {
            return Err(InputError::at(
                n.pos.clone(),
                format!("tree nested deeper than {MAX_DEPTH} levels once SubTrees are inlined"),
            )
            .into());
        }
        let (mut part, mut skips) = match &n.kind {
            Kind::SubTree { id } => self.subtree(tree, node, path.clone(), id, depth)?,
            Kind::Leaf { id, role } => {
                if self.has_tree(id) {
                    self.subtree(tree, node, path.clone(), id, depth)?
                } else {
                    (self.leaf_node(tree, node, path.clone(), id, *role), false)
                }
            }
            _ => self.inner(tree, node, path.clone(), depth)?,
        };
        // BehaviorTree.CPP v4 pre-condition attributes answer for the node
        // without ticking it: `_successIf`/`_failureIf` with SUCCESS/FAILURE,
        // `_skipIf`/`_while` with SKIPPED (which a sequence-like parent takes
        // for SUCCESS, a fallback-like one for FAILURE).
        let attrs: Vec<&str> = PRECONDITIONS
            .iter()
            .copied()
            .filter(|a| n.attribute(a).is_some())
            .collect();
        // SKIPPED that the node itself returns comes from a tick; the wrap
        // below then does not say exactly when the node is ticked.
        let skips_when_ticked = skips;
        skips |= n.attribute("_skipIf").is_some() || n.attribute("_while").is_some();
        // (An unconstrained node already answers anything.)
        let free = self.nodes[part].origin == Origin::Unconstrained;
        if !attrs.is_empty() || (skips && !free) {
            let why = if attrs.is_empty() {
                "every child may return SKIPPED".to_string()
            } else {
                format!("pre-condition {}", attrs.join(", "))
            };
            let guard = format!("{path}@skip");
            let outcome = format!("{path}@skip.s");
            let success = self.store.ap(&outcome);
            self.loose_node = skips_when_ticked || self.multi_pass;
            part = self.wrap(tree, node, part, &guard, Recall::Outcome { success });
            self.loose_node = false;
            self.note(
                tree,
                node,
                &path,
                format!(
                    "{why}: may answer SUCCESS, FAILURE or SKIPPED (taken as the parent's \
                     continue) without being ticked, when {guard} holds"
                ),
                vec![guard, outcome],
            );
        }
        Ok((part, skips))
    }

    /// Add `Recall { guard: fresh(name), recall }` over `part`, as a synthetic
    /// part at path `name`.
    fn wrap(
        &mut self,
        tree: &Tree,
        node: NodeId,
        part: PartId,
        name: &str,
        recall: Recall,
    ) -> PartId {
        let guard = self.store.ap(name);
        let p = self
            .composition
            .apply(self.store, Operator::Recall { guard, recall }, vec![part])
            .expect("recall takes one child");
        self.record(tree, node, name.to_string(), Origin::Synthetic, p);
        p
    }

    fn note(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        how: String,
        propositions: Vec<String>,
    ) {
        let n = tree.node(node);
        self.pass_props
            .extend(propositions.iter().map(|p| (path.to_string(), p.clone())));
        self.abstractions.push(Abstraction {
            path: path.to_string(),
            id: n.kind.id().to_string(),
            pos: n.pos.clone(),
            how,
            propositions,
        });
    }

    /// Whether the node being lowered may get exact transitions: allowed for
    /// the tree, and its tick proposition is its physical tick.
    fn exact_here(&self) -> bool {
        self.exact_allowed && self.loose_ticks == 0
    }

    /// BehaviorTree.CPP 4's `Sequence` (`seq`) or `Fallback`, exactly, over
    /// the composition `p` of `wrapped` (every child but the last wrapped in
    /// `done[i] ? SUCCESS : child`, resp. FAILURE).
    ///
    /// `current_child_idx_` is `k`, kept as `done[i] = i < k`. The code
    /// (`src/controls/sequence_node.cpp`, `fallback_node.cpp`): a tick starts
    /// at child `k`; a child's SUCCESS (FAILURE for the fallback) or SKIPPED
    /// moves on; RUNNING returns RUNNING and keeps the index; the other
    /// result, or the end of the children, resets the children and the index
    /// to 0. `halt()` sets the index to 0. So after an instant the index is
    /// the running child's when the node was ticked and returned RUNNING,
    /// and 0 otherwise, unless its parent halted it after that tick:
    /// `X done[i] <-> tick & running & kept & passed(0..=i)`.
    #[allow(clippy::too_many_arguments)]
    fn exact_memory(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        wrapped: &[PartId],
        done: Vec<String>,
        seq: bool,
    ) {
        let id = if seq { "Sequence" } else { "Fallback" };
        self.record(tree, node, path.clone(), Origin::Exact { how: "memory" }, p);
        let tick = self.store.ap(&tick_name(&path));
        let kept = if state::mutant(state::Mutant::IgnoreKept) {
            crate::ltl::TRUE
        } else {
            self.store.ap(&kept_name(&path))
        };
        let running = self.composition.part(p).behavior.running(self.store);
        let running = self.store.and2(running, kept);
        let go: Vec<F> = wrapped
            .iter()
            .map(|&c| {
                let b = self.composition.part(c).behavior;
                if seq { b.success } else { b.failure }
            })
            .collect();
        let passed = state::prefixes(self.store, &go);
        // Reset on halt (or, for the mutant, kept).
        let keeps = state::mutant(state::Mutant::SequenceKeepsIndexOnHalt);
        let transitions =
            state::index_transitions(self.store, &done, &passed, tick, running, |m| {
                if keeps { m } else { crate::ltl::FALSE }
            });
        let constraint = state::machine(self.store, &transitions);
        self.composition.constrain(self.store, p, constraint);
        let word = if seq { "SUCCESS" } else { "FAILURE" };
        self.exact.push(ExactNode {
            path,
            id: id.to_string(),
            how: format!(
                "current child index: the children before it are skipped as {word} \
                 (child@done = the child completed earlier in this run of the node); reset \
                 on completion and on halt"
            ),
            propositions: done,
            constraint,
            part: p,
            transitions,
        });
    }

    /// Nav2's `PipelineSequence`, exactly, over the composition `p` of
    /// `wrapped` (every child but the last wrapped in `pipe[i] ?
    /// RunningAsSuccess(child) : child`).
    ///
    /// `last_child_ticked_` is `k`, kept as `pipe[i] = i < k`. The code
    /// (`nav2_behavior_tree/plugins/control/pipeline_sequence.cpp`): a tick
    /// ticks the children from the first; SUCCESS moves on, and so does
    /// RUNNING before child `k`; RUNNING at `i >= k` sets `k = i` and returns
    /// RUNNING; FAILURE, or the end of the children, halts the children and
    /// sets `k = 0`. `halt()` only calls `ControlNode::halt()`: `k` survives
    /// it. So `X pipe[i] <-> (tick ? running & passed(0..=i) : pipe[i])`, and
    /// a child whose tick returned RUNNING is kept running only if the
    /// pipeline returned RUNNING too (`@kept`).
    fn exact_pipeline(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        p: PartId,
        wrapped: &[PartId],
        pipe: Vec<String>,
    ) {
        let running = self.composition.part(p).behavior.running(self.store);
        for &c in wrapped {
            self.custom_kept.insert(c, running);
        }
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Exact { how: "pipeline" },
            p,
        );
        let tick = self.store.ap(&tick_name(&path));
        let go: Vec<F> = wrapped
            .iter()
            .map(|&c| self.composition.part(c).behavior.success)
            .collect();
        let passed = state::prefixes(self.store, &go);
        // Kept across a halt (or, for the mutant, reset).
        let resets = state::mutant(state::Mutant::PipelineResetsOnHalt);
        let transitions =
            state::index_transitions(self.store, &pipe, &passed, tick, running, |m| {
                if resets { crate::ltl::FALSE } else { m }
            });
        let constraint = state::machine(self.store, &transitions);
        self.composition.constrain(self.store, p, constraint);
        self.exact.push(ExactNode {
            path,
            id: "PipelineSequence".to_string(),
            how: "last child ticked: the children before it count their RUNNING as SUCCESS \
                  (child@pipe); reset on completion, kept across a halt"
                .to_string(),
            propositions: pipe,
            constraint,
            part: p,
            transitions,
        });
    }

    /// A control node or decorator of unknown semantics: its contract, or
    /// the unconstrained default (children not lowered: they are never
    /// consulted).
    fn unknown(&mut self, tree: &Tree, node: NodeId, path: String, id: &str) -> (PartId, bool) {
        if let Some(b) = self.contract(id) {
            let origin = Origin::Contract {
                key: id.to_string(),
            };
            return (self.leaf(tree, node, path, b, origin), false);
        }
        let pos = tree.node(node).pos.clone();
        if self.options.strict {
            self.deferred_errors.push(InputError::at(
                pos,
                format!(
                    "node \"{id}\" at {path} has children, unknown semantics and no contract \
                     (strict mode)"
                ),
            ));
        }
        let names = vec![format!("{path}@s"), format!("{path}@f")];
        let s = self.store.ap(&names[0]);
        let f = self.store.ap(&names[1]);
        let b = behavior::unconstrained(self.store, s, f);
        self.note(
            tree,
            node,
            &path,
            "unknown control/decorator without a contract: any outcome at any instant, \
             guarantee true, children never consulted"
                .to_string(),
            names,
        );
        // Unknown semantics may include returning SKIPPED.
        (self.leaf(tree, node, path, b, Origin::Unconstrained), true)
    }

    /// Control nodes and decorators: children first, then the node.
    fn inner(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        depth: usize,
    ) -> Result<(PartId, bool), InputErrors> {
        let lowered = self.inner_node(tree, node, path, depth);
        self.loose_node = false;
        lowered
    }

    fn inner_node(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        depth: usize,
    ) -> Result<(PartId, bool), InputErrors> {
        let n = tree.node(node);
        let id = n.kind.id().to_string();
        let known = matches!(
            n.kind,
            Kind::ReactiveSequence
                | Kind::ReactiveFallback
                | Kind::Sequence
                | Kind::Fallback
                | Kind::Parallel { .. }
                | Kind::Inverter
                | Kind::ForceSuccess
                | Kind::ForceFailure
                | Kind::KeepRunningUntilFailure
        ) || MODELLED.contains(&id.as_str());
        if !known {
            return Ok(self.unknown(tree, node, path, &id));
        }
        let mut kids = Vec::with_capacity(n.children.len());
        let mut kid_skips = Vec::with_capacity(n.children.len());
        let mut kid_paths = Vec::with_capacity(n.children.len());
        self.saw_wake |= WAKES.contains(&id.as_str());
        // A child whose tick the lowering does not state exactly cannot
        // follow a transition over its tick: its subtree keeps the
        // per-instant abstractions.
        let exact_recovery = if id == "RecoveryNode" {
            self.recovery_plan(tree, node)
        } else {
            None
        };
        let exact_round_robin = id == "RoundRobin" && self.round_robin_exact(tree, node);
        let reticks =
            LOOSE_TICKS.contains(&id.as_str()) && exact_recovery.is_none() && !exact_round_robin;
        self.loose_ticks += usize::from(reticks);
        for (j, &c) in n.children.iter().enumerate() {
            let child_path = format!("{path}{}", &tree.node(c).path[n.path.len()..]);
            // A recovery child that an exact RecoveryNode cannot describe on
            // its second tick keeps the per-instant abstractions.
            // A recovery child that an exact RecoveryNode cannot describe on
            // its second tick keeps the per-instant abstractions.
            let loose_child = exact_recovery.is_some_and(|plan| j == 1 && !plan.recovery_exact);
            self.loose_ticks += usize::from(loose_child);
            let lowered = self.node(tree, c, child_path.clone(), depth + 1);
            self.loose_ticks -= usize::from(loose_child);
            let (p, sk) = match lowered {
                Ok(x) => x,
                Err(e) => {
                    self.loose_ticks -= usize::from(reticks);
                    return Err(e);
                }
            };
            kids.push(p);
            kid_skips.push(sk);
            kid_paths.push(child_path);
        }
        self.loose_ticks -= usize::from(reticks);
        self.loose_node = reticks;
        let count = kids.len();
        let all_skip = count > 0 && kid_skips.iter().all(|&x| x);
        let any_skip = kid_skips.iter().any(|&x| x);
        let arity = |need: &str| -> InputErrors {
            InputError::at(
                n.pos.clone(),
                format!("{id} needs {need}, and {path} has {count}"),
            )
            .into()
        };
        let one = |need_one: bool| -> Result<(), InputErrors> {
            if need_one && count != 1 {
                Err(arity("exactly one child"))
            } else {
                Ok(())
            }
        };
        let child_skip = kid_skips.first().copied().unwrap_or(false);
        let exact_op = match id.as_str() {
            "ReactiveSequence" => Some((Operator::Sequence, all_skip)),
            "ReactiveFallback" => Some((Operator::Fallback, all_skip)),
            "Inverter" => Some((Operator::Negation, child_skip)),
            "ForceSuccess" => Some((Operator::ForceSuccess, child_skip)),
            "ForceFailure" => Some((Operator::ForceFailure, child_skip)),
            "KeepRunningUntilFailure" => Some((Operator::KeepRunningUntilFailure, child_skip)),
            "GoalUpdater" => Some((Operator::Identity, child_skip)),
            _ => None,
        };
        if let Some((op, skips)) = exact_op {
            let part = self.composition.apply(self.store, op, kids).map_err(|_| {
                arity(match op {
                    Operator::Sequence | Operator::Fallback => "at least one child",
                    _ => "exactly one child",
                })
            })?;
            self.record(tree, node, path, Origin::Composed, part);
            return Ok((part, skips));
        }
        // Wrap children `range` of `kids` in recalls named `child@suffix`.
        let mut fresh = Vec::new();
        let mut remember = |this: &mut Self,
                            kids: &mut Vec<PartId>,
                            range: std::ops::Range<usize>,
                            suffix: &str,
                            outcome: bool,
                            recall: Recall| {
            for j in range {
                let name = format!("{}@{suffix}", kid_paths[j]);
                let r = if outcome {
                    let s_name = format!("{name}.s");
                    let success = this.store.ap(&s_name);
                    fresh.push(s_name);
                    Recall::Outcome { success }
                } else {
                    recall
                };
                kids[j] = this.wrap(tree, n.children[j], kids[j], &name, r);
                fresh.push(name);
            }
        };
        let abstracted = |how: &'static str| Origin::Abstracted { how };
        let (part, skips, how): (PartId, bool, String) = match id.as_str() {
            "Sequence" | "SequenceWithMemory" | "SequenceStar" | "AsyncSequence" | "Fallback"
            | "AsyncFallback" => {
                if count == 0 {
                    return Err(arity("at least one child"));
                }
                let seq = !id.contains("Fallback");
                let (op, recall, word) = if seq {
                    (Operator::Sequence, Recall::Success, "SUCCESS")
                } else {
                    (Operator::Fallback, Recall::Failure, "FAILURE")
                };
                remember(self, &mut kids, 0..count - 1, "done", false, recall);
                let wrapped = kids.clone();
                let p = self
                    .composition
                    .apply(self.store, op, kids)
                    .expect("children");
                if matches!(id.as_str(), "Sequence" | "Fallback") && self.exact_here() {
                    let done = kid_paths[..count - 1]
                        .iter()
                        .map(|k| format!("{k}@done"))
                        .collect();
                    self.exact_memory(tree, node, path, p, &wrapped, done, seq);
                    return Ok((p, all_skip));
                }
                let seq_memory = matches!(id.as_str(), "SequenceWithMemory" | "SequenceStar");
                let memory = match id.as_str() {
                    "SequenceWithMemory" | "SequenceStar" => {
                        "memory of the current child, kept across failures"
                    }
                    _ => "memory of the running child",
                };
                self.record(tree, node, path.clone(), abstracted("memory"), p);
                let mut how = format!(
                    "{memory}: on each tick the children before a hidden index are skipped as \
                     {word} (child@done)"
                );
                let mut p = p;
                // BT.CPP 4 returns RUNNING after a child that succeeded within
                // the tick when more children remain (to stay interruptible),
                // in AsyncSequence/AsyncFallback and in SequenceWithMemory
                // (every node of a real tree requires wake-up).
                if id.starts_with("Async") || seq_memory {
                    let name = format!("{path}@wait");
                    p = self.wrap(tree, node, p, &name, Recall::Running);
                    fresh.push(name);
                    how.push_str("; may return RUNNING between children (@wait, guarantee true)");
                }
                (p, all_skip, how)
            }
            "PipelineSequence" => {
                if count == 0 {
                    return Err(arity("at least one child"));
                }
                remember(
                    self,
                    &mut kids,
                    0..count - 1,
                    "pipe",
                    false,
                    Recall::RunningAsSuccess,
                );
                let wrapped = kids.clone();
                let p = self
                    .composition
                    .apply(self.store, Operator::Sequence, kids)
                    .expect("children");
                if self.exact_here() {
                    let pipe = kid_paths[..count - 1]
                        .iter()
                        .map(|k| format!("{k}@pipe"))
                        .collect();
                    self.exact_pipeline(tree, node, path, p, &wrapped, pipe);
                    return Ok((p, all_skip));
                }
                self.record(tree, node, path.clone(), abstracted("pipeline"), p);
                let how = "remembers the furthest child ticked: a RUNNING child before it counts \
                           as SUCCESS (child@pipe)"
                    .to_string();
                (p, all_skip, how)
            }
            "RoundRobin" => {
                if count == 0 {
                    return Err(arity("at least one child"));
                }
                if exact_round_robin {
                    debug_assert!(!any_skip, "may_skip covers the children's SKIPPED");
                    let p = self.exact_round_robin(tree, node, path, kids);
                    return Ok((p, false));
                }
                remember(self, &mut kids, 0..count, "done", false, Recall::Failure);
                let p = self
                    .composition
                    .apply(self.store, Operator::Fallback, kids)
                    .expect("children");
                self.record(tree, node, path.clone(), abstracted("round robin"), p);
                // Nav2 (`round_robin_node.cpp`) ticks at least one child on
                // every tick (its failure count is below the number of
                // children whenever it is ticked): the child that decided
                // (its SUCCESS, RUNNING or the last FAILURE) is never masked.
                let unmasked: Vec<F> = kid_paths
                    .iter()
                    .map(|k| {
                        let d = self.store.ap(&format!("{k}@done"));
                        self.store.not(d)
                    })
                    .collect();
                let one = self.store.or(unmasked);
                let always = self.store.globally(one);
                self.composition.constrain(self.store, p, always);
                let how = "hidden start index and failure count: the result is one child's \
                           SUCCESS, RUNNING or FAILURE; every other child is skipped as \
                           FAILURE (child@done, never all of them)"
                    .to_string();
                (p, false, how)
            }
            "RecoveryNode" => {
                if count != 2 {
                    return Err(arity("exactly two children"));
                }
                if let Some(plan) = exact_recovery {
                    let p = self.exact_recovery(tree, node, path, [kids[0], kids[1]], plan);
                    return Ok((p, false));
                }
                // `number_of_retries="0"`: Nav2 since jazzy
                // (`recovery_node.cpp`: `while (... retry_count_ <
                // number_of_retries_)`) returns FAILURE without ticking a
                // child; humble's loop (`retry_count_ <= number_of_retries_`)
                // ticks the first child once and never the recovery. Both
                // are covered by choosing between the first child and a
                // FAILURE that ticks nothing.
                let never = n.attribute("number_of_retries").map(str::trim) == Some("0");
                let (name, op) = if never {
                    let never_ticked = Recall::Failure;
                    (
                        format!("{}@never", kid_paths[1]),
                        Operator::Recall {
                            guard: crate::ltl::TRUE,
                            recall: never_ticked,
                        },
                    )
                } else {
                    (format!("{}@recovery", kid_paths[1]), Operator::ForceFailure)
                };
                let ff = self
                    .composition
                    .apply(self.store, op, vec![kids[1]])
                    .expect("one child");
                self.record(tree, n.children[1], name, Origin::Synthetic, ff);
                let last = format!("{path}@last");
                let guard = self.store.ap(&last);
                let p = self
                    .composition
                    .apply(self.store, Operator::Choose { guard }, vec![kids[0], ff])
                    .expect("two children");
                self.record(tree, node, path.clone(), abstracted("recovery"), p);
                fresh.push(last);
                let how = if never {
                    "no retries: the first child's result (when @last), or FAILURE without \
                     ticking a child"
                } else {
                    "retries within a tick: the result is the last child ticked, the first \
                     (when @last) or the recovery with its SUCCESS turned to FAILURE"
                }
                .to_string();
                (p, kid_skips[0], how)
            }
            "IfThenElse" | "WhileDoElse" => {
                if count != 2 && count != 3 {
                    return Err(arity("two or three children"));
                }
                if any_skip {
                    return Err(InputError::at(
                        n.pos.clone(),
                        format!(
                            "{id} at {path}: a child may return SKIPPED, which is not modelled \
                             here (give that child a contract)"
                        ),
                    )
                    .into());
                }
                let memory = id == "IfThenElse";
                if memory {
                    remember(self, &mut kids, 0..1, "done", true, Recall::Success);
                }
                let p = self
                    .composition
                    .apply(self.store, Operator::IfThenElse, kids)
                    .expect("two or three children");
                let mut p = p;
                let mut how = if memory {
                    "remembers the branch taken: the condition's result may be recalled \
                     (cond@done, cond@done.s) instead of ticked"
                        .to_string()
                } else {
                    "condition re-evaluated every tick (exact)".to_string()
                };
                self.record(tree, node, path.clone(), abstracted("if-then-else"), p);
                if !memory && count == 2 {
                    let name = format!("{path}@else");
                    let s_name = format!("{name}.s");
                    let success = self.store.ap(&s_name);
                    p = self.wrap(tree, node, p, &name, Recall::Outcome { success });
                    fresh.extend([name, s_name]);
                    how = "without an else branch, the result on a false condition is left free"
                        .to_string();
                }
                (p, false, how)
            }
            "Parallel" => return self.parallel(tree, node, path, kids, kid_paths, &kid_skips),
            _ => {
                one(true)?;
                let (suffix, recall, how): (&str, Recall, &str) = match id.as_str() {
                    "RetryUntilSuccessful" | "RetryUntilSuccesful" => (
                        "wait",
                        Recall::Running,
                        "re-ticks its child within a tick: returns the child's last result, or \
                         RUNNING with no child running (@wait, guarantee true)",
                    ),
                    "Repeat" => (
                        "wait",
                        Recall::Running,
                        "counts the child's successes: returns the child's last result, or \
                         RUNNING with no child running (@wait, guarantee true)",
                    ),
                    "Delay" => (
                        "wait",
                        Recall::Running,
                        "waits before ticking the child: RUNNING with no child running \
                         (@wait, guarantee true), then the child's result",
                    ),
                    "Timeout" => (
                        "timeout",
                        Recall::Failure,
                        "a timer may halt the child and return FAILURE (@timeout)",
                    ),
                    "Precondition" => match n.attribute("else").map(str::trim) {
                        None | Some("FAILURE") => (
                            "else",
                            Recall::Failure,
                            "its script (not modelled) may return FAILURE instead (@else)",
                        ),
                        Some("SUCCESS") => (
                            "else",
                            Recall::Success,
                            "its script (not modelled) may return SUCCESS instead (@else)",
                        ),
                        Some("RUNNING") => (
                            "else",
                            Recall::Running,
                            "its script (not modelled) may return RUNNING instead (@else, \
                             guarantee true)",
                        ),
                        Some(_) => ("else", Recall::Running, ""),
                    },
                    "RunOnce" => ("once", Recall::Running, ""),
                    "RateController" => (
                        "hold",
                        Recall::Running,
                        "between periods answers RUNNING (Nav2's `return status()`) without \
                         ticking its child (@hold, guarantee true)",
                    ),
                    _ => ("hold", Recall::Running, ""),
                };
                let name = format!("{path}@{suffix}");
                let (recall, how, skips) = if how.is_empty() {
                    // Outcomes left free: RunOnce's remembered (or skipped)
                    // result, a Precondition's non-literal `else`, and the
                    // Nav2/v3 decorators that answer without ticking.
                    let s_name = format!("{name}.s");
                    let success = self.store.ap(&s_name);
                    fresh.push(s_name);
                    match id.as_str() {
                        "RunOnce" => (
                            Recall::Outcome { success },
                            "after its child completed, returns the remembered result or \
                             SKIPPED without ticking it (@once)",
                            n.attribute("then_skip").map(str::trim) != Some("false"),
                        ),
                        "Precondition" => (
                            Recall::Outcome { success },
                            "its script (not modelled) may return its `else` status instead \
                             (@else)",
                            true,
                        ),
                        _ => {
                            let f_name = format!("{name}.f");
                            let failure = self.store.ap(&f_name);
                            fresh.push(f_name);
                            (
                                Recall::Any { success, failure },
                                "may answer any status without ticking its child (period, \
                                 distance, speed, trigger or blackboard state not modelled; \
                                 @hold, guarantee true)",
                                false,
                            )
                        }
                    }
                } else {
                    (recall, how, false)
                };
                let mut guard = self.store.ap(&name);
                fresh.push(name);
                let mut how = how.to_string();
                if id == "RateController" && pipelined(tree, node) {
                    // Holding needs a status other than IDLE, which the
                    // PipelineSequence clears whenever it completes or halts;
                    // so the controller succeeded or held before and the
                    // pipeline has moved past it: it holds only when its
                    // `@pipe` is true (and its RUNNING counts as done).
                    let pipe = self.store.ap(&format!("{path}@pipe"));
                    guard = self.store.and([guard, pipe]);
                    how.push_str("; under a PipelineSequence, only when its @pipe holds");
                }
                let p = self
                    .composition
                    .apply(self.store, Operator::Recall { guard, recall }, kids)
                    .expect("one child");
                self.record(tree, node, path.clone(), abstracted("decorator"), p);
                if id == "RateController" && !self.multi_pass {
                    // At the first instant every node is IDLE, and an IDLE
                    // RateController ticks its child (`first_time_`,
                    // `rate_controller.cpp`); so does one that its parent
                    // reset before ticking it again within the instant.
                    let hold = self.store.ap(&format!("{path}@hold"));
                    let not_yet = self.store.not(hold);
                    self.composition.constrain(self.store, p, not_yet);
                    how.push_str("; never at the first instant");
                }
                (p, skips || child_skip, how)
            }
        };
        self.note(tree, node, &path, how, fresh);
        Ok((part, skips))
    }

    /// BehaviorTree.CPP's Parallel: thresholds as integer literals (negative
    /// counts from the number of children; defaults: all must succeed, one
    /// failure fails), finished children remembered.
    fn parallel(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        mut kids: Vec<PartId>,
        kid_paths: Vec<String>,
        kid_skips: &[bool],
    ) -> Result<(PartId, bool), InputErrors> {
        let all_skip = kid_skips.iter().all(|&x| x);
        let n = tree.node(node);
        let count = kids.len() as i64;
        let err = |msg: String| -> InputErrors { InputError::at(n.pos.clone(), msg).into() };
        if count == 0 {
            return Err(err(format!(
                "Parallel needs at least one child, and {path} has 0"
            )));
        }
        let threshold = |names: &[&str], default: i64| -> Result<i64, InputErrors> {
            match names.iter().find_map(|a| n.attribute(a).map(|v| (a, v))) {
                None => Ok(default),
                Some((a, v)) => {
                    let t: i64 = v.trim().parse().map_err(|_| {
                        err(format!(
                            "Parallel at {path}: {a}=\"{v}\" is not an integer literal (a \
                             blackboard threshold is not modelled; give the node a literal)"
                        ))
                    })?;
                    Ok(if t < 0 { count + t + 1 } else { t })
                }
            }
        };
        let m = threshold(&["success_count", "success_threshold", "threshold"], -1)?;
        let ft = threshold(&["failure_count", "failure_threshold"], 1)?;
        if m < 1 || m > count {
            return Err(err(format!(
                "Parallel at {path}: success threshold {m} is outside 1..={count}"
            )));
        }
        let subsets = binomial(count as u64, m as u64);
        if subsets > MAX_PARALLEL_SUBSETS {
            return Err(err(format!(
                "Parallel at {path}: {count} children with threshold {m} make {subsets} \
                 subsets (limit {MAX_PARALLEL_SUBSETS})"
            )));
        }
        let mut fresh = Vec::new();
        // A SKIPPED child is neither a success nor a failure, except that
        // with a negative success threshold BT.CPP counts it as a success.
        let counts_skip = names_value(n, &["success_count", "success_threshold", "threshold"])
            .is_none_or(|v| v.trim().starts_with('-'));
        for (j, kp) in kid_paths.iter().enumerate() {
            if kid_skips[j] {
                let name = format!("{kp}@skipped");
                let r = if counts_skip {
                    Recall::Success
                } else {
                    Recall::Running
                };
                kids[j] = self.wrap(tree, n.children[j], kids[j], &name, r);
                fresh.push(name);
            }
            let name = format!("{kp}@done");
            let s_name = format!("{name}.s");
            let success = self.store.ap(&s_name);
            kids[j] = self.wrap(
                tree,
                n.children[j],
                kids[j],
                &name,
                Recall::Outcome { success },
            );
            fresh.extend([name, s_name]);
        }
        let m = m as usize;
        let p = self
            .composition
            .apply(self.store, Operator::ParallelMOfN { m }, kids)
            .expect("1 <= m <= n");
        self.record(
            tree,
            node,
            path.clone(),
            Origin::Abstracted { how: "parallel" },
            p,
        );
        let mut how = format!(
            "remembers finished children: each may be recalled with its result (child@done, \
             child@done.s) instead of ticked; SUCCESS at {m} successes"
        );
        let mut p = p;
        if ft >= 1 && ft < count - m as i64 + 1 {
            let name = format!("{path}@fail");
            p = self.wrap(tree, node, p, &name, Recall::Failure);
            fresh.push(name);
            how.push_str(&format!(
                "; FAILURE at {ft} failures, before success is impossible, is left free (@fail)"
            ));
        }
        if kid_skips.iter().any(|&x| x) {
            how.push_str("; a child that may be SKIPPED is recalled as such (child@skipped)");
        }
        self.note(tree, node, &path, how, fresh);
        Ok((p, all_skip))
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
        match self.leaf_contract(tree.node(node), id) {
            Ok(Some((key, b))) => {
                let origin = Origin::Contract { key };
                return self.leaf(tree, node, path, b, origin);
            }
            Ok(None) => {}
            Err(e) => self
                .deferred_errors
                .push(InputError::at(tree.node(node).pos.clone(), e)),
        }
        let pos = tree.node(node).pos.clone();
        if self.options.strict {
            self.deferred_errors.push(InputError::at(
                pos.clone(),
                format!("leaf \"{id}\" at {path} has no contract (strict mode)"),
            ));
        }
        let condition = role == LeafRole::Condition
            || SYNCHRONOUS.contains(&id)
            || (role == LeafRole::Unknown && {
                self.reads.models.insert(id.to_string());
                self.forest
                    .model(id)
                    .is_some_and(|m| m.category == crate::tree::Category::Condition)
            });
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
    ) -> Result<(PartId, bool), InputErrors> {
        if let Some(b) = self.contract(target) {
            let origin = Origin::Interface {
                tree: target.to_string(),
            };
            return Ok((self.leaf(tree, node, path, b, origin), false));
        }
        let pos = tree.node(node).pos.clone();
        self.reads.trees.insert(target.to_string());
        let from = self.stack.last().cloned().unwrap_or_default();
        let found = self
            .forest
            .subtree_target(&from, target)
            .and_then(|name| Some((self.forest.tree(&name)?, name)));
        let Some((inner, resolved)) = found else {
            let message = if self.forest.defines(target) {
                let files: Vec<&str> = self
                    .forest
                    .defining(target)
                    .into_iter()
                    .map(|(name, _)| name)
                    .collect();
                format!(
                    "SubTree \"{target}\" at {path}: several files define that ID ({}) and \
                     neither this file nor one it includes does",
                    files.join(", ")
                )
            } else {
                format!(
                    "SubTree \"{target}\" at {path}: no BehaviorTree with that ID and no \
                     contract for it (known trees: {})",
                    self.forest.some_names(8)
                )
            };
            return Err(InputError::at(pos, message).into());
        };
        let target = resolved.as_str();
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
        let (child, skips) = result?;
        let part = self
            .composition
            .apply(self.store, Operator::Identity, vec![child])
            .expect("identity takes one child");
        let origin = Origin::Inlined {
            tree: target.to_string(),
        };
        self.record(tree, node, path, origin, part);
        Ok((part, skips))
    }
}

/// Control nodes and decorators (beyond the ones the tree model names) that
/// have a lowering of their own; every other one is of unknown semantics.
pub(crate) const MODELLED: &[&str] = &[
    "SequenceWithMemory",
    "SequenceStar",
    "AsyncSequence",
    "AsyncFallback",
    "PipelineSequence",
    "RoundRobin",
    "RecoveryNode",
    "IfThenElse",
    "WhileDoElse",
    "RetryUntilSuccessful",
    "RetryUntilSuccesful",
    "Repeat",
    "Timeout",
    "Delay",
    "RunOnce",
    "Precondition",
    "RateController",
    "DistanceController",
    "SpeedController",
    "GoalUpdatedController",
    "SingleTrigger",
    "PathLongerOnApproach",
    "GoalUpdater",
    "BlackboardCheckInt",
    "BlackboardCheckDouble",
    "BlackboardCheckString",
    "BlackboardCheckBool",
];

/// Nodes that emit the wake-up signal (BehaviorTree.CPP 4: after a child
/// that was IDLE completed synchronously, `emitWakeUpSignal()`), so that
/// `Tree::tickOnce()` ticks the root again within the instant.
/// (`sequence_with_memory_node.cpp`, `sequence_node.cpp` with `asynch_`,
/// `fallback_node.cpp`, `retry_node.cpp`, `repeat_node.cpp`.)
const WAKES: &[&str] = &[
    "SequenceWithMemory",
    "SequenceStar",
    "AsyncSequence",
    "AsyncFallback",
    "RetryUntilSuccessful",
    "RetryUntilSuccesful",
    "Repeat",
];

/// Nodes whose lowering does not say exactly when their children are
/// ticked, so that a child's tick proposition would not be its physical
/// tick: `RetryUntilSuccessful` and `Repeat` loop over a child that
/// completed (`retry_node.cpp`, `repeat_node.cpp`); Nav2's `RecoveryNode`,
/// where it is not lowered exactly (`recovery::RecoveryPlan`), ticks its
/// first child again after the recovery succeeded (`recovery_node.cpp`);
/// the wake-up RUNNING of `SequenceWithMemory` and the
/// `Async*` nodes comes after a child was ticked; the `@done` of a
/// `RoundRobin` not lowered exactly (`round_robin`) stands for children
/// that were ticked and failed as well as for skipped ones; a `Parallel`'s
/// early `@fail`, a `WhileDoElse` without an else
/// branch and an `IfThenElse` answer without the composition ticking the
/// children they did tick. Their subtrees keep the per-instant
/// abstractions.
const LOOSE_TICKS: &[&str] = &[
    "RetryUntilSuccessful",
    "RetryUntilSuccesful",
    "Repeat",
    "RecoveryNode",
    "SequenceWithMemory",
    "SequenceStar",
    "AsyncSequence",
    "AsyncFallback",
    "RoundRobin",
    "Parallel",
    "IfThenElse",
    "WhileDoElse",
    // Nav2 decorators whose code was not examined: whether they leave a
    // RUNNING child unticked is not known.
    "DistanceController",
    "SpeedController",
    "GoalUpdatedController",
    "SingleTrigger",
    "PathLongerOnApproach",
    "BlackboardCheckInt",
    "BlackboardCheckDouble",
    "BlackboardCheckString",
    "BlackboardCheckBool",
];

/// BehaviorTree.CPP built-in leaves that never return RUNNING (synchronous
/// actions and conditions); without a contract they get the condition default.
const SYNCHRONOUS: &[&str] = &[
    "Script",
    "ScriptCondition",
    "SetBlackboard",
    "UnsetBlackboard",
    "WasEntryUpdated",
];

/// BehaviorTree.CPP v4 pre-condition attributes (any node).
const PRECONDITIONS: &[&str] = &["_skipIf", "_successIf", "_failureIf", "_while"];

/// A Parallel's M-of-N behavior grows with the binomial coefficient.
pub const MAX_PARALLEL_SUBSETS: u64 = 1024;

/// Whether `node` is a child, other than the last, of a PipelineSequence of
/// the same tree.
fn pipelined(tree: &Tree, node: NodeId) -> bool {
    tree.node(node).parent.is_some_and(|p| {
        let parent = tree.node(p);
        parent.kind.id() == "PipelineSequence" && parent.children.last() != Some(&node)
    })
}

fn names_value<'a>(n: &'a crate::tree::Node, names: &[&str]) -> Option<&'a str> {
    names.iter().find_map(|a| n.attribute(a))
}

fn binomial(n: u64, k: u64) -> u64 {
    let k = k.min(n - k);
    let mut r: u64 = 1;
    for i in 0..k {
        r = r.saturating_mul(n - i) / (i + 1);
    }
    r
}

mod recovery;
mod round_robin;
pub(crate) mod state;
pub mod status;

#[cfg(test)]
mod tests;
