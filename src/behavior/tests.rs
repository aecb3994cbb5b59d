//! The operators against SEMANTICS.md's table (exact formulas), and the laws of
//! the algebra (Lemma 4.18 duality, associativity, commutativity) checked on
//! random behaviors and random lassos with the lasso evaluator (no LTL engine).

use super::*;
use crate::ltl::lasso::evaluate_all;
use crate::ltl::{Lasso, parse};
use crate::testing::{self, Rng};

fn p(store: &mut Store, src: &str) -> F {
    parse(store, src).unwrap_or_else(|e| panic!("{src}: {e}"))
}

/// The behavior `(x_s, x_f, x_g)` over three fresh propositions named after `x`.
fn abstract_behavior(store: &mut Store, x: &str) -> Behavior {
    Behavior::new(
        store.ap(&format!("{x}_s")),
        store.ap(&format!("{x}_f")),
        store.ap(&format!("{x}_g")),
    )
}

fn expect(store: &mut Store, got: Behavior, s: &str, f: &str, g: &str) {
    let want = Behavior::new(p(store, s), p(store, f), p(store, g));
    assert_eq!(
        got,
        want,
        "got {:?}, want ({s}, {f}, {g})",
        got.to_text(store)
    );
}

#[test]
fn condition_and_negation() {
    let mut s = Store::new();
    let q = s.ap("q");
    let c = condition(&mut s, q);
    expect(&mut s, c, "q", "!q", "true");
    let a = abstract_behavior(&mut s, "a");
    // Swap, not the prototype's (!s, !f, g).
    expect(&mut s, negation(a), "a_f", "a_s", "a_g");
    assert_eq!(negation(negation(a)), a);
}

#[test]
fn sequence_matches_the_table() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let b = abstract_behavior(&mut s, "b");
    let got = sequence(&mut s, a, b);
    expect(
        &mut s,
        got,
        "a_s & b_s",
        "a_f | (a_s & b_f)",
        "(!a_f & !a_s & a_g) | (a_s & !b_f & !b_s & b_g)",
    );
}

#[test]
fn fallback_matches_the_table_and_its_definition() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let b = abstract_behavior(&mut s, "b");
    let got = fallback(&mut s, a, b);
    expect(
        &mut s,
        got,
        "a_s | (a_f & b_s)",
        "a_f & b_f",
        "(!a_s & !a_f & a_g) | (a_f & !b_s & !b_f & b_g)",
    );
    // A ? B = ~(~A -> ~B), formula for formula.
    let by_definition = negation(sequence(&mut s, negation(a), negation(b)));
    assert_eq!(got, by_definition);
}

#[test]
fn parallel_operators_match_the_table() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let b = abstract_behavior(&mut s, "b");
    let got = parallel_sequence(&mut s, a, b);
    expect(
        &mut s,
        got,
        "a_s & b_s",
        "a_f | b_f",
        "(!a_s & b_s & a_g) | (a_s & !b_s & b_g) | (!a_s & !b_s & a_g & b_g)",
    );
    let got = parallel_fallback(&mut s, a, b);
    let by_definition = negation(parallel_sequence(&mut s, negation(a), negation(b)));
    assert_eq!(got, by_definition);
    expect(
        &mut s,
        got,
        "a_s | b_s",
        "a_f & b_f",
        "(!a_f & b_f & a_g) | (a_f & !b_f & b_g) | (!a_f & !b_f & a_g & b_g)",
    );
}

