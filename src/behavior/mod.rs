//! Behaviors and the operators that compose them (SEMANTICS.md, "Operators").
//!
//! A [`Behavior`] is the triple `(success, failure, guarantee)` of Biggar &
//! Zamani's Definition 4.4: `success` and `failure` are propositional, mutually
//! exclusive formulas (the tree returns SUCCESS, resp. FAILURE, exactly when they
//! hold); `guarantee` is an LTL formula that holds from every instant at which the
//! tree is ticked and returns RUNNING. Control-flow nodes are operators on
//! behaviors; every function here builds the composed formulas in the caller's
//! [`Store`] and is exactly the row of SEMANTICS.md's table it is named after.
//!
//! The binary operators are associative, so an n-ary node is any bracketing
//! of them: the parallel ones fold left (`A => B => C` is `(A => B) => C`),
//! [`sequence_all`] and [`fallback_all`] bracket as a balanced tree (each
//! child's formulas then enter O(log n) junctions, not O(n)).
//!
//! Submodules: [`composition`] records *how* a behavior was composed (an operator
//! tree), and [`pre`] computes preconditions of subtrees on that record.

pub mod composition;
pub mod pre;

use crate::ltl::{F, FALSE, Store, TRUE};

/// `(success, failure, guarantee)`: what a (sub)tree returns and what it
/// guarantees while RUNNING. The formulas live in a caller-supplied [`Store`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Behavior {
    /// Propositional: the tree returns SUCCESS exactly when this holds.
    pub success: F,
    /// Propositional: the tree returns FAILURE exactly when this holds. Must be
    /// inconsistent with `success`.
    pub failure: F,
    /// LTL: holds from every instant at which the tree returns RUNNING.
    pub guarantee: F,
    /// LTL: what the hidden state of the tree's stateful nodes satisfies on
    /// every run, whether or not the tree is ticked: initial values and
    /// transition constraints `G (X m <-> next_m)` (SEMANTICS.md, "Beyond the
    /// paper"). `true` for the paper's reactive trees and for contracts.
    pub state: F,
}

impl Behavior {
    /// The behavior `(success, failure, guarantee)`.
    pub fn new(success: F, failure: F, guarantee: F) -> Self {
        Behavior {
            success,
            failure,
            guarantee,
            state: TRUE,
        }
    }

    /// The same behavior with `state` conjoined to its state constraint.
    pub fn constrained(self, store: &mut Store, state: F) -> Self {
        Behavior {
            state: store.and2(self.state, state),
            ..self
        }
    }

    /// Whether it keeps hidden state (its state constraint is not `true`).
    pub fn is_stateful(&self) -> bool {
        self.state != TRUE
    }

    /// The formula of its logical runs, `G(s | f | g) & state` (Definition
    /// 4.6, with the state constraint of BehaviorTree.CPP's stateful nodes).
    pub fn logical_runs(&self, store: &mut Store) -> F {
        let any = store.or([self.success, self.failure, self.guarantee]);
        let runs = store.globally(any);
        store.and2(runs, self.state)
    }

    /// `!s & !f`: the tree returns RUNNING when ticked.
    pub fn running(&self, store: &mut Store) -> F {
        let ns = store.not(self.success);
        let nf = store.not(self.failure);
        store.and([ns, nf])
    }

    /// Whether success and failure are both propositional (a well-formed
    /// behavior; their disjointness needs a solver and is checked elsewhere).
    pub fn is_propositional(&self, store: &Store) -> bool {
        store.is_propositional(self.success) && store.is_propositional(self.failure)
    }

    /// The three formulas in Spot syntax, for reports and tests.
    pub fn to_text(&self, store: &Store) -> [String; 3] {
        [
            store.to_text(self.success),
            store.to_text(self.failure),
            store.to_text(self.guarantee),
        ]
    }
}

/// The conjunction of the state constraints of `parts`: an operator keeps
/// every child's hidden state as it is.
fn states(store: &mut Store, parts: &[Behavior]) -> F {
    store.and(parts.iter().map(|b| b.state))
}

/// `b` with the state constraints of `parts` conjoined.
fn keeping(store: &mut Store, b: Behavior, parts: &[Behavior]) -> Behavior {
    let st = states(store, parts);
    b.constrained(store, st)
}

/// The condition over `p`: `(p, !p, true)`. `p` should be propositional.
pub fn condition(store: &mut Store, p: F) -> Behavior {
    let np = store.not(p);
    Behavior::new(p, np, TRUE)
}

