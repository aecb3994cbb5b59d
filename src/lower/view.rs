//! What the lowering may read from the project, recorded as it is read.
//!
//! A cached plan is valid while everything its lowering read is unchanged
//! (`check::memo::fingerprint` hashes what [`Reads`] lists). The lowering
//! therefore sees the forest and the contracts only through a [`View`],
//! whose fields are private to this module: every accessor records its key
//! before it answers, so a lookup that forgets to record itself cannot be
//! written, and a new kind of lookup needs a new accessor here (and a line
//! in the fingerprint).
//!
//! Error messages read the forest too (`SubTree ... known trees: ...`);
//! they are never cached (a lowering that fails leaves no plan record), so
//! those accessors are marked as such and record nothing.

use super::Reads;
use crate::behavior::Behavior;
use crate::tree::{Category, Forest, Tree};
use std::collections::BTreeMap;

/// The forest and contracts a lowering reads, and what it read of them.
pub(super) struct View<'a> {
    forest: &'a Forest,
    contracts: &'a BTreeMap<String, Behavior>,
    reads: Reads,
}

impl<'a> View<'a> {
    pub(super) fn new(forest: &'a Forest, contracts: &'a BTreeMap<String, Behavior>) -> Self {
        View {
            forest,
            contracts,
            reads: Reads::default(),
        }
    }

    /// What was read, for the plan record.
    pub(super) fn into_reads(self) -> Reads {
        self.reads
    }

    /// The contract keyed `key`.
    pub(super) fn contract(&mut self, key: &str) -> Option<Behavior> {
        self.reads.contracts.insert(key.to_string());
        self.contracts.get(key).copied()
    }

    /// Every contract whose key starts with `prefix` (`ID[`: the instance
    /// contracts of an ID), present or not: the lowering depends on the
    /// whole range, and then on the one it picks
    /// ([`View::note_contract`]).
    pub(super) fn contracts_from(&mut self, prefix: &str) -> Vec<(&'a str, Behavior)> {
        self.reads.contracts.insert(prefix.to_string());
        self.contracts
            .range(prefix.to_string()..)
            .take_while(|(k, _)| k.starts_with(prefix))
            .map(|(k, b)| (k.as_str(), *b))
            .collect()
    }

    /// A contract key from [`View::contracts_from`] that the lowering uses.
    pub(super) fn note_contract(&mut self, key: &str) {
        self.reads.contracts.insert(key.to_string());
    }

    /// Whether some file defines a tree with ID `id`.
    pub(super) fn has_tree(&mut self, id: &str) -> bool {
        self.reads.trees.insert(id.to_string());
        self.forest.defines(id)
    }

    /// The tree that `<SubTree ID="id">` in tree `from` names, and its
    /// resolved name (`None` when no file, or more than one with none
    /// preferred, defines it).
    pub(super) fn subtree(&mut self, from: &str, id: &str) -> Option<(&'a Tree, String)> {
        self.reads.trees.insert(id.to_string());
        let name = self.forest.subtree_target(from, id)?;
        Some((self.forest.tree(&name)?, name))
    }

    /// The tree named `name` (already resolved), the one being lowered.
    pub(super) fn root(&mut self, name: &str) -> Option<&'a Tree> {
        self.reads.trees.insert(name.to_string());
        self.forest.tree(name)
    }

    /// Whether `<TreeNodesModel>` declares node ID `id` a condition.
    pub(super) fn modelled_as_condition(&mut self, id: &str) -> bool {
        self.reads.models.insert(id.to_string());
        self.forest
            .model(id)
            .is_some_and(|m| m.category == Category::Condition)
    }

    /// For an error message only (never cached): the files defining `id`.
    pub(super) fn files_defining_for_error(&self, id: &str) -> Vec<&'a str> {
        self.forest
            .defining(id)
            .into_iter()
            .map(|(name, _)| name)
            .collect()
    }

    /// For an error message only (never cached): up to `n` tree IDs.
    pub(super) fn some_tree_names_for_error(&self, n: usize) -> String {
        self.forest.some_names(n)
    }
}
