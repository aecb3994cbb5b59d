//! LTL → TGBA, on the fly, with symbolic (BDD) transition relations.
//!
//! The construction is Couvreur's (FM'99), as in Spot's `ltl2tgba_fm`. A state is a
//! set of NNF formulas ("obligations") that must all hold from here on. Each
//! obligation `f` has a BDD `tr(f)` over three kinds of variables:
//!
//! * atomic propositions — what the current letter must satisfy;
//! * `next(g)` — "`g` must hold from the next instant", the successor's obligations;
//! * `promise(b)` — "an eventuality waiting for `b` is postponed on this edge".
//!
//! `tr(a U b) = tr(b) | (tr(a) & next(a U b) & promise(b))`, and so on for each
//! operator. The transition relation of a state is the conjunction of its
//! obligations' BDDs; it is never expanded into disjunctive normal form.
//! Propositions come first in the variable order, so the diagram splits into a
//! propositional top (which letters) and a bottom that is a monotone function of
//! the `next`/`promise` variables (which successors, with which promises). Each
//! path to `true` in a bottom node is one edge, with unconstrained variables left
//! false — the weakest successor and the fewest promises. An edge belongs to the
//! acceptance set of eventuality `b` when it does not promise `b`.
//!
//! Every edge found is a genuine edge of the full automaton, and for every letter
//! and every edge of the full automaton some found edge reads that letter with a
//! subset of its obligations and of its promises. A state with fewer obligations
//! accepts more words, and fewer promises means more acceptance marks, so the
//! language is that of the formula.

use super::DecideError;
use super::automaton::{Edge, Marks, OnTheFly, StateId};
use super::limits::Budget;
use crate::bdd::{Bdd, Manager, Var};
use crate::ltl::{F, Node, Store, TRUE};
use rustc_hash::FxHashMap;
use std::rc::Rc;

/// What a BDD variable stands for.
#[derive(Copy, Clone, Debug)]
enum VarRole {
    Prop(u32),
    Next(F),
    Promise(usize),
}

pub struct Tableau<'a> {
    store: &'a mut Store,
    mgr: Manager,
    roles: Vec<VarRole>,
    prop_vars: usize,
    ap_var: FxHashMap<u32, Var>,
    next_var: FxHashMap<F, Var>,
    promise_var: FxHashMap<F, Var>,
    tr_memo: FxHashMap<F, Bdd>,
    initial: Vec<F>,
    states: Vec<Box<[F]>>,
    state_index: FxHashMap<Box<[F]>, StateId>,
    mark_sets: Vec<Marks>,
    mark_index: FxHashMap<Marks, u32>,
    minimal_memo: FxHashMap<Bdd, Rc<Vec<Box<[Var]>>>>,
    bottom_memo: FxHashMap<Bdd, Rc<Vec<EdgeInfo>>>,
    visited: Vec<u32>,
    visit_generation: u32,
    budget: &'a Budget,
    edges_seen: usize,
}

impl<'a> Tableau<'a> {
    /// Build the tableau of `f`, which must be in negation normal form.
    pub fn new(store: &'a mut Store, f: F, budget: &'a Budget) -> Result<Self, DecideError> {
        let mut mgr = Manager::new(budget.max_bdd_nodes);
        mgr.set_interrupt(budget.deadline, Some(budget.cancel.clone()));
        let mut t = Tableau {
            mgr,
            roles: Vec::new(),
            prop_vars: 0,
            ap_var: FxHashMap::default(),
            next_var: FxHashMap::default(),
            promise_var: FxHashMap::default(),
            tr_memo: FxHashMap::default(),
            initial: Vec::new(),
            states: Vec::new(),
            state_index: FxHashMap::default(),
            mark_sets: Vec::new(),
            mark_index: FxHashMap::default(),
            minimal_memo: FxHashMap::default(),
            bottom_memo: FxHashMap::default(),
            visited: Vec::new(),
            visit_generation: 0,
            budget,
            edges_seen: 0,
            store,
        };
        // Propositions first: they form the top of every transition relation.
        for ap in t.store.aps_of(f) {
            let v = t.roles.len() as Var;
            t.roles.push(VarRole::Prop(ap));
            t.ap_var.insert(ap, v);
        }
        t.prop_vars = t.roles.len();
        // Allocate promise variables up front so mark numbers are fixed.
        for g in t.store.subformulas(f) {
            let target = match t.store.node(g).clone() {
                Node::Until(_, b) | Node::Finally(b) => Some(b),
                Node::StrongRelease(a, b) => Some(t.store.and2(a, b)),
                _ => None,
            };
            if let Some(b) = target
                && !t.promise_var.contains_key(&b)
            {
                let v = t.roles.len() as Var;
                t.roles.push(VarRole::Promise(t.promise_var.len()));
                t.promise_var.insert(b, v);
            }
        }
        t.initial = t.split_conjuncts(&[f]);
        Ok(t)
    }

