//! Formulas about instants, read on a word of passes.
//!
//! Under BehaviorTree.CPP's `tickOnce()` one instant may hold several passes
//! of the root over the same letter (the wake-up re-ticks, SEMANTICS.md,
//! "Time"). A model whose steps are passes marks the last pass of each
//! instant with a proposition `end`; a spec, an environment or a leaf's
//! guarantee speaks of instants. [`Relativizer::at_end`] turns a formula `φ`
//! about instants into one about passes that holds at the last pass of
//! instant `k` exactly when `φ` holds at instant `k` of the word of instants
//! (the word read at the `end` passes only), on every word with infinitely
//! many `end` passes; [`Relativizer::within`] does the same from any pass of
//! the instant. This is the stutter-relativization of LTL to the positions
//! where `end` holds:
//!
//! - propositions and the Boolean operators stay as they are (read at the
//!   `end` pass);
//! - `X ψ` becomes `X (!end U (end & ψ'))`: the next instant's last pass;
//! - `F ψ` becomes `F (end & ψ')`, `G ψ` becomes `G (end -> ψ')`;
//! - `ψ U χ` becomes `(end -> ψ') U (end & χ')`, and the other binary
//!   temporal operators likewise (`R`, `W`, `M` are duals and weakenings).
//!
//! It is the groundwork of the exact wake-up under `tick = "once"`, which is
//! not built yet: the lowering does not call it (ARCHITECTURE.md, "Exact
//! state", "Not done yet").

use super::{F, Node, Store};
use rustc_hash::FxHashMap;

/// Relativization to the passes where `end` holds, with one memo for many
/// formulas.
pub struct Relativizer {
    end: F,
    /// `f` ↦ the formula that holds at an `end` pass iff `f` holds there in
    /// the word of instants.
    memo: FxHashMap<F, F>,
}

impl Relativizer {
    /// Relativize to the passes where the formula `end` holds.
    pub fn new(end: F) -> Self {
        Relativizer {
            end,
            memo: FxHashMap::default(),
        }
    }

    /// `f` read from any pass of an instant: `!end U (end & f')`, with `f'`
    /// [`Relativizer::at_end`] (the instant's last pass is the first `end`
    /// pass from here on).
    pub fn within(&mut self, store: &mut Store, f: F) -> F {
        let at_end = self.at_end(store, f);
        self.next_end(store, at_end)
    }

    /// `f` read at the last pass of an instant. Iterative (over
    /// [`Store::subformulas`], children first): deep formulas do not reach
    /// the stack.
    pub fn at_end(&mut self, store: &mut Store, f: F) -> F {
        for g in store.subformulas(f) {
            if self.memo.contains_key(&g) {
                continue;
            }
            let node = store.node(g).clone();
            let kids: Vec<F> = store
                .children_of(&node)
                .into_iter()
                .map(|c| self.memo[&c])
                .collect();
            let end = self.end;
            let h = match node {
                Node::Next(_) => {
                    let later = self.next_end(store, kids[0]);
                    store.next(later)
                }
                Node::Finally(_) => {
                    let there = store.and2(end, kids[0]);
                    store.finally(there)
                }
                Node::Globally(_) => {
                    let there = store.implies(end, kids[0]);
                    store.globally(there)
                }
                Node::Until(..) | Node::WeakUntil(..) => {
                    let (hold, reach) = (store.implies(end, kids[0]), store.and2(end, kids[1]));
                    store.rebuild(&node, &[hold, reach])
                }
                Node::Release(..) | Node::StrongRelease(..) => {
                    let (reach, hold) = (store.and2(end, kids[0]), store.implies(end, kids[1]));
                    store.rebuild(&node, &[reach, hold])
                }
                // Propositions, constants and Boolean operators: read at the
                // `end` pass as they are.
                _ => store.rebuild(&node, &kids),
            };
            self.memo.insert(g, h);
        }
        self.memo[&f]
    }

    /// `!end U (end & f)`: `f` at the first `end` pass from here on.
    fn next_end(&self, store: &mut Store, f: F) -> F {
        let not_end = store.not(self.end);
        let there = store.and2(self.end, f);
        store.until(not_end, there)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::random::{FormulaGen, OpSet, Rng, random_lasso_over};
    use crate::ltl::{Lasso, evaluate, parse};

    /// The word of instants: the letters of the `end` passes (without `end`),
    /// `None` when the cycle has no `end` pass.
    fn instants(word: &Lasso, end: u32) -> Option<Lasso> {
        let keep = |letters: &[Vec<u32>]| -> Vec<Vec<u32>> {
            letters
                .iter()
                .filter(|l| l.contains(&end))
                .map(|l| l.iter().copied().filter(|&p| p != end).collect())
                .collect()
        };
        let cycle = keep(&word.cycle);
        (!cycle.is_empty()).then(|| Lasso {
            prefix: keep(&word.prefix),
            cycle,
        })
    }

    #[test]
    fn a_relativized_formula_reads_the_word_of_instants() {
        // On random formulas and random words of passes with infinitely
        // many `end` passes: `within(φ)` at the first pass holds exactly
        // when `φ` holds on the word of instants.
        let mut rng = Rng::new(20261225);
        let mut checked = 0;
        for round in 0..4000 {
            let mut s = Store::new();
            let size = 1 + round % 12;
            let formulas = FormulaGen::new(3, size, OpSet::Full);
            let mut props = formulas.propositions(&mut s);
            let f = formulas.generate(&mut s, &mut rng);
            let end = s.ap("end");
            let Node::Ap(end_index) = *s.node(end) else {
                unreachable!()
            };
            props.push(end_index);
            let word = random_lasso_over(&mut rng, &props, 4, 5);
            let Some(projected) = instants(&word, end_index) else {
                continue;
            };
            let mut r = Relativizer::new(end);
            let g = r.within(&mut s, f);
            assert_eq!(
                evaluate(&s, g, &word),
                evaluate(&s, f, &projected),
                "{} on {word:?} (instants {projected:?})",
                s.to_text(f)
            );
            checked += 1;
        }
        assert!(
            checked > 2500,
            "{checked} words with an end pass in the cycle"
        );
    }

    #[test]
    fn every_pass_is_an_instant_when_end_always_holds() {
        // With `end` at every pass the word of passes is the word of
        // instants: `G end -> (within(φ) <-> φ)` on the examples.
        let mut s = Store::new();
        let end = s.ap("end");
        for text in [
            "X a", "a U X b", "G F a", "a R b", "a W X b", "b M a", "F G !a",
        ] {
            let f = parse(&mut s, text).unwrap();
            let g = Relativizer::new(end).within(&mut s, f);
            let Node::Ap(e) = *s.node(end) else {
                unreachable!()
            };
            let a = s.ap_lookup("a").unwrap();
            let word = Lasso {
                prefix: vec![vec![e, a]],
                cycle: vec![vec![e], vec![e, a]],
            };
            assert_eq!(evaluate(&s, g, &word), evaluate(&s, f, &word), "{text}");
        }
    }
}
