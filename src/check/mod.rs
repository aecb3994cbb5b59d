//! `check` as a library call: load a project, plan its obligations, answer
//! what the store already knows, decide the rest, record the new answers.
//!
//! The command line (`btltl check`, `btltl watch`, the pre-commit hook) and the
//! tests all go through [`check_project`], so they see the same verdicts.

mod flex;
mod memo;
pub(crate) mod typos;

use crate::decide::Limits;
use crate::lower::{Options, Origin};
use crate::ltl::{Store, evaluate};
use crate::obligation::{
    Answers, Expect, Kind, Obligation, ObligationResult, Outcome, Plan, Source, Status, Unit,
    decide, explain, plan_project_skipping,
};
use crate::read::manifest::Project;
use crate::read::memo::{Memo, Recall};
use crate::report::{self, exit};
use crate::source::InputErrors;
use crate::store::{Batch, Cache, Key, Stored, Table, obligation_key};
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Called after each decided obligation with (done, total).
pub type ProgressFn = Arc<dyn Fn(usize, usize) + Send + Sync>;

/// Where verdicts are kept between runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CacheChoice {
    /// Decide everything afresh and write nothing (`--no-cache`).
    Off,
    /// `.btltl/cache` beside the manifest (INTERFACE.md's default).
    Default,
    /// `--cache DIR`.
    Dir(PathBuf),
}

#[derive(Clone)]
pub struct CheckOptions {
    /// A leaf without a contract is an error (`--strict`).
    pub strict: bool,
    pub limits: Limits,
    pub cache: CacheChoice,
    /// Told about every obligation decided (not those answered from the
    /// cache); for progress bars.
    pub progress: Option<ProgressFn>,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            strict: false,
            limits: Limits::default(),
            cache: CacheChoice::Default,
            progress: None,
        }
    }
}

/// The outcome of one `check`: results in the plan's (deterministic) order,
/// and the store their counterexamples' propositions live in.
pub struct CheckRun {
    pub store: Store,
    pub results: Vec<ObligationResult>,
    /// The obligations, in the same order as `results` (with the lowered
    /// trees their counterexamples are explained on).
    pub obligations: Vec<Obligation>,
    /// Things the user should know that are not verdicts (a cache that could
    /// not be read and was rebuilt, ...).
    pub warnings: Vec<String>,
}

impl CheckRun {
    /// The exit code of INTERFACE.md for the whole run.
    pub fn exit_code(&self) -> i32 {
        report::check::exit_code(&self.results)
    }
}

/// The cache folder a choice means for `manifest`, if any.
pub fn cache_dir(manifest: &Path, choice: &CacheChoice) -> Option<PathBuf> {
    match choice {
        CacheChoice::Off => None,
        CacheChoice::Default => Some(
            manifest
                .parent()
                .unwrap_or(Path::new("."))
                .join(".btltl")
                .join("cache"),
        ),
        CacheChoice::Dir(d) => Some(d.clone()),
    }
}

/// The default cache folder (`.btltl/cache`) may come with the repository:
/// neither it nor `.btltl` may be a symlink. (A `--cache DIR` is the user's
/// choice.)
fn default_folder_is_plain(
    dir: &Path,
    choice: &CacheChoice,
) -> Result<(), crate::store::CacheError> {
    match (choice, dir.parent()) {
        (CacheChoice::Default, Some(btltl)) => {
            crate::store::refuse_links(btltl)?;
            crate::store::refuse_links(dir)
        }
        _ => Ok(()),
    }
}

/// Check the project whose manifest is `manifest`. Bad input is an `Err`, and
/// then nothing has been written anywhere.
pub fn check_project(manifest: &Path, options: &CheckOptions) -> Result<CheckRun, InputErrors> {
    check_with(manifest, options, true)
}

