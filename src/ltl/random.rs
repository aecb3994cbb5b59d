//! Deterministic random formulas and lassos, for tests and benchmarks.
//!
//! Everything here is driven by [`Rng`], a small seeded generator (splitmix64), so a
//! failing case is reproduced from its seed alone, on any machine, with no
//! dependency.

use super::formula::{F, Node, Store};
use super::lasso::Lasso;

/// A seeded pseudo-random generator (splitmix64). Not for cryptography.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
}

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng { state: seed }
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n`. Panics if `n == 0`.
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "Rng::below(0)");
        let n = n as u64;
        // Multiply-shift with rejection of the short zone: exactly uniform.
        let zone = n.wrapping_neg() % n;
        loop {
            let product = u128::from(self.next_u64()) * u128::from(n);
            if (product as u64) >= zone {
                return (product >> 64) as usize;
            }
        }
    }

    /// Uniform in `lo..=hi`. Panics if `lo > hi`.
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        assert!(lo <= hi, "Rng::range({lo}, {hi})");
        lo + self.below(hi - lo + 1)
    }

    /// True with probability `1 / n`.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }

    pub fn bool(&mut self) -> bool {
        self.next_u64() >> 63 == 1
    }

    /// A uniformly chosen element. Panics on an empty slice.
    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

/// Which operators a [`FormulaGen`] may use.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum OpSet {
    /// Every operator of the store: `! X F G & | xor -> <-> U R W M`.
    Full,
    /// Everything but `X` (stutter-invariant formulas, e.g. for SPIN).
    NextFree,
    /// Only `! & | xor -> <->`.
    Propositional,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Op {
    Not,
    Next,
    Finally,
    Globally,
    And,
    Or,
    Xor,
    Implies,
    Equiv,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
}

impl Op {
    fn is_unary(self) -> bool {
        matches!(self, Op::Not | Op::Next | Op::Finally | Op::Globally)
    }
}

const FULL: &[Op] = &[
    Op::Not,
    Op::Next,
    Op::Finally,
    Op::Globally,
    Op::And,
    Op::Or,
    Op::Xor,
    Op::Implies,
    Op::Equiv,
    Op::Until,
    Op::Release,
    Op::WeakUntil,
    Op::StrongRelease,
];

const NEXT_FREE: &[Op] = &[
    Op::Not,
    Op::Finally,
    Op::Globally,
    Op::And,
    Op::Or,
    Op::Xor,
    Op::Implies,
    Op::Equiv,
    Op::Until,
    Op::Release,
    Op::WeakUntil,
    Op::StrongRelease,
];

const PROPOSITIONAL: &[Op] = &[Op::Not, Op::And, Op::Or, Op::Xor, Op::Implies, Op::Equiv];

impl OpSet {
    fn ops(self) -> &'static [Op] {
        match self {
            OpSet::Full => FULL,
            OpSet::NextFree => NEXT_FREE,
            OpSet::Propositional => PROPOSITIONAL,
        }
    }

    /// Whether formula `f` of `store` uses only operators of this set.
    pub fn allows(self, store: &Store, f: F) -> bool {
        store
            .subformulas(f)
            .into_iter()
            .all(|g| match store.node(g) {
                Node::True | Node::False | Node::Ap(_) => true,
                Node::Not(_) | Node::And(_) | Node::Or(_) => true,
                Node::Xor(..) | Node::Implies(..) | Node::Equiv(..) => true,
                Node::Next(_) => self == OpSet::Full,
                _ => self != OpSet::Propositional,
            })
    }
}

/// Random formulas over the propositions `p0 .. p{aps-1}`.
///
/// A formula is drawn as a syntax tree of exactly `size` nodes (operators chosen
/// uniformly from `ops`, unary and binary alike, leaves mostly propositions, with
/// `true`/`false` one time in ten), then built through the store's normalising
/// constructors, which may shrink it: `store.size(f) <= size` always.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FormulaGen {
    pub aps: usize,
    pub size: usize,
    pub ops: OpSet,
}

impl FormulaGen {
    pub fn new(aps: usize, size: usize, ops: OpSet) -> Self {
        FormulaGen { aps, size, ops }
    }

    /// Intern `p0 .. p{aps-1}` in this order and return their proposition indices
    /// (`0..aps` in a fresh store), for [`random_lasso_over`].
    pub fn propositions(&self, store: &mut Store) -> Vec<u32> {
        (0..self.aps)
            .map(|i| {
                let p = store.ap(&format!("p{i}"));
                match store.node(p) {
                    Node::Ap(index) => *index,
                    _ => unreachable!("an atomic proposition"),
                }
            })
            .collect()
    }

    /// One formula. Panics if `aps == 0` or `size == 0`.
    pub fn generate(&self, store: &mut Store, rng: &mut Rng) -> F {
        assert!(self.aps > 0, "FormulaGen needs at least one proposition");
        assert!(self.size > 0, "FormulaGen needs a positive size");
        let props: Vec<F> = (0..self.aps).map(|i| store.ap(&format!("p{i}"))).collect();
        let unary: Vec<Op> = self
            .ops
            .ops()
            .iter()
            .copied()
            .filter(|o| o.is_unary())
            .collect();
        let binary: Vec<Op> = self
            .ops
            .ops()
            .iter()
            .copied()
            .filter(|o| !o.is_unary())
            .collect();
        // Draw the tree top-down as a list of (operator or leaf) in pre-order, then
        // build it bottom-up: no recursion, so any size is fine.
        enum Item {
            Leaf(F),
            Op(Op),
        }
        let mut items = Vec::with_capacity(self.size);
        let mut pending = vec![self.size];
        while let Some(n) = pending.pop() {
            if n == 1 {
                let leaf = if rng.one_in(10) {
                    store.constant(rng.bool())
                } else {
                    *rng.pick(&props)
                };
                items.push(Item::Leaf(leaf));
                continue;
            }
            // Sizes 2 need a unary operator; larger ones take any operator.
            let op = if n == 2 {
                *rng.pick(&unary)
            } else {
                let k = rng.below(unary.len() + binary.len());
                if k < unary.len() {
                    unary[k]
                } else {
                    binary[k - unary.len()]
                }
            };
            items.push(Item::Op(op));
            if op.is_unary() {
                pending.push(n - 1);
            } else {
                let left = rng.range(1, n - 2);
                // Pushed right first so the left child is drawn (and built) first.
                pending.push(n - 1 - left);
                pending.push(left);
            }
        }
        let mut stack: Vec<F> = Vec::new();
        for item in items.into_iter().rev() {
            let f = match item {
                Item::Leaf(f) => f,
                Item::Op(op) if op.is_unary() => {
                    let a = stack.pop().expect("operand");
                    match op {
                        Op::Not => store.not(a),
                        Op::Next => store.next(a),
                        Op::Finally => store.finally(a),
                        _ => store.globally(a),
                    }
                }
                Item::Op(op) => {
                    let a = stack.pop().expect("left operand");
                    let b = stack.pop().expect("right operand");
                    match op {
                        Op::And => store.and2(a, b),
                        Op::Or => store.or2(a, b),
                        Op::Xor => store.xor(a, b),
                        Op::Implies => store.implies(a, b),
                        Op::Equiv => store.equiv(a, b),
                        Op::Until => store.until(a, b),
                        Op::Release => store.release(a, b),
                        Op::WeakUntil => store.weak_until(a, b),
                        _ => store.strong_release(a, b),
                    }
                }
            };
            stack.push(f);
        }
        debug_assert_eq!(stack.len(), 1);
        stack.pop().expect("a formula")
    }
}

/// A random lasso over propositions `0..aps` (store indices): a prefix of
/// `0..=max_prefix` letters and a cycle of `1..=max(max_cycle, 1)` letters, each
/// letter a uniformly random subset. In a store where `p0 .. p{aps-1}` were the
/// first propositions interned (as [`FormulaGen`] does in a fresh store), index `i`
/// is `p{i}`; otherwise use [`random_lasso_over`].
pub fn random_lasso(rng: &mut Rng, aps: usize, max_prefix: usize, max_cycle: usize) -> Lasso {
    let props: Vec<u32> = (0..aps as u32).collect();
    random_lasso_over(rng, &props, max_prefix, max_cycle)
}

/// A random lasso whose letters are subsets of `props` (store indices).
pub fn random_lasso_over(
    rng: &mut Rng,
    props: &[u32],
    max_prefix: usize,
    max_cycle: usize,
) -> Lasso {
    let letter = |rng: &mut Rng| -> Vec<u32> {
        let mut l: Vec<u32> = props.iter().copied().filter(|_| rng.bool()).collect();
        l.sort_unstable();
        l.dedup();
        l
    };
    let prefix_len = rng.range(0, max_prefix);
    let cycle_len = rng.range(1, max_cycle.max(1));
    let prefix = (0..prefix_len).map(|_| letter(rng)).collect();
    let cycle = (0..cycle_len).map(|_| letter(rng)).collect();
    Lasso { prefix, cycle }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rng_is_deterministic_and_spread() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let xs: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        assert_eq!(xs, ys);
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
        let mut counts = [0usize; 7];
        let mut r = Rng::new(7);
        for _ in 0..70_000 {
            counts[r.below(7)] += 1;
        }
        for c in counts {
            assert!((9_000..11_000).contains(&c), "{counts:?}");
        }
        for _ in 0..1000 {
            let x = r.range(3, 5);
            assert!((3..=5).contains(&x));
        }
    }

    #[test]
    fn formulas_respect_size_and_operator_set() {
        let mut rng = Rng::new(1);
        for ops in [OpSet::Full, OpSet::NextFree, OpSet::Propositional] {
            let mut s = Store::new();
            let mut max_seen = 0;
            for size in 1..40 {
                let generator = FormulaGen::new(3, size, ops);
                for _ in 0..20 {
                    let f = generator.generate(&mut s, &mut rng);
                    assert!(s.size(f) as usize <= size, "{}", s.to_text(f));
                    assert!(ops.allows(&s, f), "{ops:?}: {}", s.to_text(f));
                    assert!(s.aps_of(f).iter().all(|&p| p < 3));
                    max_seen = max_seen.max(s.size(f));
                }
            }
            // Normalisation shrinks some formulas, but not all of them.
            assert!(max_seen >= 35, "{ops:?}: largest formula {max_seen}");
            if ops == OpSet::Propositional {
                continue;
            }
            // Every operator of the set shows up.
            let mut seen = std::collections::HashSet::new();
            for i in 0..s.len() {
                seen.insert(std::mem::discriminant(s.node(F(i as u32))));
            }
            let expected = if ops == OpSet::Full { 16 } else { 15 };
            assert_eq!(seen.len(), expected, "{ops:?}");
        }
    }

    #[test]
    fn same_seed_same_formulas() {
        let generator = FormulaGen::new(4, 25, OpSet::Full);
        let texts = |seed| {
            let mut s = Store::new();
            let mut rng = Rng::new(seed);
            (0..50)
                .map(|_| {
                    let f = generator.generate(&mut s, &mut rng);
                    s.to_text(f)
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(texts(9), texts(9));
        assert_ne!(texts(9), texts(10));
    }

    #[test]
    fn large_sizes_do_not_recurse() {
        let mut s = Store::new();
        let mut rng = Rng::new(3);
        let f = FormulaGen::new(2, 200_000, OpSet::Full).generate(&mut s, &mut rng);
        assert!(s.size(f) > 1);
    }

    #[test]
    fn lassos_are_well_formed() {
        let mut rng = Rng::new(5);
        let mut s = Store::new();
        let generator = FormulaGen::new(3, 1, OpSet::Full);
        assert_eq!(generator.propositions(&mut s), vec![0, 1, 2]);
        let mut lengths = std::collections::HashSet::new();
        for _ in 0..500 {
            let w = random_lasso(&mut rng, 3, 4, 3);
            assert!(!w.cycle.is_empty() && w.cycle.len() <= 3);
            assert!(w.prefix.len() <= 4);
            for i in 0..w.len() {
                let l = w.letter(i);
                assert!(l.windows(2).all(|p| p[0] < p[1]) && l.iter().all(|&p| p < 3));
            }
            lengths.insert((w.prefix.len(), w.cycle.len()));
        }
        assert_eq!(lengths.len(), 5 * 3, "every prefix/cycle length occurs");
        let w = random_lasso(&mut rng, 2, 0, 0);
        assert!(w.prefix.is_empty() && w.cycle.len() == 1);
        let w = random_lasso_over(&mut rng, &[7, 9], 2, 2);
        assert!((0..w.len()).all(|i| w.letter(i).iter().all(|p| [7, 9].contains(p))));
    }
}
