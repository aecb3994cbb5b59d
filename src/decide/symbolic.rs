//! The symbolic engine: the LTL tableau of Clarke, Grumberg and Hamaguchi
//! ("Another look at LTL model checking", CAV'94), the construction NuSMV
//! uses, held in BDDs, with the Emerson–Lei fixpoint for the fair states.
//!
//! A passing verification is an unsatisfiable formula, and then every state
//! must be ruled out. In behavior-tree obligations the states are sets of
//! independent facts: the explicit engine enumerates 2^n of them, a BDD holds
//! them in a few hundred nodes (see "Measurements").
//!
//! # The tableau
//!
//! *State variables.* One Boolean variable `x[g]`, read "`X g` holds", for
//! every subformula `X g` and for every `F/G/U/R/W/M` subformula `g` (its
//! expansion `X g`). Propositions and Boolean combinations need none, nor
//! does `g` in a top-level conjunct `G g` (below).
//!
//! *Letters on edges.* A state's future depends only on its `x` variables,
//! never on the letter read in it, so the letter is not part of the state: it
//! is read on the edge that enters a state. A proposition therefore has one
//! variable, not a current and a next copy, and sets of states never
//! mention propositions.
//!
//! *`sat(g)`*, over a letter and the state it enters, reads `g` through its
//! expansion: `sat(p) = p`, `sat(X g) = x[g]`,
//! `sat(a U b) = sat(b) | sat(a) & x[a U b]`,
//! `sat(a R b) = sat(b) & (sat(a) | x[a R b])`, and alike for `F`, `G` (as
//! `true U`, `false R`), `W` (as `U`) and `M` (as `R`).
//!
//! *Transition relation:* `⋀_g (x[g] <-> sat'(g))` from the current copy to
//! the letter and next copy, and `sat'(φ)` for each top-level conjunct `G φ`:
//! an invariant of every entered state instead of a state variable that
//! would be true in every reachable state. It stays partitioned: conjuncts
//! are merged in the order of their top variables while a cluster stays under
//! [`Config::cluster_nodes`] nodes, and each cluster carries the cube of the
//! variables no later cluster mentions, so images and preimages (relational
//! products, [`Manager::and_exists`]) quantify every variable right after its
//! last cluster.
//!
//! *Initial states:* `sat(f)` at position 0 (invariants included), letters
//! quantified. *Fairness:* one set per eventuality `g` (`F b`, `a U b` with
//! goal `b`; `a M b` with goal `a & b`): `!sat(g) | sat(goal)`, checked on the
//! letter and the state that an edge enters.
//!
//! # Deciding
//!
//! 1. Reachable states: breadth-first images from the initial states, each
//!    image of the new states only, while the search stays within
//!    [`Config::reach_nodes`] new BDD nodes; past that it is abandoned and
//!    step 2 starts from every state (the same answer: whether a state has a
//!    fair path does not depend on its being reachable). On tree
//!    obligations an image conjoins the frontier with the whole composed
//!    behavior and quantifies every letter: Nav2's navigator
//!    (`fixtures/nav2_navigator`, spec `reaches-goal-once-failures-stop`)
//!    allocated 3.4 million nodes in six images (2.3 s of a 3.2 s decision); abandoned
//!    after 250,000 nodes the decision takes 0.67 s, its preimages staying
//!    small. The budget is 25,000 nodes: on that tree the searches that
//!    finished within 250,000 took 47,000 to 93,000 and paid less than
//!    they cost, and `check` of the fixture takes 1.5 s instead of 1.9 s
//!    (`/usr/bin/time`, three runs each, interleaved); sticky(16/64) and
//!    patrol(8/32) stay within the budget (the same images, preimages and
//!    node counts), and the labelled corpus takes 0.71-0.73 s instead of
//!    0.67-0.71 s (`examples/corpus.rs --reach`).
//! 2. Fair states: the Emerson–Lei greatest fixpoint
//!    `νZ. ⋀_i EX E[Z U (Z ∧ J_i)]`, from the reachable states (or every
//!    state). For each
//!    fairness set in turn, `Z` becomes its states with a path of one edge or
//!    more inside `Z` that enters `Z` by an edge in `J_i` (a least fixpoint of
//!    preimages of the new states only, stopped early once it is all of `Z`);
//!    rounds go on until every set in a row leaves `Z` unchanged. Each round
//!    starts by trimming `Z` to its states with an infinite path inside `Z`
//!    (`νY. Z ∧ EX Y`), which every fair state has: dead ends then go in one
//!    cheap pass instead of one layer per round (`X^300 a & F G !a`: node
//!    limit after 37 s without the trim, 0.5 s with it).
//! 3. Satisfiable iff an initial state is fair. `Z` only shrinks, so the
//!    fixpoint stops as soon as it holds no initial state: sticky and patrol
//!    end that way, before the full fixpoint.
//!
//! A top-level disjunction is decided one disjunct at a time (smallest
//! first, stopping at the first satisfiable one), each with its own tableau:
//! the product tableau of all disjuncts tracks every disjunct's obligations
//! at once, and its reachable set can be everything: lines 2899 and 2901 of
//! the labelled corpus, negated behavior-tree specifications `!(c & …)`,
//! take 0.77 s and 14.9 s as one tableau, 0.1 ms each split
//! ([`Config::split_disjunctions`]).
//!
//! # Witnesses
//!
//! From an initial fair state, a cycle is attempted: for the fairness sets not
//! yet visited, a breadth-first search forward inside the fair states, layer
//! by layer, to the nearest edge into one of them, walked back through the
//! layers to a concrete path; then a search back to the state the attempt
//! started from. If that state cannot be reached again, the attempt ended in
//! a lower strongly connected component of the fair states; the path so far
//! becomes part of the prefix and the attempt starts again from its end (as
//! NuSMV iterates). Every fair state has a fair path inside the fair states,
//! so every search succeeds, and the descent through components ends. Letters
//! are chosen on each edge (with the fairness set where one is aimed for);
//! the lasso is over the store's proposition indices, and `satisfiable_with`
//! checks it with the lasso evaluator like any witness.
//!
//! # Variable order
//!
//! Static, from the formula ([`Order::GroupsLast`]): one group per
//! proposition, in the store's proposition order (the order of first
//! occurrence for parsed text; for a decision of `check`, the order
//! `Store::import` gives its private store: the order the formula's parts
//! were made in, see `Store::import_order`): the proposition's letter variable, then the
//! state variables of subformulas whose last proposition (in that order) it
//! is, children before parents. Each state variable's current and next copies
//! are adjacent, so renaming between them preserves the order.
//!
//! The measurements that chose it, and the other choices below: release
//! build, `examples/engines.rs --repeat 3` (median) and `examples/corpus.rs`
//! on `../shared/ltl/labelled.tsv` (3038 formulas), on a 2-core machine
//! shared with other builds (load 4 to 5; unloaded, the default runs
//! sticky(64) in 23 ms and patrol(32) in 284 ms, median of 5):
//!
//! | order | sticky(16) | sticky(64) | patrol(8) | patrol(32) | corpus |
//! |---|---|---|---|---|---|
//! | `GroupsLast` (default) | 1.3 ms | 24 ms | 8.0 ms | 466 ms | 1.73 s |
//! | `Groups`: multi-proposition variables first | 1.2 ms | 39 ms | 13.8 ms | 330 ms | 14.3 s |
//! | `Dfs`: first visit in the formula | > 10 s | > 10 s | 1505 ms | > 10 s | 2.86 s |
//!
//! On sticky and patrol the two group orders are the same order (every state
//! variable there mentions one proposition; node counts are identical): the
//! differences in those columns are the machine's load. Grouping is what
//! matters for the families: `G ⋀ (d_i -> X d_i)` is linear
//! with `x[d_i]` next to `d_i` and exponential when the store's operand order
//! (sorted by content hash, unrelated to `i`) scatters them, which is what the
//! depth-first order does. Where a subformula spans several propositions
//! decides the corpus: with those variables at the top of the order, line
//! 2902 (a behavior tree with eight `F(d & F a_i)`) alone takes 7.5 s; in the
//! group of their last proposition, 0.17 s.
//!
//! # Measurements
//!
//! The other choices, on the same runs:
//!
//! | configuration | sticky(16) | sticky(64) | patrol(8) | patrol(32) | corpus |
//! |---|---|---|---|---|---|
//! | default | 1.3 ms | 24 ms | 8.0 ms | 466 ms | 1.73 s |
//! | `Relation::Implies` (`x -> sat'`) | 11.1 ms | 3534 ms | 13.3 ms | 488 ms | 1.49 s |
//! | no invariants (`G φ` as a state variable) | 5.7 ms | 150 ms | 27.7 ms | 894 ms | 2.68 s |
//! | no clustering (`cluster_nodes = 1`) | 2.1 ms | 132 ms | 58 ms | 7463 ms | 3.93 s |
//! | `cluster_nodes = 1000` | 1.1 ms | 44 ms | 12.3 ms | 597 ms | 1.69 s |
//! | no disjunct splitting | (no top-level disjunction) | | | | 17.4 s |
//!
//! `<->` keeps the reachable states exact: with `->` every subset of
//! obligations is a state, and the fixpoint needs 6178 preimages on
//! sticky(64) instead of 193 (it is slightly faster on the corpus, whose
//! formulas are small). Clustering stops paying at 5000 nodes, where
//! patrol(32)'s relation is one cluster. Without splitting, lines 2901 and
//! 2899 take 14.9 s and 0.77 s of the 17.4. Other things tried and left out:
//! simplifying frontiers against the visited states (Coudert–Madre restrict)
//! changed no frontier, they are a few hundred nodes; conjoining the
//! restricting set into the relational product doubled patrol(32);
//! processing fairness sets in reverse order halves patrol's preimages (257
//! instead of 475) but doubles sticky(64)'s time and slows the corpus by a
//! fifth (an earlier run: 231 against 317 ms, 56 against 28 ms, 1.35 against
//! 1.09 s); a sweep
//! alternating direction, sets ordered by distance from the root, iterating
//! each set to its own fixpoint, and the letter after its group's state
//! variables were no better. What is left is the BDD package: nearly all
//! the time is in the hash tables of its unique table and caches.
//!
//! # Bounds
//!
//! The manager gets `budget.max_bdd_nodes` as its node limit, and an
//! interrupt that polls `budget.check_time()` every few thousand node
//! requests, so a deadline or a cancellation also ends a single long
//! operation; every fixpoint loop checks the budget as well. A run ends with
//! `NodeLimit`, `Timeout` or `Cancelled`, never by exhausting memory.

