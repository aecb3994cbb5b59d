//! Hash-consed LTL formulas.
//!
//! Every distinct subformula is stored once in a [`Store`] and named by a small
//! [`F`] id. Constructors normalise trivially (flattening, constant folding,
//! duplicate removal, a canonical order for commutative operators) so that
//! syntactically equal formulas, up to associativity and commutativity, get equal
//! ids. Each node also carries a blake3 content hash computed bottom-up from its
//! operator and its children's hashes: it does not depend on insertion order or on
//! the process, so it can key a persistent cache.

use rustc_hash::{FxHashMap, FxHashSet};

/// The id of a formula inside its [`Store`]. Ids are only meaningful for the store
/// that made them: one serializes as its bare id, which means something only
/// next to an export of its store ([`super::portable`]).
#[derive(
    Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct F(pub(crate) u32);

impl F {
    /// The position of this formula in its store (dense, from 0).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A stable content hash of a formula (blake3 over its canonical structure).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContentHash(pub [u8; 32]);

impl ContentHash {
    /// Lower-case hex, as used in cache keys and reports.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// One operator application. Children are ids into the same store.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    True,
    False,
    /// An atomic proposition, by its index in the store's name table.
    Ap(u32),
    Not(F),
    Next(F),
    Finally(F),
    Globally(F),
    /// At least two operands, sorted by content hash, no duplicates, no nested `And`.
    And(Box<[F]>),
    /// At least two operands, sorted by content hash, no duplicates, no nested `Or`.
    Or(Box<[F]>),
    /// Operands sorted by content hash.
    Xor(F, F),
    Implies(F, F),
    /// Operands sorted by content hash.
    Equiv(F, F),
    Until(F, F),
    Release(F, F),
    WeakUntil(F, F),
    StrongRelease(F, F),
}

impl Node {
    fn tag(&self) -> u8 {
        match self {
            Node::True => 0,
            Node::False => 1,
            Node::Ap(_) => 2,
            Node::Not(_) => 3,
            Node::Next(_) => 4,
            Node::Finally(_) => 5,
            Node::Globally(_) => 6,
            Node::And(_) => 7,
            Node::Or(_) => 8,
            Node::Xor(..) => 9,
            Node::Implies(..) => 10,
            Node::Equiv(..) => 11,
            Node::Until(..) => 12,
            Node::Release(..) => 13,
            Node::WeakUntil(..) => 14,
            Node::StrongRelease(..) => 15,
        }
    }

    /// True for `true`, `false`, atomic propositions and the Boolean connectives
    /// over them; see [`Store::is_propositional`].
    fn is_boolean_operator(&self) -> bool {
        matches!(
            self,
            Node::True
                | Node::False
                | Node::Ap(_)
                | Node::Not(_)
                | Node::And(_)
                | Node::Or(_)
                | Node::Xor(..)
                | Node::Implies(..)
                | Node::Equiv(..)
        )
    }
}

/// The arena that owns formulas. Cheap to create; not shared between threads
/// (clone a formula into another store with [`Store::import`]).
#[derive(Clone, Debug)]
pub struct Store {
    nodes: Vec<Node>,
    hashes: Vec<ContentHash>,
    /// Whether each node is purely propositional (no temporal operator below it).
    propositional: Vec<bool>,
    /// Formula size: number of nodes in its tree (saturating).
    sizes: Vec<u32>,
    /// Nesting depth (a leaf has depth 1).
    depths: Vec<u32>,
    index: FxHashMap<Node, F>,
    ap_names: Vec<Box<str>>,
    ap_index: FxHashMap<Box<str>, u32>,
}

impl Default for Store {
    fn default() -> Self {
        Self::new()
    }
}

/// The `true` formula, in every store.
pub const TRUE: F = F(0);
/// The `false` formula, in every store.
pub const FALSE: F = F(1);

impl Store {
    pub fn new() -> Self {
        let mut s = Store {
            nodes: Vec::new(),
            hashes: Vec::new(),
            propositional: Vec::new(),
            sizes: Vec::new(),
            depths: Vec::new(),
            index: FxHashMap::default(),
            ap_names: Vec::new(),
            ap_index: FxHashMap::default(),
        };
        let t = s.intern(Node::True);
        let f = s.intern(Node::False);
        debug_assert_eq!((t, f), (TRUE, FALSE));
        s
    }

    /// Number of distinct formulas stored.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The operands of all stored formulas, counted per formula: what the
    /// store holds, up to a constant factor (a junction of n operands counts
    /// n, where [`Store::len`] counts it once).
    pub fn operand_count(&self) -> usize {
        self.nodes.iter().map(|n| self.children_of(n).len()).sum()
    }