    /// Whether a BDD operation stopped for the deadline or cancellation.
    pub fn interrupted(&self) -> bool {
        self.mgr.interrupted()
    }

    /// Number of BDD nodes in use.
    pub fn bdd_nodes(&self) -> usize {
        self.mgr.node_count()
    }

    pub fn edges_seen(&self) -> usize {
        self.edges_seen
    }

    fn split_conjuncts(&self, fs: &[F]) -> Vec<F> {
        let mut out = Vec::new();
        let mut stack: Vec<F> = fs.to_vec();
        while let Some(g) = stack.pop() {
            match self.store.node(g) {
                Node::And(xs) => stack.extend_from_slice(xs),
                Node::True => {}
                _ => out.push(g),
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    fn next_of(&mut self, g: F) -> Result<Bdd, DecideError> {
        match g {
            TRUE => return Ok(Bdd::TRUE),
            crate::ltl::FALSE => return Ok(Bdd::FALSE),
            _ => {}
        }
        let v = match self.next_var.get(&g) {
            Some(&v) => v,
            None => {
                let v = self.roles.len() as Var;
                self.roles.push(VarRole::Next(g));
                self.next_var.insert(g, v);
                v
            }
        };
        Ok(self.mgr.var(v)?)
    }

    fn promise_of(&mut self, b: F) -> Result<Bdd, DecideError> {
        let v = self.promise_var[&b];
        Ok(self.mgr.var(v)?)
    }

    /// The transition relation of one obligation.
    fn tr(&mut self, f: F) -> Result<Bdd, DecideError> {
        if let Some(&b) = self.tr_memo.get(&f) {
            return Ok(b);
        }
        let m = &mut self.mgr;
        let node = self.store.node(f).clone();
        let r = match node {
            Node::True => Bdd::TRUE,
            Node::False => Bdd::FALSE,
            Node::Ap(p) => m.var(self.ap_var[&p])?,
            Node::Not(a) => match self.store.node(a) {
                Node::Ap(p) => m.nvar(self.ap_var[p])?,
                _ => return Err(DecideError::Internal("tableau input is not in NNF".into())),
            },
            Node::And(xs) => self.tr_junction(&xs, true)?,
            Node::Or(xs) => self.tr_junction(&xs, false)?,
            Node::Next(a) => {
                let parts = self.split_conjuncts(&[a]);
                let mut acc = Bdd::TRUE;
                for g in parts {
                    let n = self.next_of(g)?;
                    acc = self.mgr.and(acc, n)?;
                }
                acc
            }
            Node::Finally(b) => {
                // F b = b | (X F b, promising b)
                let tb = self.tr(b)?;
                let n = self.next_of(f)?;
                let p = self.promise_of(b)?;
                let wait = self.mgr.and(n, p)?;
                self.mgr.or(tb, wait)?
            }
            Node::Globally(a) => {
                let ta = self.tr(a)?;
                let n = self.next_of(f)?;
                self.mgr.and(ta, n)?
            }
            Node::Until(a, b) => {
                let (ta, tb) = (self.tr(a)?, self.tr(b)?);
                let n = self.next_of(f)?;
                let p = self.promise_of(b)?;
                let wait = self.mgr.and(n, p)?;
                let wait = self.mgr.and(ta, wait)?;
                self.mgr.or(tb, wait)?
            }
            Node::WeakUntil(a, b) => {
                let (ta, tb) = (self.tr(a)?, self.tr(b)?);
                let n = self.next_of(f)?;
                let wait = self.mgr.and(ta, n)?;
                self.mgr.or(tb, wait)?
            }
            Node::Release(a, b) => {
                let (ta, tb) = (self.tr(a)?, self.tr(b)?);
                let n = self.next_of(f)?;
                let stop = self.mgr.or(ta, n)?;
                self.mgr.and(tb, stop)?
            }
            Node::StrongRelease(a, b) => {
                let (ta, tb) = (self.tr(a)?, self.tr(b)?);
                let n = self.next_of(f)?;
                let ab = self.store.and2(a, b);
                let p = self.promise_of(ab)?;
                let wait = self.mgr.and(n, p)?;
                let stop = self.mgr.or(ta, wait)?;
                self.mgr.and(tb, stop)?
            }
            Node::Xor(..) | Node::Implies(..) | Node::Equiv(..) => {
                return Err(DecideError::Internal("tableau input is not in NNF".into()));
            }
        };
        self.tr_memo.insert(f, r);
        Ok(r)
    }

    fn state_id(&mut self, obligations: Vec<F>) -> Result<StateId, DecideError> {
        let key = obligations.into_boxed_slice();
        if let Some(&id) = self.state_index.get(&key) {
            return Ok(id);
        }
        let id = StateId::try_from(self.states.len())
            .map_err(|_| DecideError::StateLimit(self.states.len()))?;
        self.budget.check_states(self.states.len() + 1)?;
        // (Between two expansions a state's edges can create thousands of
        // states: the process's memory budget is checked at each.)
        if let Some(bytes) = crate::memory::over_budget() {
            return Err(DecideError::MemoryLimit(bytes));
        }
        self.states.push(key.clone());
        self.state_index.insert(key, id);
        Ok(id)
    }

    /// The mark set of an edge: every eventuality it does not promise.
    fn mark_id(&mut self, promises: &[Var]) -> u32 {
        let mut marks = Marks::all(self.promise_var.len());
        for &v in promises {
            if let VarRole::Promise(i) = self.roles[v as usize] {
                marks.remove(i);
            }
        }
        if let Some(&id) = self.mark_index.get(&marks) {
            return id;
        }
        let id = self.mark_sets.len() as u32;
        self.mark_sets.push(marks.clone());
        self.mark_index.insert(marks, id);
        id
    }

    /// The conjunction (`and`) or disjunction of the `tr` of `xs`, joined
    /// deepest variable first; the operands after one that alone decides
    /// the junction are not translated.
    fn tr_junction(&mut self, xs: &[F], and: bool) -> Result<Bdd, DecideError> {
        let absorbing = if and { Bdd::FALSE } else { Bdd::TRUE };
        let mut parts = Vec::with_capacity(xs.len());
        for &x in xs {
            let t = self.tr(x)?;
            if t == absorbing {
                return Ok(absorbing);
            }
            parts.push(t);
        }
        Ok(self.mgr.join_all(and, parts)?)
    }

    /// The transition relation of a state: the conjunction of its obligations.
    fn relation(&mut self, state: StateId) -> Result<Bdd, DecideError> {
        let obligations = self.states[state as usize].clone();
        let mut acc = Bdd::TRUE;
        for f in obligations.iter() {
            let t = self.tr(*f)?;
            acc = self.mgr.and(acc, t)?;
            if acc.is_false() {
                break;
            }
        }
        Ok(acc)
    }

    fn is_prop_var(&self, b: Bdd) -> bool {
        self.mgr
            .var_of(b)
            .is_some_and(|v| (v as usize) < self.prop_vars)
    }

    /// The bottom nodes of `t`: the first nodes below the propositional top.
    fn frontier(&mut self, t: Bdd) -> Vec<Bdd> {
        // Visited marks by generation, so no per-state set is built.
        self.visit_generation += 1;
        let generation = self.visit_generation;
        if self.visited.len() < self.mgr.node_count() {
            self.visited.resize(self.mgr.node_count(), 0);
        }
        let mut out = Vec::new();
        let mut stack = vec![t];
        while let Some(b) = stack.pop() {
            if b.is_false() || self.visited[b.index()] == generation {
                continue;
            }
            self.visited[b.index()] = generation;
            if self.is_prop_var(b) {
                stack.push(self.mgr.high(b));
                stack.push(self.mgr.low(b));
            } else {
                out.push(b);
            }
        }
        out
    }

    /// The minimal sets of variables that satisfy the monotone function `r`
    /// (every other variable false), memoised per node. A non-minimal set reads
    /// the same letters as a minimal one below it, to a successor with more
    /// obligations or with more promises, so it is never needed.
    fn minimal_sets(&mut self, r: Bdd) -> Rc<Vec<Box<[Var]>>> {
        if let Some(m) = self.minimal_memo.get(&r) {
            return m.clone();
        }
        let sets = if r.is_true() {
            vec![Box::default()]
        } else if r.is_false() {
            vec![]
        } else {
            let x = self.mgr.var_of(r).expect("not a terminal");
            let (r0, r1) = (self.mgr.low(r), self.mgr.high(r));
            let m0 = self.minimal_sets(r0);
            let m1 = self.minimal_sets(r1);
            let mut out: Vec<Box<[Var]>> = m0.as_ref().clone();
            for m in m1.iter() {
                // `x ∪ m` is minimal unless `m` alone already satisfies `r0`.
                if !self.mgr.eval(r0, &|v| m.binary_search(&v).is_ok()) {
                    let mut with: Vec<Var> = Vec::with_capacity(m.len() + 1);
                    with.push(x);
                    with.extend_from_slice(m);
                    out.push(with.into_boxed_slice());
                }
            }
            out
        };
        let sets = Rc::new(sets);
        self.minimal_memo.insert(r, sets.clone());
        sets
    }

    /// The edges a bottom node stands for, memoised per node: the same bottom
    /// node recurs in many states.
    fn bottom_edges(&mut self, r: Bdd) -> Result<Rc<Vec<EdgeInfo>>, DecideError> {
        if let Some(e) = self.bottom_memo.get(&r) {
            return Ok(e.clone());
        }
        let mut out = Vec::new();
        for vars in self.minimal_sets(r).iter() {
            let mut next = Vec::new();
            let mut promises = Vec::new();
            for &v in vars.iter() {
                match self.roles[v as usize] {
                    VarRole::Next(g) => next.push(g),
                    VarRole::Promise(_) => promises.push(v),
                    VarRole::Prop(_) => unreachable!("below the propositional top"),
                }
            }
            let obligations = self.split_conjuncts(&next);
            let target = self.state_id(obligations)?;
            let marks = self.mark_id(&promises);
            out.push(EdgeInfo {
                target,
                marks,
                vars: Rc::from(&vars[..]),
            });
        }
        let out = Rc::new(out);
        self.bottom_memo.insert(r, out.clone());
        Ok(out)
    }
}

/// One edge of a bottom node: its target, marks and the variables it sets.
#[derive(Clone, Debug)]
struct EdgeInfo {
    target: StateId,
    marks: u32,
    vars: Rc<[Var]>,
}

impl Tableau<'_> {
    /// The distinct edges of `state` as `(target, marks, variables set)`, in a
    /// deterministic order.
    fn edge_assignments(&mut self, state: StateId) -> Result<Vec<EdgeInfo>, DecideError> {
        let t = self.relation(state)?;
        let bottoms = self.frontier(t);
        if let [only] = bottoms[..] {
            return Ok(self.bottom_edges(only)?.as_ref().clone());
        }
        let mut out = Vec::new();
        for r in bottoms {
            out.extend(self.bottom_edges(r)?.iter().cloned());
        }
        // Deterministic order and no duplicates: the same edge can stand under
        // several letter classes.
        out.sort_unstable_by_key(|e| (e.target, e.marks));
        out.dedup_by_key(|e| (e.target, e.marks));
        Ok(out)
    }
}

impl OnTheFly for Tableau<'_> {
    fn mark_count(&self) -> usize {
        self.promise_var.len()
    }

    fn marks(&self, index: u32) -> &Marks {
        &self.mark_sets[index as usize]
    }

    fn initial(&mut self) -> Result<StateId, DecideError> {
        let init = self.initial.clone();
        self.state_id(init)
    }

    fn state_count(&self) -> usize {
        self.states.len()
    }

    fn successors(&mut self, state: StateId) -> Result<Vec<Edge>, DecideError> {
        self.budget.check_time()?;
        let edges: Vec<Edge> = self
            .edge_assignments(state)?
            .into_iter()
            .enumerate()
            .map(|(token, e)| Edge {
                target: e.target,
                marks: e.marks,
                token: token as u32,
            })
            .collect();
        self.edges_seen += edges.len();
        Ok(edges)
    }

    fn letter(&mut self, state: StateId, edge: &Edge) -> Result<Vec<u32>, DecideError> {
        // Edges are recomputed, deterministically, rather than kept for every
        // state: only a witness's few edges ever need a label.
        let t = self.relation(state)?;
        let assignments = self.edge_assignments(state)?;
        let set = &assignments
            .get(edge.token as usize)
            .ok_or_else(|| DecideError::Internal("unknown edge token".into()))?
            .vars;
        // Fix every next/promise variable: set on the edge's path, else false.
        let mut literals: Vec<(Var, bool)> = Vec::new();
        for v in self.mgr.support(t) {
            if (v as usize) >= self.prop_vars {
                literals.push((v, set.binary_search(&v).is_ok()));
            }
        }
        let cube = self.mgr.literal_cube(&literals)?;
        let label = self.mgr.restrict(t, cube)?;
        let path = self
            .mgr
            .sat_one(label)
            .ok_or_else(|| DecideError::Internal("edge with an empty label".into()))?;
        let mut letter: Vec<u32> = path
            .into_iter()
            .filter(|&(_, value)| value)
            .filter_map(|(v, _)| match self.roles[v as usize] {
                VarRole::Prop(ap) => Some(ap),
                _ => None,
            })
            .collect();
        letter.sort_unstable();
        Ok(letter)
    }
}