/// Negation `~B` (Inverter): `(f, s, g)`, success and failure swapped, the
/// guarantee unchanged. (The authors' prototype negated both instead; that is
/// right only for conditions.)
pub fn negation(b: Behavior) -> Behavior {
    Behavior {
        success: b.failure,
        failure: b.success,
        ..b
    }
}

/// Sequence `A -> B`: `s = As & Bs`, `f = Af | (As & Bf)`,
/// `g = (!Af & !As & Ag) | (As & !Bf & !Bs & Bg)`.
pub fn sequence(store: &mut Store, a: Behavior, b: Behavior) -> Behavior {
    let success = store.and([a.success, b.success]);
    let as_bf = store.and([a.success, b.failure]);
    let failure = store.or([a.failure, as_bf]);
    let a_running = a.running(store);
    let a_runs = store.and([a_running, a.guarantee]);
    let b_running = b.running(store);
    let b_runs = store.and([a.success, b_running, b.guarantee]);
    let guarantee = store.or([a_runs, b_runs]);
    keeping(store, Behavior::new(success, failure, guarantee), &[a, b])
}

/// Fallback `A ? B`, which is `~(~A -> ~B)`: `s = As | (Af & Bs)`,
/// `f = Af & Bf`, `g = (!As & !Af & Ag) | (Af & !Bs & !Bf & Bg)`.
///
/// Built from its expansion (not through [`negation`] and [`sequence`]) so that
/// the duality tests compare two independent constructions.
pub fn fallback(store: &mut Store, a: Behavior, b: Behavior) -> Behavior {
    let af_bs = store.and([a.failure, b.success]);
    let success = store.or([a.success, af_bs]);
    let failure = store.and([a.failure, b.failure]);
    let a_running = a.running(store);
    let a_runs = store.and([a_running, a.guarantee]);
    let b_running = b.running(store);
    let b_runs = store.and([a.failure, b_running, b.guarantee]);
    let guarantee = store.or([a_runs, b_runs]);
    keeping(store, Behavior::new(success, failure, guarantee), &[a, b])
}

/// Parallel sequence `A => B` (both ticked; succeeds when both succeed, fails
/// when either fails): `s = As & Bs`, `f = Af | Bf`,
/// `g = (!As & Bs & Ag) | (As & !Bs & Bg) | (!As & !Bs & Ag & Bg)`.
pub fn parallel_sequence(store: &mut Store, a: Behavior, b: Behavior) -> Behavior {
    let success = store.and([a.success, b.success]);
    let failure = store.or([a.failure, b.failure]);
    let nas = store.not(a.success);
    let nbs = store.not(b.success);
    let only_a = store.and([nas, b.success, a.guarantee]);
    let only_b = store.and([a.success, nbs, b.guarantee]);
    let both = store.and([nas, nbs, a.guarantee, b.guarantee]);
    let guarantee = store.or([only_a, only_b, both]);
    keeping(store, Behavior::new(success, failure, guarantee), &[a, b])
}

/// Parallel fallback `A ?? B`, which is `~(~A => ~B)`: `s = As | Bs`,
/// `f = Af & Bf`, `g = (!Af & Bf & Ag) | (Af & !Bf & Bg) | (!Af & !Bf & Ag & Bg)`.
///
/// Built from its expansion, like [`fallback`].
pub fn parallel_fallback(store: &mut Store, a: Behavior, b: Behavior) -> Behavior {
    let success = store.or([a.success, b.success]);
    let failure = store.and([a.failure, b.failure]);
    let naf = store.not(a.failure);
    let nbf = store.not(b.failure);
    let only_a = store.and([naf, b.failure, a.guarantee]);
    let only_b = store.and([a.failure, nbf, b.guarantee]);
    let both = store.and([naf, nbf, a.guarantee, b.guarantee]);
    let guarantee = store.or([only_a, only_b, both]);
    keeping(store, Behavior::new(success, failure, guarantee), &[a, b])
}

fn fold_left(
    store: &mut Store,
    children: &[Behavior],
    op: fn(&mut Store, Behavior, Behavior) -> Behavior,
) -> Option<Behavior> {
    let (&first, rest) = children.split_first()?;
    Some(rest.iter().fold(first, |acc, &b| op(store, acc, b)))
}

