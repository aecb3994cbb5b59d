//! The symbolic engine against the explicit one on thousands of seeded random
//! formulas: the same verdict every time, and every symbolic witness satisfies
//! the formula (checked by `satisfiable_with`, and once more here).

use btltl::decide::symbolic::{Config, SymbolicWith};
use btltl::decide::{Explicit, Limits, Symbolic, Verdict, lasso_text, satisfiable_with};
use btltl::ltl::{F, Store, evaluate};

/// SplitMix64: a small, seedable generator, so every run sees the same
/// formulas and a failure can be replayed from its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A random formula over `aps` propositions with about `size` operators,
/// using every operator of the syntax.
fn random_formula(s: &mut Store, rng: &mut Rng, aps: usize, size: u32) -> F {
    if size == 0 || rng.below(8) == 0 {
        return match rng.below(12) {
            0 => s.tt(),
            1 => s.ff(),
            _ => {
                let name = format!("p{}", rng.below(aps as u64));
                s.ap(&name)
            }
        };
    }
    let unary = rng.below(3) == 0;
    if unary {
        let a = random_formula(s, rng, aps, size - 1);
        match rng.below(4) {
            0 => s.not(a),
            1 => s.next(a),
            2 => s.finally(a),
            _ => s.globally(a),
        }
    } else {
        let left = rng.below(size as u64) as u32;
        let a = random_formula(s, rng, aps, left);
        let b = random_formula(s, rng, aps, size - 1 - left);
        match rng.below(10) {
            0 => s.and2(a, b),
            1 => s.or2(a, b),
            2 => s.implies(a, b),
            3 => s.equiv(a, b),
            4 => s.xor(a, b),
            5 => s.until(a, b),
            6 => s.release(a, b),
            7 => s.weak_until(a, b),
            8 => s.strong_release(a, b),
            _ => {
                let na = s.not(a);
                s.and2(na, b)
            }
        }
    }
}

/// The shape behavior trees give: `G(` guarded guarantees `)` with more
/// `G`/`F` constraints, each part random and small.
fn bt_shaped(s: &mut Store, rng: &mut Rng, aps: usize) -> F {
    let cases = 2 + rng.below(3);
    let mut disjuncts = Vec::new();
    for _ in 0..cases {
        let guard = random_formula(s, rng, aps, 1);
        let guarantee = random_formula(s, rng, aps, 2);
        disjuncts.push(s.and2(guard, guarantee));
    }
    let body = s.or(disjuncts);
    let mut conjuncts = vec![s.globally(body)];
    for _ in 0..1 + rng.below(3) {
        let g = random_formula(s, rng, aps, 2);
        conjuncts.push(match rng.below(4) {
            0 => s.globally(g),
            1 => s.finally(g),
            2 => {
                let fg = s.finally(g);
                s.globally(fg)
            }
            _ => {
                let gg = s.globally(g);
                s.finally(gg)
            }
        });
    }
    s.and(conjuncts)
}

/// Decide `f` with both engines; panic with the seed on any difference.
fn compare(s: &mut Store, f: F, what: &str) -> bool {
    let limits = Limits::default();
    let text = s.to_text(f);
    let explicit = satisfiable_with(&Explicit, s, f, &limits)
        .unwrap_or_else(|e| panic!("{what}: explicit failed on {text}: {e}"));
    let symbolic = satisfiable_with(&Symbolic, s, f, &limits)
        .unwrap_or_else(|e| panic!("{what}: symbolic failed on {text}: {e}"));
    assert_eq!(
        explicit.verdict.is_sat(),
        symbolic.verdict.is_sat(),
        "{what}: verdicts differ on {text}"
    );
    // The fair states sought among all states (the forward search abandoned
    // at once), as on large tree obligations.
    let unreached = SymbolicWith(Config {
        reach_nodes: 0,
        ..Config::default()
    });
    let everywhere = satisfiable_with(&unreached, s, f, &limits)
        .unwrap_or_else(|e| panic!("{what}: symbolic from every state failed on {text}: {e}"));
    assert_eq!(
        explicit.verdict.is_sat(),
        everywhere.verdict.is_sat(),
        "{what}: verdicts differ on {text} with the fixpoint from every state"
    );
    if let Verdict::Sat(lasso) = &everywhere.verdict {
        assert!(
            evaluate(s, f, lasso),
            "{what}: witness {} (from every state) does not satisfy {text}",
            lasso_text(s, lasso)
        );
    }
    if let Verdict::Sat(lasso) = &symbolic.verdict {
        assert!(!lasso.cycle.is_empty(), "{what}: empty cycle");
        assert!(
            evaluate(s, f, lasso),
            "{what}: witness {} does not satisfy {text}",
            lasso_text(s, lasso)
        );
    }
    symbolic.verdict.is_sat()
}

#[test]
fn symbolic_agrees_with_explicit_on_random_formulas() {
    let (mut sat, mut unsat) = (0, 0);
    for seed in 0..5000u64 {
        let mut rng = Rng(seed);
        let mut s = Store::new();
        let aps = 1 + rng.below(4) as usize;
        let size = 2 + rng.below(19) as u32;
        let f = random_formula(&mut s, &mut rng, aps, size);
        if compare(&mut s, f, &format!("seed {seed}")) {
            sat += 1;
        } else {
            unsat += 1;
        }
    }
    eprintln!("random formulas: {sat} sat, {unsat} unsat");
    // Both verdicts must be well represented, or the comparison proves little.
    assert!(sat > 500 && unsat > 300, "{sat} sat, {unsat} unsat");
}

#[test]
fn symbolic_agrees_with_explicit_on_behavior_tree_shapes() {
    let (mut sat, mut unsat) = (0, 0);
    for seed in 0..1500u64 {
        let mut rng = Rng(seed ^ 0x5eed_0000);
        let mut s = Store::new();
        let aps = 2 + rng.below(3) as usize;
        let f = bt_shaped(&mut s, &mut rng, aps);
        if compare(&mut s, f, &format!("bt seed {seed}")) {
            sat += 1;
        } else {
            unsat += 1;
        }
    }
    eprintln!("behavior-tree shapes: {sat} sat, {unsat} unsat");
    assert!(sat > 200 && unsat > 200, "{sat} sat, {unsat} unsat");
}