    pub fn node(&self, f: F) -> &Node {
        &self.nodes[f.index()]
    }

    pub fn hash(&self, f: F) -> ContentHash {
        self.hashes[f.index()]
    }

    /// No temporal operator occurs in `f`.
    pub fn is_propositional(&self, f: F) -> bool {
        self.propositional[f.index()]
    }

    /// Number of nodes of `f` as a tree (shared subformulas counted each time),
    /// saturating at `u32::MAX`.
    pub fn size(&self, f: F) -> u32 {
        self.sizes[f.index()]
    }

    /// Name of atomic proposition number `ap`.
    pub fn ap_name(&self, ap: u32) -> &str {
        &self.ap_names[ap as usize]
    }

    /// Number of atomic propositions this store has seen.
    pub fn ap_count(&self) -> usize {
        self.ap_names.len()
    }

    /// The index of an atomic proposition already known by that name.
    pub fn ap_lookup(&self, name: &str) -> Option<u32> {
        self.ap_index.get(name).copied()
    }

    /// Intern a node that is already in normal form, as the constructors
    /// left it (for [`super::portable`], which brings back nodes a store
    /// built): no normalisation is applied.
    pub(crate) fn intern_normalised(&mut self, node: Node) -> F {
        self.intern(node)
    }

    fn intern(&mut self, node: Node) -> F {
        if let Some(&f) = self.index.get(&node) {
            return f;
        }
        let mut h = blake3::Hasher::new();
        h.update(&[node.tag()]);
        let mut size: u32 = 1;
        let mut depth: u32 = 1;
        let mut propositional = node.is_boolean_operator();
        match &node {
            Node::Ap(i) => {
                let name = &self.ap_names[*i as usize];
                h.update(&(name.len() as u64).to_le_bytes());
                h.update(name.as_bytes());
            }
            _ => {
                for c in self.children_of(&node) {
                    h.update(&self.hashes[c.index()].0);
                    size = size.saturating_add(self.sizes[c.index()]);
                    depth = depth.max(self.depths[c.index()] + 1);
                    propositional &= self.propositional[c.index()];
                }
            }
        }
        let f = F(u32::try_from(self.nodes.len()).expect("more than 2^32 formulas"));
        self.hashes.push(ContentHash(*h.finalize().as_bytes()));
        self.sizes.push(size);
        self.depths.push(depth);
        self.propositional.push(propositional);
        self.nodes.push(node.clone());
        self.index.insert(node, f);
        f
    }

    /// All children of a node, both operands for binary ones.
    pub fn children_of(&self, node: &Node) -> Vec<F> {
        match node {
            Node::True | Node::False | Node::Ap(_) => vec![],
            Node::Not(a) | Node::Next(a) | Node::Finally(a) | Node::Globally(a) => vec![*a],
            Node::And(xs) | Node::Or(xs) => xs.to_vec(),
            Node::Xor(a, b)
            | Node::Implies(a, b)
            | Node::Equiv(a, b)
            | Node::Until(a, b)
            | Node::Release(a, b)
            | Node::WeakUntil(a, b)
            | Node::StrongRelease(a, b) => vec![*a, *b],
        }
    }

    /// Children of the formula `f`.
    pub fn children(&self, f: F) -> Vec<F> {
        self.children_of(self.node(f))
    }

    // ---- constructors -------------------------------------------------------

    pub fn tt(&self) -> F {
        TRUE
    }

    pub fn ff(&self) -> F {
        FALSE
    }

    pub fn constant(&self, value: bool) -> F {
        if value { TRUE } else { FALSE }
    }

    /// The atomic proposition called `name` (any text).
    pub fn ap(&mut self, name: &str) -> F {
        let i = match self.ap_index.get(name) {
            Some(&i) => i,
            None => {
                let i = u32::try_from(self.ap_names.len()).expect("too many propositions");
                self.ap_names.push(name.into());
                self.ap_index.insert(name.into(), i);
                i
            }
        };
        self.intern(Node::Ap(i))
    }

    pub fn not(&mut self, a: F) -> F {
        match self.node(a) {
            Node::True => FALSE,
            Node::False => TRUE,
            Node::Not(x) => *x,
            _ => self.intern(Node::Not(a)),
        }
    }

    pub fn next(&mut self, a: F) -> F {
        match a {
            TRUE | FALSE => a,
            _ => self.intern(Node::Next(a)),
        }
    }

