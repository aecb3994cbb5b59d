//! `btltl check`, `btltl verify` and `btltl behavior`.

use super::{Format, Global, errln, jsonln, out, outln};
use crate::behavior::Behavior;
use crate::check::{CheckOptions, check_project};
use crate::decide::Limits;
use crate::lower::{self, LowerError, Options};
use crate::ltl::print::SharedText;
use crate::ltl::{Store, parse};
use crate::obligation::run::run_all_with_progress;
use crate::obligation::{Kind, Obligation, ObligationResult, plan_verify};
use crate::read::manifest::{ContractSet, Manifest, Project};
use crate::report::{self, exit};
use crate::source::{InputError, InputErrors};
use crate::tree::Forest;
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn print_input_errors(e: &InputErrors) -> i32 {
    for err in &e.0 {
        errln!("error: {err}");
    }
    exit::BAD_INPUT
}

/// Bad input of `check` or `verify`: the errors on standard error and, with
/// `--format sarif`, a log that says the run failed and why (a CI upload step
/// then gets a valid file instead of an empty one).
fn bad_input(global: &Global, root: &Path, e: &InputErrors) -> i32 {
    if global.format == Format::Sarif {
        jsonln!("{}", report::sarif::input_errors(e, root));
    }
    print_input_errors(e)
}

/// The manifest for PATH: a `btltl.toml` file, or the nearest one from a folder
/// up through its parents.
pub(super) fn manifest_path(path: Option<&Path>) -> Result<PathBuf, String> {
    let start = path.unwrap_or(Path::new("."));
    if start.is_file() {
        return Ok(start.to_path_buf());
    }
    if !start.exists() {
        return Err(format!("{}: no such file or folder", start.display()));
    }
    Manifest::find(start)
        .ok_or_else(|| format!("no btltl.toml in {} or any parent folder", start.display()))
}

/// Print `results`; `sarif` says what SARIF locations are relative to and
/// where the trees are (`None` for the other formats).
fn print_results(
    global: &Global,
    store: &Store,
    results: &[ObligationResult],
    sarif: Option<&report::sarif::Context<'_>>,
) {
    match (global.format, sarif) {
        (Format::Sarif, Some(ctx)) => jsonln!("{}", report::sarif::sarif(store, results, ctx)),
        (Format::Json | Format::Sarif, _) => {
            super::write_json_line(&report::check::report(store, results));
        }
        (Format::Text, _) => out!(
            "{}",
            report::check::text(store, results, global.quiet, global.verbose)
        ),
    }
}

