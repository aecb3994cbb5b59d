//! Preconditions of a subtree (Definition 5.6, as corrected in SEMANTICS.md).
//!
//! `pre(K)` is the propositional condition under which a tick of the root reaches
//! the subtree `K`:
//! - `pre(K, K) = true`;
//! - `pre(K, Q -> A) = pre(K, Q ? A) = pre(K, Q)` (K in the first child);
//! - `pre(K, A -> Q) = As & pre(K, Q)` (Q runs only after A succeeded; the
//!   authors' prototype wrongly used Q's success here);
//! - `pre(K, A ? Q) = Af & pre(K, Q)` (Q runs only after A failed);
//! - parallel operators and negation pass the precondition through.
//!
//! On an n-ary node folded left, `C1 -> ... -> Cn`, the child `Ci` is the second
//! operand of `(C1 -> ... -> C(i-1)) -> Ci`, whose success is `C1s & ... &
//! C(i-1)s`; so the precondition of a subtree of `Ci` gains exactly the successes
//! of its left siblings (failures, for a fallback). Beyond the paper, the
//! combinational decorators and [`Operator::Identity`] tick their child whenever
//! they are ticked and pass the precondition through, and `choose(m, A, B)` adds
//! `m` for A and `!m` for B.

use super::composition::{Composition, Operator, PartId, PartKind};
use crate::ltl::{F, Store};

/// The precondition of part `target` in `comp`: the conjunction, over every
/// ancestor of `target`, of what that ancestor requires before it ticks the
/// child on the way to `target`. It is relative to the topmost ancestor of
/// `target` (the root, for a part that belongs to the composition's tree).
pub fn pre(store: &mut Store, comp: &Composition, target: PartId) -> F {
    let route = comp.route(target);
    let mut conjuncts = Vec::new();
    for pair in route.windows(2) {
        window(store, comp, pair[0], pair[1], &mut conjuncts);
    }
    store.and(conjuncts)
}

/// What `parent` requires before it ticks its child `child`: the one step of
/// [`pre`] that `parent` contributes (the precondition of `child` relative to
/// `parent`).
pub fn pre_within(store: &mut Store, comp: &Composition, parent: PartId, child: PartId) -> F {
    let mut conjuncts = Vec::new();
    window(store, comp, parent, child, &mut conjuncts);
    store.and(conjuncts)
}

