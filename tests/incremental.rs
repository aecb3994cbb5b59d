//! Incremental checking on generated repositories (`btltl::synth`): random
//! edit sequences, and after every edit a check with a cache and one without.
//!
//! What is asserted, per step:
//! - the same status for every obligation id, and the same exit code, with
//!   and without the cache;
//! - which obligations the cached run decides, against the generator's
//!   dependency model (its fingerprints; see `src/synth/deps.rs`). Two
//!   inclusions, because a cache may keep content from before the previous run
//!   (an edit that goes back to earlier content may then be answered):
//!   `decided ⊆ CHANGED` (fingerprint not in the previous run: nothing else
//!   may be re-decided), and every fingerprint never seen in any earlier run
//!   is decided by at least one obligation that has it. Without such
//!   reverts the two meet: decided = CHANGED;
//! - a result carried by refinement names a strong interface that the
//!   obligation uses and that holds in this run.
//!
//! `model_matches_planned_formulas` checks the model itself against the
//! planner's formulas (no cache involved): after each edit, the model's set is
//! exactly the obligations whose formula content is new.
//! `assertions_accept_an_ideal_cache_and_reject_wrong_ones` runs the per-step
//! assertions on a simulated formula-keyed cache (they pass) and on a stale
//! and a wasteful one (they fail).

use btltl::synth::outcome::{CheckOutput, formula_keys, run_check};
use btltl::synth::{EditKind, ObligationModel, Params, Repo, Rng, generate};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");
const STEPS: usize = 20;
const SEEDS: [u64; 3] = [1, 2, 3];

