//! Substitution of formulas for atomic propositions.
//!
//! The lowering uses it to describe a subtree that BehaviorTree.CPP ticks
//! twice in one instant (Nav2's `RecoveryNode` re-ticks its first child after
//! a successful recovery): the second tick reads the state the first one left,
//! so each present-state proposition `m` is replaced by a formula, while the
//! `X m` of a transition (the state at the next instant) is left alone.

use super::{F, Node, Store};
use rustc_hash::FxHashMap;

/// A substitution `p := map[p]`, applied to many formulas with one memo.
pub struct Substitution {
    map: FxHashMap<u32, F>,
    /// Leave `X p` as it is (the next-state reading of a transition).
    keep_next: bool,
    memo: FxHashMap<F, F>,
}

impl Substitution {
    /// Replace proposition `p` (a store index) by `map[p]`; with `keep_next`,
    /// not where `p` is the direct operand of `X`.
    pub fn new(map: FxHashMap<u32, F>, keep_next: bool) -> Self {
        Substitution {
            map,
            keep_next,
            memo: FxHashMap::default(),
        }
    }

    /// Whether it replaces nothing.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// Replace `p` by `g` too. Only for a `p` that no formula substituted
    /// so far contains (their results are kept).
    pub fn insert(&mut self, p: u32, g: F) {
        self.map.insert(p, g);
    }

    /// `f` with the substitution applied. Visits only the subformulas of
    /// `f` not met before (the store may be far larger than `f`).
    pub fn apply(&mut self, store: &mut Store, f: F) -> F {
        if self.map.is_empty() {
            return f;
        }
        let mut stack = vec![(f, false)];
        while let Some((g, expanded)) = stack.pop() {
            if self.memo.contains_key(&g) {
                continue;
            }
            let node = store.node(g).clone();
            if !expanded {
                stack.push((g, true));
                for c in store.children_of(&node) {
                    if !self.memo.contains_key(&c) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let h = match &node {
                Node::Ap(i) => self.map.get(i).copied().unwrap_or(g),
                Node::Next(a) if self.keep_next && matches!(store.node(*a), Node::Ap(_)) => g,
                _ => {
                    let kids: Vec<F> = store
                        .children_of(&node)
                        .into_iter()
                        .map(|c| self.memo[&c])
                        .collect();
                    store.rebuild(&node, &kids)
                }
            };
            self.memo.insert(g, h);
        }
        self.memo[&f]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_present_state_but_not_next_state() {
        let mut s = Store::new();
        let m = s.ap("m");
        let a = s.ap("a");
        let xm = s.next(m);
        let step = s.equiv(xm, m);
        let f = s.and2(step, a);
        let mut map = FxHashMap::default();
        let m_index = s.ap_lookup("m").unwrap();
        let na = s.not(a);
        map.insert(m_index, na);
        let mut sub = Substitution::new(map.clone(), true);
        let g = sub.apply(&mut s, f);
        let want_step = s.equiv(xm, na);
        let want = s.and2(want_step, a);
        assert_eq!(g, want);
        // Without keep_next, X m becomes X !a.
        let mut all = Substitution::new(map, false);
        let h = all.apply(&mut s, f);
        let xna = s.next(na);
        let step = s.equiv(xna, na);
        let want = s.and2(step, a);
        assert_eq!(h, want);
    }
}
