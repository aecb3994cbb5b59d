//! Edits of a generated repository, and which obligations each must re-run.

use super::Rng;
use super::generate::success_failure;
use super::model::{LeafShape, Node, Repo, TreeRole, leaf_guarantee};
use std::collections::BTreeSet;

/// The kinds of edit a test can ask for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum EditKind {
    /// Change a leaf contract's guarantee.
    LeafContract,
    /// Swap a leaf of a tree or inlined subtree for another leaf type.
    SwapLeaf,
    /// Change an interface subtree's body so that it still refines its
    /// contract (an action for its twin: same success and failure).
    SubtreeRefining,
    /// Change an interface subtree's body so that it no longer does (a leaf
    /// for one of a group the body does not use).
    SubtreeBreaking,
    /// Swap two adjacent, different children of a control node.
    Reorder,
    /// Change a node's `name` attribute: no semantic change.
    RenameNode,
    /// Change a tree's ID, and every reference to it.
    RenameTree,
}

impl EditKind {
    pub const ALL: [EditKind; 7] = [
        EditKind::LeafContract,
        EditKind::SwapLeaf,
        EditKind::SubtreeRefining,
        EditKind::SubtreeBreaking,
        EditKind::Reorder,
        EditKind::RenameNode,
        EditKind::RenameTree,
    ];
}

/// One edit; trees are named by their index in [`Repo::trees`], nodes by
/// child-index path from the tree's root.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Edit {
    LeafContract {
        key: String,
        variant: usize,
    },
    SwapLeaf {
        tree: usize,
        at: Vec<usize>,
        to: String,
    },
    SubtreeBody {
        tree: usize,
        at: Vec<usize>,
        to: String,
        refines: bool,
    },
    Reorder {
        tree: usize,
        at: Vec<usize>,
        first: usize,
    },
    RenameNode {
        tree: usize,
        at: Vec<usize>,
        name: String,
    },
    RenameTree {
        tree: usize,
        to: String,
    },
}

/// Leaf IDs the random edits may swap in or out (not the conditions that
/// make trees and subtrees unique).
fn swappable(id: &str) -> Option<(usize, Option<char>)> {
    if let Some(rest) = id.strip_prefix("Act") {
        let (num, twin) = rest.split_at(rest.len() - 1);
        return Some((num.parse().ok()?, twin.chars().next()));
    }
    let g = id.strip_prefix("Is")?.parse().ok()?;
    Some((g, None))
}

impl Repo {
    fn groups(&self) -> usize {
        self.contracts
            .keys()
            .filter_map(|k| k.strip_prefix("Is"))
            .filter(|k| k.parse::<usize>().is_ok())
            .count()
    }

    fn leaves_of(&self, tree: usize) -> Vec<(Vec<usize>, String)> {
        let root = &self.trees[tree].root;
        root.positions()
            .into_iter()
            .filter_map(|at| match root.at(&at) {
                Node::Leaf { id, .. } if swappable(id).is_some() => Some((at, id.clone())),
                _ => None,
            })
            .collect()
    }

    fn trees_where(&self, f: impl Fn(TreeRole) -> bool) -> Vec<usize> {
        (0..self.trees.len())
            .filter(|&i| f(self.trees[i].role))
            .collect()
    }

