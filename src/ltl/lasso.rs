//! Ultimately periodic words (lassos) and the evaluation of any formula on them.
//!
//! This evaluator is the independent check every witness passes before it is
//! reported: it works on the formula as written (not on NNF or an automaton), by
//! the textbook fixpoint semantics of each operator over the finitely many
//! positions of the lasso.

use super::formula::{F, Node, Store};
use rustc_hash::FxHashMap;

/// A word `prefix · cycleω`: each letter is the set of atomic propositions (store
/// indices) that hold at that step, sorted. `cycle` is never empty.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Lasso {
    pub prefix: Vec<Vec<u32>>,
    pub cycle: Vec<Vec<u32>>,
}

impl Lasso {
    pub fn len(&self) -> usize {
        self.prefix.len() + self.cycle.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The letter at position `i` of the finite unrolled representation.
    pub fn letter(&self, i: usize) -> &[u32] {
        if i < self.prefix.len() {
            &self.prefix[i]
        } else {
            &self.cycle[i - self.prefix.len()]
        }
    }

    /// The same word over the propositions of store `to`, for a lasso over the
    /// propositions of `from` (matched by name; names `to` lacks are dropped).
    pub fn translate(&self, from: &Store, to: &Store) -> Lasso {
        let map = |letter: &Vec<u32>| -> Vec<u32> {
            let mut l: Vec<u32> = letter
                .iter()
                .filter_map(|&p| to.ap_lookup(from.ap_name(p)))
                .collect();
            l.sort_unstable();
            l
        };
        Lasso {
            prefix: self.prefix.iter().map(map).collect(),
            cycle: self.cycle.iter().map(map).collect(),
        }
    }

    /// Whether proposition `ap` holds at position `i`.
    pub fn holds(&self, i: usize, ap: u32) -> bool {
        self.letter(i).binary_search(&ap).is_ok()
    }
}

/// The truth value of `f` at position 0 of `word`. Panics if the cycle is empty.
pub fn evaluate(store: &Store, f: F, word: &Lasso) -> bool {
    evaluate_all(store, f, word)[0]
}

/// The truth value of `f` at every position of `word`'s finite representation.
pub fn evaluate_all(store: &Store, f: F, word: &Lasso) -> Vec<bool> {
    assert!(!word.cycle.is_empty(), "a lasso's cycle is never empty");
    let n = word.len();
    let loop_start = word.prefix.len();
    let succ = |i: usize| if i + 1 < n { i + 1 } else { loop_start };
    let mut values: FxHashMap<F, Vec<bool>> = FxHashMap::default();
    for g in store.subformulas(f) {
        let v: Vec<bool> = match store.node(g) {
            Node::True => vec![true; n],
            Node::False => vec![false; n],
            Node::Ap(p) => (0..n).map(|i| word.holds(i, *p)).collect(),
            Node::Not(a) => values[a].iter().map(|x| !x).collect(),
            Node::Next(a) => (0..n).map(|i| values[a][succ(i)]).collect(),
            Node::And(xs) => (0..n).map(|i| xs.iter().all(|x| values[x][i])).collect(),
            Node::Or(xs) => (0..n).map(|i| xs.iter().any(|x| values[x][i])).collect(),
            Node::Xor(a, b) => (0..n).map(|i| values[a][i] != values[b][i]).collect(),
            Node::Equiv(a, b) => (0..n).map(|i| values[a][i] == values[b][i]).collect(),
            Node::Implies(a, b) => (0..n).map(|i| !values[a][i] || values[b][i]).collect(),
            Node::Finally(a) => {
                let t = vec![true; n];
                fixpoint(n, &succ, &t, &values[a], false)
            }
            Node::Globally(a) => {
                let f = vec![false; n];
                release_fixpoint(n, &succ, &f, &values[a], true)
            }
            Node::Until(a, b) => fixpoint(n, &succ, &values[a], &values[b], false),
            Node::WeakUntil(a, b) => fixpoint(n, &succ, &values[a], &values[b], true),
            Node::Release(a, b) => release_fixpoint(n, &succ, &values[a], &values[b], true),
            Node::StrongRelease(a, b) => release_fixpoint(n, &succ, &values[a], &values[b], false),
        };
        values.insert(g, v);
    }
    values.remove(&f).expect("evaluated")
}

/// `v = b | (a & X v)`: the least fixpoint is `a U b`, the greatest `a W b`.
fn fixpoint(
    n: usize,
    succ: &dyn Fn(usize) -> usize,
    a: &[bool],
    b: &[bool],
    greatest: bool,
) -> Vec<bool> {
    let mut v = vec![greatest; n];
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            let x = b[i] || (a[i] && v[succ(i)]);
            if x != v[i] {
                v[i] = x;
                changed = true;
            }
        }
        if !changed {
            return v;
        }
    }
}

/// `v = b & (a | X v)`: the greatest fixpoint is `a R b`, the least `a M b`.
fn release_fixpoint(
    n: usize,
    succ: &dyn Fn(usize) -> usize,
    a: &[bool],
    b: &[bool],
    greatest: bool,
) -> Vec<bool> {
    let mut v = vec![greatest; n];
    loop {
        let mut changed = false;
        for i in (0..n).rev() {
            let x = b[i] && (a[i] || v[succ(i)]);
            if x != v[i] {
                v[i] = x;
                changed = true;
            }
        }
        if !changed {
            return v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    fn word(s: &mut Store, prefix: &[&[&str]], cycle: &[&[&str]]) -> Lasso {
        let mut conv = |steps: &[&[&str]]| -> Vec<Vec<u32>> {
            steps
                .iter()
                .map(|step| {
                    let mut v: Vec<u32> = step
                        .iter()
                        .map(|n| {
                            let f = s.ap(n);
                            match s.node(f) {
                                Node::Ap(i) => *i,
                                _ => unreachable!(),
                            }
                        })
                        .collect();
                    v.sort();
                    v
                })
                .collect()
        };
        Lasso {
            prefix: conv(prefix),
            cycle: conv(cycle),
        }
    }

    #[test]
    fn operators_on_a_lasso() {
        let mut s = Store::new();
        // a, then (b, {}) forever
        let w = word(&mut s, &[&["a"]], &[&["b"], &[]]);
        let cases = [
            ("a", true),
            ("b", false),
            ("X b", true),
            ("a U b", true),
            ("G F b", true),
            ("F G b", false),
            ("G(b -> X !b)", true),
            ("!b U b", true),
            ("a R b", false),
            ("false R !a", false),
            ("b R (a | b | X b)", true),
            ("a W false", false),
            ("(a | b) W (!a & !b)", true),
            ("b M true", true),
            ("a M (a | b)", true),
            ("X(b M !a)", true),
            ("F(a & b)", false),
            ("a xor b", true),
            ("a <-> X b", true),
        ];
        for (src, want) in cases {
            let f = parse(&mut s, src).unwrap();
            assert_eq!(evaluate(&s, f, &w), want, "{src}");
        }
    }
}
