//! Rewriting LTL formulas into smaller equivalent ones.
//!
//! [`Store::simplify`] rewrites bottom-up: each subformula's children are simplified
//! first (memoised, iteratively, so depth costs no stack here), the node is rebuilt
//! through the store's normalising constructors, then the rules of [`Rule`] are
//! applied at its root until none applies. Every rule is an equivalence (each
//! [`Rule`] says why it holds), so the result has the same models as the input.
//!
//! Negations are pushed down to the propositions (through every operator, `->`
//! included, while `xor` and `<->` trade places), so results are in negation
//! normal form apart from `->`, `<->` and `xor`, which are kept: expanding them can
//! deepen a formula.
//!
//! **Depth.** The result is never deeper than the input: a rule whose result at a
//! node would be deeper than that node's input is not applied (only the merging
//! rules, like `F a | F b -> F(a | b)` beside another operand, ever could be).
//!
//! **Termination.** Rewriting at a root stops because each rule lowers, in
//! lexicographic order, (whether the root is a negation of a non-proposition, tree
//! size, number of `W`/`M` operators, whether the root is not `X`): negations are
//! pushed once (no rule makes a negated root), the rules that keep the size are
//! `F X a -> X F a`, `G X a -> X G a`, `F(a M b) -> F(a & b)` and
//! `G(a W b) -> G(a | b)`, and every other rule shrinks the tree. New inner nodes
//! that a rule builds (the `a | b` of `F(a | b)`) are simplified first, and are
//! always smaller than the node being rewritten. Pushing a negation recurses on the
//! structure of the formula negated.
//!
//! **Idempotence.** `simplify(simplify(f)) == simplify(f)`: every subformula of a
//! result is a fixpoint of the rules under a depth bound at least its own depth.
//!
//! Two syntactic oracles decide side conditions: [`Simplifier::implies`] (a sound,
//! incomplete, budgeted check that `p -> q` is valid, after Somenzi and Bloem) and
//! the classes of *eventual* (`F f ≡ f`) and *universal* (`G f ≡ f`) formulas,
//! after Etessami and Holzmann.

use super::formula::{F, FALSE, Node, Store, TRUE};
use rustc_hash::{FxHashMap, FxHashSet};

/// Operand count above which the quadratic checks on `&`/`|` (pairwise
/// implication and complements) are skipped. Linear rules still apply.
const PAIRWISE_LIMIT: usize = 24;

/// Steps one [`Simplifier::implies`] query may take before answering "unknown".
const IMPLIES_FUEL: u32 = 200;