/// [`check_project`], answering remembered specs from their plan records
/// when `use_records`.
fn check_with(
    manifest: &Path,
    options: &CheckOptions,
    use_records: bool,
) -> Result<CheckRun, InputErrors> {
    let mut store = Store::new();
    let mut warnings = Vec::new();
    let cache = match cache_dir(manifest, &options.cache) {
        Some(dir) => {
            match default_folder_is_plain(&dir, &options.cache)
                .and_then(|()| Cache::open(&dir, &mut warnings))
            {
                Ok(c) => Some(c),
                Err(e) => {
                    warnings.push(format!("{}: {e}", dir.display()));
                    None
                }
            }
        }
        None => None,
    };
    // Files read before are brought back from the cache, not parsed again.
    let recall = cache.as_ref().map(|cache| CacheRecall {
        cache,
        warnings: Default::default(),
    });
    let mut parse_memo = match &recall {
        Some(r) => Memo::new(r),
        None => Memo::off(),
    };
    let project = Project::load_with(manifest, &mut store, &mut parse_memo)?;
    if let Some(r) = &recall {
        warnings.append(&mut r.warnings.lock().unwrap_or_else(|e| e.into_inner()));
    }
    if parse_memo.unusable > 0 {
        warnings.push(format!(
            "{} remembered parse(s) could not be used: the files were parsed again",
            parse_memo.unusable
        ));
    }
    warnings.extend(typos::warnings(&store, &project));
    let parsed: Batch = (Table::Parsed, std::mem::take(&mut parse_memo.fresh));
    // Units (specs, interface checks) whose planning is remembered and whose
    // verdicts are all passes in the store: answered without lowering their
    // trees.
    let (remembered, current) = match &cache {
        Some(c) if use_records => {
            remembered_units(&store, &project, options.strict, c, &mut warnings)
        }
        _ => (BTreeMap::new(), BTreeSet::new()),
    };
    let plan = plan_project_skipping(
        &project,
        &mut store,
        &Options {
            strict: options.strict,
            tick: project.manifest.tick,
            timeout: options.limits.timeout,
        },
        &|u| remembered.contains_key(u),
    );
    // An ill-formed plan is bad input: write nothing to the cache.
    let ill_formed = plan.obligations.iter().any(|o| o.planning_error.is_some());
    let cache = cache.filter(|_| !ill_formed);
    let keys: Vec<Option<Key>> = plan
        .obligations
        .iter()
        .map(|ob| obligation_key(&store, ob))
        .collect();
    let mut records = plan_records(&store, &project, &plan, &keys, options.strict, &current);
    records.push(parsed);
    let planned = decide_all(
        &mut store,
        &plan.obligations,
        &keys,
        options,
        cache.as_ref(),
        &mut warnings,
        records,
    );
    // Put the remembered units' results back where their obligations would
    // have been planned.
    let mut results = Vec::with_capacity(planned.len());
    let mut obligations = Vec::with_capacity(planned.len());
    let mut planned = plan.obligations.into_iter().zip(planned).peekable();
    let mut interfaces_of: Vec<Option<Vec<String>>> = Vec::new();
    let mut at = 0;
    for (position, unit) in &plan.skipped {
        while at < *position {
            let (ob, r) = planned.next().expect("positions are within the plan");
            interfaces_of.push(spec_interfaces(&ob));
            obligations.push(ob);
            results.push(r);
            at += 1;
        }
        for (lite, outcome) in &remembered[unit] {
            let ob = memo::stand_in(&store, lite, &project, unit);
            let mut r = explain(&store, &ob, outcome, 0.0);
            r.source = Source::Cache;
            r.key = Some(Key(lite.key).to_hex());
            obligations.push(ob);
            results.push(r);
            interfaces_of.push(matches!(unit, Unit::Spec(_)).then(|| lite.interfaces.clone()));
        }
    }
    for (ob, r) in planned {
        interfaces_of.push(spec_interfaces(&ob));
        obligations.push(ob);
        results.push(r);
    }
    credit_refinements(&mut results, &interfaces_of);
    if !remembered.is_empty() && cache.as_ref().is_some_and(|c| c.damaged()) {
        // The remembered specs' verdicts were in the damaged file: plan and
        // decide them too, so the rebuilt cache has everything.
        return check_with(manifest, options, false);
    }
    Ok(CheckRun {
        store,
        results,
        obligations,
        warnings,
    })
}

/// The cache as the reader's memo of parsed files: read-only (the input is
/// not known to be good yet), its warnings kept for the run's.
struct CacheRecall<'c> {
    cache: &'c Cache,
    warnings: std::sync::Mutex<Vec<String>>,
}

impl Recall for CacheRecall<'_> {
    fn recall(&self, keys: &[[u8; 32]]) -> Vec<Option<Vec<u8>>> {
        let mut w = Vec::new();
        let found = self.cache.get_raw_read_only(Table::Parsed, keys, &mut w);
        self.warnings
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .append(&mut w);
        found
    }
}

