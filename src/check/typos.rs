//! Warnings for what is probably a slip of the keyboard: a contract that no
//! node of any tree is keyed by (`[contracts.FolowPath]` leaves `FollowPath`
//! with the default), a contract keyed by a built-in node (its own semantics
//! is used, the contract never is), and a proposition of a spec or
//! environment that no contract, environment or other spec mentions (it is
//! unconstrained), and a built-in's name in the wrong case (`<inverter>`).
//! None of them changes a verdict; each names where it is.

use crate::ltl::Store;
use crate::read::manifest::Project;
use crate::source::SourcePos;
use crate::tree::catalogue::{Builtin, Leaf};
use std::collections::BTreeSet;

/// The warnings for `project`, in manifest order.
pub fn warnings(store: &Store, project: &Project) -> Vec<String> {
    // (From the outlines: a run answered from the cache parses no tree.)
    let forest = &project.forest;
    let mut ids: BTreeSet<&str> = forest.ids().collect();
    let mut leaves: BTreeSet<&str> = BTreeSet::new();
    let mut firsts: Vec<(&str, &SourcePos)> = Vec::new();
    for outline in forest.outlines() {
        for (id, used) in &outline.node_ids {
            if ids.insert(id) {
                firsts.push((id, &used.pos));
            }
            if used.leaf {
                leaves.insert(id);
            }
        }
    }
    let mut out = Vec::new();
    // What the XML reader tolerated.
    for outline in forest.outlines() {
        out.extend(
            outline
                .notes
                .iter()
                .map(|(pos, note)| format!("{pos}: {note}")),
        );
    }
    // A built-in's name in the wrong case (`<inverter>`): BehaviorTree.CPP
    // does not know it, and btltl takes it for a custom node.
    let builtins: Vec<&str> = Builtin::all()
        .flat_map(|b| b.names().iter().copied())
        .chain(["SubTree"])
        .collect();
    for (id, pos) in firsts {
        if builtins.contains(&id) {
            continue;
        }
        if let Some(b) = builtins.iter().find(|b| b.eq_ignore_ascii_case(id)) {
            out.push(format!(
                "{pos}: node \"{id}\" is not the built-in \"{b}\" (names are case-sensitive; \
                 BehaviorTree.CPP would not load it), so it is lowered as a custom node"
            ));
        }
    }
    let contracts = &project.manifest.contracts;
    for (full, c) in &contracts.contracts {
        // An instance contract is about its node ID.
        let key = crate::tree::selector::base(full);
        // (A leaf of that name, a custom action, does take the contract,
        // and so do the built-in leaves other than the two constant ones;
        // controls and decorators never do.)
        let never = match Builtin::from_id(key) {
            Some(Builtin::Leaf(Leaf::AlwaysSuccess | Leaf::AlwaysFailure)) => true,
            Some(Builtin::Leaf(_)) | None => false,
            Some(Builtin::Control(_) | Builtin::Decorator(_)) => !leaves.contains(key),
        };
        if never || (key == "SubTree" && !leaves.contains(key)) {
            out.push(format!(
                "{}: contract \"{full}\" is keyed by a built-in node, whose own semantics is \
                 used: the contract is never consulted",
                c.pos
            ));
        } else if !ids.contains(key) {
            let hint = closest(key, &ids)
                .map(|s| format!(" (did you mean \"{s}\"?)"))
                .unwrap_or_default();
            out.push(format!(
                "{}: contract \"{full}\" is keyed by no node of any tree{hint}",
                c.pos
            ));
        }
    }
    // Propositions a contract or environment constrains.
    let mut known: BTreeSet<u32> = BTreeSet::new();
    for c in contracts.contracts.values() {
        let b = c.behavior;
        for f in [b.success, b.failure, b.guarantee] {
            known.extend(store.aps_of(f));
        }
    }
    for e in contracts.environments.values() {
        let b = e.behavior;
        for f in [b.success, b.failure, b.guarantee] {
            known.extend(store.aps_of(f));
        }
    }
    for spec in &project.manifest.specs {
        for ap in store.aps_of(spec.formula.formula) {
            let name = store.ap_name(ap);
            // Status atoms and the lowering's own propositions are the
            // tree's.
            if known.contains(&ap) || name.contains(':') || name.contains('@') {
                continue;
            }
            out.push(format!(
                "{}: proposition \"{name}\" of spec \"{}\" is in no contract or environment, so \
                 nothing constrains it",
                spec.formula.pos, spec.name
            ));
        }
    }
    out
}

/// The node ID nearest to `key` (case aside, or at most two edits away).
fn closest<'a>(key: &str, ids: &BTreeSet<&'a str>) -> Option<&'a str> {
    let lower = key.to_lowercase();
    ids.iter()
        .map(|&id| {
            let d = if id.to_lowercase() == lower {
                0
            } else {
                edits(key, id)
            };
            (d, id)
        })
        .filter(|&(d, _)| d <= 2)
        .min()
        .map(|(_, id)| id)
}

/// Levenshtein distance (names are short).
fn edits(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance() {
        assert_eq!(edits("FolowPath", "FollowPath"), 1);
        assert_eq!(edits("abc", "abc"), 0);
        assert_eq!(edits("", "ab"), 2);
        let ids: BTreeSet<&str> = ["FollowPath", "Spin", "inverter"].into_iter().collect();
        assert_eq!(closest("FolowPath", &ids), Some("FollowPath"));
        assert_eq!(closest("Inverter", &ids), Some("inverter"));
        assert_eq!(closest("Backup", &ids), None);
    }
}
