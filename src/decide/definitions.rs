//! Defined propositions, eliminated before deciding.
//!
//! A composed tree's formula defines many propositions by a top-level
//! conjunct `G (p <-> g)`, `g` propositional and free of `p`: a child's tick
//! (`G(c@tick <-> P@tick & pre)`), whether it is halted, a status atom's
//! status. Each is a BDD variable the engines carry for nothing: replacing
//! `p` by `g` everywhere (under `X` too: the definition holds at every
//! position) and dropping the conjunct gives a formula satisfiable exactly
//! when the original is, over fewer propositions. A witness of the reduced
//! formula becomes one of the original by giving each `p` the value of `g`
//! at each letter (in definition order, so that `g` may read earlier ones).

use crate::ltl::lasso::evaluate_all;
use crate::ltl::substitute::Substitution;
use crate::ltl::{F, Lasso, Node, Store};
use rustc_hash::{FxHashMap, FxHashSet};

/// What was eliminated: `(p, g)` in the order the values must be computed.
pub struct Definitions {
    pub defined: Vec<(u32, F)>,
}

/// `f` without its top-level definitions, and those definitions.
pub fn eliminate(store: &mut Store, f: F) -> (F, Definitions) {
    let conjuncts: Vec<F> = match store.node(f) {
        Node::And(v) => v.to_vec(),
        _ => vec![f],
    };
    // Candidates: G(p <-> g), g propositional without p.
    let mut candidates: Vec<(usize, u32, F)> = Vec::new();
    let mut claimed: FxHashSet<u32> = FxHashSet::default();
    for (i, &c) in conjuncts.iter().enumerate() {
        let Node::Globally(body) = *store.node(c) else {
            continue;
        };
        let Node::Equiv(a, b) = *store.node(body) else {
            continue;
        };
        let def = match (store.node(a), store.node(b)) {
            (Node::Ap(p), _) if store.is_propositional(b) => Some((*p, b)),
            (_, Node::Ap(p)) if store.is_propositional(a) => Some((*p, a)),
            _ => None,
        };
        let Some((p, g)) = def else { continue };
        if store.aps_of(g).contains(&p) || !claimed.insert(p) {
            continue;
        }
        candidates.push((i, p, g));
    }
    // Order them so that each body reads only earlier definitions; the ones
    // on a cycle stay conjuncts.
    let index: FxHashMap<u32, usize> = candidates
        .iter()
        .enumerate()
        .map(|(k, &(_, p, _))| (p, k))
        .collect();
    let deps: Vec<Vec<usize>> = candidates
        .iter()
        .map(|&(_, _, g)| {
            store
                .aps_of(g)
                .into_iter()
                .filter_map(|q| index.get(&q).copied())
                .collect()
        })
        .collect();
    // 0 = unvisited, 1 = on the stack, 2 = done, 3 = on a cycle.
    let mut mark = vec![0u8; candidates.len()];
    let mut order: Vec<usize> = Vec::new();
    for start in 0..candidates.len() {
        if mark[start] != 0 {
            continue;
        }
        // Iterative depth-first search (definitions chain deep in tall trees).
        let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
        mark[start] = 1;
        while let Some(&mut (k, ref mut next)) = stack.last_mut() {
            if *next < deps[k].len() {
                let d = deps[k][*next];
                *next += 1;
                match mark[d] {
                    0 => {
                        mark[d] = 1;
                        stack.push((d, 0));
                    }
                    1 | 3 => {
                        // A cycle (or reading one): not eliminated.
                        mark[k] = 3;
                    }
                    _ => {}
                }
            } else {
                stack.pop();
                if mark[k] == 1 {
                    mark[k] = 2;
                    order.push(k);
                }
                if mark[k] == 3
                    && let Some(&(parent, _)) = stack.last()
                {
                    mark[parent] = 3;
                }
            }
        }
    }
    // Resolve bodies in order: each reads only resolved definitions.
    // (One substitution throughout: a body reads only definitions ordered
    // before it, so what it memoized stays right as definitions are added.)
    let mut sub = Substitution::new(FxHashMap::default(), false);
    let mut defined = Vec::with_capacity(order.len());
    let mut dropped: FxHashSet<usize> = FxHashSet::default();
    for k in order {
        let (i, p, g) = candidates[k];
        let body = sub.apply(store, g);
        sub.insert(p, body);
        defined.push((p, g));
        dropped.insert(i);
    }
    if defined.is_empty() {
        return (f, Definitions { defined });
    }
    let kept: Vec<F> = conjuncts
        .iter()
        .enumerate()
        .filter(|(i, _)| !dropped.contains(i))
        .map(|(_, &c)| sub.apply(store, c))
        .collect();
    (store.and(kept), Definitions { defined })
}

