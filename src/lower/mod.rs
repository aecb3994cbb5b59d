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
use crate::tree::catalogue::{Builtin, Control, Decorator, Leaf};
use crate::tree::{Forest, Kind, LeafRole, NodeId, Tree, escape_segment};
use control::Plans;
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
    /// Stop lowering (with [`LowerError::Timeout`]) after this long: the
    /// `--timeout` of the obligations that need the tree.
    pub timeout: Option<std::time::Duration>,
}

/// Why a tree was not lowered.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LowerError {
    /// Bad input, at its positions.
    Input(InputErrors),
    /// Lowering ran past [`Options::timeout`]: no verdict, not bad input.
    Timeout(std::time::Duration),
    /// The process's heap passed its budget (`--max-memory`, in bytes)
    /// while lowering: no verdict, not bad input.
    MemoryLimit(usize),
}

impl From<InputErrors> for LowerError {
    fn from(e: InputErrors) -> Self {
        LowerError::Input(e)
    }
}

impl std::fmt::Display for LowerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LowerError::Input(e) => e.fmt(f),
            LowerError::Timeout(d) => write!(
                f,
                "lowering the tree took longer than the timeout ({:.1} s)",
                d.as_secs_f64()
            ),
            LowerError::MemoryLimit(bytes) => write!(
                f,
                "memory budget of {} MiB reached while lowering the tree (the whole process's heap; --max-memory)",
                crate::memory::mib(*bytes)
            ),
        }
    }
}

impl std::error::Error for LowerError {}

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
    /// its tick proposition by its parent `Q` (`G(P@tick)` for the root);
    /// `None` where it is built on demand ([`Lowered::tick_def`]).
    /// Conjoined into the parent's state where the part is stateful; the
    /// others are there for status atoms.
    tick_defs: Vec<Option<F>>,
    /// Per part: the condition, over the instant's letter and state, under
    /// which its parent, when ticked, ticks it (`true` for the root);
    /// `None` where it is the part's precondition within its parent in the
    /// composition, built on demand ([`Lowered::tick_local`]).
    tick_local: Vec<Option<F>>,
    /// Per part: the condition under which its parent, having ticked it,
    /// does not halt it later in the instant (`true` but under a
    /// `PipelineSequence`); see [`kept_name`].
    pub kept_local: Vec<F>,
    /// Per part: whether its tick proposition, given its parent's, is its
    /// physical tick (false under nodes with loose ticks:
    /// [`Control::loose_ticks`], [`Decorator::loose_ticks`]).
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
    /// Per part: the outermost child ticked twice in one instant (by an
    /// exact `RecoveryNode`, `RetryUntilSuccessful` or `Repeat`) whose
    /// subtree holds the part, and when its two ticks happen.
    pub retick: Vec<Option<Retick>>,
    /// Per part: its tick condition within its parent at the child's first
    /// tick (`tick_local` before it was rewritten as the last pass), for
    /// parts below a child ticked twice.
    pub first_local: Vec<Option<F>>,
    /// Per part: whether its tick proposition is exactly its tick in the last
    /// pass of the child ticked twice above it (its tick was exact before
    /// that child's ticks were rewritten as the last pass).
    pub tick_last: Vec<bool>,
}

/// A part of a child ticked twice in one instant ([`retick`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Retick {
    /// That child.
    pub root: PartId,
    /// When its first tick happens (in terms of the instant's letter and
    /// state).
    pub first: F,
    /// When its second tick, the last pass, happens.
    pub again: F,
    /// Whether the part's status is described exactly: the child's last
    /// pass is exact and no other child ticked twice holds the part.
    pub exact: bool,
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

/// The tick condition of a child whose definitions were deferred
/// ([`Lowerer::defer_child`]): its precondition within its parent.
fn default_local(store: &mut Store, comp: &Composition, c: PartId) -> F {
    let parent = comp.part(c).parent.expect("a deferred tick has a parent");
    behavior::pre::pre_within(store, comp, parent, c)
}