    pub fn finally(&mut self, a: F) -> F {
        match self.node(a) {
            Node::True | Node::False | Node::Finally(_) => a,
            _ => self.intern(Node::Finally(a)),
        }
    }

    pub fn globally(&mut self, a: F) -> F {
        match self.node(a) {
            Node::True | Node::False | Node::Globally(_) => a,
            _ => self.intern(Node::Globally(a)),
        }
    }

    fn sort_by_hash(&self, xs: &mut Vec<F>) {
        xs.sort_unstable_by(|a, b| self.hashes[a.index()].cmp(&self.hashes[b.index()]));
        xs.dedup();
    }

    /// Conjunction of any number of operands (`true` when empty).
    pub fn and(&mut self, operands: impl IntoIterator<Item = F>) -> F {
        let mut xs = Vec::new();
        for x in operands {
            match self.node(x) {
                Node::True => {}
                Node::False => return FALSE,
                Node::And(ys) => xs.extend_from_slice(ys),
                _ => xs.push(x),
            }
        }
        self.sort_by_hash(&mut xs);
        match xs.len() {
            0 => TRUE,
            1 => xs[0],
            _ => self.intern(Node::And(xs.into_boxed_slice())),
        }
    }

    /// Disjunction of any number of operands (`false` when empty).
    pub fn or(&mut self, operands: impl IntoIterator<Item = F>) -> F {
        let mut xs = Vec::new();
        for x in operands {
            match self.node(x) {
                Node::False => {}
                Node::True => return TRUE,
                Node::Or(ys) => xs.extend_from_slice(ys),
                _ => xs.push(x),
            }
        }
        self.sort_by_hash(&mut xs);
        match xs.len() {
            0 => FALSE,
            1 => xs[0],
            _ => self.intern(Node::Or(xs.into_boxed_slice())),
        }
    }

    pub fn and2(&mut self, a: F, b: F) -> F {
        self.and([a, b])
    }

    pub fn or2(&mut self, a: F, b: F) -> F {
        self.or([a, b])
    }

    fn ordered(&self, a: F, b: F) -> (F, F) {
        if self.hashes[a.index()] <= self.hashes[b.index()] {
            (a, b)
        } else {
            (b, a)
        }
    }

    pub fn xor(&mut self, a: F, b: F) -> F {
        match (a, b) {
            _ if a == b => FALSE,
            (FALSE, x) | (x, FALSE) => x,
            (TRUE, x) | (x, TRUE) => self.not(x),
            _ => {
                let (a, b) = self.ordered(a, b);
                self.intern(Node::Xor(a, b))
            }
        }
    }

    pub fn equiv(&mut self, a: F, b: F) -> F {
        match (a, b) {
            _ if a == b => TRUE,
            (TRUE, x) | (x, TRUE) => x,
            (FALSE, x) | (x, FALSE) => self.not(x),
            _ => {
                let (a, b) = self.ordered(a, b);
                self.intern(Node::Equiv(a, b))
            }
        }
    }

    pub fn implies(&mut self, a: F, b: F) -> F {
        match (a, b) {
            (TRUE, x) => x,
            (FALSE, _) | (_, TRUE) => TRUE,
            (x, FALSE) => self.not(x),
            _ if a == b => TRUE,
            _ => self.intern(Node::Implies(a, b)),
        }
    }

    /// `a U b`: `b` eventually holds, and `a` holds until then.
    pub fn until(&mut self, a: F, b: F) -> F {
        match (a, b) {
            (_, TRUE) | (_, FALSE) | (FALSE, _) => b,
            (TRUE, _) => self.finally(b),
            _ if a == b => a,
            _ => self.intern(Node::Until(a, b)),
        }
    }

    /// `a R b`: `b` holds up to and including the first instant where `a` holds,
    /// or forever.
    pub fn release(&mut self, a: F, b: F) -> F {
        match (a, b) {
            (_, TRUE) | (_, FALSE) | (TRUE, _) => b,
            (FALSE, _) => self.globally(b),
            _ if a == b => a,
            _ => self.intern(Node::Release(a, b)),
        }
    }

    /// `a W b`: `a U b` or `G a`.
    pub fn weak_until(&mut self, a: F, b: F) -> F {
        match (a, b) {
            (_, TRUE) | (TRUE, _) => TRUE,
            (FALSE, _) => b,
            (_, FALSE) => self.globally(a),
            _ if a == b => a,
            _ => self.intern(Node::WeakUntil(a, b)),
        }
    }

