//! Negation normal form: negations only on atomic propositions; `->`, `<->` and
//! `xor` expanded. Hash-consing keeps the expansion of `<->` linear as a DAG.

use super::formula::{F, Node, Store};
use rustc_hash::FxHashMap;

/// Memo for NNF over one store: `(formula, negated) -> result`.
#[derive(Default)]
pub struct Nnf {
    memo: FxHashMap<(F, bool), F>,
}

impl Nnf {
    pub fn new() -> Self {
        Self::default()
    }

    /// NNF of `f` (or of `!f` when `negated`).
    pub fn apply(&mut self, s: &mut Store, f: F, negated: bool) -> F {
        if let Some(&g) = self.memo.get(&(f, negated)) {
            return g;
        }
        let node = s.node(f).clone();
        let g = match (node, negated) {
            (Node::True, n) | (Node::False, n) => {
                let value = matches!(s.node(f), Node::True) != n;
                s.constant(value)
            }
            (Node::Ap(_), false) => f,
            (Node::Ap(_), true) => s.not(f),
            (Node::Not(a), n) => self.apply(s, a, !n),
            (Node::Next(a), n) => {
                let a = self.apply(s, a, n);
                s.next(a)
            }
            (Node::Finally(a), n) => {
                let a = self.apply(s, a, n);
                if n { s.globally(a) } else { s.finally(a) }
            }
            (Node::Globally(a), n) => {
                let a = self.apply(s, a, n);
                if n { s.finally(a) } else { s.globally(a) }
            }
            (Node::And(xs), n) => {
                let ys: Vec<F> = xs.iter().map(|&x| self.apply(s, x, n)).collect();
                if n { s.or(ys) } else { s.and(ys) }
            }
            (Node::Or(xs), n) => {
                let ys: Vec<F> = xs.iter().map(|&x| self.apply(s, x, n)).collect();
                if n { s.and(ys) } else { s.or(ys) }
            }
            (Node::Implies(a, b), false) => {
                let na = self.apply(s, a, true);
                let b = self.apply(s, b, false);
                s.or2(na, b)
            }
            (Node::Implies(a, b), true) => {
                let a = self.apply(s, a, false);
                let nb = self.apply(s, b, true);
                s.and2(a, nb)
            }
            (Node::Equiv(a, b), n) | (Node::Xor(a, b), n)
                if matches!(s.node(f), Node::Equiv(..)) != n =>
            {
                // a <-> b, or !(a xor b): both true or both false.
                let (pa, pb) = (self.apply(s, a, false), self.apply(s, b, false));
                let (na, nb) = (self.apply(s, a, true), self.apply(s, b, true));
                let both = s.and2(pa, pb);
                let neither = s.and2(na, nb);
                s.or2(both, neither)
            }
            (Node::Equiv(a, b), _) | (Node::Xor(a, b), _) => {
                // a xor b, or !(a <-> b): exactly one holds.
                let (pa, pb) = (self.apply(s, a, false), self.apply(s, b, false));
                let (na, nb) = (self.apply(s, a, true), self.apply(s, b, true));
                let left = s.and2(pa, nb);
                let right = s.and2(na, pb);
                s.or2(left, right)
            }
            (Node::Until(a, b), n) => {
                let (a, b) = (self.apply(s, a, n), self.apply(s, b, n));
                if n { s.release(a, b) } else { s.until(a, b) }
            }
            (Node::Release(a, b), n) => {
                let (a, b) = (self.apply(s, a, n), self.apply(s, b, n));
                if n { s.until(a, b) } else { s.release(a, b) }
            }
            (Node::WeakUntil(a, b), n) => {
                let (a, b) = (self.apply(s, a, n), self.apply(s, b, n));
                if n {
                    s.strong_release(a, b)
                } else {
                    s.weak_until(a, b)
                }
            }
            (Node::StrongRelease(a, b), n) => {
                let (a, b) = (self.apply(s, a, n), self.apply(s, b, n));
                if n {
                    s.weak_until(a, b)
                } else {
                    s.strong_release(a, b)
                }
            }
        };
        self.memo.insert((f, negated), g);
        g
    }
}

impl Store {
    /// Negation normal form of `f`.
    pub fn nnf(&mut self, f: F) -> F {
        Nnf::new().apply(self, f, false)
    }

    /// Whether `f` is in negation normal form (as [`Store::nnf`] produces it).
    pub fn is_nnf(&self, f: F) -> bool {
        self.subformulas(f).into_iter().all(|g| match self.node(g) {
            Node::Not(a) => matches!(self.node(*a), Node::Ap(_)),
            Node::Implies(..) | Node::Equiv(..) | Node::Xor(..) => false,
            _ => true,
        })
    }
}