/// The tick definition of a child whose definitions were deferred.
fn default_def(store: &mut Store, comp: &Composition, nodes: &[LoweredNode], c: PartId) -> F {
    let local = default_local(store, comp, c);
    tick_definition(store, comp, nodes, c, local)
}

/// `G(c@tick <-> P@tick & local)`, with `P` the parent of `c` in `comp`.
fn tick_definition(
    store: &mut Store,
    comp: &Composition,
    nodes: &[LoweredNode],
    c: PartId,
    local: F,
) -> F {
    let parent = comp.part(c).parent.expect("a deferred tick has a parent");
    let (own, of_child) = (tick_name(&nodes[parent].path), tick_name(&nodes[c].path));
    definition(store, &own, &of_child, local)
}

/// `G(child <-> own & when)`: the child's tick (or kept) proposition
/// defined by its owner's.
fn definition(store: &mut Store, own: &str, child: &str, when: F) -> F {
    let own = store.ap(own);
    let child = store.ap(child);
    let when = store.and2(own, when);
    let iff = store.equiv(child, when);
    store.globally(iff)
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

    /// Each node's path as a person reads it, where it differs from the
    /// path: a node's segment is its `name=` when it has one that no sibling
    /// shares (Nav2's `NavigateRecovery/NavigateWithReplanning/...` instead
    /// of `RecoveryNode/PipelineSequence/...`). Paths themselves stay made of
    /// IDs: they name propositions and cache keys, which a rename must not
    /// change.
    pub fn display_paths(&self) -> BTreeMap<String, String> {
        // Parents before children: a parent's path is a prefix of theirs.
        let mut order: Vec<&LoweredNode> = self
            .nodes
            .iter()
            .filter(|n| self.copy_of[n.part].is_none() && !n.path.contains('@'))
            .collect();
        order.sort_by_key(|n| (n.path.matches('/').count(), n.path.clone()));
        // How many siblings carry each name, or have it as their segment (a
        // name equal to a sibling's ID would make two paths read the same).
        let mut names: BTreeMap<(String, String), usize> = BTreeMap::new();
        for n in &order {
            if let Some((parent, segment)) = n.path.rsplit_once('/') {
                *names
                    .entry((parent.to_string(), segment.to_string()))
                    .or_default() += 1;
                if let Some(name) = n.name.as_deref().map(str::trim).filter(|m| *m != segment) {
                    let name = crate::tree::escape_segment(name);
                    *names.entry((parent.to_string(), name)).or_default() += 1;
                }
            }
        }
        let mut shown: BTreeMap<String, String> = BTreeMap::new();
        for n in &order {
            let Some((parent, segment)) = n.path.rsplit_once('/') else {
                continue;
            };
            let label = match n.name.as_deref().map(str::trim) {
                Some(name) if !name.is_empty() && !name.contains(char::is_whitespace) => {
                    let name = crate::tree::escape_segment(name);
                    if names.get(&(parent.to_string(), name.clone())) == Some(&1) {
                        name
                    } else {
                        segment.to_string()
                    }
                }
                _ => segment.to_string(),
            };
            let prefix = shown
                .get(parent)
                .cloned()
                .unwrap_or_else(|| parent.to_string());
            shown.insert(n.path.clone(), format!("{prefix}/{label}"));
        }
        shown.retain(|path, display| path != display);
        shown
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

    /// Part `p`'s tick condition within its parent: over the instant's
    /// letter and state, when its parent, ticked, ticks it (`true` for the
    /// root).
    pub fn tick_local(&self, store: &mut Store, p: PartId) -> F {
        self.tick_local[p].unwrap_or_else(|| default_local(store, &self.composition, p))
    }

    /// Part `p`'s tick definition, `G(P@tick <-> Q@tick & c)` with `c` its
    /// [`Lowered::tick_local`] (`G(P@tick)` for the root).
    pub fn tick_def(&self, store: &mut Store, p: PartId) -> F {
        self.tick_defs[p].unwrap_or_else(|| default_def(store, &self.composition, &self.nodes, p))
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
) -> Result<Lowered, LowerError> {
    let general = |e: String| InputErrors::from(InputError::general(e));
    // (The name the caller asked for is its own input; what it resolves to
    // is recorded when the lowering reads that tree.)
    let name = forest.resolve(tree_id).map_err(general)?;
    let tree_id = name.as_str();
    // Under `tickOnce()`, a node that emits the wake-up signal makes the
    // root be ticked again within the instant, re-ticking nodes that already
    // completed in it; the exact transitions assume one tick per instant, so
    // such a tree is lowered with the per-instant abstractions throughout,
    // and no tick proposition below its root is its physical tick.
    let deadline = options.timeout.map(|t| std::time::Instant::now() + t);
    let first = lower_with(store, forest, contracts, tree_id, options, true, deadline)?;
    if options.tick == Tick::Once && first.1 {
        let again = lower_with(store, forest, contracts, tree_id, options, false, deadline);
        return Ok(again?.0);
    }
    Ok(first.0)
}

/// [`lower`], exactly where `exact_allowed`, stopping at `deadline`; also
/// whether a wake-up emitter was lowered.
#[allow(clippy::too_many_arguments)]
fn lower_with(
    store: &mut Store,
    forest: &Forest,
    contracts: &BTreeMap<String, Behavior>,
    tree_id: &str,
    options: &Options,
    exact_allowed: bool,
    deadline: Option<std::time::Instant>,
) -> Result<(Lowered, bool), LowerError> {
    let mut view = view::View::new(forest, contracts);
    let tree = view.root(tree_id).ok_or_else(|| {
        InputErrors::from(InputError::general(format!(
            "tree \"{tree_id}\" could not be read"
        )))
    })?;
    let mut l = Lowerer {
        store,
        view,
        options,
        composition: Composition::new(),
        nodes: Vec::new(),
        defaulted: Vec::new(),
        abstractions: Vec::new(),
        deferred_errors: InputErrors::default(),
        stack: vec![tree_id.to_string()],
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
        unreset_child: false,
        exact: Vec::new(),
        views: Vec::new(),
        retick: Vec::new(),
        first_local: Vec::new(),
        tick_last: Vec::new(),
        pass_props: Vec::new(),
        deadline,
        timed_out: false,
        over_memory: None,
    };
    let root = tree.root();
    let path = tree.node(root).path.clone();
    let lowered = l.node(tree, root, path, 1);
    // (Asked again: the last node may have run past the deadline after its
    // last check.)
    if l.out_of_time() {
        if let Some(bytes) = l.over_memory {
            return Err(LowerError::MemoryLimit(bytes));
        }
        let limit = options.timeout.unwrap_or_default();
        return Err(LowerError::Timeout(limit));
    }
    let (top, _) = lowered?;
    if !l.deferred_errors.is_empty() {
        return Err(l.deferred_errors.into());
    }
    // The root is ticked at every instant.
    let root_tick = l.store.ap(&tick_name(&l.nodes[top].path));
    let always = l.store.globally(root_tick);
    l.tick_defs[top] = Some(always);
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
    // (Two parts of one name would share their tick propositions: a bug in
    // a lowering, never to be answered with a verdict.)
    assert_eq!(by_path.len(), l.nodes.len(), "lowered paths are unique");
    let saw_wake = l.saw_wake;
    Ok((
        Lowered {
            tree: tree_id.to_string(),
            composition: l.composition,
            nodes: l.nodes,
            defaulted: l.defaulted,
            abstractions: l.abstractions,
            by_path,
            reads: l.view.into_reads(),
            tick_defs: l.tick_defs,
            tick_local: l.tick_local,
            kept_local: l.kept_local,
            tick_exact: l.tick_exact,
            tick_parent: l.tick_parent,
            copy_of: l.copy_of,
            exact: l.exact,
            views: l.views,
            retick: l.retick,
            first_local: l.first_local,
            tick_last: l.tick_last,
        },
        saw_wake,
    ))
}

struct Lowerer<'a> {
    store: &'a mut Store,
    /// The only way to the forest and the contracts: what is read through
    /// it is recorded ([`view`]).
    view: view::View<'a>,
    options: &'a Options,
    composition: Composition,
    nodes: Vec<LoweredNode>,
    defaulted: Vec<DefaultedLeaf>,
    abstractions: Vec<Abstraction>,
    deferred_errors: InputErrors,
    /// The trees being inlined, outermost first.
    stack: Vec<String>,
    /// Whether stateful nodes may be lowered exactly at all (see
    /// [`lower`]: not under `tickOnce()` with a wake-up emitter).
    exact_allowed: bool,
    /// How many ancestors of the node being lowered do not state exactly
    /// when it is ticked ([`Control::loose_ticks`],
    /// [`Decorator::loose_ticks`]).
    loose_ticks: usize,
    /// Whether a node that may emit the wake-up signal was lowered.
    saw_wake: bool,
    /// Children that their parent may halt after their tick returned
    /// RUNNING, with the condition under which it does not.
    custom_kept: BTreeMap<PartId, F>,
    tick_defs: Vec<Option<F>>,
    tick_local: Vec<Option<F>>,
    kept_local: Vec<F>,
    tick_exact: Vec<bool>,
    tick_parent: Vec<Option<PartId>>,
    copy_of: Vec<Option<PartId>>,
    /// Whether the root may be ticked more than once per instant
    /// (`tickOnce()` with a wake-up emitter): no tick proposition is then
    /// exact below the root.
    multi_pass: bool,
    /// Whether the parts being recorded belong to a node with loose ticks
    /// ([`Control::loose_ticks`], [`Decorator::loose_ticks`]): its own part
    /// and the wrappers around its children.
    loose_node: bool,
    /// Whether the node about to be lowered is a child that its parent
    /// never resets (`SkipUnlessUpdated`, `WaitValueUpdate`:
    /// `updated_decorator.cpp` has no `resetChild`; `ManualSelector`): its
    /// status stays SUCCESS or FAILURE between runs, so a node that counts
    /// skipped children from its IDLE start (`skipped_count_` in
    /// `sequence_node.cpp`) may answer SKIPPED when any child was.
    unreset_child: bool,
    exact: Vec<ExactNode>,
    views: Vec<Option<Behavior>>,
    retick: Vec<Option<Retick>>,
    first_local: Vec<Option<F>>,
    tick_last: Vec<bool>,
    /// Fresh propositions that stand for a choice or a fact of one tick of
    /// their node (`owner path`, name): a node ticked twice in one instant
    /// gets a copy of them for its second tick.
    pass_props: Vec<(String, String)>,
    /// When to stop ([`Options::timeout`]); `timed_out` once past it or
    /// past the memory budget (the error that unwinds the lowering is then
    /// not bad input).
    deadline: Option<std::time::Instant>,
    timed_out: bool,
    /// The memory budget (bytes) found passed.
    over_memory: Option<usize>,
}

impl Lowerer<'_> {
    /// Whether the deadline has passed (remembered in `timed_out`).
    fn out_of_time(&mut self) -> bool {
        if self
            .deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.timed_out = true;
        }
        if let Some(bytes) = crate::memory::over_budget() {
            self.over_memory = Some(bytes);
            self.timed_out = true;
        }
        self.timed_out
    }

    /// A contract lookup, recorded.
    fn contract(&mut self, key: &str) -> Option<Behavior> {
        self.view.contract(key)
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
        let mut best: Vec<(usize, &str, Behavior)> = Vec::new();
        for (key, b) in self.view.contracts_from(&prefix) {
            let Ok(s) = Selector::parse(key) else {
                continue;
            };
            if s.id != id || !s.matches(n) {
                continue;
            }
            let count = s.attributes.len();
            match best.first().map(|&(c, _, _)| c) {
                Some(c) if c > count => {}
                Some(c) if c == count => best.push((count, key, b)),
                _ => best = vec![(count, key, b)],
            }
        }
        match &best[..] {
            [] => Ok(self.contract(id).map(|b| (id.to_string(), b))),
            [(_, key, b)] => {
                self.view.note_contract(key);
                Ok(Some((key.to_string(), *b)))
            }
            _ => {
                let keys: Vec<&str> = best.iter().map(|(_, k, _)| *k).collect();
                Err(format!(
                    "leaf \"{id}\" matches the contracts {} equally: make one more specific",
                    keys.join(", ")
                ))
            }
        }
    }

    /// Whether some file defines a tree with this ID, recorded.
    fn has_tree(&mut self, id: &str) -> bool {
        self.view.has_tree(id)
    }

    fn record(&mut self, tree: &Tree, node: NodeId, path: String, origin: Origin, part: PartId) {
        debug_assert_eq!(part, self.nodes.len(), "one part per node, in order");
        // Each child is ticked when this part is and its precondition within
        // this part holds.
        // A stateful child's transitions read its tick, so the definition
        // becomes part of this part's state.
        for (i, c) in self
            .composition
            .part(part)
            .children
            .clone()
            .into_iter()
            .enumerate()
        {
            // (A node of many children is the slow case: each child's tick
            // condition names its left siblings.)
            if i % 64 == 63 && self.out_of_time() {
                break;
            }
            let kept_local = self.custom_kept.remove(&c).unwrap_or(crate::ltl::TRUE);
            let stateful = self.composition.part(c).behavior.is_stateful();
            if stateful || kept_local != crate::ltl::TRUE {
                let local = crate::behavior::pre::pre(self.store, &self.composition, c);
                let [tick, kept] = self.define_child(&path, part, c, local, kept_local);
                if stateful {
                    self.composition.constrain(self.store, part, tick);
                    self.composition.constrain(self.store, part, kept);
                }
            } else {
                self.defer_child(&path, part, c);
            }
            self.tick_exact[c] = !self.loose_node && !self.multi_pass;
        }
        self.tick_defs.push(Some(crate::ltl::TRUE));
        self.tick_local.push(Some(crate::ltl::TRUE));
        self.kept_local.push(crate::ltl::TRUE);
        self.tick_exact.push(true);
        self.tick_parent.push(None);
        self.copy_of.push(None);
        self.views.push(Some(self.composition.part(part).behavior));
        self.retick.push(None);
        self.first_local.push(None);
        self.tick_last.push(false);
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
        self.tick_local[c] = Some(local);
        self.tick_parent[c] = Some(owner);
        self.kept_local[c] = kept_local;
        let child = self.nodes[c].path.clone();
        let defs = [
            (tick_name(path), tick_name(&child), local),
            (kept_name(path), kept_name(&child), kept_local),
        ]
        .map(|(own, of_child, when)| definition(self.store, &own, &of_child, when));
        self.tick_defs[c] = Some(defs[0]);
        defs
    }

    /// Child `c` of the part `owner` at `path`, ticked when the part is and
    /// its precondition within the part holds, and never halted by it: its
    /// definitions are left to be built on demand ([`Lowerer::tick_local_of`],
    /// [`Lowerer::tick_def_of`]). The child is stateless, so no state reads
    /// them; building them here would make a node of n children cost n²
    /// (each condition names the left siblings).
    fn defer_child(&mut self, path: &str, owner: PartId, c: PartId) {
        // (The precondition within `owner` is the whole precondition only
        // while `owner` has no parent, as when `record` calls `pre`.)
        debug_assert!(self.composition.part(owner).parent.is_none());
        debug_assert_eq!(self.composition.part(c).parent, Some(owner));
        self.tick_local[c] = None;
        self.tick_defs[c] = None;
        self.tick_parent[c] = Some(owner);
        self.kept_local[c] = crate::ltl::TRUE;
        // The propositions are made now, in the order `define_child` makes
        // them: decisions number their variables by when a proposition was
        // made (`Store::import_order`).
        let child = self.nodes[c].path.clone();
        for name in [
            tick_name(path),
            tick_name(&child),
            kept_name(path),
            kept_name(&child),
        ] {
            self.store.ap(&name);
        }
    }

    /// [`Lowered::tick_local`] during the lowering, kept once built.
    fn tick_local_of(&mut self, p: PartId) -> F {
        if let Some(f) = self.tick_local[p] {
            return f;
        }
        let f = default_local(self.store, &self.composition, p);
        self.tick_local[p] = Some(f);
        f
    }

    /// [`Lowered::tick_def`] during the lowering, kept once built.
    fn tick_def_of(&mut self, p: PartId) -> F {
        if let Some(f) = self.tick_defs[p] {
            return f;
        }
        let local = self.tick_local_of(p);
        let f = tick_definition(self.store, &self.composition, &self.nodes, p, local);
        self.tick_defs[p] = Some(f);
        f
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
        if self.out_of_time() {
            // (Read as a timeout by `lower_with`, not as bad input.)
            return Err(InputError::at(n.pos.clone(), "out of time").into());
        }
        let unreset = std::mem::take(&mut self.unreset_child);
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
        if unreset && !skips {
            skips = n.children.iter().any(|&c| self.may_skip(tree, c));
        }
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

    /// Make the part `p` of the node at `path` exact: conjoin the state
    /// machine of `transitions` (initially false, `G (X m <-> next)`) to its
    /// state and list the node in [`Lowered::exact`].
    fn exact_node(
        &mut self,
        path: String,
        id: &str,
        how: String,
        propositions: Vec<String>,
        p: PartId,
        transitions: Vec<(F, F)>,
    ) {
        let constraint = state::machine(self.store, &transitions);
        self.composition.constrain(self.store, p, constraint);
        self.exact.push(ExactNode {
            path,
            id: id.to_string(),
            how,
            propositions,
            constraint,
            part: p,
            transitions,
        });
    }

    /// Whether the node being lowered may get exact transitions: allowed for
    /// the tree, and its tick proposition is its physical tick.
    fn exact_here(&self) -> bool {
        self.exact_allowed && self.loose_ticks == 0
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
        let inner = match n.kind.builtin() {
            Some(Builtin::Control(c)) => Inner::Control(c),
            Some(Builtin::Decorator(d)) => Inner::Decorator(d),
            Some(Builtin::Leaf(_)) | None => {
                return Ok(self.unknown(tree, node, path, n.kind.id()));
            }
        };
        self.saw_wake |= inner.wakes();
        // A child whose tick the lowering does not state exactly cannot
        // follow a transition over its tick: its subtree keeps the
        // per-instant abstractions.
        let plans = Plans {
            recovery: match inner {
                Inner::Control(Control::RecoveryNode) => self.recovery_plan(tree, node),
                _ => None,
            },
            round_robin: inner == Inner::Control(Control::RoundRobin)
                && self.round_robin_exact(tree, node),
            counted: match inner {
                Inner::Decorator(d @ (Decorator::RetryUntilSuccessful | Decorator::Repeat)) => {
                    self.counted_plan(tree, node, d)
                }
                _ => None,
            },
            wake: matches!(
                inner,
                Inner::Control(
                    Control::SequenceWithMemory | Control::AsyncSequence | Control::AsyncFallback
                )
            ) && self.exact_here()
                && !n.children.iter().any(|&c| self.may_skip(tree, c)),
            parallel: inner == Inner::Control(Control::Parallel)
                && self.exact_here()
                && n.children.len() <= MAX_EXACT_PARALLEL
                && !n.children.iter().any(|&c| self.may_skip(tree, c)),
        };
        // (An IfThenElse lowered exactly states when it ticks its children.)
        let exact_branch = inner == Inner::Control(Control::IfThenElse) && self.exact_here();
        let exact_plan = plans.recovery.is_some()
            || plans.round_robin
            || plans.wake
            || plans.counted.is_some()
            || plans.parallel
            || exact_branch;
        // A ParallelAll ticks a child that answers SKIPPED, which the
        // composition reads as not ticked.
        let skipping_parallel = inner == Inner::Control(Control::ParallelAll)
            && n.children.iter().any(|&c| self.may_skip(tree, c));
        let reticks = (inner.loose_ticks() && !exact_plan) || skipping_parallel;
        self.loose_ticks += usize::from(reticks);
        let mut kids = Children::default();
        for (j, &c) in n.children.iter().enumerate() {
            let child_path = format!("{path}{}", &tree.node(c).path[n.path.len()..]);
            // A recovery child that an exact RecoveryNode cannot describe on
            // its second tick keeps the per-instant abstractions.
            let loose_child = plans
                .recovery
                .is_some_and(|plan| j == 1 && plan.recovery.is_none());
            self.loose_ticks += usize::from(loose_child);
            self.unreset_child = matches!(
                inner,
                Inner::Decorator(Decorator::SkipUnlessUpdated | Decorator::WaitValueUpdate)
                    | Inner::Control(Control::ManualSelector)
            );
            let lowered = self.node(tree, c, child_path.clone(), depth + 1);
            self.loose_ticks -= usize::from(loose_child);
            let (p, sk) = match lowered {
                Ok(x) => x,
                Err(e) => {
                    self.loose_ticks -= usize::from(reticks);
                    return Err(e);
                }
            };
            kids.parts.push(p);
            kids.skips.push(sk);
            kids.paths.push(child_path);
        }
        self.loose_ticks -= usize::from(reticks);
        self.loose_node = reticks;
        let mut fresh = Vec::new();
        let made = match inner {
            Inner::Control(c) => self.control(tree, node, &path, c, kids, plans, &mut fresh)?,
            Inner::Decorator(d) => {
                self.decorator(tree, node, &path, d, kids, plans.counted, &mut fresh)?
            }
        };
        if let Some(how) = made.how {
            self.note(tree, node, &path, how, fresh);
        }
        Ok((made.part, made.skips))
    }

    /// `{id} needs {need}, and {path} has {count}`, at the node.
    fn arity(
        &self,
        tree: &Tree,
        node: NodeId,
        path: &str,
        need: &str,
        count: usize,
    ) -> InputErrors {
        let n = tree.node(node);
        let id = n.kind.id();
        InputError::at(
            n.pos.clone(),
            format!("{id} needs {need}, and {path} has {count}"),
        )
        .into()
    }

    /// Wrap children `range` of `kids` in recalls named `child@suffix`
    /// (with a free outcome `child@suffix.s` when `outcome`, else
    /// `recall`), the names pushed to `fresh`.
    #[allow(clippy::too_many_arguments)]
    fn remember(
        &mut self,
        tree: &Tree,
        node: NodeId,
        kids: &mut Children,
        range: std::ops::Range<usize>,
        suffix: &str,
        outcome: bool,
        recall: Recall,
        fresh: &mut Vec<String>,
    ) {
        for j in range {
            let name = format!("{}@{suffix}", kids.paths[j]);
            let r = if outcome {
                let s_name = format!("{name}.s");
                let success = self.store.ap(&s_name);
                fresh.push(s_name);
                Recall::Outcome { success }
            } else {
                recall
            };
            let child = tree.node(node).children[j];
            kids.parts[j] = self.wrap(tree, child, kids.parts[j], &name, r);
            fresh.push(name);
        }
    }

    fn leaf_node(
        &mut self,
        tree: &Tree,
        node: NodeId,
        path: String,
        id: &str,
        role: LeafRole,
    ) -> PartId {
        let builtin = match tree.node(node).kind.builtin() {
            Some(Builtin::Leaf(l)) => Some(l),
            _ => None,
        };
        // Built-in semantics win over a contract of that name.
        let always = match builtin {
            Some(Leaf::AlwaysSuccess) => Some(behavior::always_success()),
            Some(Leaf::AlwaysFailure) => Some(behavior::always_failure()),
            Some(
                Leaf::Script
                | Leaf::ScriptCondition
                | Leaf::SetBlackboard
                | Leaf::UnsetBlackboard
                | Leaf::WasEntryUpdated
                | Leaf::Sleep,
            )
            | None => None,
        };
        if let Some(b) = always {
            return self.leaf(tree, node, path, b, Origin::Builtin);
        }
        // `sleep_node.cpp`: its timer emits the wake-up signal.
        self.saw_wake |= builtin == Some(Leaf::Sleep);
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
            || builtin.is_some_and(Leaf::synchronous)
            || (role == LeafRole::Unknown && self.view.modelled_as_condition(id));
        let s_name = format!("{path}@s");
        let s = self.store.ap(&s_name);
        let (b, propositions) = if condition {
            (behavior::condition(self.store, s), vec![s_name])
        } else if builtin == Some(Leaf::Sleep) {
            // `sleep_node.cpp`: RUNNING until its timer fires, then SUCCESS;
            // never FAILURE.
            let b = Behavior::new(s, crate::ltl::FALSE, crate::ltl::TRUE);
            (b, vec![s_name])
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
        let from = self.stack.last().cloned().unwrap_or_default();
        let found = self.view.subtree(&from, target);
        let Some((inner, resolved)) = found else {
            let message = if self.has_tree(target) {
                let files = self.view.files_defining_for_error(target);
                format!(
                    "SubTree \"{target}\" at {path}: several files define that ID ({}) and \
                     neither this file nor one it includes does",
                    files.join(", ")
                )
            } else {
                format!(
                    "SubTree \"{target}\" at {path}: no BehaviorTree with that ID and no \
                     contract for it (known trees: {})",
                    self.view.some_tree_names_for_error(8)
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

/// A control node or a decorator of the catalogue.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Inner {
    Control(Control),
    Decorator(Decorator),
}

impl Inner {
    fn wakes(self) -> bool {
        match self {
            Inner::Control(c) => c.wakes(),
            Inner::Decorator(d) => d.wakes(),
        }
    }

    /// [`Control::loose_ticks`], [`Decorator::loose_ticks`].
    fn loose_ticks(self) -> bool {
        match self {
            Inner::Control(c) => c.loose_ticks(),
            Inner::Decorator(d) => d.loose_ticks(),
        }
    }
}

/// A control node's or decorator's children, lowered: their parts, whether
/// each may answer SKIPPED, their paths.
#[derive(Default)]
struct Children {
    parts: Vec<PartId>,
    skips: Vec<bool>,
    paths: Vec<String>,
}

impl Children {
    fn len(&self) -> usize {
        self.parts.len()
    }

    fn all_skip(&self) -> bool {
        !self.skips.is_empty() && self.skips.iter().all(|&x| x)
    }

    fn any_skip(&self) -> bool {
        self.skips.iter().any(|&x| x)
    }
}

/// What a family's lowering made: the node's part, whether it may answer
/// SKIPPED, and the note of its abstraction (none when it is exact or
/// composed, or noted itself).
struct Made {
    part: PartId,
    skips: bool,
    how: Option<String>,
}

impl Made {
    fn plain(part: PartId, skips: bool) -> Self {
        Made {
            part,
            skips,
            how: None,
        }
    }

    fn noted(part: PartId, skips: bool, how: String) -> Self {
        Made {
            part,
            skips,
            how: Some(how),
        }
    }
}

/// BehaviorTree.CPP v4 pre-condition attributes (any node).
const PRECONDITIONS: &[&str] = &["_skipIf", "_successIf", "_failureIf", "_while"];

/// The most children of a `Parallel` lowered exactly: its checks after each
/// child count over every child (O(N^2 M) formula nodes; 100 children took
/// 7 s to lower), and deciding grows fast with them (`verify --spec "G
/// true"`: 8 children with M = 4, FT = 2, 2.4 s; 16 with M = 8, FT = 3, past
/// 5 s). The corpus's have 2 or 3; a wider one keeps the abstraction.
pub const MAX_EXACT_PARALLEL: usize = 8;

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

mod control;
mod decorator;
mod recovery;
pub mod retick;
mod retry;
mod round_robin;
pub(crate) mod state;
pub mod status;
mod view;

#[cfg(test)]
mod tests;
