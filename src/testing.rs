//! Seeded random generators shared by the unit and property tests: formulas,
//! behaviors with disjoint success and failure, and lassos. Test-only.

use crate::behavior::Behavior;
use crate::ltl::lasso::evaluate_all;
use crate::ltl::{F, Lasso, Node, Store, evaluate};

/// SplitMix64: small, seedable, good enough to sample test inputs.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x9e37_79b9_7f4a_7c15)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `num / den`.
    pub fn chance(&mut self, num: usize, den: usize) -> bool {
        self.below(den) < num
    }
}

/// The store index of proposition `name`.
pub fn ap_index(store: &mut Store, name: &str) -> u32 {
    let f = store.ap(name);
    match store.node(f) {
        Node::Ap(i) => *i,
        _ => unreachable!("ap() makes an atomic proposition"),
    }
}

/// A random propositional formula over `aps` with at most `size` operators.
pub fn propositional(rng: &mut Rng, store: &mut Store, aps: &[F], size: usize) -> F {
    if size == 0 || rng.chance(1, 3) {
        return match rng.below(12) {
            0 => store.tt(),
            1 => store.ff(),
            _ => aps[rng.below(aps.len())],
        };
    }
    match rng.below(3) {
        0 => {
            let a = propositional(rng, store, aps, size - 1);
            store.not(a)
        }
        1 => {
            let a = propositional(rng, store, aps, size / 2);
            let b = propositional(rng, store, aps, size / 2);
            store.and([a, b])
        }
        _ => {
            let a = propositional(rng, store, aps, size / 2);
            let b = propositional(rng, store, aps, size / 2);
            store.or([a, b])
        }
    }
}

/// A random LTL formula over `aps` with at most `size` operators.
pub fn temporal(rng: &mut Rng, store: &mut Store, aps: &[F], size: usize) -> F {
    if size == 0 || rng.chance(1, 4) {
        return match rng.below(10) {
            0 => store.tt(),
            _ => {
                let p = aps[rng.below(aps.len())];
                if rng.chance(1, 3) { store.not(p) } else { p }
            }
        };
    }
    let sub = size - 1;
    match rng.below(9) {
        0 => {
            let a = temporal(rng, store, aps, sub);
            store.not(a)
        }
        1 => {
            let a = temporal(rng, store, aps, sub);
            store.next(a)
        }
        2 => {
            let a = temporal(rng, store, aps, sub);
            store.finally(a)
        }
        3 => {
            let a = temporal(rng, store, aps, sub);
            store.globally(a)
        }
        4 => {
            let a = temporal(rng, store, aps, sub / 2);
            let b = temporal(rng, store, aps, sub / 2);
            store.and([a, b])
        }
        5 => {
            let a = temporal(rng, store, aps, sub / 2);
            let b = temporal(rng, store, aps, sub / 2);
            store.or([a, b])
        }
        6 => {
            let a = temporal(rng, store, aps, sub / 2);
            let b = temporal(rng, store, aps, sub / 2);
            store.until(a, b)
        }
        7 => {
            let a = temporal(rng, store, aps, sub / 2);
            let b = temporal(rng, store, aps, sub / 2);
            store.release(a, b)
        }
        _ => {
            let a = temporal(rng, store, aps, sub / 2);
            let b = temporal(rng, store, aps, sub / 2);
            store.implies(a, b)
        }
    }
}

/// A random behavior: propositional success, failure made disjoint from it
/// (`f' & !s`), and a random guarantee.
pub fn behavior(rng: &mut Rng, store: &mut Store, aps: &[F], guarantee_size: usize) -> Behavior {
    let s = propositional(rng, store, aps, 3);
    let f0 = propositional(rng, store, aps, 3);
    let ns = store.not(s);
    let f = store.and([f0, ns]);
    let g = temporal(rng, store, aps, guarantee_size);
    Behavior::new(s, f, g)
}

/// A random lasso over the propositions `aps` (store indices): a prefix of
/// `0..=max_prefix` letters and a cycle of `1..=max_cycle`, each proposition true
/// with probability 1/2.
pub fn lasso(rng: &mut Rng, aps: &[u32], max_prefix: usize, max_cycle: usize) -> Lasso {
    let letter = |rng: &mut Rng| {
        let mut l: Vec<u32> = aps.iter().copied().filter(|_| rng.chance(1, 2)).collect();
        l.sort_unstable();
        l
    };
    let np = rng.below(max_prefix + 1);
    let nc = 1 + rng.below(max_cycle);
    Lasso {
        prefix: (0..np).map(|_| letter(rng)).collect(),
        cycle: (0..nc).map(|_| letter(rng)).collect(),
    }
}

/// `a` and `b` take the same value at every position of `word`.
pub fn agree_on(store: &Store, a: F, b: F, word: &Lasso) -> bool {
    evaluate_all(store, a, word) == evaluate_all(store, b, word)
}

/// Propositional equivalence of `a` and `b` by truth table over every
/// proposition occurring in either (at most 16 of them).
pub fn propositionally_equivalent(store: &Store, a: F, b: F) -> bool {
    let mut aps = store.aps_of(a);
    aps.extend(store.aps_of(b));
    aps.sort_unstable();
    aps.dedup();
    assert!(aps.len() <= 16, "too many propositions for a truth table");
    (0u32..1 << aps.len()).all(|bits| {
        let letter: Vec<u32> = aps
            .iter()
            .enumerate()
            .filter(|(i, _)| bits & (1 << i) != 0)
            .map(|(_, &p)| p)
            .collect();
        let word = Lasso {
            prefix: vec![],
            cycle: vec![letter],
        };
        evaluate(store, a, &word) == evaluate(store, b, &word)
    })
}
