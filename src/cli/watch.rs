//! `btltl watch [PATH]`: `check`, then again whenever a tree, a contract file
//! or the manifest changes, printing only what changed.
//!
//! The folders the manifest's `trees` and `contracts` patterns can match are
//! watched (see [`watch_roots`]; debounced by 200 ms), and an event counts
//! when it names a `.xml` or `.toml` file outside `.btltl/`; that covers files
//! a pattern will match once they exist. The watcher starts before the first
//! check, so an edit made while checking is not lost. Each re-check goes
//! through [`check_project`] (and so through its cache) and is compared with
//! the last one that read its input: obligations whose status changed, that
//! appeared or that disappeared are printed, then a one-line summary. Bad
//! input prints the errors and keeps watching. Ctrl-C ends it with exit 0.

use super::{Format, Global, errln, jsonln, outln};
use crate::check::{CheckOptions, CheckRun, check_project};
use crate::ltl::Store;
use crate::obligation::{Source, Status};
use crate::read::glob;
use crate::read::manifest::Manifest;
use crate::report::{self, exit};
use crate::source::InputErrors;
use notify_debouncer_full::notify::event::{CreateKind, ModifyKind, RemoveKind};
use notify_debouncer_full::notify::{EventKind, RecursiveMode, Watcher};
use notify_debouncer_full::{DebounceEventResult, Debouncer, FileIdCache, new_debouncer};
use serde_json::{Value, json};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the file system must be quiet before a re-check.
const DEBOUNCE: Duration = Duration::from_millis(200);
/// How often the watched folders are looked at, for one deleted, replaced
/// or moved away and back without a watch left to hear it.
const POLL: Duration = Duration::from_millis(500);

/// Ctrl-C ends `watch` with exit 0 (the default would be death by SIGINT,
/// status 130). `_exit` is async-signal-safe; standard output is line
/// buffered, so every line printed so far is out.
#[cfg(unix)]
fn exit_zero_on_interrupt() {
    unsafe extern "C" {
        fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
        fn _exit(status: i32) -> !;
    }
    extern "C" fn on_interrupt(_: i32) {
        // SAFETY: `_exit` may be called from a signal handler.
        unsafe { _exit(0) }
    }
    const SIGINT: i32 = 2;
    // SAFETY: installs a handler that only calls `_exit`.
    unsafe {
        signal(SIGINT, on_interrupt);
    }
}

#[cfg(not(unix))]
fn exit_zero_on_interrupt() {}

/// One obligation as last seen.
struct Seen {
    id: String,
    status: Status,
}

/// Whether a changed path can matter to a check.
fn relevant(path: &Path) -> bool {
    let ext = path.extension().and_then(|e| e.to_str());
    matches!(ext, Some("xml" | "toml")) && !path.components().any(|c| c.as_os_str() == ".btltl")
}

/// What to watch, read from the manifest: its own folder (not below it);
/// for each `trees` and `contracts` pattern, the folder before its first
/// wildcard, recursively (the nearest folder that exists, if that one does
/// not yet); the folder of a pattern without wildcards; and the folders of
/// the files the patterns match now, and of the files they include. Not the
/// whole folder tree: a workspace's `build/` or `target/` can hold more
/// folders than inotify may watch. A manifest that cannot be read gives its
/// whole folder, recursively.
fn watch_roots(manifest: &Path, dir: &Path) -> Vec<(PathBuf, RecursiveMode)> {
    let everything = vec![(dir.to_path_buf(), RecursiveMode::Recursive)];
    let Ok(text) = std::fs::read_to_string(manifest) else {
        return everything;
    };
    let Ok(table) = text.parse::<toml::Table>() else {
        return everything;
    };
    let patterns: Vec<&str> = ["trees", "contracts"]
        .iter()
        .filter_map(|key| table.get("project")?.get(key)?.as_array())
        .flatten()
        .filter_map(|v| v.as_str())
        .collect();
    let mut roots = vec![(dir.to_path_buf(), RecursiveMode::NonRecursive)];
    for pattern in patterns {
        let full = dir.join(pattern);
        if !glob::has_wildcards(pattern) {
            if let Some(parent) = full.parent() {
                roots.push((parent.to_path_buf(), RecursiveMode::NonRecursive));
            }
            continue;
        }
        let segments: Vec<&str> = pattern.split('/').filter(|s| !s.is_empty()).collect();
        let literal = segments
            .iter()
            .take_while(|seg| !glob::has_wildcards(seg))
            .count();
        let mut base = if pattern.starts_with('/') {
            PathBuf::from("/")
        } else {
            dir.to_path_buf()
        };
        base.extend(&segments[..literal]);
        let rest = &segments[literal..];
        // `*.xml` matches in one folder; `**` or `*/x.xml` go deeper.
        let mut mode = if rest.len() > 1 || rest.iter().any(|s| s.contains("**")) {
            RecursiveMode::Recursive
        } else {
            RecursiveMode::NonRecursive
        };
        // A missing folder may appear anywhere below the nearest one that
        // exists: watch that one, recursively.
        while !base.is_dir() {
            if !base.pop() {
                break;
            }
            mode = RecursiveMode::Recursive;
        }
        if !base.is_dir() {
            continue;
        }
        roots.push((base, mode));
    }
    if let Ok(m) = Manifest::read_file(manifest, &mut Store::new()) {
        for f in m.tree_files.iter().chain(&m.contract_files) {
            if let Some(parent) = f.parent() {
                roots.push((parent.to_path_buf(), RecursiveMode::NonRecursive));
            }
        }
        // Files reached through `<include>` may lie where no pattern looks:
        // their folders too (as the reader names them, from here).
        if let Ok(forest) = m.read_trees() {
            for o in forest.outlines() {
                if let Some(parent) = Path::new(&*o.file).parent() {
                    roots.push((parent.to_path_buf(), RecursiveMode::NonRecursive));
                }
            }
        }
    }
    roots
}