/// Push onto `conjuncts` what `parent` requires before it ticks `child`.
fn window(
    store: &mut Store,
    comp: &Composition,
    parent: PartId,
    child: PartId,
    conjuncts: &mut Vec<F>,
) {
    let part = comp.part(parent);
    let index = part
        .children
        .iter()
        .position(|&c| c == child)
        .expect("a part is among its parent's children");
    let left = &part.children[..index];
    let PartKind::Op(op) = part.kind else {
        unreachable!("a leaf has no children")
    };
    match op {
        Operator::Sequence => {
            conjuncts.extend(left.iter().map(|&c| comp.part(c).behavior.success));
        }
        Operator::Fallback => {
            conjuncts.extend(left.iter().map(|&c| comp.part(c).behavior.failure));
        }
        Operator::Choose { guard } => {
            conjuncts.push(if index == 0 { guard } else { store.not(guard) });
        }
        Operator::Recall { guard, recall } => {
            if recall.skips_child() {
                conjuncts.push(store.not(guard));
            }
        }
        Operator::IfThenElse => {
            let c = comp.part(part.children[0]).behavior;
            match index {
                1 => conjuncts.push(c.success),
                2 => conjuncts.push(c.failure),
                _ => {}
            }
        }
        Operator::Negation
        | Operator::ParallelSequence
        | Operator::ParallelFallback
        | Operator::ParallelMOfN { .. }
        | Operator::ParallelAll { .. }
        | Operator::ParallelThresholds { .. }
        | Operator::Wake { .. }
        | Operator::ForceSuccess
        | Operator::ForceFailure
        | Operator::KeepRunningUntilFailure
        | Operator::Identity => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behavior::{Behavior, condition};
    use crate::ltl::{FALSE, TRUE, parse};
    use crate::testing::propositionally_equivalent;

    fn p(store: &mut Store, src: &str) -> F {
        parse(store, src).unwrap_or_else(|e| panic!("{src}: {e}"))
    }

    fn leaf(c: &mut Composition, s: &mut Store, success: &str, failure: &str, g: &str) -> PartId {
        let b = Behavior::new(p(s, success), p(s, failure), p(s, g));
        c.leaf(b)
    }

    fn cond(c: &mut Composition, s: &mut Store, name: &str) -> PartId {
        let q = s.ap(name);
        let b = condition(s, q);
        c.leaf(b)
    }

    /// The Mars rover of Section VI, fixed (storm first) or failing (lowpower
    /// first). Returns the composition and the parts (GetData, SendData,
    /// Hibernate, UnfoldPanels).
    fn rover(s: &mut Store, fixed: bool) -> (Composition, [PartId; 4]) {
        let mut c = Composition::new();
        let branch = |c: &mut Composition, s: &mut Store, low: bool| {
            if low {
                let k = cond(c, s, "lowpower");
                let a = leaf(c, s, "false", "false", "charging & (day -> F !lowpower)");
                (c.apply(s, Operator::Sequence, vec![k, a]).unwrap(), a)
            } else {
                let k = cond(c, s, "storm");
                let a = leaf(c, s, "false", "false", "hibernating");
                (c.apply(s, Operator::Sequence, vec![k, a]).unwrap(), a)
            }
        };
        let (first, first_leaf) = branch(&mut c, s, !fixed);
        let (second, second_leaf) = branch(&mut c, s, fixed);
        let get = leaf(&mut c, s, "data", "false", "F data");
        let send = leaf(&mut c, s, "false", "!data", "F(sent & !data)");
        let third = c.apply(s, Operator::Sequence, vec![get, send]).unwrap();
        c.apply(s, Operator::Fallback, vec![first, second, third])
            .unwrap();
        let (hibernate, unfold) = if fixed {
            (first_leaf, second_leaf)
        } else {
            (second_leaf, first_leaf)
        };
        (c, [get, send, hibernate, unfold])
    }

    #[test]
    fn mars_rover_preconditions() {
        let mut s = Store::new();
        let (fixed, [get, send, hibernate, unfold]) = rover(&mut s, true);
        let pre_get = pre(&mut s, &fixed, get);
        let want = p(&mut s, "!storm & !lowpower");
        assert!(propositionally_equivalent(&s, pre_get, want));
        assert_eq!(pre_get, want, "the rover's pre(GetData) is exactly this");
        // SendData runs only after GetData succeeded: GetData's success, not
        // SendData's own (the prototype's bug would give `false` here).
        let pre_send = pre(&mut s, &fixed, send);
        let want = p(&mut s, "!storm & !lowpower & data");
        assert_eq!(pre_send, want);
        let send_success = fixed.part(send).behavior.success;
        let prototype = p(&mut s, "!storm & !lowpower");
        let prototype = s.and([prototype, send_success]);
        assert!(!propositionally_equivalent(&s, pre_send, prototype));
        let want = p(&mut s, "storm");
        assert_eq!(pre(&mut s, &fixed, hibernate), want);
        let want = p(&mut s, "!storm & lowpower");
        assert_eq!(pre(&mut s, &fixed, unfold), want);
        assert_eq!(pre(&mut s, &fixed, fixed.root()), TRUE);

        let (failing, [_, _, hibernate, unfold]) = rover(&mut s, false);
        let want = p(&mut s, "!lowpower & storm");
        assert_eq!(pre(&mut s, &failing, hibernate), want);
        let want = p(&mut s, "lowpower");
        assert_eq!(pre(&mut s, &failing, unfold), want);
    }

    /// The n-ary rule is the binary rule on the left fold.
    #[test]
    fn n_ary_rule_is_the_binary_rule_on_the_fold() {
        for op in [Operator::Sequence, Operator::Fallback] {
            let mut s = Store::new();
            let names = ["a", "b", "c", "d"];
            let mut flat = Composition::new();
            let ids: Vec<PartId> = names
                .iter()
                .map(|n| {
                    leaf(
                        &mut flat,
                        &mut s,
                        &format!("{n}_s"),
                        &format!("{n}_f"),
                        "true",
                    )
                })
                .collect();
            flat.apply(&mut s, op, ids.clone()).unwrap();
            let mut nested = Composition::new();
            let nids: Vec<PartId> = names
                .iter()
                .map(|n| {
                    leaf(
                        &mut nested,
                        &mut s,
                        &format!("{n}_s"),
                        &format!("{n}_f"),
                        "true",
                    )
                })
                .collect();
            let mut acc = nids[0];
            for &k in &nids[1..] {
                acc = nested.apply(&mut s, op, vec![acc, k]).unwrap();
            }
            for (i, (&f, &n)) in ids.iter().zip(&nids).enumerate() {
                let a = pre(&mut s, &flat, f);
                let b = pre(&mut s, &nested, n);
                assert_eq!(a, b, "{op:?} child {i}");
            }
            let third = pre(&mut s, &flat, ids[2]);
            let want = match op {
                Operator::Sequence => p(&mut s, "a_s & b_s"),
                _ => p(&mut s, "a_f & b_f"),
            };
            assert_eq!(third, want);
        }
    }

    #[test]
    fn pass_through_and_choice() {
        let mut s = Store::new();
        let mut c = Composition::new();
        let a = leaf(&mut c, &mut s, "a_s", "a_f", "true");
        let inv = c.apply(&mut s, Operator::Negation, vec![a]).unwrap();
        let b = leaf(&mut c, &mut s, "b_s", "b_f", "true");
        let par = c
            .apply(&mut s, Operator::ParallelSequence, vec![inv, b])
            .unwrap();
        let d = leaf(&mut c, &mut s, "d_s", "d_f", "true");
        let m = s.ap("m");
        let ch = c
            .apply(&mut s, Operator::Choose { guard: m }, vec![d, par])
            .unwrap();
        let e = leaf(&mut c, &mut s, "e_s", "e_f", "true");
        let top = c.apply(&mut s, Operator::Fallback, vec![e, ch]).unwrap();
        c.apply(&mut s, Operator::ForceSuccess, vec![top]).unwrap();
        let want = p(&mut s, "e_f & !m");
        assert_eq!(pre(&mut s, &c, a), want);
        assert_eq!(pre(&mut s, &c, b), want);
        let want = p(&mut s, "e_f & m");
        assert_eq!(pre(&mut s, &c, d), want);
        assert_eq!(pre(&mut s, &c, e), TRUE);
        // A sequence after a leaf that never succeeds is never reached.
        let mut c = Composition::new();
        let never = leaf(&mut c, &mut s, "false", "x", "true");
        let after = leaf(&mut c, &mut s, "y", "false", "true");
        c.apply(&mut s, Operator::Sequence, vec![never, after])
            .unwrap();
        assert_eq!(pre(&mut s, &c, after), FALSE);
    }
}