/// The parallel n-ary nodes fold left; `Sequence` and `Fallback` are
/// bracketed as a balanced tree (linear-logarithmic in the number of
/// children), which is the left fold's behavior by associativity: checked
/// on random lassos for five children.
#[test]
fn n_ary_nodes_fold_left_or_balanced() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let b = abstract_behavior(&mut s, "b");
    let c = abstract_behavior(&mut s, "c");
    type Op = fn(&mut Store, Behavior, Behavior) -> Behavior;
    type All = fn(&mut Store, &[Behavior]) -> Option<Behavior>;
    let ops: [(Op, All, bool); 4] = [
        (sequence, sequence_all, true),
        (fallback, fallback_all, true),
        (parallel_sequence, parallel_sequence_all, false),
        (parallel_fallback, parallel_fallback_all, false),
    ];
    // (Success and failure exclusive, as behaviors must be.)
    let kids: Vec<Behavior> = ["a", "b", "c", "d", "e"]
        .iter()
        .map(|x| {
            let success = p(&mut s, &format!("{x}_s & !{x}_f"));
            let failure = s.ap(&format!("{x}_f"));
            let guarantee = p(&mut s, &format!("X {x}_g"));
            Behavior::new(success, failure, guarantee)
        })
        .collect();
    let aps: Vec<u32> = ["a", "b", "c", "d", "e"]
        .iter()
        .flat_map(|x| ["s", "f", "g"].map(|k| format!("{x}_{k}")))
        .map(|n| testing::ap_index(&mut s, &n))
        .collect();
    let mut rng = Rng::new(5);
    for (op, all, balanced) in ops {
        let want = if balanced {
            let bc = op(&mut s, b, c);
            op(&mut s, a, bc)
        } else {
            let ab = op(&mut s, a, b);
            op(&mut s, ab, c)
        };
        assert_eq!(all(&mut s, &[a, b, c]), Some(want));
        assert_eq!(all(&mut s, &[a]), Some(a));
        assert_eq!(all(&mut s, &[]), None);
        let left = kids[1..].iter().fold(kids[0], |acc, &k| op(&mut s, acc, k));
        let got = all(&mut s, &kids).unwrap();
        for _ in 0..300 {
            let word = testing::lasso(&mut rng, &aps, 2, 3);
            for (x, y) in [
                (got.success, left.success),
                (got.failure, left.failure),
                (got.guarantee, left.guarantee),
            ] {
                assert!(testing::agree_on(&s, x, y, &word), "{word:?}");
            }
        }
    }
}

#[test]
fn parallel_m_of_n_is_lemma_4_17() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let b = abstract_behavior(&mut s, "b");
    let c = abstract_behavior(&mut s, "c");
    let kids = [a, b, c];
    // M = N: one subset, the parallel sequence of everything.
    assert_eq!(
        parallel_m_of_n(&mut s, &kids, 3),
        parallel_sequence_all(&mut s, &kids)
    );
    // M = 1: singletons, so the parallel fallback of everything.
    assert_eq!(
        parallel_m_of_n(&mut s, &kids, 1),
        parallel_fallback_all(&mut s, &kids)
    );
    // M = 2: (a => b) ?? (a => c) ?? (b => c).
    let ab = parallel_sequence(&mut s, a, b);
    let ac = parallel_sequence(&mut s, a, c);
    let bc = parallel_sequence(&mut s, b, c);
    let want = parallel_fallback_all(&mut s, &[ab, ac, bc]);
    assert_eq!(parallel_m_of_n(&mut s, &kids, 2), want);
    assert_eq!(parallel_m_of_n(&mut s, &kids, 0), None);
    assert_eq!(parallel_m_of_n(&mut s, &kids, 4), None);
    // Four children, two of them: six subsets in lexicographic order.
    let d = abstract_behavior(&mut s, "d");
    let four = [a, b, c, d];
    let pairs: Vec<Behavior> = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
        .iter()
        .map(|&(i, j)| parallel_sequence(&mut s, four[i], four[j]))
        .collect();
    let want = parallel_fallback_all(&mut s, &pairs);
    assert_eq!(parallel_m_of_n(&mut s, &four, 2), want);
}

#[test]
fn decorators_and_choice_match_the_table() {
    let mut s = Store::new();
    let b = abstract_behavior(&mut s, "b");
    let got = force_success(&mut s, b);
    expect(&mut s, got, "b_s | b_f", "false", "b_g");
    let got = force_failure(&mut s, b);
    expect(&mut s, got, "false", "b_s | b_f", "b_g");
    let got = keep_running_until_failure(&mut s, b);
    expect(&mut s, got, "false", "b_f", "b_s | b_g");
    expect(&mut s, always_success(), "true", "false", "true");
    expect(&mut s, always_failure(), "false", "true", "true");
    let a = abstract_behavior(&mut s, "a");
    let m = s.ap("m");
    let got = choose(&mut s, m, a, b);
    expect(
        &mut s,
        got,
        "(m & a_s) | (!m & b_s)",
        "(m & a_f) | (!m & b_f)",
        "(m & a_g) | (!m & b_g)",
    );
}