/// A folder's identity, to notice one deleted and made again (its watch is
/// gone with the old one).
#[cfg(unix)]
fn identity(path: &Path) -> Option<u64> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| m.ino())
}

#[cfg(not(unix))]
fn identity(path: &Path) -> Option<u64> {
    path.is_dir().then_some(0)
}

/// The folders being watched: canonical path, how, identity.
#[derive(Default)]
struct Watched(Vec<(PathBuf, RecursiveMode, Option<u64>)>);

impl Watched {
    /// Whether `path` is below a folder watched recursively.
    fn in_recursive(&self, path: &Path) -> bool {
        self.0
            .iter()
            .any(|(p, m, _)| *m == RecursiveMode::Recursive && path.starts_with(p) && path != p)
    }

    /// Whether `path` (canonical) is already covered in `mode`.
    fn covers(&self, path: &Path, mode: RecursiveMode) -> bool {
        self.0.iter().any(|(p, m, _)| match m {
            RecursiveMode::Recursive => path.starts_with(p),
            RecursiveMode::NonRecursive => p == path && mode == RecursiveMode::NonRecursive,
        })
    }

    /// Whether a watched folder is gone or was made again since it was
    /// watched (its watch then hears nothing more).
    fn stale(&self) -> bool {
        self.0
            .iter()
            .any(|(p, _, id)| id.is_none() || identity(p) != *id)
    }

    /// Watch what the manifest asks for now: drop folders that are gone,
    /// were made again or were themselves renamed or removed (`touched`:
    /// a folder renamed away and back keeps its identity, but its watch may
    /// be gone), add the roots not watched yet; returns those added.
    fn update<W: Watcher, C: FileIdCache>(
        &mut self,
        debouncer: &mut Debouncer<W, C>,
        manifest: &Path,
        dir: &Path,
        touched: &[PathBuf],
    ) -> Vec<PathBuf> {
        let mut added = Vec::new();
        self.0.retain(|(p, _, id)| {
            let same = identity(p) == *id && id.is_some() && !touched.contains(p);
            if !same {
                let _ = debouncer.unwatch(p);
            }
            same
        });
        let mut roots = watch_roots(manifest, dir);
        // Recursive roots first, so that the folders below them are covered.
        roots.sort_by_key(|(_, m)| *m != RecursiveMode::Recursive);
        for (root, mode) in roots {
            let Ok(root) = root.canonicalize() else {
                continue;
            };
            if self.covers(&root, mode) {
                continue;
            }
            if let Some(i) = self.0.iter().position(|(p, _, _)| *p == root) {
                // Watched alone before, recursively now.
                let _ = debouncer.unwatch(&root);
                self.0.remove(i);
            }
            let id = identity(&root);
            match debouncer.watch(&root, mode) {
                Ok(()) => {
                    added.push(root.clone());
                    self.0.push((root, mode, id));
                }
                Err(e) => errln!("warning: cannot watch {}: {e}", root.display()),
            }
        }
        added
    }
}

fn errors_json(run: usize, e: &InputErrors) -> Value {
    let errors: Vec<Value> =
        e.0.iter()
            .map(|err| match &err.pos {
                Some(p) => json!({"file": &*p.file, "line": p.line, "column": p.column,
                              "message": err.message}),
                None => json!({"message": err.message}),
            })
            .collect();
    json!({"run": run, "errors": errors})
}