/// Every unit a plan of `project` has: each interface check, each spec.
fn units(project: &Project) -> Vec<Unit> {
    let m = &project.manifest;
    m.contracts
        .contracts
        .keys()
        .filter(|k| project.forest.defines(k))
        .map(|k| Unit::Interface(k.clone()))
        .chain((0..m.specs.len()).map(Unit::Spec))
        .collect()
}

/// Units answered from their plan records, with their obligations' outcomes.
type Remembered = BTreeMap<Unit, Vec<(memo::LiteObligation, Outcome)>>;

/// The remembered units whose every obligation has a passing verdict in the
/// store, with those outcomes; and every unit whose stored record is current
/// (its fingerprint matches), answered or not.
fn remembered_units(
    store: &Store,
    project: &Project,
    strict: bool,
    cache: &Cache,
    warnings: &mut Vec<String>,
) -> (Remembered, BTreeSet<Unit>) {
    let units = units(project);
    let keys: Vec<[u8; 32]> = units
        .iter()
        .map(|u| memo::record_key(store, project, u, strict))
        .collect();
    let records = cache.get_raw(Table::Plans, &keys, warnings);
    // Decoding and fingerprinting hundreds of records: pure, so in parallel.
    let found: Vec<(Unit, memo::PlanRecord)> = units
        .into_par_iter()
        .zip(records)
        .filter_map(|(unit, r)| {
            let r = postcard::from_bytes::<memo::PlanRecord>(&r?).ok()?;
            (memo::fingerprint(store, project, &r.reads) == r.fingerprint).then_some((unit, r))
        })
        .collect();
    let current: BTreeSet<Unit> = found.iter().map(|(u, _)| u.clone()).collect();
    let verdict_keys: Vec<Key> = found
        .iter()
        .flat_map(|(_, r)| r.obligations.iter().map(|o| Key(o.key)))
        .collect();
    let mut verdicts = cache.get_many(&verdict_keys, warnings).into_iter();
    let mut out = BTreeMap::new();
    for (i, r) in found {
        let mut answered = Vec::new();
        let mut all = true;
        for lite in r.obligations {
            let outcome = verdicts.next().flatten().and_then(|v| v.to_outcome(store));
            match outcome {
                Some(Outcome::Holds) => answered.push((lite, Outcome::Holds)),
                Some(Outcome::Vacuous) if lite.has_runs => answered.push((lite, Outcome::Vacuous)),
                _ => all = false,
            }
        }
        if all && !answered.is_empty() {
            out.insert(i, answered);
        }
    }
    (out, current)
}

/// Plan records of the units planned in this run (all of whose obligations
/// are well-formed questions), but those whose stored record is `current`:
/// planning is a function of what the record's fingerprint covers, so it
/// made that record again. (A failing spec is planned on every run, to
/// explain its counterexample; writing its record again made every warm run
/// of such a project open the cache for writing: seven syncs.)
fn plan_records(
    store: &Store,
    project: &Project,
    plan: &Plan,
    keys: &[Option<Key>],
    strict: bool,
    current: &BTreeSet<Unit>,
) -> Vec<Batch> {
    let mut by_unit: BTreeMap<&Unit, Vec<usize>> = BTreeMap::new();
    for (i, u) in plan.unit_of.iter().enumerate() {
        if let Some(u) = u {
            by_unit.entry(u).or_default().push(i);
        }
    }
    let mut entries = Vec::new();
    for (unit, members) in by_unit {
        if current.contains(unit) {
            continue;
        }
        let Some(tree) = plan.obligations[members[0]].tree.as_ref() else {
            continue;
        };
        let Some(planned) = members
            .iter()
            .map(|&i| {
                let ob = &plan.obligations[i];
                keys[i].map(|k| (ob, k.0, interfaces_used(ob)))
            })
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let record = memo::record(store, project, &tree.reads, &planned);
        entries.push((
            memo::record_key(store, project, unit, strict),
            postcard::to_stdvec(&record).expect("plain data encodes"),
        ));
    }
    vec![(Table::Plans, entries)]
}

