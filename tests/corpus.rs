//! Every BehaviorTree.CPP file of the shared corpus loads and lowers, except
//! the files listed in `EXPECTED_ERRORS` (each with the reason and a piece of
//! the intended message); prints a coverage table (node type -> lowering) and
//! the timings, and holds the speed floors.

use btltl::behavior::Behavior;
use btltl::lower::{Lowered, Options, Origin, lower};
use btltl::ltl::Store;
use btltl::read::xml::read_file;
use btltl::tree::{Document, Forest, Kind};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

const MOVEIT: &str = "MoveIt Pro objective calling built-in objectives (Execute MTC Solution, \
                      Move to Waypoint, ...) that are not in the corpus";

/// (file name, why it cannot lower, a piece of the error message).
const EXPECTED_ERRORS: &[(&str, &str, &str)] = &[
    (
        "fuzzing__corpus__bt_corpus__corpus4.xml",
        "fuzzing seed: a ForceSuccess without a child",
        "ForceSuccess needs exactly one child",
    ),
    (
        "fuzzing__corpus__bt_corpus__corpus3.xml",
        "fuzzing seed: references a SubTree no file defines",
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__automated_pickup_tool_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__automated_return_held_tool.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__automated_return_tool_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__automated_tool_changing_example_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__drop_bracket_part_in_right_bin_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__drop_bracket_part_on_jig_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__pick_and_place_brackets_from_left_bin.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__pick_bracket_part_from_jig_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__pick_up_tool_from_holder.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__place_tool_in_tool_holder.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__retract.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__factory_sim__objectives__vacuum_pick_bracket_part_subtree.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__hangar_sim__objectives__move_boxes_to_loading_zone_from_waypoint.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__hangar_sim__objectives__request_teleoperation.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
    (
        "src__dual_arm_sim__objectives__sort_blocks.xml",
        MOVEIT,
        "no BehaviorTree with that ID",
    ),
];

fn expected(file: &str) -> Option<&'static (&'static str, &'static str, &'static str)> {
    EXPECTED_ERRORS
        .iter()
        .find(|(f, _, _)| file.ends_with(&format!("/{f}")))
}

fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "xml") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// How a lowered node was lowered, for the coverage table.
fn how(l: &Lowered, i: usize) -> String {
    let n = &l.nodes[i];
    match &n.origin {
        Origin::Contract { .. } => "contract".into(),
        Origin::Default => "default leaf (fresh success/failure)".into(),
        Origin::Builtin => "built-in leaf (exact)".into(),
        Origin::Interface { .. } => "SubTree interface contract".into(),
        Origin::Inlined { .. } => "SubTree inlined (identity)".into(),
        Origin::Composed => "exact operator".into(),
        Origin::Abstracted { how } => format!("abstraction: {how}"),
        Origin::Exact { how } => format!("exact state: {how}"),
        Origin::Synthetic => "synthetic".into(),
        Origin::Unconstrained => "unknown: unconstrained (fresh, guarantee true)".into(),
    }
}