pub fn run_check(global: &Global, path: Option<&Path>, options: &CheckOptions) -> i32 {
    let manifest = match manifest_path(path) {
        Ok(p) => p,
        Err(e) => {
            errln!("error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let root = match manifest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let progress = super::progress::Progress::new(global);
    let mut options = options.clone();
    options.progress = Some(progress.callback());
    let run = check_project(&manifest, &options);
    progress.finish();
    let run = match run {
        Ok(r) => r,
        Err(e) => return bad_input(global, root, &e),
    };
    for w in &run.warnings {
        errln!("warning: {w}");
    }
    if global.format == Format::Sarif {
        // The results name counterexample nodes by path; the positions are in
        // the trees, read again only when there is a counterexample to place.
        let project = run
            .results
            .iter()
            .any(|r| r.counterexample.is_some())
            .then(|| Project::load(&manifest, &mut Store::new()).ok())
            .flatten();
        let ctx = report::sarif::Context {
            root,
            forest: project.as_ref().map(|p| &p.forest),
            fallback: None,
        };
        print_results(global, &run.store, &run.results, Some(&ctx));
    } else {
        print_results(global, &run.store, &run.results, None);
    }
    let code = run.exit_code();
    // The process ends here: freeing a large run's formulas and trees one by
    // one would only delay the exit.
    std::mem::forget(run);
    code
}

/// Trees and contracts for `verify` and `behavior`: from an XML file (with an
/// optional contracts file), or from the manifest around the current folder.
fn load_trees(
    store: &mut Store,
    tree_file: Option<&Path>,
    contracts: Option<&Path>,
) -> Result<(Forest, BTreeMap<String, Behavior>, ContractSet), InputErrors> {
    match tree_file {
        Some(file) => {
            // Without a manifest, the file's folder is the project root that
            // its includes must stay in.
            let root = file.parent().unwrap_or(Path::new(""));
            let forest = crate::read::include::read_forest(&[file.to_path_buf()], root)?;
            let set = match contracts {
                Some(c) => ContractSet::read_file(c, store)?,
                None => ContractSet::default(),
            };
            Ok((forest, set.behaviors(), set))
        }
        None => {
            let manifest = manifest_path(None).map_err(crate::source::InputError::general)?;
            let project = Project::load(&manifest, store)?;
            let mut set = project.manifest.contracts.clone();
            if let Some(c) = contracts {
                let extra = ContractSet::read_file(c, store)?;
                set.contracts.extend(extra.contracts);
                set.environments.extend(extra.environments);
            }
            Ok((project.forest, set.behaviors(), set))
        }
    }
}

/// The tree to use: `--tree`, else the file's `main_tree_to_execute`, else its
/// only tree.
fn pick_tree(forest: &Forest, tree: Option<&str>) -> Result<String, String> {
    if let Some(t) = tree {
        return forest.resolve(t);
    }
    if let [main] = &forest.main_trees()[..] {
        return Ok(main.clone());
    }
    let ids: Vec<&str> = forest.tree_ids().collect();
    match ids[..] {
        [only] => Ok(only.to_string()),
        _ => Err(format!(
            "several trees and no main_tree_to_execute: pick one with --tree ({})",
            forest.some_names(8)
        )),
    }
}

pub struct VerifyArgs<'a> {
    pub tree_file: &'a Path,
    pub spec: &'a str,
    pub tree: Option<&'a str>,
    pub contracts: Option<&'a Path>,
    pub env: Option<&'a str>,
    pub strict: bool,
}

pub fn run_verify(global: &Global, limits: &Limits, args: &VerifyArgs<'_>) -> i32 {
    match verify(global, limits, args) {
        Ok(code) => code,
        Err(e) => bad_input(global, Path::new("."), &e),
    }
}

fn verify(global: &Global, limits: &Limits, args: &VerifyArgs<'_>) -> Result<i32, InputErrors> {
    let general = |e: String| InputErrors::from(InputError::general(e));
    let mut store = Store::new();
    let (forest, behaviors, _) = load_trees(&mut store, Some(args.tree_file), args.contracts)?;
    let tree = pick_tree(&forest, args.tree).map_err(general)?;
    let phi = parse(&mut store, args.spec).map_err(|e| general(format!("<spec>:{e}")))?;
    let env = match args.env {
        Some(text) => {
            let g = parse(&mut store, text).map_err(|e| general(format!("<env>:{e}")))?;
            Some(Behavior::new(store.ff(), store.ff(), g))
        }
        None => None,
    };
    let options = Options {
        strict: args.strict,
        timeout: limits.timeout,
        ..Default::default()
    };
    let obligations = match lower::lower(&mut store, &forest, &behaviors, &tree, &options) {
        Ok(lowered) => plan_verify(&mut store, lowered, phi, env).obligations,
        Err(LowerError::Input(e)) => return Err(e),
        Err(e @ (LowerError::Timeout(_) | LowerError::MemoryLimit(_))) => {
            vec![Obligation::timed_out(
                "spec:verify".into(),
                Kind::Spec,
                None,
                e.to_string(),
            )]
        }
    };
    let tree_pos = forest.tree(&tree).map(|t| t.pos.clone());
    let progress = super::progress::Progress::new(global);
    progress.start(obligations.len());
    let results = run_all_with_progress(&store, &obligations, limits, &|| progress.done());
    progress.finish();
    let ctx = report::sarif::Context {
        root: Path::new("."),
        forest: Some(&forest),
        fallback: tree_pos,
    };
    print_results(global, &store, &results, Some(&ctx));
    Ok(report::check::exit_code(&results))
}

/// The longest text `behavior` prints (bytes).
const MAX_PRINTED_BYTES: u64 = 16 << 20;

/// Up to this size (bytes of text, about) a behavior prints as plain
/// formulas; past it, with its shared sub-formulas named once.
const PLAIN_PRINTED_BYTES: u64 = 64 << 10;

/// About how long the text of `f` is (an upper bound, saturating): computed on
/// the shared graph, children before parents.
fn text_length(store: &Store, f: crate::ltl::F) -> u64 {
    let mut len: std::collections::HashMap<crate::ltl::F, u64> = Default::default();
    for g in store.subformulas(f) {
        let own = match store.node(g) {
            crate::ltl::Node::Ap(i) => store.ap_name(*i).len() as u64 + 2,
            _ => 8,
        };
        let kids = store
            .children(g)
            .iter()
            .fold(0u64, |acc, c| acc.saturating_add(len[c].saturating_add(4)));
        len.insert(g, own.saturating_add(kids));
    }
    len[&f]
}

pub fn run_behavior(
    global: &Global,
    tree_file: Option<&Path>,
    tree: Option<&str>,
    contracts: Option<&Path>,
    strict: bool,
) -> i32 {
    let mut store = Store::new();
    let (forest, behaviors, _) = match load_trees(&mut store, tree_file, contracts) {
        Ok(x) => x,
        Err(e) => return print_input_errors(&e),
    };
    let tree = match pick_tree(&forest, tree) {
        Ok(t) => t,
        Err(e) => {
            errln!("error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let lowered = match lower::lower(
        &mut store,
        &forest,
        &behaviors,
        &tree,
        &Options {
            strict,
            ..Default::default()
        },
    ) {
        Ok(l) => l,
        Err(LowerError::Input(e)) => return print_input_errors(&e),
        Err(e @ (LowerError::Timeout(_) | LowerError::MemoryLimit(_))) => {
            errln!("error: {e}");
            return exit::NO_VERDICT;
        }
    };
    let b = lowered.behavior();
    // Printed simplified: lowering leaves `p | !p` and the like behind.
    crate::memory::take_trip();
    let simple = [b.success, b.failure, b.guarantee, b.state].map(|x| store.simplify(x));
    // (The simplifier stops at the memory budget, notes it on this thread,
    // and returns what it was given: equivalent formulas, printed as
    // lowered.)
    if let Some(bytes) = crate::memory::take_trip() {
        errln!(
            "warning: memory budget of {} MiB reached while simplifying the behavior \
             (--max-memory): it is printed as lowered, not simplified",
            crate::memory::mib(bytes)
        );
    }
    // Formulas are shared graphs and text is a tree: a deep tree of
    // sequences prints to gigabytes. Small behaviors print plain; larger
    // ones with their shared sub-formulas named once (`$k := ...`).
    let plain: u64 = simple
        .iter()
        .fold(0u64, |acc, &x| acc.saturating_add(text_length(&store, x)));
    let shared = if plain <= PLAIN_PRINTED_BYTES {
        SharedText {
            definitions: Vec::new(),
            roots: simple.iter().map(|&x| store.to_text(x)).collect(),
        }
    } else {
        store.to_text_shared(&simple)
    };
    let printed: usize = shared
        .definitions
        .iter()
        .map(|(n, d)| n.len() + d.len() + 4)
        .chain(shared.roots.iter().map(String::len))
        .sum();
    if printed as u64 > MAX_PRINTED_BYTES {
        errln!(
            "error: the behavior of {tree} is too large to print: {} MiB as text with its \
             shared sub-formulas named once (limit {} MiB)",
            printed >> 20,
            MAX_PRINTED_BYTES >> 20
        );
        return exit::NO_VERDICT;
    }
    let [s, f, g, st] = [0, 1, 2, 3].map(|i| shared.roots[i].clone());
    let defaulted: Vec<&str> = lowered.defaulted.iter().map(|d| d.path.as_str()).collect();
    let abstractions: Vec<serde_json::Value> = lowered
        .abstractions
        .iter()
        .map(
            |a| json!({"path": a.path, "node": a.id, "how": a.how, "propositions": a.propositions}),
        )
        .collect();
    match global.format {
        Format::Json | Format::Sarif => {
            let mut out = json!({"tree": tree, "success": s, "failure": f, "guarantee": g,
                   "state": st, "defaulted_leaves": defaulted, "abstractions": abstractions});
            if !shared.definitions.is_empty() {
                let defs: Vec<serde_json::Value> = shared
                    .definitions
                    .iter()
                    .map(|(name, text)| json!({"name": name, "formula": text}))
                    .collect();
                out["definitions"] = json!(defs);
            }
            jsonln!("{out}")
        }
        Format::Text => {
            outln!("tree:      {tree}");
            for (name, text) in &shared.definitions {
                outln!("{name} := {text}");
            }
            outln!("success:   {s}");
            outln!("failure:   {f}");
            outln!("guarantee: {g}");
            if b.is_stateful() {
                outln!("state:     {st}");
            }
            for d in &lowered.defaulted {
                outln!(
                    "note: leaf {} has no contract; default over {}",
                    d.path,
                    d.propositions.join(", ")
                );
            }
            for a in &lowered.abstractions {
                outln!(
                    "note: {} {} is abstracted: {}; fresh {}",
                    a.id,
                    a.path,
                    a.how,
                    a.propositions.join(", ")
                );
            }
        }
    }
    exit::HOLDS
}