/// Where one obligation's answer comes from in a run: one value per
/// obligation, filled in as the run goes (cache, carries, decisions).
#[derive(Clone, Debug)]
enum Answer {
    /// Not answered yet.
    Pending,
    /// The verdict stored under its key.
    Cached(Outcome),
    /// Its old proof, carried to the changed tree by the refinement check
    /// named `by` (Theorem 5.7), which took `millis`.
    Carried {
        by: String,
        outcome: Outcome,
        millis: f64,
    },
    /// Decided in this run.
    Decided { outcome: Outcome, millis: f64 },
    /// The same question (equal key) as an earlier obligation of the run,
    /// decided once, there.
    SameAs(usize),
}

/// Answer each obligation from the cache where it can, carry specs across
/// edits by refinement where the theorem allows, decide the rest in parallel,
/// record the new verdicts, and explain everything in plan order.
fn decide_all(
    store: &mut Store,
    obligations: &[Obligation],
    keys: &[Option<Key>],
    options: &CheckOptions,
    cache: Option<&Cache>,
    warnings: &mut Vec<String>,
    records: Vec<Batch>,
) -> Vec<ObligationResult> {
    let n = obligations.len();
    let mut answers: Vec<Answer> = vec![Answer::Pending; n];
    if let Some(cache) = cache {
        lookup_verdicts(store, obligations, keys, cache, &mut answers, warnings);
    }
    // One decision per question in this run: a carry's vacuity check is the
    // new tree's, and so is every spec's on that tree and environment.
    let shared = Answers::new();
    // Specs whose question changed: try to carry their old proof.
    if let Some(cache) = cache {
        let carries = plan_carries(store, obligations, &answers, cache, warnings);
        let store_ref: &Store = store;
        let outcomes: Vec<(usize, String, Outcome, f64)> = carries
            .par_iter()
            .map(|(i, carry)| {
                let start = Instant::now();
                let outcome = decide(store_ref, carry, &options.limits, &shared);
                (
                    *i,
                    carry.id.clone(),
                    outcome,
                    start.elapsed().as_secs_f64() * 1e3,
                )
            })
            .collect();
        for (i, by, outcome, millis) in outcomes {
            // Vacuity was decided on the new tree's runs: an empty set of runs
            // is reported as such, not as a proof.
            if matches!(outcome, Outcome::Holds | Outcome::Vacuous) {
                answers[i] = Answer::Carried {
                    by,
                    outcome,
                    millis,
                };
            }
        }
    }
    if let Some(cache) = cache {
        cache.release();
    }
    let store: &Store = store;
    // Equal keys are the same question: decide each once (the first in plan
    // order), and give its outcome to the others.
    let mut first_with: BTreeMap<Key, usize> = BTreeMap::new();
    let mut todo: Vec<usize> = Vec::new();
    for i in 0..n {
        if !matches!(answers[i], Answer::Pending) {
            continue;
        }
        match keys[i].map(|k| *first_with.entry(k).or_insert(i)) {
            Some(first) if first != i => answers[i] = Answer::SameAs(first),
            _ => todo.push(i),
        }
    }
    let done = AtomicUsize::new(0);
    let decided: Vec<(usize, Outcome, f64)> = todo
        .par_iter()
        .map(|&i| {
            let start = Instant::now();
            let outcome = decide(store, &obligations[i], &options.limits, &shared);
            let millis = start.elapsed().as_secs_f64() * 1e3;
            if let Some(report) = &options.progress {
                report(done.fetch_add(1, Ordering::Relaxed) + 1, todo.len());
            }
            (i, outcome, millis)
        })
        .collect();
    for (i, outcome, millis) in decided {
        answers[i] = Answer::Decided { outcome, millis };
    }
    let mut fresh = Vec::new();
    let results: Vec<ObligationResult> = (0..n)
        .map(|i| {
            let ob = &obligations[i];
            let mut r = match &answers[i] {
                Answer::Pending => unreachable!("every obligation is answered or decided"),
                Answer::Cached(outcome) => {
                    let mut r = explain(store, ob, outcome, 0.0);
                    r.source = Source::Cache;
                    r
                }
                Answer::Carried {
                    by,
                    outcome,
                    millis,
                } => {
                    let mut r = explain(store, ob, outcome, *millis);
                    r.source = Source::Refinement(by.clone());
                    r.notes.push(format!(
                        "carried by {by}: the changed subtree strongly refines the version this spec was proved on (Theorem 5.7), so the spec was not decided again"
                    ));
                    r
                }
                Answer::Decided { outcome, millis } => explain(store, ob, outcome, *millis),
                Answer::SameAs(first) => match &answers[*first] {
                    Answer::Decided { outcome, millis } => explain(store, ob, outcome, *millis),
                    other => unreachable!("a question is decided where it first occurs: {other:?}"),
                },
            };
            // (A question asked twice is written once, by its first.)
            if let Answer::Carried { outcome, .. } | Answer::Decided { outcome, .. } = &answers[i]
                && let (Some(k), Some(v)) = (keys[i], Stored::from_outcome(store, outcome))
            {
                fresh.push((k, v));
            }
            r.key = keys[i].map(|k| k.to_hex());
            r
        })
        .collect();
    // Bad input anywhere: write nothing (the input must be fixed first).
    let bad_input = results.iter().any(|r| r.exit == exit::BAD_INPUT);
    if let Some(cache) = cache
        && !bad_input
    {
        // Only a run with something to write opens the file for writing (a
        // writable open syncs): a run answered from the cache stays
        // read-only, unless it found entries in the previous generation
        // (they are copied forward, once per generation).
        let has_records = records.iter().any(|(_, entries)| !entries.is_empty());
        if !fresh.is_empty() || has_records || cache.damaged() || cache.has_promotions() {
            cache.prepare_write(warnings);
        }
        if cache.damaged() {
            // The file lost what it held: put back every verdict of this run,
            // those it was able to serve included.
            for (answer, key) in answers.iter().zip(keys) {
                if let (Answer::Cached(o), Some(k)) = (answer, key)
                    && let Some(v) = Stored::from_outcome(store, o)
                {
                    fresh.push((*k, v));
                }
            }
        }
        let mut batches = vec![(
            Table::Verdicts,
            fresh.iter().map(|(k, v)| (k.0, v.encode())).collect(),
        )];
        batches.extend(proof_records(store, obligations, &results));
        batches.extend(records);
        cache.put_raw(&batches, warnings);
    }
    results
}

