//! Formulas as plain data, out of one [`Store`] and into another: how the
//! cache keeps what a parse produced (`read::memo`) without keeping the text.
//!
//! A [`Portable`] holds nodes children first, each naming its children by
//! their position in the list and propositions by name. Importing interns
//! exactly those nodes (they were normalised when first built), so a formula
//! comes back with the content hash it left with.

use super::formula::{F, Node, Store};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

/// One node; children are positions of earlier nodes.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq, Eq)]
enum PNode {
    True,
    False,
    Ap(u32),
    Not(u32),
    Next(u32),
    Finally(u32),
    Globally(u32),
    And(Vec<u32>),
    Or(Vec<u32>),
    Xor(u32, u32),
    Implies(u32, u32),
    Equiv(u32, u32),
    Until(u32, u32),
    Release(u32, u32),
    WeakUntil(u32, u32),
    StrongRelease(u32, u32),
}

/// Some formulas of a store, closed under subformulas.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq, Eq)]
pub struct Portable {
    /// Proposition names, in the order the formulas first used them.
    aps: Vec<String>,
    nodes: Vec<PNode>,
}

/// Collects formulas of `store` into a [`Portable`]; each formula is named
/// by the position [`Exporter::export`] returns.
pub struct Exporter<'s> {
    store: &'s Store,
    position: FxHashMap<F, u32>,
    ap_position: FxHashMap<u32, u32>,
    out: Portable,
}

impl<'s> Exporter<'s> {
    pub fn new(store: &'s Store) -> Self {
        Exporter {
            store,
            position: FxHashMap::default(),
            ap_position: FxHashMap::default(),
            out: Portable::default(),
        }
    }

    /// The position of `f` (and, before it, of its subformulas).
    pub fn export(&mut self, f: F) -> u32 {
        if let Some(&p) = self.position.get(&f) {
            return p;
        }
        for g in self.store.subformulas(f) {
            if self.position.contains_key(&g) {
                continue;
            }
            let at = |x: &F| self.position[x];
            let node = match self.store.node(g) {
                Node::True => PNode::True,
                Node::False => PNode::False,
                Node::Ap(i) => {
                    let next = self.out.aps.len() as u32;
                    let p = *self.ap_position.entry(*i).or_insert(next);
                    if p == next {
                        self.out.aps.push(self.store.ap_name(*i).to_string());
                    }
                    PNode::Ap(p)
                }
                Node::Not(a) => PNode::Not(at(a)),
                Node::Next(a) => PNode::Next(at(a)),
                Node::Finally(a) => PNode::Finally(at(a)),
                Node::Globally(a) => PNode::Globally(at(a)),
                Node::And(xs) => PNode::And(xs.iter().map(at).collect()),
                Node::Or(xs) => PNode::Or(xs.iter().map(at).collect()),
                Node::Xor(a, b) => PNode::Xor(at(a), at(b)),
                Node::Implies(a, b) => PNode::Implies(at(a), at(b)),
                Node::Equiv(a, b) => PNode::Equiv(at(a), at(b)),
                Node::Until(a, b) => PNode::Until(at(a), at(b)),
                Node::Release(a, b) => PNode::Release(at(a), at(b)),
                Node::WeakUntil(a, b) => PNode::WeakUntil(at(a), at(b)),
                Node::StrongRelease(a, b) => PNode::StrongRelease(at(a), at(b)),
            };
            let p = self.out.nodes.len() as u32;
            self.out.nodes.push(node);
            self.position.insert(g, p);
        }
        self.position[&f]
    }

    pub fn finish(self) -> Portable {
        self.out
    }
}

