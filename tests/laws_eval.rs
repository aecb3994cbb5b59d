//! Laws checked on the lasso evaluator, over thousands of seeded random formulas and
//! dozens of random lassos each: simplification and NNF preserve meaning (at every
//! position of every lasso), NNF is NNF, simplification never deepens and is
//! idempotent, printing then parsing gives the same id, and the F/G, U/R, W/M
//! dualities hold. Every simplification rule is also exercised on patterns with
//! random operands, and on the formulas of `../shared/ltl/labelled.tsv` against
//! Spot's verdicts. A last test shows that the lassos drawn here do catch wrong
//! laws.
//!
//! Run with `--nocapture` to see how many cases ran.

mod common;

use btltl::ltl::lasso::evaluate_all;
use btltl::ltl::random::{FormulaGen, OpSet, Rng, random_lasso, random_lasso_over};
use btltl::ltl::simplify::{Rule, Simplifier};
use btltl::ltl::{F, FALSE, Lasso, Node, Store, parse};
use common::{distinguishing, show_lasso};
use proptest::prelude::*;
use std::collections::HashMap;

const APS: usize = 3;
const FORMULAS_PER_OPSET: usize = 1500;
const LASSOS_PER_FORMULA: usize = 40;
const MAX_PREFIX: usize = 4;
const MAX_CYCLE: usize = 4;
const DUALITY_LASSOS: usize = 20;

/// Seeded random formulas of tree size 1..=30 over `p0 p1 p2`, for each operator
/// set, each with its own random lassos.
struct Case {
    f: F,
    words: Vec<Lasso>,
}

fn cases(seed: u64) -> (Store, Vec<Case>) {
    let mut s = Store::new();
    let mut rng = Rng::new(seed);
    let _ = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
    let mut out = Vec::new();
    for ops in [OpSet::Full, OpSet::NextFree, OpSet::Propositional] {
        for _ in 0..FORMULAS_PER_OPSET {
            let size = rng.range(1, 30);
            let f = FormulaGen::new(APS, size, ops).generate(&mut s, &mut rng);
            let words = (0..LASSOS_PER_FORMULA)
                .map(|_| random_lasso(&mut rng, APS, MAX_PREFIX, MAX_CYCLE))
                .collect();
            out.push(Case { f, words });
        }
    }
    (s, out)
}

fn assert_equivalent(s: &Store, what: &str, f: F, g: F, words: &[Lasso]) {
    if let Some(i) = distinguishing(s, f, g, words) {
        panic!(
            "{what}: {} and {} differ on {}",
            s.to_text(f),
            s.to_text(g),
            show_lasso(s, &words[i])
        );
    }
}

fn assert_round_trip(s: &mut Store, f: F) {
    let text = s.to_text(f);
    let g = parse(s, &text).unwrap_or_else(|e| panic!("{text}: {e}"));
    assert_eq!(f, g, "printed as {text}, parsed back as {}", s.to_text(g));
}

#[test]
fn nnf_preserves_meaning_and_is_nnf() {
    let (mut s, cases) = cases(1);
    let mut evaluations = 0;
    for c in &cases {
        let g = s.nnf(c.f);
        assert!(s.is_nnf(g), "nnf({}) = {}", s.to_text(c.f), s.to_text(g));
        assert_equivalent(&s, "nnf", c.f, g, &c.words);
        // NNF of NNF is the identity.
        assert_eq!(s.nnf(g), g);
        evaluations += c.words.len();
    }
    println!(
        "nnf: {} formulas, {evaluations} formula/lasso pairs",
        cases.len()
    );
}

#[test]
fn printing_then_parsing_gives_the_same_id() {
    let (mut s, cases) = cases(2);
    let mut checked = 0;
    for c in &cases {
        let n = s.nnf(c.f);
        for f in [c.f, n] {
            assert_round_trip(&mut s, f);
            checked += 1;
        }
        // A fresh store, where ids and hash order differ, agrees on the hash.
        let mut fresh = Store::new();
        let g = parse(&mut fresh, &s.to_text(c.f)).expect("printed text parses");
        assert_eq!(fresh.hash(g), s.hash(c.f));
    }
    println!("round trip: {checked} formulas");
}