use super::limits::Budget;
use super::{DecideError, Engine, Stats};
use crate::bdd::{Bdd, Manager, Var};
use crate::ltl::{F, Lasso, Node, Store};
use rustc_hash::{FxHashMap, FxHashSet};

/// The symbolic engine with its default configuration. Its [`Stats`]:
/// `states` counts reachable tableau states (saturating; summed over
/// disjuncts; 0 where the forward search was abandoned), `edges` counts images and preimages, `bdd_nodes` is the
/// largest node count of a manager.
pub struct Symbolic;

impl Engine for Symbolic {
    fn name(&self) -> &'static str {
        "symbolic"
    }

    fn run(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError> {
        run(&Config::default(), store, f, budget, stats)
    }
}

/// The symbolic engine with a chosen configuration: for measurements.
pub struct SymbolicWith(pub Config);

impl Engine for SymbolicWith {
    fn name(&self) -> &'static str {
        "symbolic"
    }

    fn run(
        &self,
        store: &mut Store,
        f: F,
        budget: &Budget,
        stats: &mut Stats,
    ) -> Result<Option<Lasso>, DecideError> {
        run(&self.0, store, f, budget, stats)
    }
}

/// How the state variables are ordered.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Order {
    /// One group per atomic proposition, in the store's proposition order: the
    /// proposition's letter variable, then the state variables of the
    /// subformulas that mention only that proposition. State variables of
    /// subformulas over several propositions come first.
    Groups,
    /// Like `Groups`, but the state variable of a subformula over several
    /// propositions goes into the group of the last of them.
    GroupsLast,
    /// First visit in a depth-first walk of the formula.
    Dfs,
}

/// How a state variable `x` for `X g` is tied to the next state.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Relation {
    /// `x <-> sat'(g)`, as in the original construction.
    Iff,
    /// `x -> sat'(g)`: enough for formulas in negation normal form.
    Implies,
}

/// Tuning knobs of the symbolic engine.
#[derive(Copy, Clone, Debug)]
pub struct Config {
    pub order: Order,
    pub relation: Relation,
    /// Top-level `G φ` conjuncts become a constraint on every state instead of
    /// a state variable.
    pub invariants: bool,
    /// Conjuncts of the transition relation are merged while the merged BDD
    /// stays under this many nodes.
    pub cluster_nodes: usize,
    /// A top-level disjunction is decided one disjunct at a time.
    pub split_disjunctions: bool,
    /// The conjuncts of the invariants are merged into one conjunct of the
    /// relation while it stays under this many nodes; the others stay
    /// conjuncts of their own.
    pub invariant_nodes: usize,
    /// The forward search for reachable states may allocate this many BDD
    /// nodes; past that it is abandoned and the fair states are sought
    /// among all states.
    pub reach_nodes: usize,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            order: Order::GroupsLast,
            relation: Relation::Iff,
            invariants: true,
            cluster_nodes: 5000,
            split_disjunctions: true,
            invariant_nodes: 100_000,
            reach_nodes: 25_000,
        }
    }
}

