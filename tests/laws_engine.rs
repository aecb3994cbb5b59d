//! Laws checked with the LTL engine itself, over random formulas and random
//! behaviors: each is a satisfiability question whose answer is known, so an
//! engine bug (or a wrong law) makes a test fail.

use btltl::behavior::{self, Behavior};
use btltl::decide::{Limits, Verdict, satisfiable};
use btltl::ltl::random::{FormulaGen, OpSet, Rng};
use btltl::ltl::{F, Store, evaluate};

fn sat(store: &mut Store, f: F) -> Verdict {
    satisfiable(store, f, &Limits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", store.to_text(f)))
        .verdict
}

fn valid(store: &mut Store, f: F) -> bool {
    let nf = store.not(f);
    !sat(store, nf).is_sat()
}

fn equivalent(store: &mut Store, a: F, b: F) -> bool {
    let e = store.equiv(a, b);
    valid(store, e)
}

#[test]
fn contradiction_is_unsat_and_witnesses_survive_rewriting() {
    let mut rng = Rng::new(0xB7);
    let mut sats = 0;
    for i in 0..600 {
        let mut s = Store::new();
        let g = FormulaGen::new(3, 4 + i % 14, OpSet::Full);
        let f = g.generate(&mut s, &mut rng);
        let nf = s.not(f);
        let both = s.and2(f, nf);
        assert!(!sat(&mut s, both).is_sat(), "{} & !it", s.to_text(f));
        let simple = s.simplify(f);
        let nnf = s.nnf(f);
        let v = sat(&mut s, f);
        assert_eq!(
            v.is_sat(),
            sat(&mut s, simple).is_sat(),
            "simplify: {}",
            s.to_text(f)
        );
        assert_eq!(
            v.is_sat(),
            sat(&mut s, nnf).is_sat(),
            "nnf: {}",
            s.to_text(f)
        );
        if let Verdict::Sat(w) = v {
            sats += 1;
            assert!(
                evaluate(&s, simple, &w),
                "witness of {} vs simplified",
                s.to_text(f)
            );
            assert!(evaluate(&s, nnf, &w), "witness of {} vs NNF", s.to_text(f));
        }
    }
    assert!(sats > 100, "too few satisfiable samples: {sats}");
}

#[test]
fn temporal_dualities_are_valid() {
    let mut rng = Rng::new(0xD0A1);
    for i in 0..300 {
        let mut s = Store::new();
        let g = FormulaGen::new(3, 2 + i % 8, OpSet::Full);
        let a = g.generate(&mut s, &mut rng);
        let b = g.generate(&mut s, &mut rng);
        let (na, nb) = (s.not(a), s.not(b));
        // F a == !G !a
        let fa = s.finally(a);
        let gna = s.globally(na);
        let not_gna = s.not(gna);
        assert!(equivalent(&mut s, fa, not_gna), "F/G: {}", s.to_text(a));
        // a U b == !(!a R !b)
        let u = s.until(a, b);
        let r = s.release(na, nb);
        let not_r = s.not(r);
        assert!(
            equivalent(&mut s, u, not_r),
            "U/R: {} {}",
            s.to_text(a),
            s.to_text(b)
        );
        // a W b == !(!a M !b)
        let w = s.weak_until(a, b);
        let m = s.strong_release(na, nb);
        let not_m = s.not(m);
        assert!(
            equivalent(&mut s, w, not_m),
            "W/M: {} {}",
            s.to_text(a),
            s.to_text(b)
        );
    }
}

#[test]
fn a_wrong_law_is_refuted() {
    let mut s = Store::new();
    let a = s.ap("a");
    let fa = s.finally(a);
    let gfa = s.globally(fa);
    let gfa_f = s.finally(gfa);
    let fga = {
        let ga = s.globally(a);
        s.finally(ga)
    };
    assert!(!equivalent(&mut s, gfa_f, fga), "F G F a is not F G a");
}

fn random_behavior(s: &mut Store, rng: &mut Rng) -> Behavior {
    let prop = FormulaGen::new(3, 3, OpSet::Propositional);
    let temporal = FormulaGen::new(3, 4, OpSet::Full);
    let a = prop.generate(s, rng);
    let b = prop.generate(s, rng);
    let na = s.not(a);
    // Disjoint by construction.
    let failure = s.and2(na, b);
    let g = temporal.generate(s, rng);
    Behavior::new(a, failure, g)
}

/// Equal as behaviors: success and failure equivalent, the same logical runs.
fn same_behavior(s: &mut Store, x: Behavior, y: Behavior) -> bool {
    let lx = x.logical_runs(s);
    let ly = y.logical_runs(s);
    equivalent(s, x.success, y.success)
        && equivalent(s, x.failure, y.failure)
        && equivalent(s, lx, ly)
}

#[test]
fn algebra_laws_hold_as_equivalences_of_behaviors() {
    let mut rng = Rng::new(0x5E9);
    for _ in 0..120 {
        let mut s = Store::new();
        let a = random_behavior(&mut s, &mut rng);
        let b = random_behavior(&mut s, &mut rng);
        let c = random_behavior(&mut s, &mut rng);
        // Duality (Lemma 4.18): ~(A -> B) = ~A ? ~B.
        let lhs = behavior::sequence(&mut s, a, b);
        let lhs = behavior::negation(lhs);
        let rhs = behavior::fallback(&mut s, behavior::negation(a), behavior::negation(b));
        assert!(same_behavior(&mut s, lhs, rhs), "duality");
        // Associativity of sequence and fallback.
        for op in [behavior::sequence, behavior::fallback] {
            let ab = op(&mut s, a, b);
            let left = op(&mut s, ab, c);
            let bc = op(&mut s, b, c);
            let right = op(&mut s, a, bc);
            assert!(same_behavior(&mut s, left, right), "associativity");
        }
        // Commutativity of the parallel operators.
        for op in [behavior::parallel_sequence, behavior::parallel_fallback] {
            let ab = op(&mut s, a, b);
            let ba = op(&mut s, b, a);
            assert!(same_behavior(&mut s, ab, ba), "commutativity");
        }
    }
}

#[test]
fn the_law_check_catches_a_non_law() {
    // Sequence is not commutative: some pair of behaviors tells them apart.
    let mut rng = Rng::new(0xBAD);
    let mut told_apart = false;
    for _ in 0..40 {
        let mut s = Store::new();
        let a = random_behavior(&mut s, &mut rng);
        let b = random_behavior(&mut s, &mut rng);
        let ab = behavior::sequence(&mut s, a, b);
        let ba = behavior::sequence(&mut s, b, a);
        if !same_behavior(&mut s, ab, ba) {
            told_apart = true;
            break;
        }
    }
    assert!(told_apart);
}