    /// `a M b`: `b` holds up to and including an instant where `a` holds, which
    /// must come.
    pub fn strong_release(&mut self, a: F, b: F) -> F {
        match (a, b) {
            (_, FALSE) | (FALSE, _) => FALSE,
            (TRUE, _) => b,
            (_, TRUE) => self.finally(a),
            _ if a == b => a,
            _ => self.intern(Node::StrongRelease(a, b)),
        }
    }

    /// Rebuild `node` with its children replaced by `kids` (same arity), through
    /// the normalising constructors.
    pub fn rebuild(&mut self, node: &Node, kids: &[F]) -> F {
        match node {
            Node::True => TRUE,
            Node::False => FALSE,
            Node::Ap(_) => self.intern(node.clone()),
            Node::Not(_) => self.not(kids[0]),
            Node::Next(_) => self.next(kids[0]),
            Node::Finally(_) => self.finally(kids[0]),
            Node::Globally(_) => self.globally(kids[0]),
            Node::And(_) => self.and(kids.iter().copied()),
            Node::Or(_) => self.or(kids.iter().copied()),
            Node::Xor(..) => self.xor(kids[0], kids[1]),
            Node::Implies(..) => self.implies(kids[0], kids[1]),
            Node::Equiv(..) => self.equiv(kids[0], kids[1]),
            Node::Until(..) => self.until(kids[0], kids[1]),
            Node::Release(..) => self.release(kids[0], kids[1]),
            Node::WeakUntil(..) => self.weak_until(kids[0], kids[1]),
            Node::StrongRelease(..) => self.strong_release(kids[0], kids[1]),
        }
    }

    /// Copy formula `f` of store `other` into this store.
    pub fn import(&mut self, other: &Store, f: F) -> F {
        // The propositions first, in the order engines should number their
        // variables (see `import_order`).
        for i in other.import_order(f) {
            self.ap(other.ap_name(i));
        }
        let mut memo: FxHashMap<F, F> = FxHashMap::default();
        self.import_memo(other, f, &mut memo)
    }

    /// The propositions of `f` in the order of a depth-first walk that
    /// visits a node's operands by the smallest proposition index below
    /// each. The engines number their variables by proposition index, so
    /// this order decides their BDD sizes. Propositions that occur together
    /// stay together (as in a plain walk), and where operands are
    /// independent (a junction, whose operands the store keeps in
    /// content-hash order) they follow the order the formula's parts were
    /// made in, which for a composed behavior is the tree's. Measured, whole
    /// `check --no-cache`: Nav2's navigator 0.55 s with this order, 1.10 s
    /// with a plain walk in hash order, 19.6 s in proposition-index order;
    /// the tree-shaped patrol(32) 0.16 s, 2.34 s and 0.21 s.
    fn import_order(&self, f: F) -> Vec<u32> {
        let subs = self.subformulas(f);
        let mut smallest: FxHashMap<F, u32> = FxHashMap::default();
        for &g in &subs {
            let m = match self.node(g) {
                Node::Ap(i) => *i,
                _ => self
                    .children(g)
                    .iter()
                    .map(|c| smallest[c])
                    .min()
                    .unwrap_or(u32::MAX),
            };
            smallest.insert(g, m);
        }
        let mut order = Vec::new();
        let mut seen: FxHashSet<F> = FxHashSet::default();
        let mut stack = vec![f];
        while let Some(g) = stack.pop() {
            if !seen.insert(g) {
                continue;
            }
            if let Node::Ap(i) = self.node(g) {
                order.push(*i);
            }
            let mut kids = self.children(g);
            // (Popped smallest first.)
            kids.sort_by_key(|c| std::cmp::Reverse(smallest[c]));
            stack.extend(kids);
        }
        order
    }

    fn import_memo(&mut self, other: &Store, f: F, memo: &mut FxHashMap<F, F>) -> F {
        if let Some(&g) = memo.get(&f) {
            return g;
        }
        let node = other.node(f).clone();
        let g = match &node {
            Node::Ap(i) => self.ap(other.ap_name(*i)),
            _ => {
                let kids: Vec<F> = other
                    .children_of(&node)
                    .into_iter()
                    .map(|c| self.import_memo(other, c, memo))
                    .collect();
                self.rebuild(&node, &kids)
            }
        };
        memo.insert(f, g);
        g
    }