fn run(
    config: &Config,
    store: &mut Store,
    f: F,
    budget: &Budget,
    stats: &mut Stats,
) -> Result<Option<Lasso>, DecideError> {
    // A disjunction is satisfiable when one of its disjuncts is: each gets a
    // tableau of its own, smallest first, instead of one product tableau that
    // tracks the obligations of all of them at once.
    let mut disjuncts = match store.node(f) {
        Node::Or(xs) if config.split_disjunctions => xs.to_vec(),
        _ => vec![f],
    };
    disjuncts.sort_by_key(|&g| (store.size(g), g));
    for g in disjuncts {
        let outcome = decide_one(config, store, g, budget, stats);
        match outcome {
            Ok(Some(lasso)) => return Ok(Some(lasso)),
            Ok(None) => {}
            // The manager reports an interrupt as a node limit: the clock
            // tells which it was.
            Err(DecideError::NodeLimit) => {
                budget.check_time()?;
                return Err(DecideError::NodeLimit);
            }
            Err(e) => return Err(e),
        }
    }
    Ok(None)
}

fn decide_one(
    config: &Config,
    store: &Store,
    f: F,
    budget: &Budget,
    stats: &mut Stats,
) -> Result<Option<Lasso>, DecideError> {
    let mut mgr = Manager::new(budget.max_bdd_nodes);
    mgr.set_interrupt(budget.deadline, Some(budget.cancel.clone()));
    crate::memory::take_trip();
    let built = Model::build(config, store, f, budget, mgr);
    let outcome = built.and_then(|mut model| {
        let result = model.decide();
        stats.states = stats.states.saturating_add(model.reachable_states);
        stats.edges += model.steps;
        stats.bdd_nodes = stats.bdd_nodes.max(model.mgr.node_count());
        result
    });
    // (An interrupt by the memory budget reaches here as a node limit.)
    match (outcome, crate::memory::take_trip()) {
        (Err(DecideError::NodeLimit), Some(bytes)) => Err(DecideError::MemoryLimit(bytes)),
        (outcome, _) => outcome,
    }
}

/// What a BDD variable stands for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Role {
    /// The letter read on entering a state: atomic proposition number `.0` of
    /// the store, at position `.1` in [`Model::aps`].
    Letter(u32, usize),
    /// State variable `k`, current copy.
    Cur(usize),
    /// State variable `k`, next copy.
    Next(usize),
}

/// A conjunct of the partitioned transition relation, with the cubes of the
/// variables quantified right after it in images and preimages.
struct Cluster {
    bdd: Bdd,
    pre_cube: Bdd,
    img_cube: Bdd,
}

struct Model<'a> {
    store: &'a Store,
    budget: &'a Budget,
    mgr: Manager,
    roles: Vec<Role>,
    /// Atomic propositions of the formula (store indices) and their letter
    /// variables.
    aps: Vec<(u32, Var)>,
    letter_of: FxHashMap<u32, Var>,
    /// The current-copy variable of each state variable; its next copy is the
    /// variable right after it.
    cur: Vec<Var>,
    /// State variable standing for `X g`, by `g`.
    xvar: FxHashMap<F, usize>,
    /// `sat(g)` over letter and next-copy variables.
    sat_memo: FxHashMap<F, Bdd>,
    /// `sat` of the top-level conjuncts other than invariants, over letter
    /// and next copy (with the invariants: the first letter and state).
    top: Bdd,
    /// Initial states (letters quantified), current copy.
    init_x: Bdd,
    clusters: Vec<Cluster>,
    /// Fairness sets, over the letter entering a state and that state (next
    /// copy).
    fair: Vec<Bdd>,
    reachable_states: usize,
    steps: usize,
    /// See [`Config::reach_nodes`].
    reach_nodes: usize,
}