#[test]
fn simplify_keeps_meaning_never_deepens_and_is_idempotent() {
    let (mut s, cases) = cases(5);
    let mut simplifier = Simplifier::new();
    let (mut evaluations, mut smaller, mut to_constant) = (0, 0, 0);
    let (mut size_in, mut size_out) = (0u64, 0u64);
    for c in &cases {
        let g = simplifier.simplify(&mut s, c.f);
        assert_equivalent(&s, "simplify", c.f, g, &c.words);
        assert!(
            s.depth(g) <= s.depth(c.f),
            "{} (depth {}) -> {} (depth {})",
            s.to_text(c.f),
            s.depth(c.f),
            s.to_text(g),
            s.depth(g)
        );
        let again = s.simplify(g);
        assert_eq!(
            again,
            g,
            "not idempotent: {} -> {} -> {}",
            s.to_text(c.f),
            s.to_text(g),
            s.to_text(again)
        );
        assert_round_trip(&mut s, g);
        // Simplifying the NNF is sound too, and agrees with simplifying directly.
        let n = s.nnf(c.f);
        let gn = simplifier.simplify(&mut s, n);
        assert_equivalent(&s, "simplify(nnf)", c.f, gn, &c.words);
        evaluations += 2 * c.words.len();
        smaller += usize::from(s.size(g) < s.size(c.f));
        to_constant += usize::from(matches!(s.node(g), Node::True | Node::False));
        size_in += u64::from(s.size(c.f));
        size_out += u64::from(s.size(g));
    }
    println!(
        "simplify: {} formulas, {evaluations} formula/lasso pairs; {smaller} made \
         smaller, {to_constant} to a constant, total size {size_in} -> {size_out}",
        cases.len()
    );
    assert!(size_out * 10 < size_in * 9, "simplify removed under 10%");
}

/// Replace propositions of `f` by formulas, bottom-up.
fn substitute(s: &mut Store, f: F, by: &HashMap<u32, F>) -> F {
    let mut memo: HashMap<F, F> = HashMap::new();
    for g in s.subformulas(f) {
        let node = s.node(g).clone();
        let h = match node {
            Node::Ap(i) => by.get(&i).copied().unwrap_or(g),
            _ => {
                let kids: Vec<F> = s.children_of(&node).iter().map(|c| memo[c]).collect();
                s.rebuild(&node, &kids)
            }
        };
        memo.insert(g, h);
    }
    memo[&f]
}