    /// The atomic propositions occurring in `f`, by index, sorted by name.
    pub fn aps_of(&self, f: F) -> Vec<u32> {
        // (A set of the nodes met, not a flag per node of the store: callers
        // ask about small formulas of large stores, one after another.)
        let mut seen: FxHashSet<F> = FxHashSet::default();
        let mut stack = vec![f];
        let mut aps = Vec::new();
        while let Some(g) = stack.pop() {
            if !seen.insert(g) {
                continue;
            }
            match self.node(g) {
                Node::Ap(i) => aps.push(*i),
                node => stack.extend(self.children_of(node)),
            }
        }
        aps.sort_by(|a, b| self.ap_name(*a).cmp(self.ap_name(*b)));
        aps.dedup();
        aps
    }

    /// Every distinct subformula of `f` (including `f`), children before parents.
    pub fn subformulas(&self, f: F) -> Vec<F> {
        // (A set of the nodes met, as in `aps_of`.)
        let mut seen: FxHashSet<F> = FxHashSet::default();
        let mut order = Vec::new();
        // Iterative post-order, so deep formulas cannot overflow the stack.
        let mut stack: Vec<(F, bool)> = vec![(f, false)];
        while let Some((g, expanded)) = stack.pop() {
            if expanded {
                order.push(g);
                continue;
            }
            if !seen.insert(g) {
                continue;
            }
            stack.push((g, true));
            for c in self.children(g).into_iter().rev() {
                if !seen.contains(&c) {
                    stack.push((c, false));
                }
            }
        }
        order
    }

    /// Nesting depth of `f` (a leaf has depth 1).
    pub fn depth(&self, f: F) -> usize {
        self.depths[f.index()] as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commutative_operators_get_equal_ids() {
        let mut s = Store::new();
        let a = s.ap("a");
        let b = s.ap("b");
        let c = s.ap("c");
        let ab = s.and([a, b]);
        let ab_c = s.and([ab, c]);
        let cb = s.and([c, b]);
        let a_cb = s.and([a, cb]);
        assert_eq!(ab_c, a_cb);
        assert_eq!(s.or([a, b, a]), s.or([b, a]));
        assert_eq!(s.xor(a, b), s.xor(b, a));
        assert_eq!(s.equiv(a, b), s.equiv(b, a));
        assert_ne!(s.until(a, b), s.until(b, a));
    }

    #[test]
    fn content_hash_does_not_depend_on_insertion_order() {
        let mut s1 = Store::new();
        let a = s1.ap("a");
        let b = s1.ap("b");
        let f1 = s1.and([a, b]);
        let g1 = s1.until(f1, a);

        let mut s2 = Store::new();
        let b2 = s2.ap("b");
        let _junk = s2.ap("zzz");
        let a2 = s2.ap("a");
        let f2 = s2.and([b2, a2]);
        let g2 = s2.until(f2, a2);
        assert_eq!(s1.hash(g1), s2.hash(g2));
        assert_ne!(s1.hash(g1), s1.hash(f1));
    }

    #[test]
    fn constants_fold() {
        let mut s = Store::new();
        let a = s.ap("a");
        assert_eq!(s.and([a, TRUE]), a);
        assert_eq!(s.and([a, FALSE]), FALSE);
        assert_eq!(s.or([]), FALSE);
        let na = s.not(a);
        assert_eq!(s.not(na), a);
        let fa = s.finally(a);
        assert_eq!(s.until(TRUE, a), fa);
        assert_eq!(s.finally(fa), fa);
    }

    #[test]
    fn import_preserves_hash() {
        let mut s1 = Store::new();
        let a = s1.ap("a");
        let b = s1.ap("b");
        let u = s1.until(a, b);
        let g = s1.globally(u);
        let mut s2 = Store::new();
        let _ = s2.ap("b");
        let g2 = s2.import(&s1, g);
        assert_eq!(s1.hash(g), s2.hash(g2));
    }

    /// Independent operands are imported in the order their propositions
    /// were made (not in the store's content-hash order of a junction), and
    /// propositions of one operand stay together.
    #[test]
    fn import_numbers_propositions_in_the_order_they_were_made() {
        let mut s1 = Store::new();
        let n = 12;
        let clauses: Vec<F> = (0..n)
            .map(|i| {
                let p = s1.ap(&format!("p{i}"));
                let q = s1.ap(&format!("q{i}"));
                let fp = s1.finally(p);
                let nq = s1.not(q);
                s1.or([fp, nq])
            })
            .collect();
        let f = s1.and(clauses);
        let mut s2 = Store::new();
        s2.import(&s1, f);
        let names: Vec<&str> = (0..s2.ap_count() as u32).map(|i| s2.ap_name(i)).collect();
        let expected: Vec<String> = (0..n)
            .flat_map(|i| [format!("p{i}"), format!("q{i}")])
            .collect();
        assert_eq!(names, expected);
    }
}
