//! The generator against the planner: obligation ids, intended verdicts, and
//! the dependency model of every kind of edit.

use super::outcome::formula_keys;
use super::*;
use crate::check::{CacheChoice, CheckOptions, check_project};
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

fn small(seed: u64) -> Params {
    Params {
        seed,
        trees: 24,
        nodes_per_tree: 7,
        shared: 10,
        depth: 3,
        groups: 12,
        failing: 2,
        big_tree: None,
    }
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btltl-synth-unit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn model(repo: &Repo) -> BTreeMap<String, ObligationModel> {
    repo.obligations()
        .into_iter()
        .map(|o| (o.id.clone(), o))
        .collect()
}

#[test]
fn deterministic_from_the_seed() {
    assert_eq!(generate(&small(3)).files(), generate(&small(3)).files());
    assert_ne!(generate(&small(3)).files(), generate(&small(4)).files());
}

#[test]
fn ids_and_verdicts_are_the_planned_ones() {
    for seed in [1, 2] {
        let mut params = small(seed);
        // Seed 2 also has a (small) big tree.
        params.big_tree = (seed == 2).then_some(300);
        let repo = generate(&params);
        let d = dir(&format!("verdicts{seed}"));
        repo.write_to(&d).unwrap();
        let run = check_project(
            &d.join("btltl.toml"),
            &CheckOptions {
                cache: CacheChoice::Off,
                ..CheckOptions::default()
            },
        )
        .expect("a generated repo is good input");
        let m = model(&repo);
        let got: BTreeMap<&str, &str> = run
            .results
            .iter()
            .map(|r| (r.id.as_str(), r.status.name()))
            .collect();
        let ids: BTreeSet<&str> = m.keys().map(String::as_str).collect();
        assert_eq!(got.keys().copied().collect::<BTreeSet<_>>(), ids);
        for (id, o) in &m {
            assert_eq!(Some(got[id.as_str()]), o.expected, "{id}");
        }
        assert_eq!(
            got.values().filter(|s| **s == "fails").count(),
            2,
            "exactly the specs generated to fail fail"
        );
        assert!(
            m.keys().any(|k| k.starts_with("pre:")),
            "a weak interface is used"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// Each edit kind once on a fresh repo: what it must re-run, said in terms of
/// the structural dependencies, and checked against the formulas the
/// planner builds.
#[test]
fn each_edit_reruns_what_it_should() {
    let d = dir("edits");
    let mut rng = Rng::new(11);
    for (step, kind) in EditKind::ALL
        .iter()
        .cycle()
        .take(3 * EditKind::ALL.len())
        .enumerate()
    {
        let mut repo = generate(&small(5 + step as u64));
        repo.write_to(&d).unwrap();
        let keys_before = formula_keys(&d.join("btltl.toml")).unwrap();
        let before = model(&repo);
        let Some(edit) = repo.random_edit(*kind, &mut rng) else {
            continue;
        };
        let must = repo.apply(&edit);
        let after = model(&repo);
        let touching = |file: &str| -> BTreeSet<String> {
            after
                .values()
                .filter(|o| o.deps.files.contains(file) && !o.id.starts_with("contract:"))
                .map(|o| o.id.clone())
                .collect()
        };
        match &edit {
            Edit::LeafContract { key, .. } => {
                let mut expect: BTreeSet<String> = after
                    .values()
                    .filter(|o| {
                        o.deps.contract_keys.contains(key) && !o.id.starts_with("contract:")
                    })
                    .map(|o| o.id.clone())
                    .collect();
                expect.insert(format!("contract:{key}"));
                assert_eq!(must, expect, "{edit:?}");
            }
            Edit::SwapLeaf { tree, .. } | Edit::Reorder { tree, .. } => {
                assert_eq!(must, touching(&repo.trees[*tree].file), "{edit:?}");
            }
            Edit::SubtreeBody { tree, .. } => {
                let id = &repo.trees[*tree].id;
                assert_eq!(
                    must,
                    BTreeSet::from([format!("interface:{id}")]),
                    "{edit:?}"
                );
                assert_eq!(
                    touching(&repo.trees[*tree].file),
                    must,
                    "used only through its interface"
                );
            }
            Edit::RenameNode { .. } => assert!(must.is_empty(), "{edit:?}: {must:?}"),
            Edit::RenameTree { tree, to } => {
                // Only names of fresh propositions (memory nodes' paths) and
                // the ids of pre obligations change.
                let old = before
                    .keys()
                    .find(|k| !after.contains_key(*k) && !k.starts_with("pre:"))
                    .cloned();
                for id in &must {
                    let o = &after[id];
                    assert!(
                        id.starts_with("pre:")
                            || o.deps.bodies.contains(to)
                            || o.deps.interfaces.contains(to)
                            || o.deps.files.contains(&repo.trees[*tree].file),
                        "{edit:?}: {id} does not use the renamed tree (old id {old:?})"
                    );
                    assert!(!id.starts_with("contract:"), "{edit:?}: {id}");
                }
            }
        }
        // The model against the planner's formulas: exactly the obligations
        // whose formulas are new content are in `must`.
        repo.write_to(&d).unwrap();
        let keys_after = formula_keys(&d.join("btltl.toml")).unwrap();
        let old: BTreeSet<&String> = keys_before.values().collect();
        let new_content: BTreeSet<String> = keys_after
            .iter()
            .filter(|(_, k)| !old.contains(k))
            .map(|(id, _)| id.clone())
            .collect();
        assert_eq!(must, new_content, "{edit:?}");
        if let Edit::SubtreeBody { tree, refines, .. } = &edit {
            let run = check_project(
                &d.join("btltl.toml"),
                &CheckOptions {
                    cache: CacheChoice::Off,
                    ..CheckOptions::default()
                },
            )
            .unwrap();
            let id = format!("interface:{}", repo.trees[*tree].id);
            let status = run
                .results
                .iter()
                .find(|r| r.id == id)
                .unwrap()
                .status
                .name();
            assert_eq!(status, if *refines { "holds" } else { "fails" }, "{edit:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}
