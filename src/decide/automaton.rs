//! The interface between an on-the-fly automaton and the algorithms on it.
//!
//! A transition-based generalized Büchi automaton (TGBA) explored lazily: states
//! are numbered as they are discovered, each edge carries a set of acceptance
//! marks, and a run is accepting when it crosses an edge of every mark infinitely
//! often. Edge labels are not needed to decide emptiness, so they are computed
//! only for the few edges of a witness.

use super::DecideError;

pub type StateId = u32;

/// A set of acceptance marks, one bit per mark. The first 128 marks are stored
/// inline, so the common case never allocates.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Marks {
    low: u128,
    high: Vec<u64>,
}

impl Marks {
    pub fn empty(count: usize) -> Self {
        Marks {
            low: 0,
            high: vec![0; count.saturating_sub(128).div_ceil(64)],
        }
    }

    pub fn all(count: usize) -> Self {
        let mut m = Self::empty(count);
        for i in 0..count {
            m.insert(i);
        }
        m
    }

    pub fn insert(&mut self, mark: usize) {
        if mark < 128 {
            self.low |= 1 << mark;
        } else {
            self.high[(mark - 128) / 64] |= 1 << ((mark - 128) % 64);
        }
    }

    pub fn remove(&mut self, mark: usize) {
        if mark < 128 {
            self.low &= !(1 << mark);
        } else {
            self.high[(mark - 128) / 64] &= !(1 << ((mark - 128) % 64));
        }
    }

    pub fn contains(&self, mark: usize) -> bool {
        if mark < 128 {
            self.low >> mark & 1 == 1
        } else {
            self.high[(mark - 128) / 64] >> ((mark - 128) % 64) & 1 == 1
        }
    }

    pub fn union_with(&mut self, other: &Marks) {
        self.low |= other.low;
        for (a, b) in self.high.iter_mut().zip(&other.high) {
            *a |= *b;
        }
    }

    pub fn is_superset(&self, other: &Marks) -> bool {
        self.low & other.low == other.low
            && self.high.iter().zip(&other.high).all(|(a, b)| a & b == *b)
    }
}

/// An edge to state `target`, with an index into the automaton's table of mark
/// sets and an opaque token from which the automaton can compute its label.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Edge {
    pub target: StateId,
    pub marks: u32,
    pub token: u32,
}

/// An automaton explored on the fly.
pub trait OnTheFly {
    /// Number of acceptance marks.
    fn mark_count(&self) -> usize;
    /// The mark set with this index (see [`Edge::marks`]).
    fn marks(&self, index: u32) -> &Marks;
    fn initial(&mut self) -> Result<StateId, DecideError>;
    /// Every edge leaving `state`.
    fn successors(&mut self, state: StateId) -> Result<Vec<Edge>, DecideError>;
    /// A letter (sorted atomic-proposition indices that hold) read by `edge`
    /// from `state`.
    fn letter(&mut self, state: StateId, edge: &Edge) -> Result<Vec<u32>, DecideError>;
    /// Number of states discovered so far.
    fn state_count(&self) -> usize;
}