macro_rules! rules {
    ($($(#[$doc:meta])* $name:ident => $text:literal,)*) => {
        /// The rewrite rules, by name. `a`, `b`, `c` stand for simplified
        /// subformulas.
        #[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Rule {
            $($(#[$doc])* $name,)*
        }

        impl Rule {
            /// Every rule, in declaration order.
            pub const ALL: &'static [Rule] = &[$(Rule::$name,)*];

            /// The rule as an equation.
            pub fn text(self) -> &'static str {
                match self {
                    $(Rule::$name => $text,)*
                }
            }
        }
    };
}

rules! {
    /// Negations move inward by duality; see [`Simplifier::negate`].
    PushNegation => "!X a = X !a, !F a = G !a, !(a U b) = !a R !b, !(a & b) = !a | !b, ...",
    /// `a & !a` is unsatisfiable (also for complements written in NNF).
    AndComplement => "a & !a = false",
    /// `a | !a` is valid.
    OrComplement => "a | !a = true",
    /// A conjunct implied by another is redundant (absorption, `G a & a = G a`).
    AndImplied => "a & b = a when a -> b",
    /// A disjunct implying another is redundant (absorption, `a | F a = F a`).
    OrImplied => "a | b = b when a -> b",
    /// A disjunct contradicted by another conjunct is dropped.
    AndResolution => "a & (!a | b) = a & b",
    /// A conjunct complemented by another disjunct is dropped.
    OrResolution => "a | (!a & b) = a | b",
    /// `G` distributes over `&`.
    AndMergeG => "G a & G b = G(a & b)",
    /// `X` distributes over `&`.
    AndMergeX => "X a & X b = X(a & b)",
    /// `F G` distributes over `&`.
    AndMergeFG => "F G a & F G b = F G(a & b)",
    /// Conjoined untils with one goal wait on the conjunction.
    AndMergeUntil => "(a U c) & (b U c) = (a & b) U c",
    /// Conjoined weak untils with one goal likewise.
    AndMergeWeakUntil => "(a W c) & (b W c) = (a & b) W c",
    /// Conjoined releases with one releaser hold the conjunction.
    AndMergeRelease => "(a R b) & (a R c) = a R (b & c)",
    /// Conjoined strong releases with one releaser likewise.
    AndMergeStrongRelease => "(a M b) & (a M c) = a M (b & c)",
    /// `F` distributes over `|`.
    OrMergeF => "F a | F b = F(a | b)",
    /// `X` distributes over `|`.
    OrMergeX => "X a | X b = X(a | b)",
    /// `G F` distributes over `|`.
    OrMergeGF => "G F a | G F b = G F(a | b)",
    /// Disjoined untils with one waiting condition reach either goal.
    OrMergeUntil => "(a U b) | (a U c) = a U (b | c)",
    /// Disjoined weak untils with one waiting condition likewise.
    OrMergeWeakUntil => "(a W b) | (a W c) = a W (b | c)",
    /// Disjoined releases with one released condition wait for either releaser.
    OrMergeRelease => "(a R c) | (b R c) = (a | b) R c",
    /// Disjoined strong releases with one released condition likewise.
    OrMergeStrongRelease => "(a M c) | (b M c) = (a | b) M c",
    /// A prefix-independent formula (eventual and universal) ignores one step.
    NextPrefixIndependent => "X a = a when F a = a = G a",
    /// An eventual formula is its own `F`: `F G F a = G F a`, `F X F a = X F a`.
    FinallyEventual => "F a = a when a is eventual",
    /// Only the goal of an until matters eventually.
    FinallyUntil => "F(a U b) = F b",
    /// A strong release eventually sees both operands at once.
    FinallyStrongRelease => "F(a M b) = F(a & b)",
    /// `X` moves out of `F` (the canonical direction).
    FinallyNext => "F X a = X F a",
    /// A universal formula is its own `G`: `G F G a = F G a`.
    GloballyUniversal => "G a = a when a is universal",
    /// Only the released condition of a release matters globally.
    GloballyRelease => "G(a R b) = G b",
    /// A weak until holds globally iff one operand holds at each step.
    GloballyWeakUntil => "G(a W b) = G(a | b)",
    /// `X` moves out of `G` (the canonical direction).
    GloballyNext => "G X a = X G a",
    /// `X` distributes over every binary operator.
    BinaryNext => "X a op X b = X(a op b)",
    /// Waiting for an eventual goal is the goal: `a U F b = F b`.
    UntilEventual => "a U b = b when b is eventual",
    /// Nested untils with one waiting condition.
    UntilAbsorbRight => "a U (a U b) = a U b",
    /// Nested untils with one goal.
    UntilAbsorbLeft => "(a U b) U b = a U b",
    /// A waiting condition that implies the goal is the goal.
    UntilImplied => "a U b = b when a -> b",
    /// Waiting for `b` while `!b` is waiting for `b`.
    UntilComplement => "!b U b = F b",
    /// A universal released condition is itself: `a R G b = G b`.
    ReleaseUniversal => "a R b = b when b is universal",
    /// Nested releases with one releaser.
    ReleaseAbsorbRight => "a R (a R b) = a R b",
    /// Nested releases with one released condition.
    ReleaseAbsorbLeft => "(a R b) R b = a R b",
    /// A released condition that implies the releaser is itself.
    ReleaseImplied => "a R b = b when b -> a",
    /// Released by its own negation: holds forever.
    ReleaseComplement => "!b R b = G b",
    /// Nested weak untils with one waiting condition.
    WeakUntilAbsorbRight => "a W (a W b) = a W b",
    /// Nested weak untils with one goal.
    WeakUntilAbsorbLeft => "(a W b) W b = a W b",
    /// A waiting condition that implies the goal is the goal.
    WeakUntilImplied => "a W b = b when a -> b",
    /// `!b` holds until `b`, or forever.
    WeakUntilComplement => "!b W b = true",
    /// Nested strong releases with one releaser.
    StrongReleaseAbsorbRight => "a M (a M b) = a M b",
    /// Nested strong releases with one released condition.
    StrongReleaseAbsorbLeft => "(a M b) M b = a M b",
    /// A released condition that implies the releaser is itself.
    StrongReleaseImplied => "a M b = b when b -> a",
    /// `b` cannot hold together with its releaser `!b`.
    StrongReleaseComplement => "!b M b = false",
    /// A syntactically valid implication.
    ImpliesValid => "a -> b = true when a -> b is valid",
    /// An implication between complements is its consequent.
    ImpliesComplement => "!b -> b = b, a -> !a = !a",
    /// Complements differ everywhere.
    XorComplement => "a xor !a = true",
    /// Complements are never equivalent.
    EquivComplement => "a <-> !a = false",
}

/// A simplification run over one store, with its memo tables and a count of how
/// often each rule fired. Reuse one across formulas of the same store to share
/// work; [`Store::simplify`] makes a fresh one.
#[derive(Default)]
pub struct Simplifier {
    /// Input subformula -> simplified.
    memo: FxHashMap<F, F>,
    /// Node with simplified children -> simplified, for nodes the rules build.
    fresh: FxHashMap<F, F>,
    /// Simplified formula -> simplified negation.
    negations: FxHashMap<F, F>,
    eventual: FxHashMap<F, bool>,
    universal: FxHashMap<F, bool>,
    fired: FxHashMap<Rule, u64>,
    /// When to give up (see [`Store::simplify_until`]).
    deadline: Option<std::time::Instant>,
}

impl Store {
    /// An equivalent formula, usually smaller, never deeper; see the module docs.
    pub fn simplify(&mut self, f: F) -> F {
        Simplifier::new().simplify(self, f)
    }

    /// [`Store::simplify`], or `f` itself once `deadline` has passed: the
    /// rewriting is an optimisation, and a decision's `--timeout` must
    /// bound it too (a fallback of 3,000 leaves took 8 s here, past a 1 s
    /// timeout).
    pub fn simplify_until(&mut self, f: F, deadline: Option<std::time::Instant>) -> F {
        let mut simplifier = Simplifier::new();
        simplifier.deadline = deadline;
        simplifier.simplify(self, f)
    }
}

impl Simplifier {
    pub fn new() -> Self {
        Self::default()
    }

    /// How many times `rule` fired in this simplifier's runs.
    pub fn fired(&self, rule: Rule) -> u64 {
        self.fired.get(&rule).copied().unwrap_or(0)
    }

    /// Simplify `f` of `s` (see [`Store::simplify`]).
    pub fn simplify(&mut self, s: &mut Store, f: F) -> F {
        for (visited, g) in s.subformulas(f).into_iter().enumerate() {
            if self.memo.contains_key(&g) {
                continue;
            }
            // (Past the memory budget too: the caller's budget check names it,
            // and the thread's trip says that simplification stopped.)
            if visited % 64 == 0 {
                if let Some(bytes) = crate::memory::over_budget() {
                    crate::memory::note_trip(bytes);
                    return f;
                }
                if self
                    .deadline
                    .is_some_and(|d| std::time::Instant::now() >= d)
                {
                    return f;
                }
            }
            let node = s.node(g).clone();
            let limit = s.depth(g);
            let r = match node {
                Node::Not(a) => {
                    let a = self.memo[&a];
                    self.negate(s, a)
                }
                _ => {
                    let kids: Vec<F> = s.children_of(&node).iter().map(|c| self.memo[c]).collect();
                    let h = s.rebuild(&node, &kids);
                    self.normalise(s, h, limit)
                }
            };
            debug_assert!(s.depth(r) <= limit, "simplify deepened a formula");
            self.memo.insert(g, r);
        }
        self.memo[&f]
    }

    fn fire(&mut self, rule: Rule) {
        *self.fired.entry(rule).or_insert(0) += 1;
    }

    /// Simplify a node the rules built, whose children are simplified already.
    fn fresh(&mut self, s: &mut Store, h: F) -> F {
        if let Some(&r) = self.fresh.get(&h) {
            return r;
        }
        let r = self.normalise(s, h, s.depth(h));
        self.fresh.insert(h, r);
        r
    }

    /// Apply root rules to `g` (whose children are simplified) until none applies,
    /// keeping the depth at most `limit` (which is at least `depth(g)`).
    fn normalise(&mut self, s: &mut Store, mut g: F, limit: usize) -> F {
        while let Some((rule, h)) = self.rewrite(s, g, limit) {
            debug_assert!(h != g && s.depth(h) <= limit);
            self.fire(rule);
            g = h;
        }
        g
    }

    /// The simplified negation of the simplified formula `t`: negations move
    /// inward by the dualities `!X a = X !a`, `!F a = G !a`, `!G a = F !a`,
    /// `!(a & b) = !a | !b`, `!(a | b) = !a & !b`, `!(a -> b) = a & !b`,
    /// `!(a xor b) = a <-> b`, `!(a <-> b) = a xor b`, `!(a U b) = !a R !b`,
    /// `!(a R b) = !a U !b`, `!(a W b) = !a M !b`, `!(a M b) = !a W !b`.
    /// At most one level deeper than `t`. (On a formula that is not simplified the
    /// result is still its negation, only perhaps not simplified.)
    pub fn negate(&mut self, s: &mut Store, t: F) -> F {
        if let Some(&r) = self.negations.get(&t) {
            return r;
        }
        let node = s.node(t).clone();
        let built = match node {
            Node::True => FALSE,
            Node::False => TRUE,
            Node::Ap(_) => s.not(t),
            Node::Not(a) => a,
            Node::Next(a) => {
                let na = self.negate(s, a);
                s.next(na)
            }
            Node::Finally(a) => {
                let na = self.negate(s, a);
                s.globally(na)
            }
            Node::Globally(a) => {
                let na = self.negate(s, a);
                s.finally(na)
            }
            Node::And(xs) => {
                let ns: Vec<F> = xs.iter().map(|&x| self.negate(s, x)).collect();
                s.or(ns)
            }
            Node::Or(xs) => {
                let ns: Vec<F> = xs.iter().map(|&x| self.negate(s, x)).collect();
                s.and(ns)
            }
            Node::Implies(a, b) => {
                let nb = self.negate(s, b);
                s.and2(a, nb)
            }
            Node::Xor(a, b) => s.equiv(a, b),
            Node::Equiv(a, b) => s.xor(a, b),
            Node::Until(a, b) => {
                let (na, nb) = (self.negate(s, a), self.negate(s, b));
                s.release(na, nb)
            }
            Node::Release(a, b) => {
                let (na, nb) = (self.negate(s, a), self.negate(s, b));
                s.until(na, nb)
            }
            Node::WeakUntil(a, b) => {
                let (na, nb) = (self.negate(s, a), self.negate(s, b));
                s.strong_release(na, nb)
            }
            Node::StrongRelease(a, b) => {
                let (na, nb) = (self.negate(s, a), self.negate(s, b));
                s.weak_until(na, nb)
            }
        };
        let r = match s.node(t) {
            Node::True | Node::False | Node::Ap(_) | Node::Not(_) => built,
            _ => {
                self.fire(Rule::PushNegation);
                self.fresh(s, built)
            }
        };
        self.negations.insert(t, r);
        r
    }

    // ---- side conditions -----------------------------------------------------

    /// Whether `F f ≡ f` follows from the syntax of `f` (an *eventual* formula).
    pub fn is_eventual(&mut self, s: &Store, f: F) -> bool {
        if let Some(&v) = self.eventual.get(&f) {
            return v;
        }
        let v = match s.node(f) {
            Node::True | Node::False | Node::Finally(_) => true,
            // F G a with a eventual: a holds from some point on, so at every
            // earlier point too.
            Node::Globally(a) | Node::Next(a) => self.is_eventual(s, *a),
            Node::And(xs) | Node::Or(xs) => xs.iter().all(|&x| self.is_eventual(s, x)),
            // a U b = b when b is eventual (see UntilEventual).
            Node::Until(_, b) => self.is_eventual(s, *b),
            // a R b with b eventual: wherever a R b holds, b holds up to some
            // point that ends it (or forever), hence at every earlier point too.
            Node::Release(_, b) => self.is_eventual(s, *b),
            // a M b = a & b when both are eventual.
            Node::StrongRelease(a, b) => {
                let (a, b) = (*a, *b);
                self.is_eventual(s, a) && self.is_eventual(s, b)
            }
            _ => false,
        };
        self.eventual.insert(f, v);
        v
    }

    /// Whether `G f ≡ f` follows from the syntax of `f` (a *universal* formula).
    pub fn is_universal(&mut self, s: &Store, f: F) -> bool {
        if let Some(&v) = self.universal.get(&f) {
            return v;
        }
        let v = match s.node(f) {
            Node::True | Node::False | Node::Globally(_) => true,
            // G F a with a universal: once a holds it holds forever.
            Node::Finally(a) | Node::Next(a) => self.is_universal(s, *a),
            Node::And(xs) | Node::Or(xs) => xs.iter().all(|&x| self.is_universal(s, x)),
            // a R b = b when b is universal (see ReleaseUniversal).
            Node::Release(_, b) => self.is_universal(s, *b),
            // The dual of the eventual a R b: !(a U b) = !a R !b.
            Node::Until(_, b) => self.is_universal(s, *b),
            // a W b = a | b when both are universal.
            Node::WeakUntil(a, b) => {
                let (a, b) = (*a, *b);
                self.is_universal(s, a) && self.is_universal(s, b)
            }
            _ => false,
        };
        self.universal.insert(f, v);
        v
    }

    /// A sound, incomplete check that `p -> q` is valid (holds at every position
    /// of every word), within a fixed budget of steps: `false` means "not shown".
    pub fn implies(&mut self, s: &Store, p: F, q: F) -> bool {
        let mut fuel = IMPLIES_FUEL;
        self.implies_within(s, p, q, &mut fuel)
    }

    fn implies_within(&mut self, s: &Store, p: F, q: F, fuel: &mut u32) -> bool {
        if p == q || p == FALSE || q == TRUE {
            return true;
        }
        if *fuel == 0 {
            return false;
        }
        *fuel -= 1;
        let (np, nq) = (s.node(p).clone(), s.node(q).clone());
        // p -> (y1 & y2) iff p -> y1 and p -> y2; (x1 | x2) -> q likewise.
        if let Node::And(ys) = &nq {
            return ys.iter().all(|&y| self.implies_within(s, p, y, fuel));
        }
        if let Node::Or(xs) = &np {
            return xs.iter().all(|&x| self.implies_within(s, x, q, fuel));
        }
        // p -> y for one disjunct y of q; x -> q for one conjunct x of p.
        if let Node::Or(ys) = &nq
            && ys.iter().any(|&y| self.implies_within(s, p, y, fuel))
        {
            return true;
        }
        if let Node::And(xs) = &np
            && xs.iter().any(|&x| self.implies_within(s, x, q, fuel))
        {
            return true;
        }
        // Everything below is monotone reasoning about one operator at a time.
        let mut imp = |this: &mut Self, a: F, b: F| this.implies_within(s, a, b, fuel);
        let q_eventual = self.is_eventual(s, q);
        let p_universal = self.is_universal(s, p);
        match (&np, &nq) {
            // Same operator on both sides, operands implying operandwise (every
            // temporal operator is monotone in each operand).
            (Node::Next(a), Node::Next(b))
            | (Node::Finally(a), Node::Finally(b))
            | (Node::Globally(a), Node::Globally(b))
                if imp(self, *a, *b) =>
            {
                return true;
            }
            (Node::Until(a, b), Node::Until(c, d))
            | (Node::Until(a, b), Node::WeakUntil(c, d))
            | (Node::WeakUntil(a, b), Node::WeakUntil(c, d))
            | (Node::Release(a, b), Node::Release(c, d))
            | (Node::StrongRelease(a, b), Node::StrongRelease(c, d))
            | (Node::StrongRelease(a, b), Node::Release(c, d))
                if imp(self, *a, *c) && imp(self, *b, *d) =>
            {
                return true;
            }
            _ => {}
        }
        // What p gives at the current position: G a, a R b and a M b give their
        // (last) operand, a U b and a W b give a | b.
        let now = match &np {
            Node::Globally(a) => imp(self, *a, q),
            Node::Release(_, b) | Node::StrongRelease(_, b) => imp(self, *b, q),
            Node::Until(a, b) | Node::WeakUntil(a, b) => imp(self, *a, q) && imp(self, *b, q),
            _ => false,
        };
        if now {
            return true;
        }
        // What q asks at the current position.
        let asked = match &nq {
            // y -> F y, y -> a U y, y -> a W y.
            Node::Finally(y) | Node::Until(_, y) | Node::WeakUntil(_, y) => imp(self, p, *y),
            // a & b -> a R b, a & b -> a M b.
            Node::Release(a, b) | Node::StrongRelease(a, b) => imp(self, p, *a) && imp(self, p, *b),
            _ => false,
        };
        if asked {
            return true;
        }
        // An eventual q is implied by anything that eventually implies it.
        if q_eventual {
            let later = match &np {
                Node::Finally(x) | Node::Next(x) | Node::Until(_, x) => imp(self, *x, q),
                _ => false,
            };
            if later {
                return true;
            }
        }
        // A universal p implies whatever it implies at every later position.
        if p_universal {
            let always = match &nq {
                Node::Globally(y) | Node::Next(y) | Node::Release(_, y) => imp(self, p, *y),
                Node::WeakUntil(a, _) => imp(self, p, *a),
                _ => false,
            };
            if always {
                return true;
            }
        }
        false
    }

    // ---- the rules -----------------------------------------------------------

    /// One rule applied at the root of `g`, if any applies within `limit`.
    fn rewrite(&mut self, s: &mut Store, g: F, limit: usize) -> Option<(Rule, F)> {
        let node = s.node(g).clone();
        // Rules are tried in order; the first whose result is new and within the
        // depth limit wins.
        macro_rules! rule {
            ($rule:expr, $result:expr) => {
                if let Some(h) = $result
                    && h != g
                    && s.depth(h) <= limit
                {
                    return Some(($rule, h));
                }
            };
        }
        match node {
            Node::True | Node::False | Node::Ap(_) => {}
            Node::Not(a) => {
                // Only a constructor (`a -> false`, `a xor true`) makes these.
                if !matches!(s.node(a), Node::Ap(_)) {
                    rule!(Rule::PushNegation, Some(self.negate(s, a)));
                }
            }
            Node::Next(a) => {
                let pi = self.is_eventual(s, a) && self.is_universal(s, a);
                rule!(Rule::NextPrefixIndependent, pi.then_some(a));
            }
            Node::Finally(a) => {
                rule!(Rule::FinallyEventual, self.is_eventual(s, a).then_some(a));
                let inner = s.node(a).clone();
                if let Node::Until(_, b) = inner {
                    rule!(Rule::FinallyUntil, Some(s.finally(b)));
                }
                if let Node::StrongRelease(x, y) = inner {
                    let both = s.and2(x, y);
                    let both = self.fresh(s, both);
                    rule!(Rule::FinallyStrongRelease, Some(s.finally(both)));
                }
                if let Node::Next(x) = inner {
                    let fx = s.finally(x);
                    let fx = self.fresh(s, fx);
                    rule!(Rule::FinallyNext, Some(s.next(fx)));
                }
            }
            Node::Globally(a) => {
                rule!(
                    Rule::GloballyUniversal,
                    self.is_universal(s, a).then_some(a)
                );
                let inner = s.node(a).clone();
                if let Node::Release(_, b) = inner {
                    rule!(Rule::GloballyRelease, Some(s.globally(b)));
                }
                if let Node::WeakUntil(x, y) = inner {
                    let either = s.or2(x, y);
                    let either = self.fresh(s, either);
                    rule!(Rule::GloballyWeakUntil, Some(s.globally(either)));
                }
                if let Node::Next(x) = inner {
                    let gx = s.globally(x);
                    let gx = self.fresh(s, gx);
                    rule!(Rule::GloballyNext, Some(s.next(gx)));
                }
            }
            Node::And(xs) => return self.rewrite_junction(s, g, &xs, true, limit),
            Node::Or(xs) => return self.rewrite_junction(s, g, &xs, false, limit),
            Node::Xor(a, b) => {
                rule!(Rule::XorComplement, is_negation(s, a, b).then_some(TRUE));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::Equiv(a, b) => {
                rule!(Rule::EquivComplement, is_negation(s, a, b).then_some(FALSE));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::Implies(a, b) => {
                rule!(Rule::ImpliesComplement, is_negation(s, a, b).then_some(b));
                rule!(Rule::ImpliesValid, self.implies(s, a, b).then_some(TRUE));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::Until(a, b) => {
                rule!(Rule::UntilEventual, self.is_eventual(s, b).then_some(b));
                let absorb_right = matches!(s.node(b), Node::Until(x, _) if *x == a);
                rule!(Rule::UntilAbsorbRight, absorb_right.then_some(b));
                let absorb_left = matches!(s.node(a), Node::Until(_, y) if *y == b);
                rule!(Rule::UntilAbsorbLeft, absorb_left.then_some(a));
                rule!(
                    Rule::UntilComplement,
                    is_negation(s, a, b).then(|| s.finally(b))
                );
                rule!(Rule::UntilImplied, self.implies(s, a, b).then_some(b));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::Release(a, b) => {
                rule!(Rule::ReleaseUniversal, self.is_universal(s, b).then_some(b));
                let absorb_right = matches!(s.node(b), Node::Release(x, _) if *x == a);
                rule!(Rule::ReleaseAbsorbRight, absorb_right.then_some(b));
                let absorb_left = matches!(s.node(a), Node::Release(_, y) if *y == b);
                rule!(Rule::ReleaseAbsorbLeft, absorb_left.then_some(a));
                let complement = is_negation(s, a, b);
                rule!(Rule::ReleaseComplement, complement.then(|| s.globally(b)));
                rule!(Rule::ReleaseImplied, self.implies(s, b, a).then_some(b));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::WeakUntil(a, b) => {
                let absorb_right = matches!(s.node(b), Node::WeakUntil(x, _) if *x == a);
                rule!(Rule::WeakUntilAbsorbRight, absorb_right.then_some(b));
                let absorb_left = matches!(s.node(a), Node::WeakUntil(_, y) if *y == b);
                rule!(Rule::WeakUntilAbsorbLeft, absorb_left.then_some(a));
                let complement = is_negation(s, a, b);
                rule!(Rule::WeakUntilComplement, complement.then_some(TRUE));
                rule!(Rule::WeakUntilImplied, self.implies(s, a, b).then_some(b));
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
            Node::StrongRelease(a, b) => {
                let absorb_right = matches!(s.node(b), Node::StrongRelease(x, _) if *x == a);
                rule!(Rule::StrongReleaseAbsorbRight, absorb_right.then_some(b));
                let absorb_left = matches!(s.node(a), Node::StrongRelease(_, y) if *y == b);
                rule!(Rule::StrongReleaseAbsorbLeft, absorb_left.then_some(a));
                let complement = is_negation(s, a, b);
                rule!(Rule::StrongReleaseComplement, complement.then_some(FALSE));
                rule!(
                    Rule::StrongReleaseImplied,
                    self.implies(s, b, a).then_some(b)
                );
                rule!(Rule::BinaryNext, self.lift_next(s, &node));
            }
        }
        None
    }

    /// `X a op X b -> X(a op b)` for a binary `node`.
    fn lift_next(&mut self, s: &mut Store, node: &Node) -> Option<F> {
        let kids = s.children_of(node);
        let [l, r] = kids[..] else { return None };
        let (Node::Next(a), Node::Next(b)) = (s.node(l).clone(), s.node(r).clone()) else {
            return None;
        };
        let inner = s.rebuild(node, &[a, b]);
        let inner = self.fresh(s, inner);
        Some(s.next(inner))
    }

    /// The rules for `&` (`conj`) and `|` over the operands `xs`.
    fn rewrite_junction(
        &mut self,
        s: &mut Store,
        g: F,
        xs: &[F],
        conj: bool,
        limit: usize,
    ) -> Option<(Rule, F)> {
        let pick = |and_rule: Rule, or_rule: Rule| if conj { and_rule } else { or_rule };
        if has_complements(s, xs) {
            let rule = pick(Rule::AndComplement, Rule::OrComplement);
            return Some((rule, s.constant(!conj)));
        }
        if xs.len() <= PAIRWISE_LIMIT {
            let kept = self.drop_implied(s, xs, conj);
            if kept.len() < xs.len() {
                let h = junction(s, conj, kept);
                return Some((pick(Rule::AndImplied, Rule::OrImplied), h));
            }
        }
        if xs.len() <= PAIRWISE_LIMIT
            && let Some(h) = self.resolve(s, xs, conj)
        {
            return Some((pick(Rule::AndResolution, Rule::OrResolution), h));
        }
        let merges: [(Rule, Merge); 7] = if conj {
            [
                (Rule::AndMergeG, Merge::Unary(&[Shape::Globally])),
                (Rule::AndMergeX, Merge::Unary(&[Shape::Next])),
                (
                    Rule::AndMergeFG,
                    Merge::Unary(&[Shape::Finally, Shape::Globally]),
                ),
                (Rule::AndMergeUntil, Merge::SameRight(Shape::Until)),
                (Rule::AndMergeWeakUntil, Merge::SameRight(Shape::WeakUntil)),
                (Rule::AndMergeRelease, Merge::SameLeft(Shape::Release)),
                (
                    Rule::AndMergeStrongRelease,
                    Merge::SameLeft(Shape::StrongRelease),
                ),
            ]
        } else {
            [
                (Rule::OrMergeF, Merge::Unary(&[Shape::Finally])),
                (Rule::OrMergeX, Merge::Unary(&[Shape::Next])),
                (
                    Rule::OrMergeGF,
                    Merge::Unary(&[Shape::Globally, Shape::Finally]),
                ),
                (Rule::OrMergeUntil, Merge::SameLeft(Shape::Until)),
                (Rule::OrMergeWeakUntil, Merge::SameLeft(Shape::WeakUntil)),
                (Rule::OrMergeRelease, Merge::SameRight(Shape::Release)),
                (
                    Rule::OrMergeStrongRelease,
                    Merge::SameRight(Shape::StrongRelease),
                ),
            ]
        };
        for (rule, merge) in merges {
            if let Some(h) = self.merge(s, xs, conj, merge)
                && h != g
                && s.depth(h) <= limit
            {
                return Some((rule, h));
            }
        }
        None
    }

    /// The operands of a junction without those made redundant by another kept
    /// operand: for `&`, `x` goes when a kept `y` implies it; for `|`, when it
    /// implies a kept `y`. (Only kept operands justify a removal, so of two
    /// equivalent operands one stays.)
    fn drop_implied(&mut self, s: &Store, xs: &[F], conj: bool) -> Vec<F> {
        let mut kept = vec![true; xs.len()];
        for i in 0..xs.len() {
            for j in 0..xs.len() {
                if i == j || !kept[j] {
                    continue;
                }
                let (p, q) = if conj { (xs[j], xs[i]) } else { (xs[i], xs[j]) };
                if self.implies(s, p, q) {
                    kept[i] = false;
                    break;
                }
            }
        }
        xs.iter()
            .zip(kept)
            .filter_map(|(&x, k)| k.then_some(x))
            .collect()
    }

    /// In a conjunction, drop from a disjunction operand every disjunct whose
    /// negation is another operand (dually for a disjunction); the first operand
    /// that loses something is rebuilt.
    fn resolve(&mut self, s: &mut Store, xs: &[F], conj: bool) -> Option<F> {
        for (i, &x) in xs.iter().enumerate() {
            let inner = match (conj, s.node(x)) {
                (true, Node::Or(ys)) | (false, Node::And(ys)) => ys.clone(),
                _ => continue,
            };
            let contradicted = |y: F| {
                xs.iter()
                    .enumerate()
                    .any(|(j, &z)| j != i && is_negation(s, z, y))
            };
            let remaining: Vec<F> = inner
                .iter()
                .copied()
                .filter(|&y| !contradicted(y))
                .collect();
            if remaining.len() == inner.len() {
                continue;
            }
            let reduced = junction(s, !conj, remaining);
            let reduced = self.fresh(s, reduced);
            let mut operands: Vec<F> = xs.to_vec();
            operands[i] = reduced;
            return Some(junction(s, conj, operands));
        }
        None
    }

    /// Merge the first group of operands of `xs` that `merge` applies to, and
    /// return the rebuilt junction.
    fn merge(&mut self, s: &mut Store, xs: &[F], conj: bool, merge: Merge) -> Option<F> {
        let (group, rest, merged) = match merge {
            Merge::Unary(shapes) => {
                let inner_of = |x: F| {
                    let mut y = x;
                    for shape in shapes {
                        y = shape.unary_operand(s.node(y))?;
                    }
                    Some(y)
                };
                let (group, rest): (Vec<F>, Vec<F>) =
                    xs.iter().partition(|&&x| inner_of(x).is_some());
                if group.len() < 2 {
                    return None;
                }
                let inners: Vec<F> = group
                    .iter()
                    .map(|&x| inner_of(x).expect("in group"))
                    .collect();
                let mut acc = junction(s, conj, inners);
                acc = self.fresh(s, acc);
                for shape in shapes.iter().rev() {
                    acc = shape.build_unary(s, acc);
                    acc = self.fresh(s, acc);
                }
                (group, rest, acc)
            }
            Merge::SameLeft(shape) | Merge::SameRight(shape) => {
                let same_left = matches!(merge, Merge::SameLeft(_));
                // (shared operand, varying operand) of each operand of that shape.
                let split = |x: F| {
                    let (a, b) = shape.binary_operands(s.node(x))?;
                    Some(if same_left { (a, b) } else { (b, a) })
                };
                let key = xs.iter().enumerate().find_map(|(i, &x)| {
                    let (k, _) = split(x)?;
                    xs[i + 1..]
                        .iter()
                        .any(|&y| split(y).is_some_and(|(k2, _)| k2 == k))
                        .then_some(k)
                })?;
                let (group, rest): (Vec<F>, Vec<F>) = xs
                    .iter()
                    .partition(|&&x| split(x).is_some_and(|(k, _)| k == key));
                let varying: Vec<F> = group
                    .iter()
                    .map(|&x| split(x).expect("in group").1)
                    .collect();
                let v = junction(s, conj, varying);
                let v = self.fresh(s, v);
                let built = if same_left {
                    shape.build_binary(s, key, v)
                } else {
                    shape.build_binary(s, v, key)
                };
                (group, rest, self.fresh(s, built))
            }
        };
        debug_assert!(group.len() >= 2);
        let mut operands = rest;
        operands.push(merged);
        Some(junction(s, conj, operands))
    }
}

/// How [`Simplifier::merge`] groups operands of a junction.
#[derive(Copy, Clone)]
enum Merge {
    /// Operands under this chain of unary operators (outermost first) merge
    /// under it: `G a & G b -> G(a & b)`.
    Unary(&'static [Shape]),
    /// Binary operands sharing their left operand merge on the right.
    SameLeft(Shape),
    /// Binary operands sharing their right operand merge on the left.
    SameRight(Shape),
}

#[derive(Copy, Clone)]
enum Shape {
    Next,
    Finally,
    Globally,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
}

impl Shape {
    fn unary_operand(self, node: &Node) -> Option<F> {
        match (self, node) {
            (Shape::Next, Node::Next(a))
            | (Shape::Finally, Node::Finally(a))
            | (Shape::Globally, Node::Globally(a)) => Some(*a),
            _ => None,
        }
    }

    fn binary_operands(self, node: &Node) -> Option<(F, F)> {
        match (self, node) {
            (Shape::Until, Node::Until(a, b))
            | (Shape::Release, Node::Release(a, b))
            | (Shape::WeakUntil, Node::WeakUntil(a, b))
            | (Shape::StrongRelease, Node::StrongRelease(a, b)) => Some((*a, *b)),
            _ => None,
        }
    }

    fn build_unary(self, s: &mut Store, a: F) -> F {
        match self {
            Shape::Next => s.next(a),
            Shape::Finally => s.finally(a),
            _ => s.globally(a),
        }
    }

    fn build_binary(self, s: &mut Store, a: F, b: F) -> F {
        match self {
            Shape::Until => s.until(a, b),
            Shape::Release => s.release(a, b),
            Shape::WeakUntil => s.weak_until(a, b),
            _ => s.strong_release(a, b),
        }
    }
}

fn junction(s: &mut Store, conj: bool, xs: Vec<F>) -> F {
    if conj { s.and(xs) } else { s.or(xs) }
}

/// Whether two operands of `xs` are syntactic complements: `x` and `!x` by a
/// hash lookup, and, for few operands, [`is_negation`] on every pair.
fn has_complements(s: &Store, xs: &[F]) -> bool {
    let set: FxHashSet<F> = xs.iter().copied().collect();
    if xs
        .iter()
        .any(|&x| matches!(s.node(x), Node::Not(a) if set.contains(a)))
    {
        return true;
    }
    xs.len() <= PAIRWISE_LIMIT
        && xs
            .iter()
            .enumerate()
            .any(|(i, &x)| xs[i + 1..].iter().any(|&y| is_negation(s, x, y)))
}

/// Whether `y` is syntactically the negation of `x` (sound, not complete):
/// `!x`, or the dual operator over negated operands, as [`Simplifier::negate`]
/// writes it.
pub fn is_negation(s: &Store, x: F, y: F) -> bool {
    let mut fuel = IMPLIES_FUEL;
    negation_within(s, x, y, &mut fuel)
}

fn negation_within(s: &Store, x: F, y: F, fuel: &mut u32) -> bool {
    if *fuel == 0 {
        return false;
    }
    *fuel -= 1;
    let mut neg = |a: F, b: F| negation_within(s, a, b, fuel);
    match (s.node(x), s.node(y)) {
        (Node::Not(a), _) if *a == y => true,
        (_, Node::Not(b)) if *b == x => true,
        (Node::True, Node::False) | (Node::False, Node::True) => true,
        (Node::Next(a), Node::Next(b))
        | (Node::Finally(a), Node::Globally(b))
        | (Node::Globally(a), Node::Finally(b)) => neg(*a, *b),
        (Node::Until(a, b), Node::Release(c, d))
        | (Node::Release(a, b), Node::Until(c, d))
        | (Node::WeakUntil(a, b), Node::StrongRelease(c, d))
        | (Node::StrongRelease(a, b), Node::WeakUntil(c, d)) => neg(*a, *c) && neg(*b, *d),
        // Operands are sorted by hash on both sides, so compare in place.
        (Node::Xor(a, b), Node::Equiv(c, d)) | (Node::Equiv(a, b), Node::Xor(c, d)) => {
            a == c && b == d
        }
        (Node::Implies(a, b), Node::And(ys)) | (Node::And(ys), Node::Implies(a, b))
            if ys.len() == 2 =>
        {
            let (a, b) = (*a, *b);
            (ys[0] == a && neg(b, ys[1])) || (ys[1] == a && neg(b, ys[0]))
        }
        (Node::And(xs), Node::Or(ys)) | (Node::Or(xs), Node::And(ys)) if xs.len() == ys.len() => {
            // A greedy matching of each operand to a distinct negation.
            let mut used = vec![false; ys.len()];
            xs.iter().all(|&a| {
                let m = (0..ys.len()).find(|&j| !used[j] && neg(a, ys[j]));
                m.map(|j| used[j] = true).is_some()
            })
        }
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::lasso::{Lasso, evaluate_all};
    use crate::ltl::parse;
    use crate::ltl::random::{FormulaGen, OpSet, Rng, random_lasso};

    const APS: usize = 3;

    fn store() -> Store {
        let mut s = Store::new();
        let _ = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
        s
    }

    fn lassos(rng: &mut Rng, n: usize) -> Vec<Lasso> {
        (0..n).map(|_| random_lasso(rng, APS, 4, 4)).collect()
    }

    fn differs(s: &Store, f: F, g: F, words: &[Lasso]) -> bool {
        words
            .iter()
            .any(|w| evaluate_all(s, f, w) != evaluate_all(s, g, w))
    }

    /// One example per rule: the input, what it simplifies to, and the rule that
    /// must fire on the way.
    const TABLE: &[(Rule, &str, &str)] = &[
        (Rule::PushNegation, "!X p0", "X !p0"),
        (Rule::PushNegation, "!(p0 U (p1 -> p2))", "!p0 R (p1 & !p2)"),
        (Rule::PushNegation, "!(p0 <-> p1)", "p0 xor p1"),
        (Rule::PushNegation, "(G p0) -> false", "F !p0"),
        (Rule::AndComplement, "p0 & p1 & !p0", "false"),
        (Rule::AndComplement, "F p0 & G !p0", "false"),
        (Rule::OrComplement, "p0 | !p0", "true"),
        (Rule::OrComplement, "(p0 U p1) | (!p0 R !p1)", "true"),
        (Rule::AndImplied, "G p0 & p0", "G p0"),
        (Rule::AndImplied, "p0 & (p0 | p1)", "p0"),
        (Rule::AndImplied, "G F p0 & F p0", "G F p0"),
        (Rule::OrImplied, "p0 | F p0", "F p0"),
        (Rule::OrImplied, "(p0 & X p1) | p0", "p0"),
        (Rule::AndResolution, "p0 & (!p0 | p1)", "p0 & p1"),
        (Rule::AndResolution, "!(p1 | X p0) & (p1 | X p0)", "false"),
        (Rule::OrResolution, "G p0 | (F !p0 & p1)", "G p0 | p1"),
        (Rule::AndMergeG, "G p0 & G p1", "G(p0 & p1)"),
        (Rule::AndMergeX, "X p0 & X p1", "X(p0 & p1)"),
        (Rule::AndMergeFG, "F G p0 & F G p1", "F G(p0 & p1)"),
        (
            Rule::AndMergeUntil,
            "(p0 U p2) & (p1 U p2)",
            "(p0 & p1) U p2",
        ),
        (
            Rule::AndMergeWeakUntil,
            "(p0 W p2) & (p1 W p2)",
            "(p0 & p1) W p2",
        ),
        (
            Rule::AndMergeRelease,
            "(p0 R p1) & (p0 R p2)",
            "p0 R (p1 & p2)",
        ),
        (
            Rule::AndMergeStrongRelease,
            "(p0 M p1) & (p0 M p2)",
            "p0 M (p1 & p2)",
        ),
        (Rule::OrMergeF, "F p0 | F p1", "F(p0 | p1)"),
        (Rule::OrMergeX, "X p0 | X p1", "X(p0 | p1)"),
        (Rule::OrMergeGF, "G F p0 | G F p1", "G F(p0 | p1)"),
        (
            Rule::OrMergeUntil,
            "(p0 U p1) | (p0 U p2)",
            "p0 U (p1 | p2)",
        ),
        (
            Rule::OrMergeWeakUntil,
            "(p0 W p1) | (p0 W p2)",
            "p0 W (p1 | p2)",
        ),
        (
            Rule::OrMergeRelease,
            "(p0 R p2) | (p1 R p2)",
            "(p0 | p1) R p2",
        ),
        (
            Rule::OrMergeStrongRelease,
            "(p0 M p2) | (p1 M p2)",
            "(p0 | p1) M p2",
        ),
        (Rule::NextPrefixIndependent, "X G F p0", "G F p0"),
        (Rule::FinallyEventual, "F G F p0", "G F p0"),
        (
            Rule::FinallyEventual,
            "F(X F p0 & G F p1)",
            "X F p0 & G F p1",
        ),
        (Rule::FinallyUntil, "F(p0 U p1)", "F p1"),
        (Rule::FinallyStrongRelease, "F(p0 M p1)", "F(p0 & p1)"),
        (Rule::FinallyNext, "F X p0", "X F p0"),
        (Rule::GloballyUniversal, "G F G p0", "F G p0"),
        (Rule::GloballyRelease, "G(p0 R p1)", "G p1"),
        (Rule::GloballyWeakUntil, "G(p0 W p1)", "G(p0 | p1)"),
        (Rule::GloballyNext, "G X p0", "X G p0"),
        (Rule::BinaryNext, "X p0 U X p1", "X(p0 U p1)"),
        (Rule::BinaryNext, "X p0 -> X p1", "X(p0 -> p1)"),
        (Rule::UntilEventual, "p0 U F p1", "F p1"),
        (Rule::UntilAbsorbRight, "p0 U (p0 U p1)", "p0 U p1"),
        (Rule::UntilAbsorbLeft, "(p0 U p1) U p1", "p0 U p1"),
        (Rule::UntilImplied, "(p0 & p1) U p0", "p0"),
        (Rule::UntilComplement, "!p0 U p0", "F p0"),
        (Rule::ReleaseUniversal, "p0 R G p1", "G p1"),
        (Rule::ReleaseAbsorbRight, "p0 R (p0 R p1)", "p0 R p1"),
        (Rule::ReleaseAbsorbLeft, "(p0 R p1) R p1", "p0 R p1"),
        (Rule::ReleaseImplied, "p0 R (p0 & p1)", "p0 & p1"),
        (Rule::ReleaseComplement, "!p0 R p0", "G p0"),
        (Rule::WeakUntilAbsorbRight, "p0 W (p0 W p1)", "p0 W p1"),
        (Rule::WeakUntilAbsorbLeft, "(p0 W p1) W p1", "p0 W p1"),
        (Rule::WeakUntilImplied, "(p0 & p1) W p0", "p0"),
        (Rule::WeakUntilComplement, "!p0 W p0", "true"),
        (Rule::StrongReleaseAbsorbRight, "p0 M (p0 M p1)", "p0 M p1"),
        (Rule::StrongReleaseAbsorbLeft, "(p0 M p1) M p1", "p0 M p1"),
        (Rule::StrongReleaseImplied, "p0 M (p0 & p1)", "p0 & p1"),
        (Rule::StrongReleaseComplement, "!p0 M p0", "false"),
        (Rule::ImpliesValid, "G p0 -> F p0", "true"),
        (Rule::ImpliesComplement, "!p0 -> p0", "p0"),
        (Rule::XorComplement, "p0 xor !p0", "true"),
        (Rule::EquivComplement, "p0 <-> !p0", "false"),
    ];

    #[test]
    fn every_rule_has_an_example_that_fires_it() {
        let mut s = store();
        let mut rng = Rng::new(11);
        let mut covered = FxHashSet::default();
        for &(rule, input, expected) in TABLE {
            let f = parse(&mut s, input).unwrap();
            let want = parse(&mut s, expected).unwrap();
            let mut simplifier = Simplifier::new();
            let got = simplifier.simplify(&mut s, f);
            assert_eq!(s.to_text(got), s.to_text(want), "{input} ({})", rule.text());
            assert!(
                simplifier.fired(rule) > 0,
                "{rule:?} did not fire on {input}"
            );
            let words = lassos(&mut rng, 200);
            assert!(
                !differs(&s, f, got, &words),
                "{input} -> {expected} is wrong"
            );
            covered.insert(rule);
        }
        let missing: Vec<&Rule> = Rule::ALL.iter().filter(|r| !covered.contains(r)).collect();
        assert!(missing.is_empty(), "rules without an example: {missing:?}");
    }

    /// Seeded random formulas: meaning kept on random lassos (at every position),
    /// depth never grows, a second pass changes nothing, the result parses back.
    #[test]
    fn random_formulas_keep_their_meaning() {
        let mut s = store();
        let mut rng = Rng::new(12);
        let mut simplifier = Simplifier::new();
        let (mut formulas, mut pairs, mut smaller) = (0, 0, 0);
        for ops in [OpSet::Full, OpSet::NextFree, OpSet::Propositional] {
            for _ in 0..700 {
                let size = rng.range(1, 35);
                let f = FormulaGen::new(APS, size, ops).generate(&mut s, &mut rng);
                let g = simplifier.simplify(&mut s, f);
                let words = lassos(&mut rng, 30);
                if let Some(w) = words
                    .iter()
                    .find(|w| evaluate_all(&s, f, w) != evaluate_all(&s, g, w))
                {
                    panic!("{} -> {} differs on {w:?}", s.to_text(f), s.to_text(g));
                }
                assert!(
                    s.depth(g) <= s.depth(f),
                    "{} -> {}",
                    s.to_text(f),
                    s.to_text(g)
                );
                let again = s.simplify(g);
                assert_eq!(
                    again,
                    g,
                    "not idempotent: {} -> {} -> {}",
                    s.to_text(f),
                    s.to_text(g),
                    s.to_text(again)
                );
                let text = s.to_text(g);
                assert_eq!(parse(&mut s, &text), Ok(g), "{text}");
                formulas += 1;
                pairs += words.len();
                smaller += usize::from(s.size(g) < s.size(f));
            }
        }
        let silent: Vec<&Rule> = Rule::ALL
            .iter()
            .filter(|&&r| simplifier.fired(r) == 0)
            .collect();
        println!(
            "simplify: {formulas} random formulas, {pairs} lassos, {smaller} made smaller; \
             rules never fired on them: {silent:?}"
        );
        assert!(
            smaller > formulas / 10,
            "only {smaller} of {formulas} simplified"
        );
    }

    /// The same check catches a wrong rule: a simplifier that also rewrites
    /// `F G a` into `G F a` is refuted on some random formula.
    #[test]
    fn a_wrong_rule_is_caught() {
        fn wrong(s: &mut Store, f: F) -> F {
            let mut memo: FxHashMap<F, F> = FxHashMap::default();
            for g in s.subformulas(f) {
                let node = s.node(g).clone();
                let kids: Vec<F> = s.children_of(&node).iter().map(|c| memo[c]).collect();
                let mut h = s.rebuild(&node, &kids);
                if let Node::Finally(a) = s.node(h).clone()
                    && let Node::Globally(b) = s.node(a).clone()
                {
                    let fb = s.finally(b);
                    h = s.globally(fb);
                }
                memo.insert(g, h);
            }
            memo[&f]
        }
        let mut s = store();
        let mut rng = Rng::new(13);
        let (mut changed, mut caught) = (0, 0);
        for _ in 0..2000 {
            let f = FormulaGen::new(APS, 12, OpSet::Full).generate(&mut s, &mut rng);
            let g = wrong(&mut s, f);
            if g == f {
                continue;
            }
            changed += 1;
            let words = lassos(&mut rng, 30);
            caught += usize::from(differs(&s, f, g, &words));
        }
        println!("wrong rule: changed {changed} formulas, caught on {caught}");
        assert!(
            changed > 20 && caught > changed / 4,
            "{caught} of {changed}"
        );
        // And the smallest instance is refuted outright.
        let fg = parse(&mut s, "F G p0").unwrap();
        let gf = parse(&mut s, "G F p0").unwrap();
        assert!(differs(&s, fg, gf, &lassos(&mut rng, 30)));
    }

    #[test]
    fn deep_and_wide_inputs() {
        // Run on a thread with the default 2 MiB test stack, as callers would.
        std::thread::spawn(|| {
            let mut s = store();
            for src in [
                format!("{}p0", "X".repeat(990)),
                format!("{}p0", "!X".repeat(495)),
                format!("{}p0{}", "F(p1 U G(".repeat(300), "))".repeat(300)),
                format!("{}p0{}", "(p1 & X(".repeat(490), "))".repeat(490)),
                vec!["(G p0 | F p1)"; 300].join(" & "),
                (0..20_000)
                    .map(|i| format!("q{i}"))
                    .collect::<Vec<_>>()
                    .join(" | "),
            ] {
                let f = parse(&mut s, &src).unwrap();
                let g = s.simplify(f);
                assert!(s.depth(g) <= s.depth(f));
                assert_eq!(s.simplify(g), g);
            }
        })
        .join()
        .expect("no stack overflow");
    }

    #[test]
    fn implication_oracle_is_sound_on_random_pairs() {
        let mut s = store();
        let mut rng = Rng::new(14);
        let mut simplifier = Simplifier::new();
        let mut shown = 0;
        for _ in 0..4000 {
            let p = FormulaGen::new(2, rng.range(1, 8), OpSet::Full).generate(&mut s, &mut rng);
            let q = FormulaGen::new(2, rng.range(1, 8), OpSet::Full).generate(&mut s, &mut rng);
            let (p, q) = (
                simplifier.simplify(&mut s, p),
                simplifier.simplify(&mut s, q),
            );
            for (x, y, neg) in [(p, q, false), (p, q, true)] {
                let claimed = if neg {
                    is_negation(&s, x, y)
                } else {
                    simplifier.implies(&s, x, y)
                };
                if !claimed || x == y {
                    continue;
                }
                shown += 1;
                for w in lassos(&mut rng, 20) {
                    let (vx, vy) = (evaluate_all(&s, x, &w), evaluate_all(&s, y, &w));
                    for (a, b) in vx.iter().zip(&vy) {
                        let ok = if neg { a != b } else { !a || *b };
                        assert!(ok, "{} {} {}", s.to_text(x), neg, s.to_text(y));
                    }
                }
            }
        }
        println!("oracles: {shown} claims checked");
        assert!(shown > 100);
    }
}