/// `op` over `children` bracketed as a balanced tree: for an associative
/// operator the same behavior as the left fold, but each child's formulas
/// enter O(log n) junctions instead of O(n) (a left fold of n children
/// builds junctions of 1, 2, ..., n operands, which the store flattens,
/// hashes and sorts: quadratic, 5 s of lowering a 3,000-leaf
/// ReactiveFallback), and the formulas stay O(log n) deep.
fn fold_balanced(
    store: &mut Store,
    children: &[Behavior],
    op: fn(&mut Store, Behavior, Behavior) -> Behavior,
) -> Option<Behavior> {
    match children {
        [] => None,
        [one] => Some(*one),
        _ => {
            let (left, right) = children.split_at(children.len() / 2);
            let l = fold_balanced(store, left, op)?;
            let r = fold_balanced(store, right, op)?;
            Some(op(store, l, r))
        }
    }
}

/// `C1 -> C2 -> ... -> Cn` (associative: bracketed as a balanced tree);
/// `None` for no children.
pub fn sequence_all(store: &mut Store, children: &[Behavior]) -> Option<Behavior> {
    fold_balanced(store, children, sequence)
}

/// `C1 ? C2 ? ... ? Cn` (associative: bracketed as a balanced tree); `None`
/// for no children.
pub fn fallback_all(store: &mut Store, children: &[Behavior]) -> Option<Behavior> {
    fold_balanced(store, children, fallback)
}

/// `C1 => C2 => ... => Cn`, folded left; `None` for no children.
pub fn parallel_sequence_all(store: &mut Store, children: &[Behavior]) -> Option<Behavior> {
    fold_left(store, children, parallel_sequence)
}

/// `C1 ?? C2 ?? ... ?? Cn`, folded left; `None` for no children.
pub fn parallel_fallback_all(store: &mut Store, children: &[Behavior]) -> Option<Behavior> {
    fold_left(store, children, parallel_fallback)
}

/// A Parallel node with N = `children.len()` children and success threshold `m`
/// (SUCCESS when at least `m` children succeed, FAILURE when at least `N - m + 1`
/// fail), by Lemma 4.17: the `??`-composition, over every `m`-element subset of
/// the children (in lexicographic order of indices), of the `=>`-composition of
/// that subset, all folded left. `None` unless `1 <= m <= N`.
///
/// The formula grows with the binomial coefficient `C(N, m)`.
pub fn parallel_m_of_n(store: &mut Store, children: &[Behavior], m: usize) -> Option<Behavior> {
    let n = children.len();
    if m == 0 || m > n {
        return None;
    }
    let mut acc: Option<Behavior> = None;
    // Indices of the current subset, advanced in lexicographic order.
    let mut idx: Vec<usize> = (0..m).collect();
    loop {
        let subset: Vec<Behavior> = idx.iter().map(|&i| children[i]).collect();
        let conj = parallel_sequence_all(store, &subset).expect("m >= 1");
        acc = Some(match acc {
            None => conj,
            Some(prev) => parallel_fallback(store, prev, conj),
        });
        // Next combination: the rightmost index that can still move.
        let Some(k) = (0..m).rev().find(|&k| idx[k] < n - m + k) else {
            break;
        };
        idx[k] += 1;
        for j in k + 1..m {
            idx[j] = idx[j - 1] + 1;
        }
    }
    acc
}

/// BehaviorTree.CPP's `ParallelAll` on one tick (`parallel_all_node.cpp`):
/// every child is ticked (the caller wraps the finished ones, which are
/// recalled instead), and the node completes when every child has: FAILURE
/// when at least `max_failures` of them failed, SUCCESS otherwise; while one
/// runs it returns RUNNING, and every running child's guarantee holds.
/// `s = D & !K`, `f = D & K`, `g = ⋀ (Cs | Cf | Cg)`, with `D = ⋀ (Cs | Cf)`
/// and `K` = "at least `max_failures` of the `Cf`". `None` without children.
pub fn parallel_all(
    store: &mut Store,
    children: &[Behavior],
    max_failures: usize,
) -> Option<Behavior> {
    if children.is_empty() {
        return None;
    }
    let done: Vec<F> = children
        .iter()
        .map(|c| store.or([c.success, c.failure]))
        .collect();
    let all_done = store.and(done);
    let failures: Vec<F> = children.iter().map(|c| c.failure).collect();
    let enough = at_least(store, max_failures, &failures);
    let not_enough = store.not(enough);
    let success = store.and([all_done, not_enough]);
    let failure = store.and([all_done, enough]);
    let guarantee = running_guarantees(store, children);
    Some(keeping(
        store,
        Behavior::new(success, failure, guarantee),
        children,
    ))
}