fn params(seed: u64) -> Params {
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

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btltl-incremental-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn model(repo: &Repo) -> BTreeMap<String, ObligationModel> {
    repo.obligations()
        .into_iter()
        .map(|o| (o.id.clone(), o))
        .collect()
}

fn random_edit(repo: &Repo, rng: &mut Rng) -> btltl::synth::Edit {
    loop {
        let kind = *rng.pick(&EditKind::ALL);
        if let Some(e) = repo.random_edit(kind, rng) {
            return e;
        }
    }
}

fn check(project: &Path, extra: &[&str]) -> btltl::synth::outcome::Run {
    run_check(Path::new(BIN), project, extra).unwrap_or_else(|e| panic!("{e}"))
}

/// The assertions of the module doc for one step.
fn compare(
    step: &str,
    cached: &CheckOutput,
    fresh: &CheckOutput,
    m: &BTreeMap<String, ObligationModel>,
    changed: &BTreeSet<String>,
    history: &BTreeSet<String>,
) {
    assert_eq!(
        cached.statuses(),
        fresh.statuses(),
        "{step}: statuses with and without the cache"
    );
    let ids: BTreeSet<&String> = m.keys().collect();
    assert_eq!(
        fresh.obligations.keys().collect::<BTreeSet<_>>(),
        ids,
        "{step}: the model knows every obligation"
    );
    // Work done in this run: obligations decided, and specs carried across an
    // edit by a refinement check decided now (`carry:`, check::flex).
    let carried: BTreeSet<String> = cached
        .obligations
        .iter()
        .filter(|(_, r)| {
            r.source == "refinement"
                && r.carried_by
                    .as_deref()
                    .is_some_and(|b| b.starts_with("carry:"))
        })
        .map(|(id, _)| id.clone())
        .collect();
    let decided: BTreeSet<String> = cached.decided().union(&carried).cloned().collect();
    let extra: Vec<&String> = decided.difference(changed).collect();
    assert!(
        extra.is_empty(),
        "{step}: re-decided although nothing they are built from changed: {extra:?}"
    );
    let mut new_fps: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (id, o) in m {
        if !history.contains(&o.fingerprint) {
            new_fps.entry(&o.fingerprint).or_default().push(id);
        }
    }
    let missing: Vec<&Vec<&str>> = new_fps
        .values()
        .filter(|ids| !ids.iter().any(|id| decided.contains(*id)))
        .collect();
    assert!(
        missing.is_empty(),
        "{step}: content never seen before, yet not decided: {missing:?} ({} decided, {} cached)",
        decided.len(),
        cached.obligations.values().filter(|r| r.cached).count()
    );
    for (id, r) in &cached.obligations {
        assert_eq!(
            r.cached,
            r.source == "cache",
            "{step}: {id}: cached flag and source agree"
        );
        if carried.contains(id) {
            let by = r.carried_by.as_deref().unwrap_or("");
            assert!(
                by.starts_with(&format!("carry:{}:", id.trim_start_matches("spec:"))),
                "{step}: {id} carried by {by:?}, which is not about it"
            );
            assert_eq!(r.status, fresh.obligations[id].status, "{step}: {id}");
        } else if r.source == "refinement" {
            let by = r.carried_by.as_deref().unwrap_or("");
            let s = by
                .strip_prefix("interface:")
                .unwrap_or_else(|| panic!("{step}: {id} carried by {by:?}, not an interface"));
            assert!(
                m[id].deps.interfaces.contains(s),
                "{step}: {id} carried by {by}, which it does not use"
            );
            assert_eq!(
                cached.obligations[by].status, "holds",
                "{step}: {id} carried by {by}, which does not hold"
            );
        }
    }
    let summary = |k: &str| cached.summary[k].as_u64();
    assert_eq!(
        summary("decided"),
        Some(cached.decided().len() as u64),
        "{step}: summary.decided"
    );
}

#[test]
fn cache_decides_exactly_what_changed() {
    for seed in SEEDS {
        let dir = scratch(&format!("edits{seed}"));
        let project = dir.join("repo");
        let cache = dir.join("cache");
        let cache_arg = cache.to_str().unwrap();
        let mut repo = generate(&params(seed));
        repo.write_to(&project).unwrap();
        let mut rng = Rng::new(seed * 7919);
        let mut history: BTreeSet<String> = BTreeSet::new();
        let mut changed: BTreeSet<String> = model(&repo).into_keys().collect();
        let mut reverts = 0;
        for step in 0..=STEPS {
            let label = if step == 0 {
                format!("seed {seed}, cold")
            } else {
                let edit = random_edit(&repo, &mut rng);
                changed = repo.apply(&edit);
                repo.write_to(&project).unwrap();
                format!("seed {seed}, step {step}: {edit:?}")
            };
            let m = model(&repo);
            let with = check(&project, &["--cache", cache_arg]);
            let without = check(&project, &["--no-cache"]);
            assert_eq!(with.code, without.code, "{label}: exit code");
            compare(
                &label,
                &with.output,
                &without.output,
                &m,
                &changed,
                &history,
            );
            let fresh_ids: BTreeSet<String> = m
                .values()
                .filter(|o| !history.contains(&o.fingerprint))
                .map(|o| o.id.clone())
                .collect();
            if fresh_ids != changed {
                reverts += 1;
            }
            history.extend(m.into_values().map(|o| o.fingerprint));
        }
        println!("seed {seed}: {STEPS} edits, {reverts} went back to content seen before");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn nothing_changed_decides_nothing() {
    let dir = scratch("unchanged");
    let project = dir.join("repo");
    let cache = dir.join("cache");
    let cache_arg = cache.to_str().unwrap();
    let mut repo = generate(&params(9));
    repo.write_to(&project).unwrap();
    let first = check(&project, &["--cache", cache_arg]);
    assert!(!first.output.decided().is_empty());
    let mut rng = Rng::new(5);
    for round in 0..3 {
        // Round 0: nothing touched; then a name attribute changes (no
        // semantic change, a file changes).
        if round > 0 {
            let e = repo.random_edit(EditKind::RenameNode, &mut rng).unwrap();
            assert!(repo.apply(&e).is_empty());
            repo.write_to(&project).unwrap();
        }
        let again = check(&project, &["--cache", cache_arg]);
        assert_eq!(again.output.statuses(), first.output.statuses());
        let not_cached: Vec<(&String, &str)> = again
            .output
            .obligations
            .iter()
            .filter(|(_, r)| r.source != "cache")
            .map(|(id, r)| (id, r.source.as_str()))
            .collect();
        assert!(
            not_cached.is_empty(),
            "round {round}: not from the cache: {not_cached:?}"
        );
        assert_eq!(again.output.summary["decided"].as_u64(), Some(0));
        assert_eq!(
            again.output.summary["cached"].as_u64(),
            again.output.summary["total"].as_u64(),
            "round {round}: every obligation from the cache"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn model_matches_planned_formulas() {
    for seed in SEEDS {
        let dir = scratch(&format!("formulas{seed}"));
        let mut repo = generate(&params(seed + 100));
        repo.write_to(&dir).unwrap();
        let manifest = dir.join("btltl.toml");
        let mut keys = formula_keys(&manifest).unwrap();
        let mut rng = Rng::new(seed);
        for step in 0..STEPS {
            let edit = random_edit(&repo, &mut rng);
            let must = repo.apply(&edit);
            repo.write_to(&dir).unwrap();
            let now = formula_keys(&manifest).unwrap();
            let before: BTreeSet<&String> = keys.values().collect();
            let new_content: BTreeSet<String> = now
                .iter()
                .filter(|(_, k)| !before.contains(k))
                .map(|(id, _)| id.clone())
                .collect();
            assert_eq!(must, new_content, "seed {seed}, step {step}: {edit:?}");
            // Equal fingerprints, equal formulas (the model's other half).
            let mut by_fp: BTreeMap<String, &String> = BTreeMap::new();
            for o in repo.obligations() {
                if let Some(k) = by_fp.get(&o.fingerprint) {
                    assert_eq!(
                        *k, &now[&o.id],
                        "seed {seed}, step {step}: {} shares a fingerprint",
                        o.id
                    );
                } else {
                    by_fp.insert(o.fingerprint.clone(), &now[&o.id]);
                }
            }
            keys = now;
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The assertions above against a simulated ideal cache (an obligation is
/// answered exactly when its formulas' content was seen in an earlier run),
/// and against two wrong ones: they accept the first and reject the others,
/// so the test above can fail, and a correct cache can pass it.
#[test]
fn assertions_accept_an_ideal_cache_and_reject_wrong_ones() {
    use btltl::check::{CacheChoice, CheckOptions, check_project};
    use btltl::synth::outcome::Reported;
    let dir = scratch("ideal");
    let manifest = dir.join("btltl.toml");
    let mut repo = generate(&params(4));
    repo.write_to(&dir).unwrap();
    let mut rng = Rng::new(4);
    let mut seen_keys: BTreeSet<String> = BTreeSet::new();
    let mut history: BTreeSet<String> = BTreeSet::new();
    let mut changed: BTreeSet<String> = model(&repo).into_keys().collect();
    let (mut rejected_stale, mut rejected_wasteful) = (0, 0);
    for step in 0..STEPS {
        if step > 0 {
            let edit = random_edit(&repo, &mut rng);
            changed = repo.apply(&edit);
            repo.write_to(&dir).unwrap();
        }
        let run = check_project(
            &manifest,
            &CheckOptions {
                cache: CacheChoice::Off,
                ..CheckOptions::default()
            },
        )
        .unwrap();
        let keys = formula_keys(&manifest).unwrap();
        let output = |source: &dyn Fn(&str) -> &'static str| {
            let obligations: BTreeMap<String, Reported> = run
                .results
                .iter()
                .map(|r| {
                    let s = source(&r.id);
                    let rep = Reported {
                        status: r.status.name().to_string(),
                        cached: s == "cache",
                        source: s.to_string(),
                        carried_by: None,
                    };
                    (r.id.clone(), rep)
                })
                .collect();
            let decided = obligations
                .values()
                .filter(|r| r.source == "decided")
                .count();
            CheckOutput {
                obligations,
                summary: serde_json::json!({ "decided": decided }),
            }
        };
        let ideal = |id: &str| {
            if seen_keys.contains(&keys[id]) {
                "cache"
            } else {
                "decided"
            }
        };
        let m = model(&repo);
        let fresh = output(&|_| "decided");
        compare(
            &format!("ideal, step {step}"),
            &output(&ideal),
            &fresh,
            &m,
            &changed,
            &history,
        );
        // A stale cache: answers one obligation whose content is new.
        let new_ids: Vec<&String> = m
            .values()
            .filter(|o| !history.contains(&o.fingerprint))
            .filter(|o| {
                m.values()
                    .filter(|p| p.fingerprint == o.fingerprint)
                    .count()
                    == 1
            })
            .map(|o| &o.id)
            .collect();
        if let Some(victim) = new_ids.first() {
            let stale = output(&|id| {
                if id == victim.as_str() {
                    "cache"
                } else {
                    ideal(id)
                }
            });
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                compare("stale", &stale, &fresh, &m, &changed, &history)
            }));
            assert!(
                r.is_err(),
                "step {step}: a stale answer for {victim} was accepted"
            );
            rejected_stale += 1;
        }
        // A wasteful cache: re-decides one obligation that did not change.
        if let Some(victim) = m.keys().find(|id| !changed.contains(*id)) {
            let wasteful = output(&|id| {
                if id == victim.as_str() {
                    "decided"
                } else {
                    ideal(id)
                }
            });
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                compare("wasteful", &wasteful, &fresh, &m, &changed, &history)
            }));
            assert!(
                r.is_err(),
                "step {step}: re-deciding unchanged {victim} was accepted"
            );
            rejected_wasteful += 1;
        }
        seen_keys.extend(keys.into_values());
        history.extend(m.into_values().map(|o| o.fingerprint));
    }
    println!("rejected {rejected_stale} stale and {rejected_wasteful} wasteful simulated caches");
    assert!(rejected_stale > 0 && rejected_wasteful > 0);
    let _ = std::fs::remove_dir_all(&dir);
}