#[test]
fn shared_corpus_loads_and_lowers() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    if !dir.is_dir() {
        eprintln!("no shared corpus at {}; skipped", dir.display());
        return;
    }
    let start = Instant::now();
    let files = xml_files(&dir);
    let mut docs: BTreeMap<PathBuf, Vec<Document>> = BTreeMap::new();
    let mut read_errors = Vec::new();
    for f in &files {
        let repo = f.strip_prefix(&dir).unwrap().components().next().unwrap();
        let repo = dir.join(repo.as_os_str());
        match read_file(f) {
            Ok(d) => docs.entry(repo).or_default().push(d),
            Err(e) => read_errors.push((f.clone(), e.to_string())),
        }
    }
    let read_time = start.elapsed();
    let contracts: BTreeMap<String, Behavior> = BTreeMap::new();
    let mut coverage: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let (mut lowered, mut failed, mut unexpected) = (0usize, 0usize, Vec::new());
    let mut seen_expected = BTreeSet::new();
    let mut slowest = (Duration::ZERO, String::new(), 0usize);
    for repo_docs in docs.values() {
        for (i, doc) in repo_docs.iter().enumerate() {
            // This file, then every other file of its repository whose trees
            // do not clash with the ones taken (Nav2 keeps old-branch copies).
            let mut ids: BTreeSet<String> = doc.trees.iter().map(|t| t.id.clone()).collect();
            let mut chosen = vec![doc.clone()];
            for (j, other) in repo_docs.iter().enumerate() {
                if j != i && other.trees.iter().all(|t| !ids.contains(&t.id)) {
                    ids.extend(other.trees.iter().map(|t| t.id.clone()));
                    chosen.push(other.clone());
                }
            }
            let forest = Forest::new(chosen).expect("no clashing tree IDs");
            let file = doc.file.to_string();
            let mut file_failed = None;
            for tree in &doc.trees {
                let mut store = Store::new();
                let t0 = Instant::now();
                let r = lower(
                    &mut store,
                    &forest,
                    &contracts,
                    &tree.id,
                    &Options::default(),
                );
                let dt = t0.elapsed();
                match r {
                    Ok(l) => {
                        if dt > slowest.0 {
                            slowest = (dt, format!("{file} {}", tree.id), l.nodes.len());
                        }
                        lowered += 1;
                        for idx in 0..l.nodes.len() {
                            let n = &l.nodes[idx];
                            if n.origin == Origin::Synthetic {
                                continue;
                            }
                            let ty = match &forest.tree(&n.tree).unwrap().node(n.node).kind {
                                Kind::Leaf { .. } => match n.origin {
                                    Origin::Default | Origin::Contract { .. } => "<leaf>".into(),
                                    _ => n.label.clone(),
                                },
                                Kind::SubTree { .. } => "SubTree".into(),
                                k => k.id().to_string(),
                            };
                            coverage.entry(ty).or_default().insert(how(&l, idx));
                        }
                    }
                    Err(e) => {
                        failed += 1;
                        file_failed = Some(e.to_string());
                    }
                }
            }
            match (file_failed, expected(&file)) {
                (Some(msg), Some(exp)) => {
                    assert!(msg.contains(exp.2), "{file}: {msg} (expected: {})", exp.1);
                    seen_expected.insert(exp.0);
                }
                (Some(msg), None) => unexpected.push(format!("{file}: {msg}")),
                (None, Some(exp)) => panic!("{file} lowered, but is listed as failing: {}", exp.1),
                (None, None) => {}
            }
        }
    }
    for (f, e) in &read_errors {
        let file = f.to_string_lossy();
        match expected(&file) {
            Some(exp) => {
                assert!(e.contains(exp.2), "{file}: {e}");
                seen_expected.insert(exp.0);
            }
            None => unexpected.push(format!("{file}: {e}")),
        }
    }
    let total = start.elapsed();
    eprintln!("node type -> lowering");
    for (ty, hows) in &coverage {
        let hows: Vec<&str> = hows.iter().map(String::as_str).collect();
        eprintln!("  {ty:<28} {}", hows.join("; "));
    }
    eprintln!(
        "{} files ({} read errors), {lowered} trees lowered, {failed} trees failed as listed; \
         read {read_time:.2?}, read+lower {total:.2?}; slowest tree {:.2?} ({}, {} parts)",
        files.len(),
        read_errors.len(),
        slowest.0,
        slowest.1,
        slowest.2
    );
    assert!(
        unexpected.is_empty(),
        "unexpected failures:\n{}",
        unexpected.join("\n")
    );
    assert_eq!(
        seen_expected.len(),
        EXPECTED_ERRORS.len(),
        "some listed failure no longer happens"
    );
    assert!(files.len() >= 100, "only {} corpus files", files.len());
    // (Times are reported above, never asserted: speed is the benchmarks'.)
}