/// BehaviorTree.CPP 4's `Parallel` on one tick, over children that are
/// each ticked or recalled (`parallel_node.cpp`; the caller wraps the
/// finished children, recalled with their results, and the ones its early
/// return leaves unticked, recalled as RUNNING): SUCCESS at `m` successes;
/// else FAILURE at exactly `failures` failures (the code compares with
/// `==`, which matters for 0), or once more than `N - m` failed (success is
/// out of reach); else RUNNING, with every running child's guarantee. `s =
/// S`, `f = !S & (K | L)`, `g = ⋀ (Cs | Cf | Cg)`, with `S` = "at least `m`
/// of the `Cs`", `K` = "exactly `failures` of the `Cf`", `L` = "at least `N
/// - m + 1` of the `Cf`". `None` unless `1 <= m <= N`.
pub fn parallel_thresholds(
    store: &mut Store,
    children: &[Behavior],
    m: usize,
    failures: usize,
) -> Option<Behavior> {
    let n = children.len();
    if m == 0 || m > n {
        return None;
    }
    let successes: Vec<F> = children.iter().map(|c| c.success).collect();
    let fails: Vec<F> = children.iter().map(|c| c.failure).collect();
    let success = at_least(store, m, &successes);
    let threshold = exactly(store, failures, &fails);
    let hopeless = at_least(store, n - m + 1, &fails);
    let not_success = store.not(success);
    let failed = store.or([threshold, hopeless]);
    let failure = store.and([not_success, failed]);
    let guarantee = running_guarantees(store, children);
    Some(keeping(
        store,
        Behavior::new(success, failure, guarantee),
        children,
    ))
}

/// BehaviorTree.CPP 4's wake-up (`sequence_node.cpp` with `asynch_`,
/// `sequence_with_memory_node.cpp`, `fallback_node.cpp`): in a sequence
/// (`on_success`), a child that succeeded lets the parent go on only if it
/// was RUNNING before (`was_running`); one that was IDLE makes the parent
/// return RUNNING (its guarantee: the child's success). So
/// `(Cs & w, Cf, Cg | Cs & !w)`, and dually `(Cs, Cf & w, Cg | Cf & !w)`.
pub fn wake(store: &mut Store, c: Behavior, was_running: F, on_success: bool) -> Behavior {
    let not_w = store.not(was_running);
    let (go, stop) = if on_success {
        (c.success, c.failure)
    } else {
        (c.failure, c.success)
    };
    let go_on = store.and2(go, was_running);
    let woken = store.and2(go, not_w);
    let guarantee = store.or2(c.guarantee, woken);
    let (success, failure) = if on_success {
        (go_on, stop)
    } else {
        (stop, go_on)
    };
    Behavior {
        success,
        failure,
        guarantee,
        state: c.state,
    }
}

/// Every running child's guarantee: `⋀ (Cs | Cf | Cg)` (the guarantee of a
/// parallel node whose children are all ticked or recalled).
fn running_guarantees(store: &mut Store, children: &[Behavior]) -> F {
    let each: Vec<F> = children
        .iter()
        .map(|c| store.or([c.success, c.failure, c.guarantee]))
        .collect();
    store.and(each)
}

/// "At least `k` of `xs` hold", as a formula of size `O(k * xs.len())`
/// (`at[j]` after `i` elements: at least `j` of the first `i`).
pub fn at_least(store: &mut Store, k: usize, xs: &[F]) -> F {
    let mut at = vec![FALSE; k + 1];
    at[0] = TRUE;
    for &x in xs {
        for j in (1..=k).rev() {
            let with = store.and([x, at[j - 1]]);
            at[j] = store.or([at[j], with]);
        }
    }
    at[k]
}

/// "Exactly `k` of `xs` hold".
pub fn exactly(store: &mut Store, k: usize, xs: &[F]) -> F {
    let enough = at_least(store, k, xs);
    let more = at_least(store, k + 1, xs);
    let not_more = store.not(more);
    store.and2(enough, not_more)
}

/// ForceSuccess: `(Bs | Bf, false, Bg)`.
pub fn force_success(store: &mut Store, b: Behavior) -> Behavior {
    let done = store.or([b.success, b.failure]);
    Behavior {
        success: done,
        failure: FALSE,
        ..b
    }
}