fn lookup_verdicts(
    store: &Store,
    obligations: &[Obligation],
    keys: &[Option<Key>],
    cache: &Cache,
    answers: &mut [Answer],
    warnings: &mut Vec<String>,
) {
    let present: Vec<(usize, Key)> = keys
        .iter()
        .enumerate()
        .filter_map(|(i, k)| k.map(|k| (i, k)))
        .collect();
    let lookup: Vec<Key> = present.iter().map(|&(_, k)| k).collect();
    let stored = cache.get_many(&lookup, warnings);
    let mut implausible = 0;
    for (&(i, _), value) in present.iter().zip(stored) {
        let Some(value) = value else { continue };
        match value.to_outcome(store) {
            Some(outcome) if plausible(store, &obligations[i], &outcome) => {
                answers[i] = Answer::Cached(outcome)
            }
            _ => implausible += 1,
        }
    }
    if implausible > 0 {
        warnings.push(format!(
            "{}: {implausible} cached verdict(s) did not fit their obligation (a witness that does not refute it): decided again",
            cache.dir().display()
        ));
    }
}

/// For every spec not answered by the cache that has a proof record of an
/// earlier version: the refinement obligation that would carry that proof.
fn plan_carries(
    store: &mut Store,
    obligations: &[Obligation],
    answers: &[Answer],
    cache: &Cache,
    warnings: &mut Vec<String>,
) -> Vec<(usize, Obligation)> {
    let candidates: Vec<(usize, [u8; 32])> = obligations
        .iter()
        .enumerate()
        .filter(|(i, ob)| matches!(answers[*i], Answer::Pending) && ob.tree.is_some())
        .filter_map(|(i, ob)| ob.spec.map(|q| (i, flex::proof_key(store, ob, &q))))
        .collect();
    if candidates.is_empty() {
        return Vec::new();
    }
    let keys: Vec<[u8; 32]> = candidates.iter().map(|&(_, k)| k).collect();
    let records = cache.get_raw(Table::Proofs, &keys, warnings);
    let mut carries = Vec::new();
    for (&(i, _), record) in candidates.iter().zip(records) {
        let Some(record) = record.and_then(|r| postcard::from_bytes::<flex::ProofRecord>(&r).ok())
        else {
            continue;
        };
        let tree = obligations[i].tree.as_ref().expect("filtered above");
        let shape = flex::shape(store, tree);
        let Some((part, old_part)) = flex::changed_subtree(&record, tree, &shape) else {
            continue;
        };
        let Some(old) = flex::read_behavior(store, &record, old_part) else {
            continue;
        };
        let ob = &obligations[i];
        let tree = ob.tree.as_ref().expect("filtered above");
        let new = tree.composition.part(part).behavior;
        // Theorem 5.7 is about the paper's stateless behaviors: a subtree
        // with hidden state (its own transition constraints) is decided again.
        if new.is_stateful() || old.is_stateful() {
            continue;
        }
        let path = tree.nodes[part].path.clone();
        carries.push((i, flex::carry_obligation(store, ob, &path, new, old)));
    }
    carries
}

