//! Reduced ordered binary decision diagrams.
//!
//! A small, single-threaded BDD package with the operations the LTL engines need:
//! Boolean connectives, existential quantification, relational product, cofactors,
//! variable renaming, and walking a diagram's nodes. Variables are numbered; a
//! smaller number is closer to the root. Every operation that can create nodes
//! returns `Err(NodeLimit)` once the manager holds more nodes than its limit, so
//! a runaway computation ends in a clean "resource limit" instead of exhausting
//! memory.

use rustc_hash::FxHashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// A Boolean function, as a node of its [`Manager`].
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Bdd(u32);

impl Bdd {
    pub const FALSE: Bdd = Bdd(0);
    pub const TRUE: Bdd = Bdd(1);

    pub fn is_false(self) -> bool {
        self == Bdd::FALSE
    }

    pub fn is_true(self) -> bool {
        self == Bdd::TRUE
    }

    pub fn is_const(self) -> bool {
        self.0 < 2
    }

    /// Dense index of this node in its manager.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A variable number; smaller numbers are tested first.
pub type Var = u32;

const TERMINAL: Var = Var::MAX;

/// The node limit was reached: the computation was abandoned.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct NodeLimit;

impl std::fmt::Display for NodeLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "BDD node limit reached")
    }
}

impl std::error::Error for NodeLimit {}

pub type BddResult = Result<Bdd, NodeLimit>;

#[derive(Copy, Clone, Debug)]
struct Node {
    var: Var,
    lo: Bdd,
    hi: Bdd,
}

#[derive(Copy, Clone, PartialEq, Eq, Hash)]
enum Op {
    And,
    Or,
    Xor,
    Exists,
    AndExists(u32),
}

impl Op {
    fn code(self) -> u64 {
        match self {
            Op::And => 1,
            Op::Or => 2,
            Op::Xor => 3,
            Op::Exists => 4,
            Op::AndExists(v) => 5 + u64::from(v),
        }
    }
}

/// A lossy, direct-mapped memo of operation results: a slot is overwritten on
/// collision, which only costs a recomputation.
struct Cache {
    slots: Vec<(u64, u32, u32, u32)>,
}

impl Cache {
    fn new(bits: u32) -> Self {
        Cache {
            slots: vec![(0, 0, 0, 0); 1 << bits],
        }
    }

    fn slot(&self, op: u64, a: Bdd, b: Bdd) -> usize {
        let h = (op.wrapping_mul(0x9E37_79B9_7F4A_7C15))
            ^ (u64::from(a.0).wrapping_mul(0xC2B2_AE3D_27D4_EB4F))
            ^ (u64::from(b.0).wrapping_mul(0x1656_67B1_9E37_79F9));
        (h >> 20) as usize & (self.slots.len() - 1)
    }

    fn get(&self, op: Op, a: Bdd, b: Bdd) -> Option<Bdd> {
        let code = op.code();
        let e = self.slots[self.slot(code, a, b)];
        (e.0 == code && e.1 == a.0 && e.2 == b.0).then_some(Bdd(e.3))
    }

    fn put(&mut self, op: Op, a: Bdd, b: Bdd, r: Bdd) {
        let code = op.code();
        let i = self.slot(code, a, b);
        self.slots[i] = (code, a.0, b.0, r.0);
    }
}

/// Owner of all nodes. Functions from different managers must not be mixed.
pub struct Manager {
    /// Checked every few thousand allocations: a long operation stops with
    /// `NodeLimit` and [`Manager::interrupted`] says why.
    deadline: Option<Instant>,
    cancel: Option<Arc<AtomicBool>>,
    interrupted: bool,
    nodes: Vec<Node>,
    unique: FxHashMap<(Var, Bdd, Bdd), Bdd>,
    cache: Cache,
    limit: usize,
}

impl Default for Manager {
    fn default() -> Self {
        Self::new(usize::MAX)
    }
}

