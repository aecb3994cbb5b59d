//! Lowering benchmarks (floors in ARCHITECTURE.md): read and lower every
//! BehaviorTree.CPP file of the shared corpus (each with the other files of
//! its repository, as `tests/corpus.rs` does; files that cannot lower are
//! counted, not fatal), and lower the largest tree once its SubTrees are
//! inlined. SubTrees that no corpus file defines (MoveIt Pro's built-in
//! objectives) get an unconstrained interface contract here, so that the
//! largest tree, which calls some, can be lowered at all.

use btltl::behavior::{self, Behavior};
use btltl::lower::{Options, Origin, lower};
use btltl::ltl::Store;
use btltl::read::xml::read_file;
use btltl::tree::{Document, Forest, Kind};
use criterion::{Criterion, criterion_group, criterion_main};
use std::collections::{BTreeMap, BTreeSet};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
}

fn xml_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable corpus directory") {
            let p = e.expect("directory entry").path();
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

/// Every readable document, grouped by repository.
fn read_corpus(dir: &Path) -> (BTreeMap<PathBuf, Vec<Document>>, usize) {
    let mut docs: BTreeMap<PathBuf, Vec<Document>> = BTreeMap::new();
    let mut unreadable = 0;
    for f in xml_files(dir) {
        let repo = dir.join(f.strip_prefix(dir).unwrap().components().next().unwrap());
        match read_file(&f) {
            Ok(d) => docs.entry(repo).or_default().push(d),
            Err(_) => unreadable += 1,
        }
    }
    (docs, unreadable)
}

/// Per document: a forest of it and the other files of its repository whose
/// tree IDs do not clash with the ones taken (Nav2 keeps old-branch copies).
fn forests(docs: &BTreeMap<PathBuf, Vec<Document>>) -> Vec<(Forest, Vec<String>)> {
    let mut out = Vec::new();
    for repo_docs in docs.values() {
        for (i, doc) in repo_docs.iter().enumerate() {
            let mut ids: BTreeSet<String> = doc.trees.iter().map(|t| t.id.clone()).collect();
            let mut chosen = vec![doc.clone()];
            for (j, other) in repo_docs.iter().enumerate() {
                if j != i && other.trees.iter().all(|t| !ids.contains(&t.id)) {
                    ids.extend(other.trees.iter().map(|t| t.id.clone()));
                    chosen.push(other.clone());
                }
            }
            let own = doc.trees.iter().map(|t| t.id.clone()).collect();
            out.push((Forest::new(chosen).expect("no clashing tree IDs"), own));
        }
    }
    out
}

/// Read and lower the whole corpus; returns (trees lowered, trees failed,
/// unreadable files).
fn load_and_lower(dir: &Path) -> (usize, usize, usize) {
    let (docs, unreadable) = read_corpus(dir);
    let contracts: BTreeMap<String, Behavior> = BTreeMap::new();
    let (mut ok, mut failed) = (0, 0);
    for (forest, ids) in forests(&docs) {
        for id in ids {
            let mut store = Store::new();
            match lower(&mut store, &forest, &contracts, &id, &Options::default()) {
                Ok(l) => {
                    black_box(l.behavior());
                    ok += 1;
                }
                Err(_) => failed += 1,
            }
        }
    }
    (ok, failed, unreadable)
}

/// Interface contracts (fresh, unconstrained) for every SubTree ID the
/// forest references but does not define.
fn missing_subtrees(store: &mut Store, forest: &Forest) -> BTreeMap<String, Behavior> {
    let mut out = BTreeMap::new();
    let ids: Vec<String> = forest.tree_ids().map(str::to_string).collect();
    for t in &ids {
        for n in forest.tree(t).unwrap().nodes() {
            if let Kind::SubTree { id } = &n.kind
                && forest.tree(id).is_none()
                && !out.contains_key(id)
            {
                let s = store.ap(&format!("{id}@s"));
                let f = store.ap(&format!("{id}@f"));
                out.insert(id.clone(), behavior::unconstrained(store, s, f));
            }
        }
    }
    out
}

/// The tree with the most nodes once its SubTrees are inlined: its forest,
/// ID, and tree-node count (synthetic parts of abstractions not counted).
fn largest(dir: &Path) -> (Forest, String, usize, usize) {
    let (docs, _) = read_corpus(dir);
    let mut best: Option<(Forest, String, usize, usize)> = None;
    for (forest, ids) in forests(&docs) {
        for id in ids {
            let mut store = Store::new();
            let contracts = missing_subtrees(&mut store, &forest);
            let Ok(l) = lower(&mut store, &forest, &contracts, &id, &Options::default()) else {
                continue;
            };
            let nodes = l
                .nodes
                .iter()
                .filter(|n| n.origin != Origin::Synthetic)
                .count();
            if best.as_ref().is_none_or(|b| nodes > b.2) {
                best = Some((forest.clone(), id, nodes, l.nodes.len()));
            }
        }
    }
    best.expect("some corpus tree lowers")
}

fn benches(c: &mut Criterion) {
    let dir = corpus_dir();
    if !dir.is_dir() {
        eprintln!(
            "no shared corpus at {}; lowering benchmarks skipped",
            dir.display()
        );
        return;
    }
    let (ok, failed, unreadable) = load_and_lower(&dir);
    eprintln!(
        "corpus: {ok} trees lowered, {failed} trees failed to lower, {unreadable} files \
         unreadable (tests/corpus.rs lists the files expected to fail)"
    );
    let mut g = c.benchmark_group("lower");
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.bench_function("corpus: read + lower every tree", |b| {
        b.iter(|| black_box(load_and_lower(&dir)))
    });
    let (forest, id, nodes, parts) = largest(&dir);
    {
        let mut store = Store::new();
        let contracts = missing_subtrees(&mut store, &forest);
        let l = lower(&mut store, &forest, &contracts, &id, &Options::default()).expect("lowers");
        let count = |o: fn(&Origin) -> bool| l.nodes.iter().filter(|n| o(&n.origin)).count();
        eprintln!(
            "largest tree: {id}, {nodes} nodes with SubTrees inlined ({parts} parts); {} \
             unknown controls/decorators (children not lowered), {} missing SubTrees given a \
             contract",
            count(|o| *o == Origin::Unconstrained),
            contracts.len()
        );
    }
    g.bench_function(format!("largest tree ({id}, {nodes} nodes): lower"), |b| {
        b.iter(|| {
            let mut store = Store::new();
            let contracts = missing_subtrees(&mut store, &forest);
            let l =
                lower(&mut store, &forest, &contracts, &id, &Options::default()).expect("lowers");
            black_box(l.behavior())
        })
    });
    g.finish();
}

criterion_group!(lower_benches, benches);
criterion_main!(lower_benches);