#[test]
fn logical_runs_is_always_s_or_f_or_g() {
    let mut s = Store::new();
    let a = abstract_behavior(&mut s, "a");
    let want = p(&mut s, "G(a_s | a_f | a_g)");
    assert_eq!(a.logical_runs(&mut s), want);
    let want = p(&mut s, "!a_s & !a_f");
    assert_eq!(a.running(&mut s), want);
}

/// The paper's worked example after Definition 4.10: `lowpower -> UnfoldPanels`
/// is `(false, !lowpower, lowpower & charging & (day -> F !lowpower))`, up to
/// propositional simplification, which we check on random lassos.
#[test]
fn paper_example_lowpower_then_unfold_panels() {
    let mut s = Store::new();
    let lowpower = s.ap("lowpower");
    let low = condition(&mut s, lowpower);
    let g = p(&mut s, "charging & (day -> F !lowpower)");
    let unfold = Behavior::new(FALSE, FALSE, g);
    let b = sequence(&mut s, low, unfold);
    assert_eq!(b.success, FALSE);
    let want_f = p(&mut s, "!lowpower");
    assert!(testing::propositionally_equivalent(&s, b.failure, want_f));
    let want_g = p(&mut s, "lowpower & charging & (day -> F !lowpower)");
    let aps: Vec<u32> = ["lowpower", "charging", "day"]
        .iter()
        .map(|n| testing::ap_index(&mut s, n))
        .collect();
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        let w = testing::lasso(&mut rng, &aps, 3, 3);
        assert!(testing::agree_on(&s, b.guarantee, want_g, &w));
    }
}

// ---- laws of the algebra on random behaviors and lassos ----------------------

/// Random behaviors over a few propositions, and random lassos over them.
struct Laws {
    store: Store,
    rng: Rng,
    aps: Vec<F>,
    ap_ids: Vec<u32>,
}

impl Laws {
    fn new(seed: u64) -> Self {
        let mut store = Store::new();
        let names = ["p", "q", "r"];
        let aps: Vec<F> = names.iter().map(|n| store.ap(n)).collect();
        let ap_ids = names
            .iter()
            .map(|n| testing::ap_index(&mut store, n))
            .collect();
        Laws {
            store,
            rng: Rng::new(seed),
            aps,
            ap_ids,
        }
    }

    fn behavior(&mut self) -> Behavior {
        testing::behavior(&mut self.rng, &mut self.store, &self.aps, 5)
    }

    fn lasso(&mut self) -> Lasso {
        testing::lasso(&mut self.rng, &self.ap_ids, 3, 4)
    }

    /// Success and failure agree at every position, and so do the logical runs.
    fn same_runs(&mut self, x: Behavior, y: Behavior, w: &Lasso) -> bool {
        let lx = x.logical_runs(&mut self.store);
        let ly = y.logical_runs(&mut self.store);
        testing::agree_on(&self.store, x.success, y.success, w)
            && testing::agree_on(&self.store, x.failure, y.failure, w)
            && evaluate_all(&self.store, lx, w) == evaluate_all(&self.store, ly, w)
    }

    /// Check `law` on `rounds` random triples of behaviors, each on `words`
    /// random lassos; panics with the failing instance.
    fn check(
        &mut self,
        name: &str,
        rounds: usize,
        words: usize,
        law: impl Fn(&mut Store, Behavior, Behavior, Behavior) -> (Behavior, Behavior),
    ) {
        for round in 0..rounds {
            let (a, b, c) = (self.behavior(), self.behavior(), self.behavior());
            let (x, y) = law(&mut self.store, a, b, c);
            for _ in 0..words {
                let w = self.lasso();
                assert!(
                    self.same_runs(x, y, &w),
                    "{name} fails in round {round}: A = {:?}, B = {:?}, C = {:?}, word {w:?}",
                    a.to_text(&self.store),
                    b.to_text(&self.store),
                    c.to_text(&self.store),
                );
            }
        }
    }
}