/// The operation cache starts with 2^12 slots and doubles, up to 2^22, as the
/// node table grows: small problems stay cheap to set up, large ones get a
/// cache in proportion.
const CACHE_MIN_BITS: u32 = 12;
const CACHE_MAX_BITS: u32 = 22;

impl Manager {
    /// A manager that refuses to hold more than `limit` nodes.
    pub fn new(limit: usize) -> Self {
        let terminal = |b| Node {
            var: TERMINAL,
            lo: b,
            hi: b,
        };
        Manager {
            deadline: None,
            cancel: None,
            interrupted: false,
            nodes: vec![terminal(Bdd::FALSE), terminal(Bdd::TRUE)],
            unique: FxHashMap::default(),
            cache: Cache::new(CACHE_MIN_BITS),
            limit: limit.max(2),
        }
    }

    /// Stop allocating (with `Err(NodeLimit)`) once `deadline` passes or
    /// `cancel` is set.
    pub fn set_interrupt(&mut self, deadline: Option<Instant>, cancel: Option<Arc<AtomicBool>>) {
        self.deadline = deadline;
        self.cancel = cancel;
    }

    /// Whether the last `NodeLimit` came from the deadline, the cancel flag
    /// or the process's memory budget ([`crate::memory::take_trip`] tells)
    /// rather than from the node ceiling.
    pub fn interrupted(&self) -> bool {
        self.interrupted
    }