    /// A random edit of `kind`, if the repo has a place for one.
    pub fn random_edit(&self, kind: EditKind, rng: &mut Rng) -> Option<Edit> {
        let groups = self.groups();
        match kind {
            EditKind::LeafContract => {
                let keys: Vec<&String> = self
                    .contracts
                    .iter()
                    .filter(|(_, c)| c.leaf.is_some())
                    .map(|(k, _)| k)
                    .collect();
                let key = (*rng.pick(&keys)).clone();
                let now = self.contracts[&key].leaf.as_ref()?.variant;
                let mut variant = rng.below(6);
                if variant == now {
                    variant = (variant + 1) % 6;
                }
                Some(Edit::LeafContract { key, variant })
            }
            EditKind::SwapLeaf => {
                let trees = self.trees_where(|r| !matches!(r, TreeRole::Interface { .. }));
                let tree = *rng.pick(&trees);
                let leaves = self.leaves_of(tree);
                if leaves.is_empty() {
                    return None;
                }
                let (at, id) = rng.pick(&leaves).clone();
                let mut to = id.clone();
                while to == id {
                    let g = rng.below(groups);
                    to = match rng.below(3) {
                        0 => format!("Is{g}"),
                        1 => format!("Act{g}A"),
                        _ => format!("Act{g}B"),
                    };
                }
                Some(Edit::SwapLeaf { tree, at, to })
            }
            EditKind::SubtreeRefining | EditKind::SubtreeBreaking => {
                let trees = self.trees_where(|r| matches!(r, TreeRole::Interface { .. }));
                if trees.is_empty() {
                    return None;
                }
                let tree = *rng.pick(&trees);
                let leaves = self.leaves_of(tree);
                if kind == EditKind::SubtreeRefining {
                    let actions: Vec<_> = leaves
                        .into_iter()
                        .filter(|(_, id)| matches!(swappable(id), Some((_, Some(_)))))
                        .collect();
                    if actions.is_empty() {
                        return None;
                    }
                    let (at, id) = rng.pick(&actions).clone();
                    let (g, twin) = swappable(&id)?;
                    let to = format!("Act{g}{}", if twin == Some('A') { 'B' } else { 'A' });
                    Some(Edit::SubtreeBody {
                        tree,
                        at,
                        to,
                        refines: true,
                    })
                } else {
                    if leaves.is_empty() {
                        return None;
                    }
                    let used: BTreeSet<usize> = leaves
                        .iter()
                        .filter_map(|(_, id)| swappable(id))
                        .map(|(g, _)| g)
                        .collect();
                    let unused: Vec<usize> = (0..groups).filter(|g| !used.contains(g)).collect();
                    if unused.is_empty() {
                        return None;
                    }
                    let (at, _) = rng.pick(&leaves).clone();
                    let to = format!("Act{}A", rng.pick(&unused));
                    Some(Edit::SubtreeBody {
                        tree,
                        at,
                        to,
                        refines: false,
                    })
                }
            }
            EditKind::Reorder => {
                let mut places = Vec::new();
                for (tree, t) in self.trees.iter().enumerate() {
                    // The weak SubTree stays right after `Go` (see generate).
                    let keep = matches!(t.root.at(&[]), Node::Control { children, .. }
                        if children.iter().any(|c| matches!(c, Node::Sub { target, .. }
                            if self.contracts.get(target).and_then(|c| c.interface) == Some(true))));
                    for at in t.root.positions() {
                        if let Node::Control { children, .. } = t.root.at(&at) {
                            let from = if keep && at.is_empty() { 2 } else { 0 };
                            for first in from..children.len().saturating_sub(1) {
                                if children[first].unnamed() != children[first + 1].unnamed() {
                                    places.push((tree, at.clone(), first));
                                }
                            }
                        }
                    }
                }
                let (tree, at, first) = rng.pick(&places).clone();
                Some(Edit::Reorder { tree, at, first })
            }
            EditKind::RenameNode => {
                let tree = rng.below(self.trees.len());
                let positions = self.trees[tree].root.positions();
                let at = rng.pick(&positions).clone();
                Some(Edit::RenameNode {
                    tree,
                    at,
                    name: format!("renamed{}", self.serial + 1),
                })
            }
            EditKind::RenameTree => {
                let tree = rng.below(self.trees.len());
                let base = self.trees[tree]
                    .id
                    .split('_')
                    .next()
                    .unwrap_or("T")
                    .to_string();
                Some(Edit::RenameTree {
                    tree,
                    to: format!("{base}_v{}", self.serial + 1),
                })
            }
        }
    }

    /// Apply `edit`. Returns the obligations that must be re-decided: those
    /// (by their id after the edit) whose fingerprint is not among the
    /// fingerprints before it — a cache keyed by content can answer every
    /// other one, and must answer none of these.
    pub fn apply(&mut self, edit: &Edit) -> BTreeSet<String> {
        let before: BTreeSet<String> = self
            .obligations()
            .into_iter()
            .map(|o| o.fingerprint)
            .collect();
        self.serial += 1;
        match edit {
            Edit::LeafContract { key, variant } => {
                let c = self.contracts.get_mut(key).expect("contract exists");
                let shape = c.leaf.as_mut().expect("a leaf contract");
                shape.variant = *variant;
                let shape: LeafShape = shape.clone();
                c.guarantee = leaf_guarantee(&shape);
            }
            Edit::SwapLeaf { tree, at, to } | Edit::SubtreeBody { tree, at, to, .. } => {
                if let Node::Leaf { id, .. } = self.trees[*tree].root.at_mut(at) {
                    *id = to.clone();
                }
                if let Edit::SubtreeBody { refines, .. } = edit {
                    let t = &mut self.trees[*tree];
                    t.refines = t.refines.map(|r| r && *refines);
                }
            }
            Edit::Reorder { tree, at, first } => {
                if let Node::Control { children, .. } = self.trees[*tree].root.at_mut(at) {
                    children.swap(*first, *first + 1);
                }
                let t = &mut self.trees[*tree];
                if let TreeRole::Interface { .. } = t.role {
                    // Still refines exactly when success and failure are unchanged.
                    let (s, f) = success_failure(&self.contracts, &self.trees[*tree].root);
                    let c = &self.contracts[&self.trees[*tree].id];
                    let same = s == c.success && f == c.failure;
                    let t = &mut self.trees[*tree];
                    t.refines = if same { t.refines } else { None };
                }
            }
            Edit::RenameNode { tree, at, name } => {
                *self.trees[*tree].root.at_mut(at).name_mut() = name.clone();
            }
            Edit::RenameTree { tree, to } => {
                let from = std::mem::replace(&mut self.trees[*tree].id, to.clone());
                for t in &mut self.trees {
                    rename_refs(&mut t.root, &from, to);
                }
                for s in &mut self.specs {
                    if s.tree == from {
                        s.tree = to.clone();
                    }
                }
                if let Some(mut c) = self.contracts.remove(&from) {
                    c.key = to.clone();
                    self.contracts.insert(to.clone(), c);
                }
            }
        }
        self.obligations()
            .into_iter()
            .filter(|o| !before.contains(&o.fingerprint))
            .map(|o| o.id)
            .collect()
    }
}

fn rename_refs(n: &mut Node, from: &str, to: &str) {
    match n {
        Node::Sub { target, .. } if target == from => *target = to.to_string(),
        Node::Control { children, .. } => {
            for c in children {
                rename_refs(c, from, to);
            }
        }
        _ => {}
    }
}
