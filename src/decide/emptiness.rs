//! Emptiness of an on-the-fly TGBA: Couvreur's SCC algorithm, which stops at the
//! first strongly connected component whose edges carry every acceptance mark,
//! and the extraction of an accepting lasso from that component.
//!
//! The depth-first search is iterative, so deep automata cannot overflow the
//! stack.

use super::DecideError;
use super::automaton::{Edge, Marks, OnTheFly, StateId};
use crate::ltl::Lasso;
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::VecDeque;

const UNSEEN: u32 = 0;
const DEAD: u32 = u32::MAX;

struct Frame {
    state: StateId,
    edges: Vec<Edge>,
    next: usize,
}

struct Root {
    index: u32,
    acc: Marks,
    /// Marks of the tree edge that entered this root.
    incoming: Marks,
}

/// The result of an emptiness check.
pub enum Emptiness {
    Empty,
    /// An accepting run, as the word it reads.
    Accepting(Lasso),
}

/// Decide whether `aut` accepts some word.
pub fn check(aut: &mut dyn OnTheFly) -> Result<Emptiness, DecideError> {
    let count = aut.mark_count();
    let all = Marks::all(count);
    let mut index: Vec<u32> = Vec::new();
    let mut counter: u32 = 0;
    let mut live: Vec<StateId> = Vec::new();
    let mut frames: Vec<Frame> = Vec::new();
    let mut roots: Vec<Root> = Vec::new();

    let init = aut.initial()?;
    let mut pending = Some((init, Marks::empty(count)));
    loop {
        if let Some((s, incoming)) = pending.take() {
            counter += 1;
            if index.len() <= s as usize {
                index.resize(s as usize + 1, UNSEEN);
            }
            index[s as usize] = counter;
            live.push(s);
            let edges = aut.successors(s)?;
            frames.push(Frame {
                state: s,
                edges,
                next: 0,
            });
            roots.push(Root {
                index: counter,
                acc: Marks::empty(count),
                incoming,
            });
        }
        let Some(top) = frames.last_mut() else {
            return Ok(Emptiness::Empty);
        };
        if top.next < top.edges.len() {
            let edge = top.edges[top.next].clone();
            top.next += 1;
            let t = edge.target as usize;
            if index.len() <= t {
                index.resize(t + 1, UNSEEN);
            }
            match index[t] {
                UNSEEN => pending = Some((edge.target, aut.marks(edge.marks).clone())),
                DEAD => {}
                target_index => {
                    // A cycle: merge every root above the target into one SCC.
                    let mut acc = aut.marks(edge.marks).clone();
                    loop {
                        let r = roots.pop().expect("target is on the stack");
                        acc.union_with(&r.acc);
                        if target_index >= r.index {
                            roots.push(Root {
                                index: r.index,
                                acc,
                                incoming: r.incoming,
                            });
                            break;
                        }
                        acc.union_with(&r.incoming);
                    }
                    let root = roots.last().expect("just pushed");
                    if root.acc.is_superset(&all) {
                        let lasso = witness(aut, &frames, &live, &index, root.index, &all)?;
                        return Ok(Emptiness::Accepting(lasso));
                    }
                }
            }
        } else {
            let frame = frames.pop().expect("non-empty");
            let s_index = index[frame.state as usize];
            if roots.last().is_some_and(|r| r.index == s_index) {
                roots.pop();
                while let Some(x) = live.pop() {
                    index[x as usize] = DEAD;
                    if x == frame.state {
                        break;
                    }
                }
            }
        }
    }
}

/// An accepting lasso through the SCC whose root has DFS index `root_index`.
fn witness(
    aut: &mut dyn OnTheFly,
    frames: &[Frame],
    live: &[StateId],
    index: &[u32],
    root_index: u32,
    all: &Marks,
) -> Result<Lasso, DecideError> {
    let scc: FxHashSet<StateId> = live
        .iter()
        .copied()
        .filter(|&x| index[x as usize] >= root_index && index[x as usize] != DEAD)
        .collect();
    // The prefix follows the DFS stack from the initial state to the root.
    let mut prefix: Vec<(StateId, Edge)> = Vec::new();
    let mut root = None;
    for f in frames {
        if index[f.state as usize] == root_index {
            root = Some(f.state);
            break;
        }
        prefix.push((f.state, f.edges[f.next - 1].clone()));
    }
    let root = root.ok_or_else(|| DecideError::Internal("SCC root not on the DFS stack".into()))?;

    let mut succ_cache: FxHashMap<StateId, Vec<Edge>> = FxHashMap::default();
    let mut cycle: Vec<(StateId, Edge)> = Vec::new();
    let mut cur = root;
    let mut covered = Marks::empty(aut.mark_count());
    while !covered.is_superset(all) {
        // Breadth-first to the nearest edge carrying a mark not yet covered.
        let missing: Vec<usize> = (0..aut.mark_count())
            .filter(|&i| !covered.contains(i))
            .collect();
        let path = bfs(aut, &scc, &mut succ_cache, cur, &|aut, e| {
            let marks = aut.marks(e.marks);
            missing.iter().any(|&i| marks.contains(i))
        })?;
        for (_, e) in &path {
            covered.union_with(aut.marks(e.marks));
        }
        cur = path.last().expect("non-empty path").1.target;
        cycle.extend(path);
    }
    if cur != root || cycle.is_empty() {
        let path = bfs(aut, &scc, &mut succ_cache, cur, &|_, e| e.target == root)?;
        cycle.extend(path);
    }
    let mut lasso = Lasso::default();
    for (s, e) in &prefix {
        lasso.prefix.push(aut.letter(*s, e)?);
    }
    for (s, e) in &cycle {
        lasso.cycle.push(aut.letter(*s, e)?);
    }
    Ok(lasso)
}

type Goal<'a> = dyn Fn(&dyn OnTheFly, &Edge) -> bool + 'a;

/// Shortest path (at least one edge) inside `scc` from `start` ending with an
/// edge that satisfies `goal`.
fn bfs(
    aut: &mut dyn OnTheFly,
    scc: &FxHashSet<StateId>,
    cache: &mut FxHashMap<StateId, Vec<Edge>>,
    start: StateId,
    goal: &Goal<'_>,
) -> Result<Vec<(StateId, Edge)>, DecideError> {
    let mut parent: FxHashMap<StateId, (StateId, Edge)> = FxHashMap::default();
    let mut queue = VecDeque::from([start]);
    let mut visited = FxHashSet::from_iter([start]);
    while let Some(u) = queue.pop_front() {
        if let std::collections::hash_map::Entry::Vacant(slot) = cache.entry(u) {
            slot.insert(aut.successors(u)?);
        }
        for e in cache[&u].clone() {
            if !scc.contains(&e.target) {
                continue;
            }
            if goal(aut, &e) {
                let mut path = vec![(u, e)];
                let mut x = u;
                while x != start {
                    let (p, pe) = parent[&x].clone();
                    path.push((p, pe));
                    x = p;
                }
                path.reverse();
                return Ok(path);
            }
            if visited.insert(e.target) {
                parent.insert(e.target, (u, e.clone()));
                queue.push_back(e.target);
            }
        }
    }
    Err(DecideError::Internal(
        "accepting SCC without the expected cycle".into(),
    ))
}