const ROUNDS: usize = 300;
const WORDS: usize = 20;

#[test]
fn duality_lemma_4_18() {
    let mut laws = Laws::new(1);
    laws.check("~~A = A", ROUNDS, WORDS, |_, a, _, _| {
        (negation(negation(a)), a)
    });
    laws.check("~(A -> B) = ~A ? ~B", ROUNDS, WORDS, |s, a, b, _| {
        let l = negation(sequence(s, a, b));
        let r = fallback(s, negation(a), negation(b));
        (l, r)
    });
    laws.check("~(A ? B) = ~A -> ~B", ROUNDS, WORDS, |s, a, b, _| {
        let l = negation(fallback(s, a, b));
        let r = sequence(s, negation(a), negation(b));
        (l, r)
    });
    laws.check("~(A => B) = ~A ?? ~B", ROUNDS, WORDS, |s, a, b, _| {
        let l = negation(parallel_sequence(s, a, b));
        let r = parallel_fallback(s, negation(a), negation(b));
        (l, r)
    });
    laws.check("~(A ?? B) = ~A => ~B", ROUNDS, WORDS, |s, a, b, _| {
        let l = negation(parallel_fallback(s, a, b));
        let r = parallel_sequence(s, negation(a), negation(b));
        (l, r)
    });
}

#[test]
fn associativity() {
    type Op = fn(&mut Store, Behavior, Behavior) -> Behavior;
    let ops: [(&str, Op); 4] = [
        ("->", sequence),
        ("?", fallback),
        ("=>", parallel_sequence),
        ("??", parallel_fallback),
    ];
    for (seed, (name, op)) in ops.into_iter().enumerate() {
        let mut laws = Laws::new(10 + seed as u64);
        let law = format!("(A {name} B) {name} C = A {name} (B {name} C)");
        laws.check(&law, ROUNDS, WORDS, move |s, a, b, c| {
            let ab = op(s, a, b);
            let l = op(s, ab, c);
            let bc = op(s, b, c);
            let r = op(s, a, bc);
            (l, r)
        });
    }
}

#[test]
fn parallel_operators_commute() {
    let mut laws = Laws::new(20);
    laws.check("A => B = B => A", ROUNDS, WORDS, |s, a, b, _| {
        (parallel_sequence(s, a, b), parallel_sequence(s, b, a))
    });
    laws.check("A ?? B = B ?? A", ROUNDS, WORDS, |s, a, b, _| {
        (parallel_fallback(s, a, b), parallel_fallback(s, b, a))
    });
}

/// The checker is not vacuous: sequence does not commute, and the prototype's
/// negation `(!s, !f, g)` breaks duality, on some sampled instance.
#[test]
fn the_law_checker_can_fail() {
    fn finds_a_difference(
        seed: u64,
        law: impl Fn(&mut Store, Behavior, Behavior) -> (Behavior, Behavior),
    ) -> bool {
        let mut laws = Laws::new(seed);
        (0..ROUNDS).any(|_| {
            let (a, b) = (laws.behavior(), laws.behavior());
            let (x, y) = law(&mut laws.store, a, b);
            (0..WORDS).any(|_| {
                let w = laws.lasso();
                !laws.same_runs(x, y, &w)
            })
        })
    }
    assert!(finds_a_difference(30, |s, a, b| {
        (sequence(s, a, b), sequence(s, b, a))
    }));
    let buggy_negation = |s: &mut Store, b: Behavior| {
        let ns = s.not(b.success);
        let nf = s.not(b.failure);
        Behavior::new(ns, nf, b.guarantee)
    };
    assert!(finds_a_difference(31, move |s, a, b| {
        let ab = sequence(s, a, b);
        let l = buggy_negation(s, ab);
        let na = buggy_negation(s, a);
        let nb = buggy_negation(s, b);
        let r = fallback(s, na, nb);
        (l, r)
    }));
}