/// The left-hand side of every rule, with `a`, `b`, `c` replaced by random
/// formulas: each instance keeps its meaning, and every rule fires on some.
#[test]
fn rule_patterns_with_random_operands() {
    const PATTERNS: &[&str] = &[
        "!X a",
        "!(a U (b -> c))",
        "!(a W b) | !(a xor c) | !(b M c) | !(a <-> b)",
        "a & !a & b",
        "F a & G !a",
        "a | !a | b",
        "G a & a",
        "a & (a | b)",
        "a | F a",
        "a & (!a | b)",
        "a | (!a & b)",
        "!(b | X a) & (b | X a)",
        "G a & G b & c",
        "X a & X b",
        "F G a & F G b",
        "(a U c) & (b U c)",
        "(a W c) & (b W c)",
        "(a R b) & (a R c)",
        "(a M b) & (a M c)",
        "F a | F b | c",
        "X a | X b",
        "G F a | G F b",
        "(a U b) | (a U c)",
        "(a W b) | (a W c)",
        "(a R c) | (b R c)",
        "(a M c) | (b M c)",
        "X G F a",
        "F G F a",
        "F(a U b)",
        "F(a M b)",
        "F X a",
        "G F G a",
        "G(a R b)",
        "G(a W b)",
        "G X a",
        "X a U X b",
        "X a <-> X b",
        "a U F b",
        "a U (a U b)",
        "(a U b) U b",
        "(a & b) U a",
        "!a U a",
        "a R G b",
        "a R (a R b)",
        "(a R b) R b",
        "a R (a & b)",
        "!a R a",
        "a W (a W b)",
        "(a W b) W b",
        "(a & b) W a",
        "!a W a",
        "a M (a M b)",
        "(a M b) M b",
        "a M (a & b)",
        "!a M a",
        "G a -> F a",
        "!a -> a",
        "a xor !a",
        "a <-> !a",
        // Near misses: shapes like the above that must not be rewritten alike.
        "G F a & G F b",
        "F G a | F G b",
        "F a & F b",
        "G a | G b",
        "(a U b) & (a U c)",
        "(a U c) | (b U c)",
        "(a R c) & (b R c)",
        "(a R b) | (a R c)",
        "(a W b) & (a W c)",
        "(a M c) & (b M c)",
        "X a U b",
        "F(a R b)",
        "G(a U b)",
        "a U G a",
        "(a U b) U a",
        "a U (b U a)",
        "F(a W b)",
        "G(a M b)",
        "a R F b",
        "a U G b",
        "a W F b",
    ];
    const INSTANCES: usize = 150;
    let mut s = Store::new();
    let props = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
    let metas: Vec<u32> = ["a", "b", "c"]
        .iter()
        .map(|name| {
            let m = s.ap(name);
            match s.node(m) {
                Node::Ap(i) => *i,
                _ => unreachable!(),
            }
        })
        .collect();
    let mut rng = Rng::new(6);
    let mut simplifier = Simplifier::new();
    let mut checked = 0;
    for pattern in PATTERNS {
        let p = parse(&mut s, pattern).unwrap();
        for k in 0..INSTANCES {
            // Small operands first (propositions at k = 0), larger later.
            let by: HashMap<u32, F> = metas
                .iter()
                .map(|&m| {
                    let size = 1 + k * 8 / INSTANCES;
                    (
                        m,
                        FormulaGen::new(APS, size, OpSet::Full).generate(&mut s, &mut rng),
                    )
                })
                .collect();
            let f = substitute(&mut s, p, &by);
            let g = simplifier.simplify(&mut s, f);
            let words: Vec<Lasso> = (0..DUALITY_LASSOS)
                .map(|_| random_lasso_over(&mut rng, &props, MAX_PREFIX, MAX_CYCLE))
                .collect();
            assert_equivalent(&s, pattern, f, g, &words);
            assert!(s.depth(g) <= s.depth(f));
            checked += 1;
        }
    }
    let silent: Vec<&Rule> = Rule::ALL
        .iter()
        .filter(|&&r| simplifier.fired(r) == 0)
        .collect();
    assert!(silent.is_empty(), "rules that never fired: {silent:?}");
    let least = Rule::ALL
        .iter()
        .map(|&r| (simplifier.fired(r), r))
        .min()
        .expect("rules");
    println!(
        "rule patterns: {checked} instances, {DUALITY_LASSOS} lassos each; every rule \
         fired, the rarest {:?} {} times",
        least.1, least.0
    );
}