impl Portable {
    /// Intern every node into `store`: the formula at each position, or
    /// `None` when the data is not a well-formed export (a child that is not
    /// an earlier node, an unknown proposition, a connective short of
    /// operands). The nodes before a bad one stay in the store, unused.
    pub fn import(&self, store: &mut Store) -> Option<Vec<F>> {
        let aps: Vec<F> = self.aps.iter().map(|name| store.ap(name)).collect();
        let mut made: Vec<F> = Vec::with_capacity(self.nodes.len());
        for node in &self.nodes {
            let get = |i: &u32| made.get(*i as usize).copied();
            let f = match node {
                PNode::True => crate::ltl::TRUE,
                PNode::False => crate::ltl::FALSE,
                PNode::Ap(i) => *aps.get(*i as usize)?,
                PNode::Not(a) => store.intern_normalised(Node::Not(get(a)?)),
                PNode::Next(a) => store.intern_normalised(Node::Next(get(a)?)),
                PNode::Finally(a) => store.intern_normalised(Node::Finally(get(a)?)),
                PNode::Globally(a) => store.intern_normalised(Node::Globally(get(a)?)),
                PNode::And(xs) | PNode::Or(xs) => {
                    if xs.len() < 2 {
                        return None;
                    }
                    let kids = xs.iter().map(get).collect::<Option<Box<[F]>>>()?;
                    store.intern_normalised(if matches!(node, PNode::And(_)) {
                        Node::And(kids)
                    } else {
                        Node::Or(kids)
                    })
                }
                PNode::Xor(a, b) => store.intern_normalised(Node::Xor(get(a)?, get(b)?)),
                PNode::Implies(a, b) => store.intern_normalised(Node::Implies(get(a)?, get(b)?)),
                PNode::Equiv(a, b) => store.intern_normalised(Node::Equiv(get(a)?, get(b)?)),
                PNode::Until(a, b) => store.intern_normalised(Node::Until(get(a)?, get(b)?)),
                PNode::Release(a, b) => store.intern_normalised(Node::Release(get(a)?, get(b)?)),
                PNode::WeakUntil(a, b) => {
                    store.intern_normalised(Node::WeakUntil(get(a)?, get(b)?))
                }
                PNode::StrongRelease(a, b) => {
                    store.intern_normalised(Node::StrongRelease(get(a)?, get(b)?))
                }
            };
            made.push(f);
        }
        Some(made)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    #[test]
    fn formulas_come_back_with_their_content_hashes() {
        let mut a = Store::new();
        let texts = [
            "G (req -> F grant)",
            "a U (b R !c) & X X d | (e <-> f) ^ g",
            "(p W q) M r",
            "true & false | p",
            "G F ok & F G go",
        ];
        let roots: Vec<F> = texts.iter().map(|t| parse(&mut a, t).unwrap()).collect();
        let mut ex = Exporter::new(&a);
        let at: Vec<u32> = roots.iter().map(|&f| ex.export(f)).collect();
        let portable = ex.finish();
        let bytes = postcard::to_stdvec(&portable).unwrap();
        let back: Portable = postcard::from_bytes(&bytes).unwrap();
        // Into a store that already holds other formulas, too.
        let mut b = Store::new();
        parse(&mut b, "zz & F yy").unwrap();
        let made = back.import(&mut b).unwrap();
        for (&f, &p) in roots.iter().zip(&at) {
            assert_eq!(a.hash(f), b.hash(made[p as usize]));
        }
        // Importing twice yields the same formulas (hash-consed).
        let again = back.import(&mut b).unwrap();
        assert_eq!(made, again);
    }

    #[test]
    fn malformed_data_is_refused() {
        let forward = Portable {
            aps: vec!["p".into()],
            nodes: vec![PNode::Not(1), PNode::Ap(0)],
        };
        assert_eq!(forward.import(&mut Store::new()), None);
        let unknown_ap = Portable {
            aps: vec![],
            nodes: vec![PNode::Ap(0)],
        };
        assert_eq!(unknown_ap.import(&mut Store::new()), None);
        let short_and = Portable {
            aps: vec!["p".into()],
            nodes: vec![PNode::Ap(0), PNode::And(vec![0])],
        };
        assert_eq!(short_and.import(&mut Store::new()), None);
    }
}
