//! `btltl watch [PATH]`: `check`, then again whenever a tree, a contract file
//! or the manifest changes, printing only what changed.
//!
//! The manifest's folder is watched recursively (debounced by 200 ms) and an
//! event counts when it names a `.xml` or `.toml` file outside `.btltl/`; that
//! covers files a glob will match once they exist. Tree and contract files
//! outside the folder (`../trees/*.xml`) get their own folders watched. The
//! watcher starts before the first check, so an edit made while checking is
//! not lost. Each re-check goes through [`check_project`] (and so through its
//! cache) and is compared with the last one that read its input: obligations
//! whose status changed, that appeared or that disappeared are printed, then a
//! one-line summary. Bad input prints the errors and keeps watching. Ctrl-C
//! ends it with exit 0.

use super::{Format, Global, outln};
use crate::check::{CheckOptions, CheckRun, check_project};
use crate::ltl::Store;
use crate::obligation::{Source, Status};
use crate::read::manifest::Manifest;
use crate::report::{self, exit};
use crate::source::InputErrors;
use notify_debouncer_full::notify::{EventKind, RecursiveMode};
use notify_debouncer_full::{DebounceEventResult, new_debouncer};
use serde_json::{Value, json};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the file system must be quiet before a re-check.
const DEBOUNCE: Duration = Duration::from_millis(200);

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

/// The folders of tree and contract files that lie outside `dir` (which is
/// watched recursively anyway).
fn outside_folders(manifest: &Path, dir: &Path) -> BTreeSet<PathBuf> {
    let Ok(m) = Manifest::read_file(manifest, &mut Store::new()) else {
        return BTreeSet::new();
    };
    let dir = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    m.tree_files
        .iter()
        .chain(&m.contract_files)
        .filter_map(|f| f.canonicalize().ok()?.parent().map(Path::to_path_buf))
        .filter(|p| !p.starts_with(&dir))
        .collect()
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
    let all = report::check::text(&run.store, std::slice::from_ref(&run.results[i]), false);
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
    let was = |id: &str| before.and_then(|b| b.iter().find(|s| s.id == id).map(|s| s.status));
    let changed: Vec<usize> = (0..run.results.len())
        .filter(|&i| was(&run.results[i].id) != Some(run.results[i].status))
        .collect();
    let gone: Vec<&Seen> = before
        .unwrap_or_default()
        .iter()
        .filter(|s| !run.results.iter().any(|r| r.id == s.id))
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
            outln!(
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
                report::check::text(&run.store, &run.results, global.quiet)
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
        eprintln!("error: --format sarif applies to check and verify; watch prints text or json");
        return exit::BAD_INPUT;
    }
    let manifest = match super::check::manifest_path(path) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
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
            eprintln!("error: cannot watch files: {e}");
            return exit::NO_VERDICT;
        }
    };
    if let Err(e) = debouncer.watch(&dir, RecursiveMode::Recursive) {
        eprintln!("error: cannot watch {}: {e}", dir.display());
        return exit::NO_VERDICT;
    }
    let mut extra: BTreeSet<PathBuf> = BTreeSet::new();
    let mut watch_outside = |debouncer: &mut notify_debouncer_full::Debouncer<_, _>| {
        for folder in outside_folders(&manifest, &dir) {
            if !extra.contains(&folder)
                && debouncer
                    .watch(&folder, RecursiveMode::NonRecursive)
                    .is_ok()
            {
                extra.insert(folder);
            }
        }
    };
    watch_outside(&mut debouncer);

    let mut seen: Option<Vec<Seen>> = None;
    let mut number = 0;
    loop {
        let start = Instant::now();
        match check_project(&manifest, options) {
            Ok(run) => {
                for w in &run.warnings {
                    eprintln!("warning: {w}");
                }
                let millis = start.elapsed().as_secs_f64() * 1e3;
                seen = Some(print_changes(global, number, millis, seen.as_deref(), &run));
                watch_outside(&mut debouncer);
            }
            Err(e) => {
                for err in &e.0 {
                    eprintln!("error: {err}");
                }
                if global.format != Format::Text {
                    outln!("{}", errors_json(number, &e));
                } else {
                    outln!("bad input: not checked; still watching");
                }
            }
        }
        if number == 0 && !global.quiet {
            eprintln!(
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
            let Ok(batch) = rx.recv() else {
                eprintln!("error: the file watcher stopped");
                return exit::NO_VERDICT;
            };
            collect(batch, &mut changed);
            while let Ok(more) = rx.try_recv() {
                collect(more, &mut changed);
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

/// Add the relevant paths of a debounced batch to `into`.
fn collect(batch: DebounceEventResult, into: &mut BTreeSet<PathBuf>) {
    match batch {
        Ok(events) => {
            for e in events {
                if matches!(e.kind, EventKind::Access(_)) {
                    continue;
                }
                into.extend(e.paths.iter().filter(|p| relevant(p)).cloned());
            }
        }
        Err(errors) => {
            for e in errors {
                eprintln!("warning: file watcher: {e}");
            }
        }
    }
}