/// Spot's verdicts on `../shared/ltl/labelled.tsv`: every formula parses and
/// round-trips; its simplification agrees with it on random lassos, is idempotent
/// and no deeper; a `sat` formula never simplifies to `false`, and an `unsat` one
/// holds on no lasso.
#[test]
fn labelled_formulas() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{path}: {e} (shared/ must sit beside the project)"));
    let mut s = Store::new();
    let mut rng = Rng::new(7);
    let mut simplifier = Simplifier::new();
    let (mut total, mut unsat, mut unsat_to_false) = (0, 0, 0);
    for (number, line) in text.lines().enumerate() {
        let (verdict, src) = line
            .split_once('\t')
            .unwrap_or_else(|| panic!("line {}: no tab", number + 1));
        let f = parse(&mut s, src).unwrap_or_else(|e| panic!("line {}: {e}", number + 1));
        assert_round_trip(&mut s, f);
        let g = simplifier.simplify(&mut s, f);
        let props = s.aps_of(f);
        let words: Vec<Lasso> = (0..DUALITY_LASSOS)
            .map(|_| random_lasso_over(&mut rng, &props, MAX_PREFIX, MAX_CYCLE))
            .collect();
        assert_equivalent(&s, src, f, g, &words);
        assert!(s.depth(g) <= s.depth(f), "{src}");
        assert_eq!(s.simplify(g), g, "not idempotent on {src}");
        assert_round_trip(&mut s, g);
        match verdict {
            "sat" => assert_ne!(g, FALSE, "satisfiable {src} simplified to false"),
            "unsat" => {
                unsat += 1;
                unsat_to_false += usize::from(g == FALSE);
                for w in &words {
                    assert!(!evaluate_all(&s, f, w)[0], "unsat {src} holds on {w:?}");
                }
            }
            other => panic!("line {}: verdict {other:?}", number + 1),
        }
        total += 1;
    }
    println!(
        "labelled.tsv: {total} formulas ({unsat} unsat), {DUALITY_LASSOS} lassos each; \
         simplify alone proves {unsat_to_false} unsat formulas false"
    );
    assert!(total > 3000);
    // A floor on strength (413 when written): weakening the rules fails here.
    assert!(
        unsat_to_false >= 350,
        "only {unsat_to_false} unsat formulas became false"
    );
}

/// `F a = !G !a`, `a U b = !(!a R !b)`, `a W b = !(!a M !b)` and the other
/// definitional identities, on random subformulas `a` and `b`.
#[test]
fn dualities_hold_on_the_evaluator() {
    let (mut s, cases) = cases(3);
    let mut checked = 0;
    // Every third pair, and half of its lassos: the composite formulas cost more.
    for pair in cases.chunks(2).step_by(3) {
        let [x, y] = pair else { continue };
        let words = &x.words[..DUALITY_LASSOS];
        let (a, b) = (x.f, y.f);
        let (na, nb) = (s.not(a), s.not(b));
        let mut laws: Vec<(&str, F, F)> = Vec::new();
        let fa = s.finally(a);
        let g_na = s.globally(na);
        let not_g_na = s.not(g_na);
        laws.push(("F a = !G !a", fa, not_g_na));
        let ga = s.globally(a);
        let f_na = s.finally(na);
        let not_f_na = s.not(f_na);
        laws.push(("G a = !F !a", ga, not_f_na));
        let xa = s.next(a);
        let x_na = s.next(na);
        let not_x_na = s.not(x_na);
        laws.push(("X a = !X !a", xa, not_x_na));
        let aub = s.until(a, b);
        let na_r_nb = s.release(na, nb);
        let not_na_r_nb = s.not(na_r_nb);
        laws.push(("a U b = !(!a R !b)", aub, not_na_r_nb));
        let arb = s.release(a, b);
        let na_u_nb = s.until(na, nb);
        let not_na_u_nb = s.not(na_u_nb);
        laws.push(("a R b = !(!a U !b)", arb, not_na_u_nb));
        let awb = s.weak_until(a, b);
        let na_m_nb = s.strong_release(na, nb);
        let not_na_m_nb = s.not(na_m_nb);
        laws.push(("a W b = !(!a M !b)", awb, not_na_m_nb));
        let amb = s.strong_release(a, b);
        let na_w_nb = s.weak_until(na, nb);
        let not_na_w_nb = s.not(na_w_nb);
        laws.push(("a M b = !(!a W !b)", amb, not_na_w_nb));
        let aub_or_ga = s.or2(aub, ga);
        laws.push(("a W b = a U b | G a", awb, aub_or_ga));
        let ab = s.and2(a, b);
        let b_u_ab = s.until(b, ab);
        laws.push(("a M b = b U (a & b)", amb, b_u_ab));
        let b_w_ab = s.weak_until(b, ab);
        laws.push(("a R b = b W (a & b)", arb, b_w_ab));
        let arb_and_fa = s.and2(arb, fa);
        laws.push(("a M b = a R b & F a", amb, arb_and_fa));
        let x_aub = s.next(aub);
        let unfold = s.and2(a, x_aub);
        let unfold = s.or2(b, unfold);
        laws.push(("a U b = b | (a & X(a U b))", aub, unfold));
        for (law, l, r) in laws {
            assert_equivalent(&s, law, l, r, words);
            checked += 1;
        }
    }
    println!("dualities: {checked} instances, {DUALITY_LASSOS} lassos each");
}