/// ForceFailure: `(false, Bs | Bf, Bg)`.
pub fn force_failure(store: &mut Store, b: Behavior) -> Behavior {
    let done = store.or([b.success, b.failure]);
    Behavior {
        success: FALSE,
        failure: done,
        ..b
    }
}

/// The AlwaysSuccess leaf: `(true, false, true)`.
pub fn always_success() -> Behavior {
    Behavior::new(TRUE, FALSE, TRUE)
}

/// The AlwaysFailure leaf: `(false, true, true)`.
pub fn always_failure() -> Behavior {
    Behavior::new(FALSE, TRUE, TRUE)
}

/// KeepRunningUntilFailure: `(false, Bf, Bs | Bg)` (a child's SUCCESS becomes
/// RUNNING).
pub fn keep_running_until_failure(store: &mut Store, b: Behavior) -> Behavior {
    let g = store.or([b.success, b.guarantee]);
    Behavior {
        success: FALSE,
        guarantee: g,
        ..b
    }
}

/// Guarded choice on the proposition `m` (which the caller makes fresh): "A or B,
/// depending on memory we do not track":
/// `((m & As) | (!m & Bs), (m & Af) | (!m & Bf), (m & Ag) | (!m & Bg))`.
pub fn choose(store: &mut Store, m: F, a: Behavior, b: Behavior) -> Behavior {
    let nm = store.not(m);
    let mut pick = |x: F, y: F| {
        let l = store.and([m, x]);
        let r = store.and([nm, y]);
        store.or([l, r])
    };
    let success = pick(a.success, b.success);
    let failure = pick(a.failure, b.failure);
    let guarantee = pick(a.guarantee, b.guarantee);
    keeping(store, Behavior::new(success, failure, guarantee), &[a, b])
}

/// The behavior of [`composition::Operator::Recall`]: `choose(guard, K, b)`
/// where `K` is the constant behavior `recall` stands for (for
/// [`composition::Recall::RunningAsSuccess`], `K = (!Bf, Bf, false)`: the
/// child ticked, its RUNNING taken for SUCCESS).
pub fn recall(store: &mut Store, guard: F, recall: composition::Recall, b: Behavior) -> Behavior {
    use composition::Recall as R;
    let k = match recall {
        R::Success => always_success(),
        R::Failure => always_failure(),
        R::Running => Behavior::new(FALSE, FALSE, TRUE),
        R::Outcome { success } => condition(store, success),
        R::Any { success, failure } => unconstrained(store, success, failure),
        R::RunningAsSuccess => {
            let nf = store.not(b.failure);
            Behavior::new(nf, b.failure, FALSE)
        }
    };
    choose(store, guard, k, b)
}

/// BehaviorTree.CPP's `IfThenElse` on one tick, condition `c`, branches `t`
/// and `e`: `s = Cs & Ts | Cf & Es`, `f = Cs & Tf | Cf & Ef`,
/// `g = (!Cs & !Cf & Cg) | (Cs & !Ts & !Tf & Tg) | (Cf & !Es & !Ef & Eg)`.
pub fn if_then_else(store: &mut Store, c: Behavior, t: Behavior, e: Behavior) -> Behavior {
    let cs_ts = store.and([c.success, t.success]);
    let cf_es = store.and([c.failure, e.success]);
    let success = store.or([cs_ts, cf_es]);
    let cs_tf = store.and([c.success, t.failure]);
    let cf_ef = store.and([c.failure, e.failure]);
    let failure = store.or([cs_tf, cf_ef]);
    let c_running = c.running(store);
    let c_runs = store.and([c_running, c.guarantee]);
    let t_running = t.running(store);
    let t_runs = store.and([c.success, t_running, t.guarantee]);
    let e_running = e.running(store);
    let e_runs = store.and([c.failure, e_running, e.guarantee]);
    let guarantee = store.or([c_runs, t_runs, e_runs]);
    keeping(
        store,
        Behavior::new(success, failure, guarantee),
        &[c, t, e],
    )
}

/// A behavior that claims nothing: `(s, f & !s, true)` over the (fresh)
/// propositional `s` and `f`. Every outcome is possible at every instant.
pub fn unconstrained(store: &mut Store, s: F, f: F) -> Behavior {
    let ns = store.not(s);
    let failure = store.and([f, ns]);
    Behavior::new(s, failure, TRUE)
}

#[cfg(test)]
mod tests;