/// Proof records (and the behaviors they name) of every spec that holds by a
/// proof made in this run, decided or carried.
fn proof_records(
    store: &Store,
    obligations: &[Obligation],
    results: &[ObligationResult],
) -> Vec<Batch> {
    let mut proofs = Vec::new();
    for (ob, r) in obligations.iter().zip(results) {
        let fresh_proof = matches!(r.source, Source::Decided | Source::Refinement(_));
        let (Some(q), Some(tree)) = (ob.spec, ob.tree.as_ref()) else {
            continue;
        };
        if r.status != Status::Holds || !fresh_proof {
            continue;
        }
        let record = flex::record(store, tree);
        proofs.push((
            flex::proof_key(store, ob, &q),
            postcard::to_stdvec(&record).expect("plain data encodes"),
        ));
    }
    vec![(Table::Proofs, proofs)]
}

/// Can this cached outcome be the outcome of this obligation? A refuting
/// witness must really refute (it is evaluated on the formula); the rest of a
/// cached value is vouched for by its MAC.
fn plausible(store: &Store, ob: &Obligation, outcome: &Outcome) -> bool {
    match outcome {
        Outcome::Holds => true,
        Outcome::Vacuous => ob.runs.is_some(),
        Outcome::Violated { check, witness } => {
            let Some(c) = ob.checks.get(*check) else {
                return false;
            };
            match (c.expect, witness) {
                (Expect::Unsat, Some(lasso)) => evaluate(store, c.formula, lasso),
                (Expect::Sat, None) => true,
                _ => false,
            }
        }
        Outcome::NoVerdict { .. } | Outcome::IllFormed(_) => false,
    }
}

/// The interfaces (`interface:TREE`) a spec's proof relies on: the SubTrees
/// its tree uses through their contracts.
fn interfaces_used(ob: &Obligation) -> Vec<String> {
    let mut ids: Vec<String> = ob
        .tree
        .iter()
        .flat_map(|t| t.nodes.iter())
        .filter_map(|n| match &n.origin {
            Origin::Interface { tree } => Some(format!("interface:{tree}")),
            _ => None,
        })
        .collect();
    ids.sort();
    ids.dedup();
    ids
}

/// For a spec, the interfaces its proof relies on.
fn spec_interfaces(ob: &Obligation) -> Option<Vec<String>> {
    (ob.kind == Kind::Spec).then(|| interfaces_used(ob))
}

/// The flexibility theorem in the report. A spec proved against a SubTree's
/// interface contract does not change when only that SubTree's body does; it
/// then comes from the cache while `interface:TREE` is decided again. When
/// that refinement holds, the spec is *carried by refinement*; when it does
/// not, the spec's proof stands only relative to the contract, and says so.
fn credit_refinements(results: &mut [ObligationResult], interfaces_of: &[Option<Vec<String>>]) {
    let status: BTreeMap<String, (Status, Source)> = results
        .iter()
        .map(|r| (r.id.clone(), (r.status, r.source.clone())))
        .collect();
    for (r, used) in results.iter_mut().zip(interfaces_of) {
        let Some(used) = used else { continue };
        let mut carried_by = Vec::new();
        for id in used {
            match status.get(id) {
                Some((Status::Holds, Source::Decided)) => carried_by.push(id.clone()),
                Some((Status::Holds, _)) => {}
                Some((st, _)) => r.notes.push(format!(
                    "relies on {id}, which is {}: this result holds only relative to that contract",
                    st.name()
                )),
                None => {}
            }
        }
        if r.source == Source::Cache && !carried_by.is_empty() {
            r.source = Source::Refinement(carried_by.join(", "));
        }
    }
}