impl Definitions {
    /// `lasso` (a word of the reduced formula) with every defined
    /// proposition set as its definition says, at every letter.
    pub fn extend(&self, store: &Store, lasso: Lasso) -> Lasso {
        let mut lasso = lasso;
        let np = lasso.prefix.len();
        for &(p, g) in &self.defined {
            // (In order: `g` may read earlier definitions, already set.)
            let values = evaluate_all(store, g, &lasso);
            for (i, on) in values.into_iter().enumerate() {
                let letter = if i < np {
                    &mut lasso.prefix[i]
                } else {
                    &mut lasso.cycle[i - np]
                };
                letter.retain(|&q| q != p);
                if on {
                    letter.push(p);
                    letter.sort_unstable();
                }
            }
        }
        lasso
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decide::limits::Budget;
    use crate::decide::{Engine, Explicit, Limits, Stats, Verdict, satisfiable};
    use crate::ltl::lasso::evaluate;
    use crate::ltl::random::{FormulaGen, OpSet, Rng};

    /// Random formulas over `p0..p2` and two defined propositions `d0`
    /// (over the `p`s) and `d1` (over the `p`s and `d0`), used inside the
    /// temporal part: deciding after elimination agrees with the explicit
    /// engine on the whole formula, and every witness (extended) satisfies
    /// the whole formula.
    #[test]
    fn elimination_keeps_satisfiability_and_witnesses() {
        let mut rng = Rng::new(41);
        let temporal = FormulaGen::new(5, 9, OpSet::Full);
        let boolean = FormulaGen::new(3, 4, OpSet::Propositional);
        let (mut sat, mut eliminated) = (0, 0);
        for _ in 0..400 {
            let mut s = Store::new();
            // p3 and p4 of `temporal` play d0 and d1.
            let body = temporal.generate(&mut s, &mut rng);
            let g0 = boolean.generate(&mut s, &mut rng);
            let g1 = {
                let g = boolean.generate(&mut s, &mut rng);
                let d0 = s.ap("p3");
                if rng.bool() { s.xor(g, d0) } else { g }
            };
            let d0 = s.ap("p3");
            let d1 = s.ap("p4");
            let e0 = s.equiv(d0, g0);
            let def0 = s.globally(e0);
            let e1 = s.equiv(g1, d1);
            let def1 = s.globally(e1);
            let f = s.and([body, def1, def0]);
            let (reduced, defs) = eliminate(&mut s, f);
            eliminated += defs.defined.len();
            assert!(
                !s.aps_of(reduced)
                    .iter()
                    .any(|&p| { defs.defined.iter().any(|&(q, _)| q == p) })
            );
            let outcome = satisfiable(&mut s, f, &Limits::default()).unwrap();
            let nnf = s.nnf(f);
            let budget = Budget::start(&Limits::default());
            let direct = Explicit
                .run(&mut s, nnf, &budget, &mut Stats::default())
                .unwrap();
            match outcome.verdict {
                Verdict::Sat(lasso) => {
                    sat += 1;
                    assert!(direct.is_some(), "{}", s.to_text(f));
                    // (`satisfiable` checks its witness against `f` too.)
                    assert!(evaluate(&s, f, &lasso));
                }
                Verdict::Unsat => assert!(direct.is_none(), "{}", s.to_text(f)),
            }
        }
        assert!(sat > 50 && sat < 390, "{sat} satisfiable");
        assert!(eliminated > 700, "{eliminated} definitions eliminated");
    }

    /// A definition on a cycle (`a <-> !b`, `b <-> a`) is not eliminated
    /// through itself: the formula stays unsatisfiable.
    #[test]
    fn cyclic_definitions_stay() {
        let mut s = Store::new();
        let a = s.ap("a");
        let b = s.ap("b");
        let nb = s.not(b);
        let e1 = s.equiv(a, nb);
        let e2 = s.equiv(b, a);
        let g1 = s.globally(e1);
        let g2 = s.globally(e2);
        let f = s.and2(g1, g2);
        let outcome = satisfiable(&mut s, f, &Limits::default()).unwrap();
        assert_eq!(outcome.verdict, Verdict::Unsat);
    }
}