/// The text of one result as `check` prints it, without the summary line.
fn result_text(run: &CheckRun, i: usize) -> String {
    let all = report::check::text(
        &run.store,
        std::slice::from_ref(&run.results[i]),
        false,
        true,
    );
    let mut lines: Vec<&str> = all.lines().collect();
    lines.pop(); // "1 obligations: ..."
    lines.join("\n")
}

/// Print the difference between `before` and `run`; returns what is now seen.
fn print_changes(
    global: &Global,
    number: usize,
    millis: f64,
    before: Option<&[Seen]>,
    run: &CheckRun,
) -> Vec<Seen> {
    let then: HashMap<&str, Status> = before
        .unwrap_or_default()
        .iter()
        .map(|s| (s.id.as_str(), s.status))
        .collect();
    let now: HashSet<&str> = run.results.iter().map(|r| r.id.as_str()).collect();
    let was = |id: &str| then.get(id).copied();
    let changed: Vec<usize> = (0..run.results.len())
        .filter(|&i| was(&run.results[i].id) != Some(run.results[i].status))
        .collect();
    let gone: Vec<&Seen> = before
        .unwrap_or_default()
        .iter()
        .filter(|s| !now.contains(s.id.as_str()))
        .collect();
    let unchanged = run.results.len() - changed.len();
    let from_cache = (0..run.results.len())
        .filter(|i| !changed.contains(i) && run.results[*i].source == Source::Cache)
        .count();
    match global.format {
        Format::Json | Format::Sarif => {
            let full = report::check::json(&run.store, &run.results);
            let changed: Vec<Value> = changed
                .iter()
                .map(|&i| {
                    let mut o = full["obligations"][i].clone();
                    o["was"] = json!(was(&run.results[i].id).map(Status::name));
                    o
                })
                .collect();
            let gone: Vec<Value> = gone
                .iter()
                .map(|s| json!({"id": s.id, "was": s.status.name()}))
                .collect();
            jsonln!(
                "{}",
                json!({"run": number, "millis": (millis * 1000.0).round() / 1000.0,
                       "changed": changed, "gone": gone, "unchanged": unchanged,
                       "unchanged_from_cache": from_cache,
                       "summary": full["summary"], "exit": run.exit_code()})
            );
        }
        Format::Text if before.is_none() => {
            super::out!(
                "{}",
                report::check::text(&run.store, &run.results, global.quiet, global.verbose)
            );
        }
        Format::Text => {
            for &i in &changed {
                let r = &run.results[i];
                let mut text = result_text(run, i);
                let note = match was(&r.id) {
                    Some(s) => format!("         (was {})", s.name()),
                    None => "         (new obligation)".to_string(),
                };
                // After the first line, which names the obligation.
                match text.find('\n') {
                    Some(n) => text.insert_str(n + 1, &format!("{note}\n")),
                    None => {
                        text.push('\n');
                        text.push_str(&note);
                    }
                }
                outln!("{text}");
            }
            for s in &gone {
                outln!("gone     {}  (was {})", s.id, s.status.name());
            }
            outln!(
                "re-checked in {:.0} ms: {} changed, {} unchanged ({} from cache){}",
                millis,
                changed.len() + gone.len(),
                unchanged,
                from_cache,
                match run.exit_code() {
                    exit::HOLDS => "; everything holds".to_string(),
                    code => format!("; exit {code}"),
                }
            );
        }
    }
    run.results
        .iter()
        .map(|r| Seen {
            id: r.id.clone(),
            status: r.status,
        })
        .collect()
}