impl<'a> Model<'a> {
    fn build(
        config: &Config,
        store: &'a Store,
        f: F,
        budget: &'a Budget,
        mgr: Manager,
    ) -> Result<Self, DecideError> {
        // Top-level conjuncts; `G φ` among them becomes the invariant `φ`.
        let mut conjuncts = vec![f];
        let mut tops = Vec::new();
        let mut invariants = Vec::new();
        while let Some(g) = conjuncts.pop() {
            match store.node(g) {
                Node::And(xs) => conjuncts.extend_from_slice(xs),
                Node::Globally(a) if config.invariants => {
                    // Each conjunct of an invariant on its own (merged below
                    // while small): the conjunction of every state machine
                    // of a tree, its behavior and the environment can be
                    // far larger than its pieces.
                    let mut inner = vec![*a];
                    while let Some(h) = inner.pop() {
                        match store.node(h) {
                            Node::And(ys) => inner.extend_from_slice(ys),
                            _ => invariants.push(h),
                        }
                    }
                }
                _ => tops.push(g),
            }
        }
        // Every subformula `g` whose `X g` needs a state variable, children
        // before parents.
        let roots: Vec<F> = tops.iter().chain(&invariants).copied().collect();
        let mut needs: Vec<F> = Vec::new();
        let mut needed: FxHashSet<F> = FxHashSet::default();
        let mut seen: FxHashSet<F> = FxHashSet::default();
        let mut visit_order: Vec<F> = Vec::new();
        for &r in &roots {
            for g in store.subformulas(r) {
                if !seen.insert(g) {
                    continue;
                }
                visit_order.push(g);
                let want = match store.node(g) {
                    Node::Next(h) => Some(*h),
                    Node::Finally(_)
                    | Node::Globally(_)
                    | Node::Until(..)
                    | Node::Release(..)
                    | Node::WeakUntil(..)
                    | Node::StrongRelease(..) => Some(g),
                    _ => None,
                };
                if let Some(h) = want
                    && needed.insert(h)
                {
                    needs.push(h);
                }
            }
        }
        // `X h` for `h` met only under `X` may appear before `h` itself; sort
        // children before parents by depth.
        needs.sort_by_key(|&h| store.depth(h));

        let mut aps: Vec<u32> = visit_order
            .iter()
            .filter_map(|&g| match store.node(g) {
                Node::Ap(p) => Some(*p),
                _ => None,
            })
            .collect();
        aps.sort_unstable();
        aps.dedup();

        // The variable order: a list of letters and state variables.
        enum Item {
            Letter(u32),
            State(F),
        }
        let mut items: Vec<Item> = Vec::new();
        match config.order {
            Order::Groups | Order::GroupsLast => {
                let position: FxHashMap<u32, usize> =
                    aps.iter().enumerate().map(|(i, &p)| (p, i)).collect();
                // The first and last proposition of each subformula, in that
                // order, bottom-up.
                let mut span: FxHashMap<F, (usize, usize)> = FxHashMap::default();
                for &g in &visit_order {
                    let range = match store.node(g) {
                        Node::Ap(p) => Some((position[p], position[p])),
                        node => store
                            .children_of(node)
                            .iter()
                            .filter_map(|c| span.get(c).copied())
                            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d))),
                    };
                    if let Some(r) = range {
                        span.insert(g, r);
                    }
                }
                let mut groups: Vec<Vec<F>> = vec![Vec::new(); aps.len()];
                let mut top = Vec::new();
                for &h in &needs {
                    match (config.order, span.get(&h).copied()) {
                        (Order::GroupsLast, Some((_, last))) => groups[last].push(h),
                        (_, Some((first, last))) if first == last => groups[last].push(h),
                        _ => top.push(h),
                    }
                }
                items.extend(top.into_iter().map(Item::State));
                for (i, &ap) in aps.iter().enumerate() {
                    items.push(Item::Letter(ap));
                    items.extend(groups[i].iter().map(|&h| Item::State(h)));
                }
            }
            Order::Dfs => {
                let mut placed: FxHashSet<F> = FxHashSet::default();
                for &g in &visit_order {
                    if let Node::Ap(p) = store.node(g) {
                        items.push(Item::Letter(*p));
                    }
                    // A state variable goes where its formula is first met.
                    let owner = match store.node(g) {
                        Node::Next(h) => Some(*h),
                        _ if needed.contains(&g) => Some(g),
                        _ => None,
                    };
                    if let Some(h) = owner
                        && placed.insert(h)
                    {
                        items.push(Item::State(h));
                    }
                }
            }
        }

        let mut model = Model {
            store,
            budget,
            mgr,
            roles: Vec::new(),
            aps: Vec::new(),
            letter_of: FxHashMap::default(),
            cur: Vec::new(),
            xvar: FxHashMap::default(),
            sat_memo: FxHashMap::default(),
            top: Bdd::TRUE,
            init_x: Bdd::TRUE,
            clusters: Vec::new(),
            fair: Vec::new(),
            reachable_states: 0,
            steps: 0,
            reach_nodes: config.reach_nodes,
        };
        let mut state_formulas = Vec::new();
        for item in items {
            match item {
                Item::Letter(ap) => {
                    let v = model.roles.len() as Var;
                    model.roles.push(Role::Letter(ap, model.aps.len()));
                    model.aps.push((ap, v));
                    model.letter_of.insert(ap, v);
                }
                Item::State(h) => {
                    let k = model.cur.len();
                    let v = model.roles.len() as Var;
                    model.roles.push(Role::Cur(k));
                    model.roles.push(Role::Next(k));
                    model.cur.push(v);
                    model.xvar.insert(h, k);
                    state_formulas.push(h);
                }
            }
        }

        model.compute_sat(&visit_order)?;

        // The relation: one conjunct per state variable, one per invariant.
        let mut parts: Vec<Bdd> = Vec::new();
        for (k, &h) in state_formulas.iter().enumerate() {
            let x = model.mgr.var(model.cur[k])?;
            let s = model.sat(h)?;
            let t = match config.relation {
                Relation::Iff => model.mgr.equiv(x, s)?,
                Relation::Implies => model.mgr.implies(x, s)?,
            };
            parts.push(t);
        }
        // The invariants' conjunction prunes every image early, so it is
        // kept whole while it stays small; beyond that, in pieces.
        let mut inv = Bdd::TRUE;
        // Smallest first: on Nav2's navigator the merge is a third cheaper
        // than in formula order (0.49 s against 0.66 s for the decision
        // of `reaches-goal-once-failures-stop`; the families and the
        // corpus are the same either way).
        let mut sats = Vec::with_capacity(invariants.len());
        for &a in &invariants {
            sats.push(model.sat(a)?);
        }
        sats.sort_by_key(|&b| (model.mgr.size(b), b));
        for s in sats {
            let merged = model.mgr.and(inv, s)?;
            if model.mgr.size(merged) <= config.invariant_nodes {
                inv = merged;
            } else {
                parts.push(s);
            }
        }
        if !inv.is_true() {
            parts.push(inv);
        }
        // Initial states: the top-level conjuncts and invariants at position
        // 0 (computed once the relation is clustered, below).
        let mut top = Bdd::TRUE;
        for &g in &tops {
            let s = model.sat(g)?;
            top = model.mgr.and(top, s)?;
        }
        model.top = top;

        // Fairness: each eventuality is infinitely often fulfilled or not
        // pending.
        let mut fair_seen: FxHashSet<Bdd> = FxHashSet::default();
        for &h in &state_formulas {
            let goal = match *store.node(h) {
                Node::Finally(b) | Node::Until(_, b) => model.sat(b)?,
                Node::StrongRelease(a, b) => {
                    let (sa, sb) = (model.sat(a)?, model.sat(b)?);
                    model.mgr.and(sa, sb)?
                }
                _ => continue,
            };
            let pending = model.sat(h)?;
            let not_pending = model.mgr.not(pending)?;
            let j = model.mgr.or(not_pending, goal)?;
            if !j.is_true() && fair_seen.insert(j) {
                model.fair.push(j);
            }
        }

        model.cluster(parts, config.cluster_nodes)?;
        // The states entered at position 0: where the top-level conjuncts
        // and the invariants hold, reached from no state (every current
        // variable is free, and each occurs in its own conjunct only).
        let first = model.image(Bdd::TRUE, model.top)?;
        model.init_x = model.cur_copy(first)?;
        Ok(model)
    }

    /// `sat(g)`: the states (with the letter entering them) where `g` holds by
    /// the tableau's reading, over letter and next-copy variables; computed
    /// for every subformula by [`Model::compute_sat`].
    fn sat(&self, g: F) -> Result<Bdd, DecideError> {
        self.sat_memo
            .get(&g)
            .copied()
            .ok_or_else(|| DecideError::Internal("subformula outside the closure".into()))
    }

    /// `sat` of every formula of `order`, children before parents (bottom-up,
    /// without recursion: formulas can be deep).
    fn compute_sat(&mut self, order: &[F]) -> Result<(), DecideError> {
        for &g in order {
            if self.sat_memo.contains_key(&g) {
                continue;
            }
            let node = self.store.node(g).clone();
            let r = match node {
                Node::True => Bdd::TRUE,
                Node::False => Bdd::FALSE,
                Node::Ap(p) => {
                    let v = self.letter_var(p)?;
                    self.mgr.var(v)?
                }
                Node::Not(a) => match *self.store.node(a) {
                    Node::Ap(p) => {
                        let v = self.letter_var(p)?;
                        self.mgr.nvar(v)?
                    }
                    _ => return Err(not_nnf()),
                },
                Node::And(xs) => self.junction(&xs, true)?,
                Node::Or(xs) => self.junction(&xs, false)?,
                Node::Next(a) => self.next_of(a)?,
                Node::Finally(b) => {
                    let (sb, x) = (self.sat(b)?, self.next_of(g)?);
                    self.mgr.or(sb, x)?
                }
                Node::Globally(a) => {
                    let (sa, x) = (self.sat(a)?, self.next_of(g)?);
                    self.mgr.and(sa, x)?
                }
                Node::Until(a, b) | Node::WeakUntil(a, b) => {
                    let (sa, sb, x) = (self.sat(a)?, self.sat(b)?, self.next_of(g)?);
                    let wait = self.mgr.and(sa, x)?;
                    self.mgr.or(sb, wait)?
                }
                Node::Release(a, b) | Node::StrongRelease(a, b) => {
                    let (sa, sb, x) = (self.sat(a)?, self.sat(b)?, self.next_of(g)?);
                    let stop = self.mgr.or(sa, x)?;
                    self.mgr.and(sb, stop)?
                }
                Node::Xor(..) | Node::Implies(..) | Node::Equiv(..) => return Err(not_nnf()),
            };
            self.sat_memo.insert(g, r);
        }
        Ok(())
    }

    /// The conjunction (`and`) or disjunction of the `sat` of `xs`
    /// ([`Manager::join_all`]: joined deepest variable first).
    fn junction(&mut self, xs: &[F], and: bool) -> Result<Bdd, DecideError> {
        let mut parts = Vec::with_capacity(xs.len());
        for &x in xs {
            parts.push(self.sat(x)?);
        }
        Ok(self.mgr.join_all(and, parts)?)
    }

    fn letter_var(&self, ap: u32) -> Result<Var, DecideError> {
        self.letter_of
            .get(&ap)
            .copied()
            .ok_or_else(|| DecideError::Internal("proposition without a variable".into()))
    }

    /// The state variable of `X g`, as a next-copy literal: "`X g` holds in
    /// the state entered" is "`g` holds from the one after".
    fn next_of(&mut self, g: F) -> Result<Bdd, DecideError> {
        let k = *self
            .xvar
            .get(&g)
            .ok_or_else(|| DecideError::Internal("subformula without a state variable".into()))?;
        Ok(self.mgr.var(self.cur[k] + 1)?)
    }

    /// Rename next copies to current copies (an order-preserving renaming:
    /// the two copies are adjacent).
    fn cur_copy(&mut self, f: Bdd) -> Result<Bdd, DecideError> {
        let roles = &self.roles;
        let map = |v: Var| match roles[v as usize] {
            Role::Next(_) => v - 1,
            _ => v,
        };
        Ok(self.mgr.rename(f, &map)?)
    }

    /// Rename current copies to next copies.
    fn next_copy(&mut self, f: Bdd) -> Result<Bdd, DecideError> {
        let roles = &self.roles;
        let map = |v: Var| match roles[v as usize] {
            Role::Cur(_) => v + 1,
            _ => v,
        };
        Ok(self.mgr.rename(f, &map)?)
    }

    /// Merge the relation's conjuncts into clusters and schedule the early
    /// quantification of each variable after the last cluster that mentions it.
    fn cluster(&mut self, mut parts: Vec<Bdd>, limit: usize) -> Result<(), DecideError> {
        // Conjuncts in the order of their topmost variable: neighbours in the
        // order share variables, so merging them keeps clusters small.
        let tops: FxHashMap<Bdd, Var> = parts
            .iter()
            .map(|&p| (p, self.mgr.var_of(p).unwrap_or(Var::MAX)))
            .collect();
        parts.sort_by_key(|p| tops[p]);
        let mut merged: Vec<Bdd> = Vec::new();
        for p in parts {
            if let Some(&last) = merged.last() {
                let m = self.mgr.and(last, p)?;
                if self.mgr.size(m) <= limit {
                    *merged.last_mut().expect("non-empty") = m;
                    continue;
                }
            }
            merged.push(p);
        }
        if merged.is_empty() {
            merged.push(Bdd::TRUE);
        }
        let supports: Vec<Vec<Var>> = merged.iter().map(|&c| self.mgr.support(c)).collect();
        // The last cluster that mentions each variable (0 for none: such a
        // variable occurs at most in the set the product starts from).
        let mut last = vec![0usize; self.roles.len()];
        for (i, s) in supports.iter().enumerate() {
            for &v in s {
                last[v as usize] = i;
            }
        }
        for (i, &bdd) in merged.iter().enumerate() {
            let mut pre_vars = Vec::new();
            let mut img_vars = Vec::new();
            for (v, role) in self.roles.iter().enumerate() {
                if last[v] != i {
                    continue;
                }
                match role {
                    Role::Letter(..) => {
                        pre_vars.push(v as Var);
                        img_vars.push(v as Var);
                    }
                    Role::Next(_) => pre_vars.push(v as Var),
                    Role::Cur(_) => img_vars.push(v as Var),
                }
            }
            let pre_cube = self.mgr.cube(&pre_vars)?;
            let img_cube = self.mgr.cube(&img_vars)?;
            self.clusters.push(Cluster {
                bdd,
                pre_cube,
                img_cube,
            });
        }
        Ok(())
    }

    /// The states (current copy) with an edge into `target`, a set of letters
    /// and entered states (next copy).
    fn pre(&mut self, target: Bdd) -> Result<Bdd, DecideError> {
        self.steps += 1;
        let mut acc = target;
        for i in 0..self.clusters.len() {
            if acc.is_false() {
                break;
            }
            let c = &self.clusters[i];
            let (bdd, cube) = (c.bdd, c.pre_cube);
            acc = self.mgr.and_exists(acc, bdd, cube)?;
        }
        Ok(acc)
    }

    /// The states (next copy) entered from `from` (current copy) by an edge
    /// whose letter and target satisfy `edge` (letter and next copy).
    fn image(&mut self, from: Bdd, edge: Bdd) -> Result<Bdd, DecideError> {
        self.steps += 1;
        let mut acc = self.mgr.and(from, edge)?;
        for i in 0..self.clusters.len() {
            if acc.is_false() {
                break;
            }
            let c = &self.clusters[i];
            let (bdd, cube) = (c.bdd, c.img_cube);
            acc = self.mgr.and_exists(acc, bdd, cube)?;
        }
        Ok(acc)
    }

    /// The letters on which a run starts in state `s0`: the top-level
    /// conjuncts and the invariants hold on them and `s0` (no current
    /// state: its variables are quantified as soon as their cluster is in).
    fn first_letters(&mut self, s0: &[bool]) -> Result<Bdd, DecideError> {
        let entered = self.state_cube(s0, true)?;
        let mut acc = self.mgr.and(self.top, entered)?;
        let cur = self.cur.clone();
        let cube = self.mgr.cube(&cur)?;
        for i in 0..self.clusters.len() {
            let bdd = self.clusters[i].bdd;
            acc = self.mgr.and_exists(acc, bdd, cube)?;
        }
        let next: Vec<Var> = self.cur.iter().map(|&v| v + 1).collect();
        let next = self.mgr.cube(&next)?;
        Ok(self.mgr.exists(acc, next)?)
    }

    /// Successors of `from`, current copy.
    fn post(&mut self, from: Bdd) -> Result<Bdd, DecideError> {
        let n = self.image(from, Bdd::TRUE)?;
        self.cur_copy(n)
    }

    fn and_not(&mut self, a: Bdd, b: Bdd) -> Result<Bdd, DecideError> {
        let nb = self.mgr.not(b)?;
        Ok(self.mgr.and(a, nb)?)
    }

    fn decide(&mut self) -> Result<Option<Lasso>, DecideError> {
        let reach = self.reachable_within_budget()?;
        let fair = self.fair_states(reach)?;
        let start = self.mgr.and(fair, self.init_x)?;
        if start.is_false() {
            return Ok(None);
        }
        self.witness(fair).map(Some)
    }

    /// The reachable states, or every state when the forward search would
    /// cost more than [`Config::reach_nodes`] new nodes: the fair states are
    /// then sought among all states, which is the same answer (a state with
    /// a fair path is fair whether or not it is reachable) reached without
    /// images. On tree obligations an image conjoins the frontier with the
    /// whole composed behavior and quantifies every letter, while preimages
    /// of the small fair-state sets stay cheap.
    fn reachable_within_budget(&mut self) -> Result<Bdd, DecideError> {
        let ceiling = self.mgr.limit();
        let phase = self.mgr.node_count().saturating_add(self.reach_nodes);
        if phase >= ceiling {
            return self.reachable();
        }
        self.mgr.set_limit(phase);
        let reach = self.reachable();
        self.mgr.set_limit(ceiling);
        match reach {
            Err(DecideError::NodeLimit) if !self.mgr.interrupted() => Ok(Bdd::TRUE),
            other => other,
        }
    }

    /// Forward breadth-first search from the initial states.
    fn reachable(&mut self) -> Result<Bdd, DecideError> {
        let mut reach = self.init_x;
        let mut frontier = reach;
        while !frontier.is_false() {
            self.budget.check_time()?;
            let succ = self.post(frontier)?;
            frontier = self.and_not(succ, reach)?;
            reach = self.mgr.or(reach, frontier)?;
        }
        self.reachable_states = self.count_states(reach);
        Ok(reach)
    }

    /// The number of states of `set` (current copy), saturating.
    fn count_states(&self, set: Bdd) -> usize {
        let n = self.mgr.sat_count(set, &self.cur);
        if n >= usize::MAX as f64 {
            usize::MAX
        } else {
            n as usize
        }
    }

    /// The Emerson–Lei fixpoint `νZ. ⋀_i EX E[Z U (Z ∧ J_i)]` inside `reach`,
    /// over states without their letter: a state's future does not depend on
    /// the letter that entered it, so the fairness set is checked on the letter
    /// and state an edge enters.
    fn fair_states(&mut self, reach: Bdd) -> Result<Bdd, DecideError> {
        // Each round trims the states without an infinite path inside `z`
        // (`νY. z ∧ EX Y`) before the fairness sets. Fair states survive it,
        // so the fixpoint is the same; without it, states whose obligations
        // die out after k steps (`X^k a` under `G !a`) go one layer per round,
        // each round a backward search as deep as the formula.
        let mut steps: Vec<Option<Bdd>> = vec![None];
        steps.extend(self.fair.iter().copied().map(Some));
        let mut z = reach;
        // Steps in a row that left `z` unchanged: when all have, `z` is the
        // fixpoint.
        let mut stable = 0;
        let mut i = 0;
        while stable < steps.len() {
            self.budget.check_time()?;
            let v = match steps[i] {
                None => self.trim(z)?,
                Some(j) => self.reach_fair_set(z, j)?,
            };
            if v == z {
                stable += 1;
            } else {
                // `z` only shrinks: once no initial state is left, none will be.
                stable = 0;
                z = v;
                let live = self.mgr.and(z, self.init_x)?;
                if live.is_false() {
                    return Ok(Bdd::FALSE);
                }
            }
            i = (i + 1) % steps.len();
        }
        Ok(z)
    }

    /// `νY. z ∧ EX Y`: the states of `z` with an infinite path inside `z`.
    fn trim(&mut self, z: Bdd) -> Result<Bdd, DecideError> {
        let mut y = z;
        loop {
            self.budget.check_time()?;
            let yn = self.next_copy(y)?;
            let p = self.pre(yn)?;
            let next = self.mgr.and(p, y)?;
            if next == y {
                return Ok(y);
            }
            y = next;
        }
    }

    /// `Z ∧ EX E[Z U (Z ∧ J)]`: the states of `z` from which a path of one
    /// edge or more inside `z` enters `z` by an edge in the fairness set `j`.
    fn reach_fair_set(&mut self, z: Bdd, j: Bdd) -> Result<Bdd, DecideError> {
        let zn = self.next_copy(z)?;
        let goal = self.mgr.and(zn, j)?;
        let first = self.pre(goal)?;
        let mut v = self.mgr.and(first, z)?;
        let mut frontier = v;
        // `v` never leaves `z`: once it is all of `z`, nothing can be added.
        while !frontier.is_false() && v != z {
            self.budget.check_time()?;
            let fnext = self.next_copy(frontier)?;
            let p = self.pre(fnext)?;
            let p = self.mgr.and(p, z)?;
            frontier = self.and_not(p, v)?;
            v = self.mgr.or(v, frontier)?;
        }
        Ok(v)
    }

    // ---- witnesses -----------------------------------------------------------

    /// One state of `set` (current copy): unconstrained variables false.
    fn pick_state(&self, set: Bdd) -> Result<Vec<bool>, DecideError> {
        let path = self
            .mgr
            .sat_one(set)
            .ok_or_else(|| DecideError::Internal("picking a state of an empty set".into()))?;
        let mut values = vec![false; self.cur.len()];
        for (v, b) in path {
            match self.roles[v as usize] {
                Role::Cur(k) => values[k] = b,
                _ => {
                    return Err(DecideError::Internal(
                        "state set over other variables".into(),
                    ));
                }
            }
        }
        Ok(values)
    }

    /// One letter of `set` (over letter variables only): as proposition values
    /// in [`Model::aps`] order.
    fn pick_letter(&self, set: Bdd) -> Result<Vec<bool>, DecideError> {
        let path = self
            .mgr
            .sat_one(set)
            .ok_or_else(|| DecideError::Internal("edge without a letter".into()))?;
        let mut values = vec![false; self.aps.len()];
        for (v, b) in path {
            match self.roles[v as usize] {
                Role::Letter(_, i) => values[i] = b,
                _ => {
                    return Err(DecideError::Internal(
                        "letter set over other variables".into(),
                    ));
                }
            }
        }
        Ok(values)
    }

    fn state_literals(&self, state: &[bool], next: bool) -> Vec<(Var, bool)> {
        state
            .iter()
            .enumerate()
            .map(|(k, &b)| (self.cur[k] + next as Var, b))
            .collect()
    }

    fn state_cube(&mut self, state: &[bool], next: bool) -> Result<Bdd, DecideError> {
        let lits = self.state_literals(state, next);
        Ok(self.mgr.literal_cube(&lits)?)
    }

    /// A letter on an edge from `s` to `t` that also satisfies `edge` (over
    /// letter and next copy).
    fn edge_letter(&mut self, s: &[bool], t: &[bool], edge: Bdd) -> Result<Vec<bool>, DecideError> {
        let mut lits = self.state_literals(s, false);
        lits.extend(self.state_literals(t, true));
        let both = self.mgr.literal_cube(&lits)?;
        let mut letters = self.mgr.restrict(edge, both)?;
        for i in 0..self.clusters.len() {
            let c = self.mgr.restrict(self.clusters[i].bdd, both)?;
            letters = self.mgr.and(letters, c)?;
        }
        self.pick_letter(letters)
    }

    /// Whether the edge entering `t` with `letter` satisfies `set` (letter and
    /// next copy).
    fn edge_in(&self, set: Bdd, letter: &[bool], t: &[bool]) -> bool {
        self.mgr.eval(set, &|v| match self.roles[v as usize] {
            Role::Letter(_, i) => letter[i],
            Role::Next(k) => t[k],
            Role::Cur(_) => false,
        })
    }

    /// A shortest path of at least one edge from `from` through states of
    /// `within` whose last edge satisfies `goal` (letter and next copy; it
    /// should imply `within` for the target): the states entered and their
    /// letters. `None` if there is none.
    fn path_to(
        &mut self,
        from: &[bool],
        within: Bdd,
        goal: Bdd,
    ) -> Result<Option<Path>, DecideError> {
        let start = self.state_cube(from, false)?;
        let mut layers = vec![start];
        let mut visited = start;
        loop {
            self.budget.check_time()?;
            let layer = *layers.last().expect("non-empty");
            let hit = self.image(layer, goal)?;
            if !hit.is_false() {
                // Walk back through the layers.
                let hit = self.cur_copy(hit)?;
                let mut t = self.pick_state(hit)?;
                let mut edge = goal;
                let mut path = Vec::new();
                for k in (0..layers.len()).rev() {
                    let tc = self.state_cube(&t, true)?;
                    let into = self.mgr.and(tc, edge)?;
                    let preds = self.pre(into)?;
                    let preds = self.mgr.and(preds, layers[k])?;
                    let s = self.pick_state(preds)?;
                    let letter = self.edge_letter(&s, &t, edge)?;
                    path.push((t, letter));
                    t = s;
                    edge = Bdd::TRUE;
                }
                path.reverse();
                return Ok(Some(path));
            }
            let succ = self.post(layer)?;
            let succ = self.mgr.and(succ, within)?;
            let fresh = self.and_not(succ, visited)?;
            if fresh.is_false() {
                return Ok(None);
            }
            visited = self.mgr.or(visited, fresh)?;
            layers.push(fresh);
        }
    }

    /// A lasso through fair states: from an initial state, cycles that visit
    /// every fairness set are tried; when one cannot be closed, its end lies in
    /// a lower strongly connected component of `fair`, and the attempt starts
    /// again from there (so the path so far becomes part of the prefix).
    fn witness(&mut self, fair: Bdd) -> Result<Lasso, DecideError> {
        let starts = self.mgr.and(fair, self.init_x)?;
        let s0 = self.pick_state(starts)?;
        let first = self.first_letters(&s0)?;
        let l0 = self.pick_letter(first)?;
        let mut states = vec![s0];
        let mut letters = vec![l0];
        let fair_next = self.next_copy(fair)?;
        let mut start = 0;
        loop {
            self.budget.check_time()?;
            let mut pending: Vec<Bdd> = self.fair.clone();
            let mut moved = false;
            while !pending.is_empty() || !moved {
                let mut any = Bdd::FALSE;
                for &j in &pending {
                    any = self.mgr.or(any, j)?;
                }
                if pending.is_empty() {
                    any = Bdd::TRUE;
                }
                let goal = self.mgr.and(any, fair_next)?;
                let from = states.last().expect("non-empty").clone();
                let path = self.path_to(&from, fair, goal)?.ok_or_else(|| {
                    DecideError::Internal("a fair state cannot reach a fairness set".into())
                })?;
                for (t, letter) in path {
                    pending.retain(|&j| !self.edge_in(j, &letter, &t));
                    states.push(t);
                    letters.push(letter);
                }
                moved = true;
            }
            // Close the cycle back to states[start].
            let last = states.last().expect("non-empty").clone();
            if last != states[start] {
                let target = states[start].clone();
                let tc = self.state_cube(&target, true)?;
                match self.path_to(&last, fair, tc)? {
                    Some(path) => {
                        for (t, letter) in path {
                            states.push(t);
                            letters.push(letter);
                        }
                    }
                    None => {
                        start = states.len() - 1;
                        continue;
                    }
                }
            }
            let to_aps = |l: &Vec<bool>| -> Vec<u32> {
                let mut v: Vec<u32> = l
                    .iter()
                    .enumerate()
                    .filter(|&(_, &b)| b)
                    .map(|(i, _)| self.aps[i].0)
                    .collect();
                v.sort_unstable();
                v
            };
            return Ok(Lasso {
                prefix: letters[..=start].iter().map(to_aps).collect(),
                cycle: letters[start + 1..].iter().map(to_aps).collect(),
            });
        }
    }
}