    fn check_interrupt(&mut self) -> Result<(), NodeLimit> {
        let over_memory = crate::memory::over_budget().inspect(|&b| crate::memory::note_trip(b));
        let late = self.deadline.is_some_and(|d| Instant::now() >= d) || over_memory.is_some();
        let cancelled = self
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed));
        if late || cancelled {
            self.interrupted = true;
            return Err(NodeLimit);
        }
        Ok(())
    }

    /// The most nodes this manager may hold.
    pub fn limit(&self) -> usize {
        self.limit
    }

    /// Change the node ceiling: a phase of work can be given a smaller
    /// budget of its own and the old ceiling put back after it.
    pub fn set_limit(&mut self, limit: usize) {
        self.limit = limit.max(2);
    }

    /// Number of nodes allocated (including the two terminals).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    pub fn constant(&self, value: bool) -> Bdd {
        if value { Bdd::TRUE } else { Bdd::FALSE }
    }

    /// The top variable of `f` (`None` for constants).
    pub fn var_of(&self, f: Bdd) -> Option<Var> {
        let v = self.nodes[f.index()].var;
        (v != TERMINAL).then_some(v)
    }

    fn level(&self, f: Bdd) -> Var {
        self.nodes[f.index()].var
    }

    /// The cofactor of `f` by its top variable set to false.
    pub fn low(&self, f: Bdd) -> Bdd {
        self.nodes[f.index()].lo
    }

    /// The cofactor of `f` by its top variable set to true.
    pub fn high(&self, f: Bdd) -> Bdd {
        self.nodes[f.index()].hi
    }

    fn mk(&mut self, var: Var, lo: Bdd, hi: Bdd) -> BddResult {
        if lo == hi {
            return Ok(lo);
        }
        if let Some(&b) = self.unique.get(&(var, lo, hi)) {
            return Ok(b);
        }
        if self.nodes.len() >= self.limit || self.interrupted {
            return Err(NodeLimit);
        }
        if self.nodes.len().is_multiple_of(4096) {
            self.check_interrupt()?;
        }
        let b = Bdd(u32::try_from(self.nodes.len()).map_err(|_| NodeLimit)?);
        self.nodes.push(Node { var, lo, hi });
        self.unique.insert((var, lo, hi), b);
        let slots = self.cache.slots.len();
        if self.nodes.len() > 2 * slots && slots < 1 << CACHE_MAX_BITS {
            // Results stay valid as the table grows: keep nothing, rehash nothing.
            self.cache = Cache::new(slots.trailing_zeros() + 1);
        }
        Ok(b)
    }

    fn cache_put(&mut self, key: (Op, Bdd, Bdd), value: Bdd) {
        self.cache.put(key.0, key.1, key.2, value);
    }

    fn cache_get(&self, key: (Op, Bdd, Bdd)) -> Option<Bdd> {
        self.cache.get(key.0, key.1, key.2)
    }

    /// The function that is true exactly when `v` is.
    pub fn var(&mut self, v: Var) -> BddResult {
        self.mk(v, Bdd::FALSE, Bdd::TRUE)
    }

    /// The function that is true exactly when `v` is false.
    pub fn nvar(&mut self, v: Var) -> BddResult {
        self.mk(v, Bdd::TRUE, Bdd::FALSE)
    }

    /// `v` when `positive`, otherwise `!v`.
    pub fn literal(&mut self, v: Var, positive: bool) -> BddResult {
        if positive { self.var(v) } else { self.nvar(v) }
    }

    fn cofactors(&self, f: Bdd, v: Var) -> (Bdd, Bdd) {
        let n = self.nodes[f.index()];
        if n.var == v { (n.lo, n.hi) } else { (f, f) }
    }

    fn apply(&mut self, op: Op, a: Bdd, b: Bdd) -> BddResult {
        // Terminal cases.
        match op {
            Op::And => {
                if a.is_false() || b.is_false() {
                    return Ok(Bdd::FALSE);
                }
                if a.is_true() || a == b {
                    return Ok(b);
                }
                if b.is_true() {
                    return Ok(a);
                }
            }
            Op::Or => {
                if a.is_true() || b.is_true() {
                    return Ok(Bdd::TRUE);
                }
                if a.is_false() || a == b {
                    return Ok(b);
                }
                if b.is_false() {
                    return Ok(a);
                }
            }
            Op::Xor => {
                if a == b {
                    return Ok(Bdd::FALSE);
                }
                if a.is_false() {
                    return Ok(b);
                }
                if b.is_false() {
                    return Ok(a);
                }
                if a.is_true() && b.is_true() {
                    return Ok(Bdd::FALSE);
                }
            }
            _ => unreachable!("not a binary connective"),
        }
        // Commutative: normalise the cache key.
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        if let Some(r) = self.cache_get((op, a, b)) {
            return Ok(r);
        }
        let v = self.level(a).min(self.level(b));
        let (a0, a1) = self.cofactors(a, v);
        let (b0, b1) = self.cofactors(b, v);
        let lo = self.apply(op, a0, b0)?;
        let hi = self.apply(op, a1, b1)?;
        let r = self.mk(v, lo, hi)?;
        self.cache_put((op, a, b), r);
        Ok(r)
    }

    pub fn and(&mut self, a: Bdd, b: Bdd) -> BddResult {
        self.apply(Op::And, a, b)
    }

    pub fn or(&mut self, a: Bdd, b: Bdd) -> BddResult {
        self.apply(Op::Or, a, b)
    }

    /// The conjunction of `parts`, in any order given.
    pub fn and_all(&mut self, parts: Vec<Bdd>) -> BddResult {
        self.join_all(true, parts)
    }

    /// The disjunction of `parts`, in any order given.
    pub fn or_all(&mut self, parts: Vec<Bdd>) -> BddResult {
        self.join_all(false, parts)
    }

    /// The conjunction (`and`) or disjunction of `parts`, joined deepest top
    /// variable first. Formulas list a junction's
    /// operands in an order unrelated to the variable order (the formula
    /// store sorts them by content hash), and joining a literal below a
    /// chain rebuilds the chain: a 1,000-leaf ReactiveFallback's junctions
    /// of hundreds of literals took seconds. Joined bottom-up, each operand
    /// mostly lands above what is built. Stops early at the absorbing
    /// constant.
    pub fn join_all(&mut self, and: bool, mut parts: Vec<Bdd>) -> BddResult {
        let (op, unit, absorbing) = if and {
            (Op::And, Bdd::TRUE, Bdd::FALSE)
        } else {
            (Op::Or, Bdd::FALSE, Bdd::TRUE)
        };
        if parts.contains(&absorbing) {
            return Ok(absorbing);
        }
        parts.sort_unstable_by_key(|&b| std::cmp::Reverse(self.level(b)));
        let mut acc = unit;
        for b in parts {
            acc = self.apply(op, acc, b)?;
            if acc == absorbing {
                break;
            }
        }
        Ok(acc)
    }

    pub fn xor(&mut self, a: Bdd, b: Bdd) -> BddResult {
        self.apply(Op::Xor, a, b)
    }

    pub fn not(&mut self, a: Bdd) -> BddResult {
        self.apply(Op::Xor, a, Bdd::TRUE)
    }

    pub fn implies(&mut self, a: Bdd, b: Bdd) -> BddResult {
        let na = self.not(a)?;
        self.or(na, b)
    }

    pub fn equiv(&mut self, a: Bdd, b: Bdd) -> BddResult {
        let x = self.xor(a, b)?;
        self.not(x)
    }

    /// `if c then t else e`.
    pub fn ite(&mut self, c: Bdd, t: Bdd, e: Bdd) -> BddResult {
        let ct = self.and(c, t)?;
        let nc = self.not(c)?;
        let ce = self.and(nc, e)?;
        self.or(ct, ce)
    }

    /// The conjunction of the positive literals of `vars`: the form quantifiers
    /// take their variable sets in.
    pub fn cube(&mut self, vars: &[Var]) -> BddResult {
        let mut sorted = vars.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        let mut r = Bdd::TRUE;
        for &v in sorted.iter().rev() {
            r = self.mk(v, Bdd::FALSE, r)?;
        }
        Ok(r)
    }

    /// A conjunction of literals, as `(variable, value)` pairs.
    pub fn literal_cube(&mut self, literals: &[(Var, bool)]) -> BddResult {
        let mut sorted = literals.to_vec();
        sorted.sort_unstable();
        sorted.dedup();
        let mut r = Bdd::TRUE;
        for &(v, positive) in sorted.iter().rev() {
            r = if positive {
                self.mk(v, Bdd::FALSE, r)?
            } else {
                self.mk(v, r, Bdd::FALSE)?
            };
        }
        Ok(r)
    }

    /// `∃ vars. f`, with `vars` given as a [`Manager::cube`].
    pub fn exists(&mut self, f: Bdd, vars: Bdd) -> BddResult {
        if f.is_const() || vars.is_true() {
            return Ok(f);
        }
        let fv = self.level(f);
        // Skip quantified variables above f's top variable.
        let mut vars = vars;
        while !vars.is_true() && self.level(vars) < fv {
            vars = self.high(vars);
        }
        if vars.is_true() {
            return Ok(f);
        }
        if let Some(r) = self.cache_get((Op::Exists, f, vars)) {
            return Ok(r);
        }
        let n = self.nodes[f.index()];
        let r = if self.level(vars) == fv {
            let rest = self.high(vars);
            let lo = self.exists(n.lo, rest)?;
            if lo.is_true() {
                Bdd::TRUE
            } else {
                let hi = self.exists(n.hi, rest)?;
                self.or(lo, hi)?
            }
        } else {
            let lo = self.exists(n.lo, vars)?;
            let hi = self.exists(n.hi, vars)?;
            self.mk(fv, lo, hi)?
        };
        self.cache_put((Op::Exists, f, vars), r);
        Ok(r)
    }

    /// `∀ vars. f`.
    pub fn forall(&mut self, f: Bdd, vars: Bdd) -> BddResult {
        let nf = self.not(f)?;
        let e = self.exists(nf, vars)?;
        self.not(e)
    }

    /// The relational product `∃ vars. (a & b)`, without building `a & b`.
    pub fn and_exists(&mut self, a: Bdd, b: Bdd, vars: Bdd) -> BddResult {
        if a.is_false() || b.is_false() {
            return Ok(Bdd::FALSE);
        }
        if a.is_true() {
            return self.exists(b, vars);
        }
        if b.is_true() || a == b {
            return self.exists(a, vars);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        let top = self.level(a).min(self.level(b));
        let mut vars = vars;
        while !vars.is_true() && self.level(vars) < top {
            vars = self.high(vars);
        }
        if vars.is_true() {
            return self.and(a, b);
        }
        let key = (Op::AndExists(vars.0), a, b);
        if let Some(r) = self.cache_get(key) {
            return Ok(r);
        }
        let (a0, a1) = self.cofactors(a, top);
        let (b0, b1) = self.cofactors(b, top);
        let r = if self.level(vars) == top {
            let rest = self.high(vars);
            let lo = self.and_exists(a0, b0, rest)?;
            if lo.is_true() {
                Bdd::TRUE
            } else {
                let hi = self.and_exists(a1, b1, rest)?;
                self.or(lo, hi)?
            }
        } else {
            let lo = self.and_exists(a0, b0, vars)?;
            let hi = self.and_exists(a1, b1, vars)?;
            self.mk(top, lo, hi)?
        };
        self.cache_put(key, r);
        Ok(r)
    }

    /// `f` with the variables of the literal cube `assignment` fixed to their
    /// values (the generalised cofactor by a cube).
    pub fn restrict(&mut self, f: Bdd, assignment: Bdd) -> BddResult {
        let mut memo = FxHashMap::default();
        self.restrict_memo(f, assignment, &mut memo)
    }

    fn restrict_memo(
        &mut self,
        f: Bdd,
        assignment: Bdd,
        memo: &mut FxHashMap<(Bdd, Bdd), Bdd>,
    ) -> BddResult {
        if f.is_const() || assignment.is_true() {
            return Ok(f);
        }
        let fv = self.level(f);
        let mut a = assignment;
        // Skip assigned variables above f's top variable: f does not test them.
        while !a.is_const() && self.level(a) < fv {
            a = self.cube_step(a);
        }
        if a.is_const() {
            return Ok(f);
        }
        if let Some(&r) = memo.get(&(f, a)) {
            return Ok(r);
        }
        let n = self.nodes[f.index()];
        let r = if self.level(a) == fv {
            let value = self.low(a).is_false();
            let rest = self.cube_step(a);
            self.restrict_memo(if value { n.hi } else { n.lo }, rest, memo)?
        } else {
            let lo = self.restrict_memo(n.lo, a, memo)?;
            let hi = self.restrict_memo(n.hi, a, memo)?;
            self.mk(fv, lo, hi)?
        };
        memo.insert((f, a), r);
        Ok(r)
    }

    /// The rest of a literal cube below its top literal.
    fn cube_step(&self, cube: Bdd) -> Bdd {
        let n = self.nodes[cube.index()];
        if n.lo.is_false() { n.hi } else { n.lo }
    }

    /// `f` with every variable `v` replaced by `map(v)` (variables that map to
    /// themselves are kept). Any mapping is allowed; an order-preserving one is
    /// cheapest.
    pub fn rename(&mut self, f: Bdd, map: &dyn Fn(Var) -> Var) -> BddResult {
        let mut memo: FxHashMap<Bdd, Bdd> = FxHashMap::default();
        self.rename_memo(f, map, &mut memo)
    }

    fn rename_memo(
        &mut self,
        f: Bdd,
        map: &dyn Fn(Var) -> Var,
        memo: &mut FxHashMap<Bdd, Bdd>,
    ) -> BddResult {
        if f.is_const() {
            return Ok(f);
        }
        if let Some(&r) = memo.get(&f) {
            return Ok(r);
        }
        let n = self.nodes[f.index()];
        let lo = self.rename_memo(n.lo, map, memo)?;
        let hi = self.rename_memo(n.hi, map, memo)?;
        let v = map(n.var);
        let r = if v < self.level(lo) && v < self.level(hi) {
            self.mk(v, lo, hi)?
        } else {
            let x = self.var(v)?;
            self.ite(x, hi, lo)?
        };
        memo.insert(f, r);
        Ok(r)
    }

    /// One satisfying partial assignment (the variables on one path to `true`),
    /// or `None` if `f` is unsatisfiable.
    pub fn sat_one(&self, f: Bdd) -> Option<Vec<(Var, bool)>> {
        if f.is_false() {
            return None;
        }
        let mut path = Vec::new();
        let mut g = f;
        while !g.is_true() {
            let n = self.nodes[g.index()];
            // Prefer the low branch: unconstrained choices default to false.
            if !n.lo.is_false() {
                path.push((n.var, false));
                g = n.lo;
            } else {
                path.push((n.var, true));
                g = n.hi;
            }
        }
        Some(path)
    }

    /// The variables `f` depends on, ascending.
    pub fn support(&self, f: Bdd) -> Vec<Var> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![f];
        let mut vars = Vec::new();
        while let Some(g) = stack.pop() {
            if g.is_const() || std::mem::replace(&mut seen[g.index()], true) {
                continue;
            }
            let n = self.nodes[g.index()];
            vars.push(n.var);
            stack.push(n.lo);
            stack.push(n.hi);
        }
        vars.sort_unstable();
        vars.dedup();
        vars
    }

    /// The value of `f` under a total assignment.
    pub fn eval(&self, f: Bdd, value: &dyn Fn(Var) -> bool) -> bool {
        let mut g = f;
        while !g.is_const() {
            let n = self.nodes[g.index()];
            g = if value(n.var) { n.hi } else { n.lo };
        }
        g.is_true()
    }

    /// Number of nodes reachable from `f` (terminals excluded).
    pub fn size(&self, f: Bdd) -> usize {
        let mut seen = FxHashMap::default();
        let mut stack = vec![f];
        while let Some(g) = stack.pop() {
            if g.is_const() || seen.insert(g, ()).is_some() {
                continue;
            }
            stack.push(self.low(g));
            stack.push(self.high(g));
        }
        seen.len()
    }

    /// The number of assignments to `vars` that satisfy `f`, as a float
    /// (exact up to 2^53). `f` must depend on no variable outside `vars`.
    pub fn sat_count(&self, f: Bdd, vars: &[Var]) -> f64 {
        let mut vars = vars.to_vec();
        vars.sort_unstable();
        vars.dedup();
        // Position of each node's variable among `vars` (terminals at the end).
        let position = |m: &Manager, g: Bdd| -> usize {
            if g.is_const() {
                vars.len()
            } else {
                vars.binary_search(&m.level(g))
                    .expect("sat_count: f depends on a variable outside vars")
            }
        };
        // Assignments to the variables from `g`'s own position down.
        let mut memo: FxHashMap<Bdd, f64> = FxHashMap::default();
        let mut stack = vec![f];
        while let Some(&g) = stack.last() {
            if g.is_const() || memo.contains_key(&g) {
                stack.pop();
                continue;
            }
            let (lo, hi) = (self.low(g), self.high(g));
            let pending: Vec<Bdd> = [lo, hi]
                .into_iter()
                .filter(|x| !x.is_const() && !memo.contains_key(x))
                .collect();
            if !pending.is_empty() {
                stack.extend(pending);
                continue;
            }
            stack.pop();
            let p = position(self, g);
            let below = |x: Bdd| -> f64 {
                let count = if x.is_const() {
                    if x.is_true() { 1.0 } else { 0.0 }
                } else {
                    memo[&x]
                };
                count * 2f64.powi((position(self, x) - p - 1) as i32)
            };
            let c = below(lo) + below(hi);
            memo.insert(g, c);
        }
        let top = if f.is_const() {
            if f.is_true() { 1.0 } else { 0.0 }
        } else {
            memo[&f]
        };
        top * 2f64.powi(position(self, f) as i32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Evaluate every function on every assignment of `n` variables.
    fn truth_table(m: &Manager, f: Bdd, n: u32) -> Vec<bool> {
        (0..1u32 << n)
            .map(|bits| m.eval(f, &|v| bits >> v & 1 == 1))
            .collect()
    }

    #[test]
    fn connectives_match_truth_tables() {
        let mut m = Manager::default();
        let a = m.var(0).unwrap();
        let b = m.var(1).unwrap();
        let c = m.var(2).unwrap();
        let ab = m.and(a, b).unwrap();
        let abc = m.or(ab, c).unwrap();
        let t = truth_table(&m, abc, 3);
        for bits in 0..8u32 {
            let (x, y, z) = (bits & 1 == 1, bits & 2 == 2, bits & 4 == 4);
            assert_eq!(t[bits as usize], (x && y) || z);
        }
        let n = m.not(abc).unwrap();
        let back = m.not(n).unwrap();
        assert_eq!(back, abc, "canonical");
        let x = m.xor(a, a).unwrap();
        assert!(x.is_false());
        let e = m.equiv(a, b).unwrap();
        let e2 = m.equiv(b, a).unwrap();
        assert_eq!(e, e2);
    }

    /// `and_all`/`or_all` are the folds of `and`/`or` whatever the order of
    /// their parts, constants included (canonical: the same node).
    #[test]
    fn joins_of_many_parts_are_the_folds() {
        let mut m = Manager::default();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..200 {
            let mut parts = Vec::new();
            for _ in 0..(next() % 7) {
                let r = next();
                let part = match r % 5 {
                    0 => m.constant(r & 8 == 0),
                    1 | 2 => m.literal((r >> 4) as u32 % 6, r & 16 == 0).unwrap(),
                    _ => {
                        let a = m.literal((r >> 4) as u32 % 6, r & 16 == 0).unwrap();
                        let b = m.literal((r >> 8) as u32 % 6, r & 32 == 0).unwrap();
                        m.xor(a, b).unwrap()
                    }
                };
                parts.push(part);
            }
            let and = parts
                .iter()
                .fold(Bdd::TRUE, |acc, &p| m.and(acc, p).unwrap());
            let or = parts
                .iter()
                .fold(Bdd::FALSE, |acc, &p| m.or(acc, p).unwrap());
            assert_eq!(m.and_all(parts.clone()).unwrap(), and);
            assert_eq!(m.or_all(parts).unwrap(), or);
        }
    }

    #[test]
    fn quantifiers_and_relational_product() {
        let mut m = Manager::default();
        let a = m.var(0).unwrap();
        let b = m.var(1).unwrap();
        let c = m.var(2).unwrap();
        let nb = m.not(b).unwrap();
        let f = m.and(a, b).unwrap(); // a & b
        let g = m.or(nb, c).unwrap(); // !b | c
        let vb = m.cube(&[1]).unwrap();
        let fg = m.and(f, g).unwrap();
        let want = m.exists(fg, vb).unwrap();
        let got = m.and_exists(f, g, vb).unwrap();
        assert_eq!(want, got);
        let ac = m.and(a, c).unwrap();
        assert_eq!(got, ac);
        let all = m.forall(g, vb).unwrap();
        assert_eq!(all, c);
    }

    #[test]
    fn restrict_and_rename() {
        let mut m = Manager::default();
        let a = m.var(0).unwrap();
        let b = m.var(1).unwrap();
        let c = m.var(2).unwrap();
        let ab = m.xor(a, b).unwrap();
        let f = m.or(ab, c).unwrap();
        let cube = m.literal_cube(&[(0, true), (2, false)]).unwrap();
        let r = m.restrict(f, cube).unwrap();
        let nb = m.not(b).unwrap();
        assert_eq!(r, nb);
        // Swap variables 0 and 2.
        let g = m.rename(f, &|v| 2 - v).unwrap();
        let cb = m.xor(c, b).unwrap();
        let want = m.or(cb, a).unwrap();
        assert_eq!(g, want);
        assert_eq!(m.support(g), vec![0, 1, 2]);
        let path = m.sat_one(g).unwrap();
        assert!(m.eval(g, &|v| path.iter().any(|&(w, val)| w == v && val)));
    }

    #[test]
    fn sat_count_counts_over_the_given_variables() {
        let mut m = Manager::default();
        let a = m.var(1).unwrap();
        let c = m.var(5).unwrap();
        let ac = m.or(a, c).unwrap();
        // Over {1, 3, 5}: a | c has 3 of 4 assignments to (a, c), times 2 for v3.
        assert_eq!(m.sat_count(ac, &[5, 3, 1]), 6.0);
        assert_eq!(m.sat_count(Bdd::TRUE, &[0, 1, 2]), 8.0);
        assert_eq!(m.sat_count(Bdd::FALSE, &[0, 1, 2]), 0.0);
        let x = m.xor(a, c).unwrap();
        assert_eq!(m.sat_count(x, &[1, 5]), 2.0);
        // Agrees with brute force on a random-looking function.
        let mut f = Bdd::FALSE;
        for (i, j) in [(0, 2), (1, 3), (2, 4), (0, 4)] {
            let (x, y) = (m.var(i).unwrap(), m.nvar(j).unwrap());
            let xy = m.and(x, y).unwrap();
            f = m.xor(f, xy).unwrap();
        }
        let brute = (0..32u32)
            .filter(|bits| m.eval(f, &|v| bits >> v & 1 == 1))
            .count();
        assert_eq!(m.sat_count(f, &[0, 1, 2, 3, 4]), brute as f64);
    }

    #[test]
    fn an_interrupt_stops_operations() {
        let mut m = Manager::default();
        let stop = Arc::new(AtomicBool::new(false));
        m.set_interrupt(None, Some(stop.clone()));
        // Before the interrupt fires, work goes on as usual.
        let mut f = Bdd::FALSE;
        for i in 0..200 {
            // Adjacent pairs keep the disjunction linear in size.
            let x = m.var(2 * i).unwrap();
            let y = m.var(2 * i + 1).unwrap();
            let xy = m.xor(x, y).unwrap();
            f = m.or(f, xy).unwrap();
        }
        assert!(!m.interrupted());
        stop.store(true, Ordering::Relaxed);
        // A long computation now fails within one polling period.
        let mut result = Ok(f);
        for i in 0..(2 * 4096) {
            let v = 400 + i;
            result = m.var(v).and_then(|x| m.and(x, f));
            if result.is_err() {
                break;
            }
        }
        assert_eq!(result, Err(NodeLimit));
        assert!(m.interrupted());
        assert_eq!(m.var(100_000), Err(NodeLimit), "an interrupt sticks");
    }

    #[test]
    fn node_limit_is_an_error_not_a_crash() {
        let mut m = Manager::new(40);
        let mut f = Bdd::FALSE;
        let mut hit = false;
        for i in 0..64 {
            let x = match m.var(i) {
                Ok(x) => x,
                Err(NodeLimit) => {
                    hit = true;
                    break;
                }
            };
            let y = match m.var(127 - i) {
                Ok(y) => y,
                Err(NodeLimit) => {
                    hit = true;
                    break;
                }
            };
            let xy = match m.and(x, y) {
                Ok(b) => b,
                Err(NodeLimit) => {
                    hit = true;
                    break;
                }
            };
            match m.or(f, xy) {
                Ok(b) => f = b,
                Err(NodeLimit) => {
                    hit = true;
                    break;
                }
            }
        }
        assert!(hit);
        assert!(m.node_count() <= 40);
    }
}