/// `btltl watch`. `max_rechecks` (hidden; for tests) ends it with exit 0
/// after that many re-checks.
pub fn run_watch(
    global: &Global,
    path: Option<&Path>,
    options: &CheckOptions,
    max_rechecks: Option<usize>,
) -> i32 {
    if global.format == Format::Sarif {
        errln!("error: --format sarif applies to check and verify; watch prints text or json");
        return exit::BAD_INPUT;
    }
    let manifest = match super::check::manifest_path(path) {
        Ok(p) => p,
        Err(e) => {
            errln!("error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let dir = match manifest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    exit_zero_on_interrupt();
    let (tx, rx) = mpsc::channel::<DebounceEventResult>();
    let mut debouncer = match new_debouncer(DEBOUNCE, None, tx) {
        Ok(d) => d,
        Err(e) => {
            errln!("error: cannot watch files: {e}");
            return exit::NO_VERDICT;
        }
    };
    let mut watched = Watched::default();
    let _ = watched.update(&mut debouncer, &manifest, &dir, &[]);
    if watched.0.is_empty() {
        errln!("error: cannot watch {}", dir.display());
        return exit::NO_VERDICT;
    }

    let mut seen: Option<Vec<Seen>> = None;
    let mut number = 0;
    loop {
        let start = Instant::now();
        match check_project(&manifest, options) {
            Ok(run) => {
                for w in &run.warnings {
                    errln!("warning: {w}");
                }
                let millis = start.elapsed().as_secs_f64() * 1e3;
                seen = Some(print_changes(global, number, millis, seen.as_deref(), &run));
            }
            Err(e) => {
                for err in &e.0 {
                    errln!("error: {err}");
                }
                if global.format != Format::Text {
                    jsonln!("{}", errors_json(number, &e));
                } else {
                    outln!("bad input: not checked; still watching");
                }
            }
        }
        if number == 0 && !global.quiet {
            errln!(
                "watching {} for changes to .xml and .toml files (Ctrl-C to stop)",
                dir.display()
            );
        }
        if max_rechecks.is_some_and(|m| number >= m) {
            return exit::HOLDS;
        }
        number += 1;
        // Wait for a relevant change, then take everything that queued up
        // behind it (edits made while checking) into the same re-check.
        let mut changed: BTreeSet<PathBuf> = BTreeSet::new();
        while changed.is_empty() {
            // A watched folder deleted and made again, or the project moved
            // away and back, may leave no watch to hear it: every
            // `POLL`, a folder gone or replaced is watched anew.
            let batch = match rx.recv_timeout(POLL) {
                Ok(batch) => batch,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if watched.stale() {
                        changed.extend(watched.update(&mut debouncer, &manifest, &dir, &[]));
                    }
                    continue;
                }
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    errln!("error: the file watcher stopped");
                    return exit::NO_VERDICT;
                }
            };
            let mut folders = Vec::new();
            let mut touched = Vec::new();
            collect(batch, &mut changed, &mut folders, &mut touched);
            while let Ok(more) = rx.try_recv() {
                collect(more, &mut changed, &mut folders, &mut touched);
            }
            // Files may be written into a new folder before the watcher
            // follows it: a folder made (or moved) inside a recursive watch
            // is a change.
            changed.extend(folders.iter().filter(|f| watched.in_recursive(f)).cloned());
            // The manifest may name new folders now, and a watched folder may
            // have been replaced; a folder watched anew is a change too.
            if !folders.is_empty() || !changed.is_empty() || !touched.is_empty() {
                changed.extend(watched.update(&mut debouncer, &manifest, &dir, &touched));
            }
        }
        if global.format == Format::Text && !global.quiet {
            let canon_dir = dir.canonicalize().unwrap_or_else(|_| dir.clone());
            let names: Vec<String> = changed
                .iter()
                .map(|p| {
                    p.strip_prefix(&canon_dir)
                        .or_else(|_| p.strip_prefix(&dir))
                        .unwrap_or(p)
                        .display()
                        .to_string()
                })
                .collect();
            outln!("changed: {}", names.join(", "));
        }
    }
}

/// Add the relevant paths of a debounced batch to `into`, the folders
/// made, removed or renamed to `folders`, and every path removed or renamed
/// to `touched`.
fn collect(
    batch: DebounceEventResult,
    into: &mut BTreeSet<PathBuf>,
    folders: &mut Vec<PathBuf>,
    touched: &mut Vec<PathBuf>,
) {
    match batch {
        Ok(events) => {
            for e in events {
                if matches!(
                    e.kind,
                    EventKind::Remove(_) | EventKind::Modify(ModifyKind::Name(_))
                ) {
                    touched.extend(e.paths.iter().cloned());
                }
                match e.kind {
                    EventKind::Create(CreateKind::Folder)
                    | EventKind::Remove(RemoveKind::Folder) => {
                        folders.extend(e.paths.iter().cloned());
                    }
                    EventKind::Modify(ModifyKind::Name(_)) => {
                        folders.extend(e.paths.iter().filter(|p| p.is_dir()).cloned());
                    }
                    _ => {}
                }
                if matches!(e.kind, EventKind::Access(_)) {
                    continue;
                }
                into.extend(e.paths.iter().filter(|p| relevant(p)).cloned());
            }
        }
        Err(errors) => {
            for e in errors {
                errln!("warning: file watcher: {e}");
            }
        }
    }
}