/// Steps of a path: each state entered (current-copy values of the state
/// variables) with the letter read on entering it.
type Path = Vec<(Vec<bool>, Vec<bool>)>;

fn not_nnf() -> DecideError {
    DecideError::Internal("symbolic engine input is not in NNF".into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decide::{Limits, Verdict, satisfiable_with};
    use crate::ltl::{evaluate, families, parse};
    use std::sync::atomic::Ordering;
    use std::time::Duration;

    fn decide(engine: &dyn Engine, src: &str) -> Verdict {
        let mut s = Store::new();
        let f = parse(&mut s, src).unwrap();
        let outcome = satisfiable_with(engine, &mut s, f, &Limits::default())
            .unwrap_or_else(|e| panic!("{src}: {e}"));
        if let Verdict::Sat(lasso) = &outcome.verdict {
            assert!(evaluate(&s, f, lasso), "{src}");
        }
        outcome.verdict
    }

    const CASES: &[(&str, bool)] = &[
        ("G F a & G F !a", true),
        ("F G a & G F !a", false),
        ("a U b & G !b", false),
        ("(a U b) & G(b -> X !b) & G F b", true),
        ("a R b & F !b & G !a", false),
        ("a W b & G !b", true),
        ("a M b & G !a", false),
        ("b M a & F b & G(b -> X !a)", true),
        ("X X X (G a & G F b & G F !b)", true),
        ("G(a -> X !a) & G(!a -> X a) & F G a", false),
        ("G(a <-> X !a) & a & X X !a", false),
        ("X(a & !a) | F b", true),
        ("X(a & !a) | G(b & !b)", false),
        ("G(a & F !a)", false),
        ("G(X a | X !a) & G F(a & X a) & G F(!a & X !a)", true),
    ];

    #[test]
    fn verdicts_and_witnesses_on_small_formulas() {
        for &(src, sat) in CASES {
            assert_eq!(decide(&Symbolic, src).is_sat(), sat, "{src}");
        }
    }

    #[test]
    fn every_configuration_agrees() {
        for order in [Order::Groups, Order::GroupsLast, Order::Dfs] {
            for relation in [Relation::Iff, Relation::Implies] {
                for invariants in [false, true] {
                    for cluster_nodes in [1, 1000] {
                        let engine = SymbolicWith(Config {
                            order,
                            relation,
                            invariants,
                            cluster_nodes,
                            split_disjunctions: cluster_nodes == 1,
                            // Every invariant conjunct apart, or merged.
                            invariant_nodes: if cluster_nodes == 1 { 0 } else { 100_000 },
                            // The fixpoint from the reachable states, or
                            // from every state.
                            reach_nodes: if invariants { 0 } else { usize::MAX },
                        });
                        for &(src, sat) in CASES {
                            assert_eq!(decide(&engine, src).is_sat(), sat, "{src}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn witness_leaves_transient_states_through_the_prefix() {
        // The initial states lie on no cycle: the first cycle attempts fail,
        // and the lasso starts its cycle three steps in.
        let mut s = Store::new();
        let f = parse(&mut s, "X X X (G a & G F b & G F !b)").unwrap();
        let outcome = satisfiable_with(&Symbolic, &mut s, f, &Limits::default()).unwrap();
        let Verdict::Sat(lasso) = outcome.verdict else {
            panic!("satisfiable")
        };
        assert!(lasso.prefix.len() >= 3, "{lasso:?}");
        assert!(lasso.cycle.len() >= 2, "b and !b both recur: {lasso:?}");
        assert!(evaluate(&s, f, &lasso));
    }

    #[test]
    fn deep_formulas_are_fine() {
        // X^300 a with G !a (unsatisfiable) and with F G !a (satisfiable, by a
        // lasso whose prefix is the whole chain).
        let mut s = Store::new();
        let a = s.ap("a");
        let mut chain = a;
        for _ in 0..300 {
            chain = s.next(chain);
        }
        let na = s.not(a);
        let never = s.globally(na);
        let unsat = s.and2(chain, never);
        let eventually = s.finally(never);
        let sat = s.and2(chain, eventually);
        let limits = Limits::default();
        let outcome = satisfiable_with(&Symbolic, &mut s, unsat, &limits).unwrap();
        assert!(!outcome.verdict.is_sat());
        let outcome = satisfiable_with(&Symbolic, &mut s, sat, &limits).unwrap();
        let Verdict::Sat(lasso) = outcome.verdict else {
            panic!("satisfiable")
        };
        assert!(lasso.len() > 300);
        assert!(evaluate(&s, sat, &lasso));
    }

    #[test]
    fn families_are_decided() {
        for n in [1, 2, 3, 8, 16] {
            assert!(
                !decide(&Symbolic, &families::sticky(n)).is_sat(),
                "sticky({n})"
            );
            assert!(
                !decide(&Symbolic, &families::patrol(n)).is_sat(),
                "patrol({n})"
            );
        }
        for n in [1, 2, 3] {
            assert!(
                decide(&Symbolic, &families::counter(n)).is_sat(),
                "counter({n})"
            );
        }
    }

    #[test]
    fn benchmark_sizes_stay_far_from_exponential() {
        // The floors are sticky(64) and patrol(32) under a second in a release
        // build; thirty seconds here only catches a blow-up, not a slowdown.
        let limits = Limits {
            timeout: Some(Duration::from_secs(30)),
            ..Limits::default()
        };
        for text in [families::sticky(64), families::patrol(32)] {
            let mut s = Store::new();
            let f = parse(&mut s, &text).unwrap();
            let outcome = satisfiable_with(&Symbolic, &mut s, f, &limits).unwrap();
            assert!(!outcome.verdict.is_sat());
            // 2^64 reachable states and more, in a few hundred thousand nodes.
            assert_eq!(outcome.stats.states, usize::MAX);
            assert!(outcome.stats.bdd_nodes < 5_000_000);
        }
    }

    #[test]
    fn bounds_end_a_run_with_the_right_error() {
        let text = families::patrol(16);
        let run = |limits: &Limits, cancel: bool| {
            let mut s = Store::new();
            let f = parse(&mut s, &text).unwrap();
            let g = s.nnf(f);
            let budget = Budget::start(limits);
            budget.cancel.store(cancel, Ordering::Relaxed);
            let mut stats = Stats::default();
            Symbolic.run(&mut s, g, &budget, &mut stats)
        };
        let nodes = Limits {
            max_bdd_nodes: 5000,
            ..Limits::default()
        };
        assert_eq!(run(&nodes, false), Err(DecideError::NodeLimit));
        let time = Limits {
            timeout: Some(Duration::ZERO),
            ..Limits::default()
        };
        assert_eq!(run(&time, false), Err(DecideError::Timeout));
        assert_eq!(run(&Limits::default(), true), Err(DecideError::Cancelled));
        assert_eq!(run(&Limits::default(), false), Ok(None));
    }

    #[test]
    fn an_expired_deadline_interrupts_a_long_operation() {
        // The DFS order makes sticky's relation exponential: the run is stuck in
        // single BDD operations, and the deadline must still end it promptly.
        let engine = SymbolicWith(Config {
            order: Order::Dfs,
            ..Config::default()
        });
        let mut s = Store::new();
        let f = parse(&mut s, &families::sticky(40)).unwrap();
        let limits = Limits {
            timeout: Some(Duration::from_millis(300)),
            ..Limits::default()
        };
        let start = std::time::Instant::now();
        let result = satisfiable_with(&engine, &mut s, f, &limits);
        assert_eq!(result.err(), Some(DecideError::Timeout));
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "{:?}",
            start.elapsed()
        );
    }
}