/// The lassos drawn above are good enough to refute plausible wrong laws: each of
/// these pairs differs on at least one of 40 random lassos (so a wrong rewrite rule
/// of that shape would make the law tests fail).
#[test]
fn wrong_laws_are_refuted() {
    let mut s = Store::new();
    let _ = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
    let wrong = [
        ("F G p0", "G F p0"),
        ("F(p0 & p1)", "F p0 & F p1"),
        ("G(p0 | p1)", "G p0 | G p1"),
        ("G F p0 & G F p1", "G F(p0 & p1)"),
        ("F G p0 | F G p1", "F G(p0 | p1)"),
        ("p0 U p1", "p1 U p0"),
        ("(p0 U p1) U p2", "p0 U (p1 U p2)"),
        ("p0 U (p1 U p2)", "(p0 | p1) U p2"),
        ("X F p0", "F p0"),
        ("p0 R p1", "p0 W p1"),
        ("p0 W p1", "p0 U p1"),
        ("p0 M p1", "p0 R p1"),
        ("p0 U p1", "F p1"),
        ("G(p0 U p1)", "G(p0 | p1)"),
        ("F(p0 R p1)", "F p1"),
        ("X(p0 U p1)", "p0 U X p1"),
        ("(p0 U p1) & (p0 U p2)", "p0 U (p1 & p2)"),
        ("G p0 & F p1", "G(p0 & F p1) & p1"),
    ];
    let mut rng = Rng::new(4);
    for (l, r) in wrong {
        let (fl, fr) = (parse(&mut s, l).unwrap(), parse(&mut s, r).unwrap());
        let words: Vec<Lasso> = (0..LASSOS_PER_FORMULA)
            .map(|_| random_lasso(&mut rng, APS, MAX_PREFIX, MAX_CYCLE))
            .collect();
        assert!(
            distinguishing(&s, fl, fr, &words).is_some(),
            "{l} and {r} agree on all {LASSOS_PER_FORMULA} lassos"
        );
    }
    println!("wrong laws refuted: {}", wrong.len());
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 500,
        // The shrunk counterexample is printed; nothing is written beside the test.
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// The same NNF and round-trip laws on proptest's formulas, which shrink to a
    /// small counterexample when one fails.
    #[test]
    fn nnf_and_round_trip_on_generated_formulas(
        syn in common::formula(3, 6, OpSet::Full),
        words in proptest::collection::vec(common::lasso(3, MAX_PREFIX, MAX_CYCLE), 20),
    ) {
        let mut s = Store::new();
        let _ = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
        let f = syn.build(&mut s);
        let g = s.nnf(f);
        prop_assert!(s.is_nnf(g));
        prop_assert_eq!(distinguishing(&s, f, g, &words), None);
        let text = s.to_text(f);
        prop_assert_eq!(parse(&mut s, &text).ok(), Some(f));
    }

    /// Simplification on proptest's formulas: same meaning, no deeper, idempotent.
    #[test]
    fn simplify_on_generated_formulas(
        syn in common::formula(3, 7, OpSet::Full),
        words in proptest::collection::vec(common::lasso(3, MAX_PREFIX, MAX_CYCLE), 20),
    ) {
        let mut s = Store::new();
        let _ = FormulaGen::new(APS, 1, OpSet::Full).propositions(&mut s);
        let f = syn.build(&mut s);
        let g = s.simplify(f);
        prop_assert_eq!(distinguishing(&s, f, g, &words), None, "{} -> {}", s.to_text(f), s.to_text(g));
        prop_assert!(s.depth(g) <= s.depth(f));
        prop_assert_eq!(s.simplify(g), g);
    }
}
