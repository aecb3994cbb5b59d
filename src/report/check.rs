//! Reports of `check` and `verify`: a table per counterexample for people, the
//! JSON of INTERFACE.md for scripts.

use super::{clean, lasso_json};
use crate::ltl::Store;
use crate::obligation::{ObligationResult, Source, Status};
use crate::simulate::Status as Tick;
use serde::Serialize;
use serde_json::{Value, json};

/// The exit code of a whole run: bad input first, then missing verdicts, then
/// failures.
pub fn exit_code(results: &[ObligationResult]) -> i32 {
    let has = |code| results.iter().any(|r| r.exit == code);
    if has(super::exit::BAD_INPUT) {
        super::exit::BAD_INPUT
    } else if has(super::exit::NO_VERDICT) {
        super::exit::NO_VERDICT
    } else if has(super::exit::FAILS) {
        super::exit::FAILS
    } else {
        super::exit::HOLDS
    }
}

/// One obligation as INTERFACE.md's JSON has it. Serialized straight from
/// the results (fields in output order): a large run's report is written
/// without building a `Value` tree first.
#[derive(Serialize)]
struct Entry<'a> {
    id: &'a str,
    kind: &'static str,
    status: &'static str,
    cached: bool,
    source: &'static str,
    millis: f64,
    message: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    location: Option<Location<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    key: Option<&'a str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    carried_by: Option<&'a str>,
    /// The obligation's notes, then its tree's (INTERFACE.md: one list),
    /// each `{"text": ...}`, with `path`, `file`, `line` and `column` when
    /// it is about a node.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    notes: Vec<Note<'a>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    counterexample: Option<Value>,
}

#[derive(Serialize)]
struct Note<'a> {
    text: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    path: Option<&'a str>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    location: Option<Location<'a>>,
}

#[derive(Serialize)]
struct Location<'a> {
    file: &'a str,
    line: usize,
    column: usize,
}

#[derive(Serialize)]
struct Summary {
    total: usize,
    holds: usize,
    fails: usize,
    vacuous: usize,
    error: usize,
    timeout: usize,
    cached: usize,
    decided: usize,
    carried: usize,
}

/// The whole report: `{"obligations": [...], "summary": {...}}`.
#[derive(Serialize)]
pub struct Report<'a> {
    obligations: Vec<Entry<'a>>,
    summary: Summary,
}

/// The JSON report of `results`, ready to serialize.
pub fn report<'a>(store: &Store, results: &'a [ObligationResult]) -> Report<'a> {
    let obligations = results
        .iter()
        .map(|r| Entry {
            id: &r.id,
            kind: r.kind.name(),
            status: r.status.name(),
            cached: r.source == Source::Cache,
            source: r.source.name(),
            millis: (r.millis * 1000.0).round() / 1000.0,
            message: &r.message,
            location: r.pos.as_ref().map(|pos| Location {
                file: &pos.file,
                line: pos.line,
                column: pos.column,
            }),
            key: r.key.as_deref(),
            carried_by: match &r.source {
                Source::Refinement(by) => Some(by),
                _ => None,
            },
            notes: r
                .notes
                .iter()
                .map(|text| Note {
                    text,
                    path: None,
                    location: None,
                })
                .chain(r.tree_notes.lines.iter().map(|n| Note {
                    text: &n.text,
                    path: Some(&n.path),
                    location: Some(Location {
                        file: &n.pos.file,
                        line: n.pos.line,
                        column: n.pos.column,
                    }),
                }))
                .collect(),
            counterexample: r.counterexample.as_ref().map(|c| {
                let mut cx = lasso_json(store, &c.shown, &c.lasso);
                if !c.hidden.is_empty() {
                    cx["hidden"] = lasso_json(store, &c.hidden, &c.lasso);
                }
                if c.trace.is_some() {
                    let root: Vec<&str> = (0..c.lasso.len())
                        .map(|i| tick_name(c.root.get(i).copied().flatten()))
                        .collect();
                    cx["root"] = json!(root);
                }
                cx["running"] = json!(c.running);
                let ticked: Vec<Value> = c
                    .ticked
                    .iter()
                    .map(|step| {
                        let m: serde_json::Map<String, Value> = step
                            .iter()
                            .map(|(p, st)| (p.clone(), json!(tick_name(Some(*st)))))
                            .collect();
                        Value::Object(m)
                    })
                    .collect();
                cx["ticked"] = json!(ticked);
                cx["logical"] = json!(true);
                cx
            }),
        })
        .collect();
    let count = |s: Status| results.iter().filter(|r| r.status == s).count();
    Report {
        obligations,
        summary: Summary {
            total: results.len(),
            holds: count(Status::Holds),
            fails: count(Status::Fails),
            vacuous: count(Status::Vacuous),
            error: count(Status::Error),
            timeout: count(Status::Timeout),
            cached: results.iter().filter(|r| r.source == Source::Cache).count(),
            decided: results
                .iter()
                .filter(|r| r.source == Source::Decided)
                .count(),
            carried: results
                .iter()
                .filter(|r| matches!(r.source, Source::Refinement(_)))
                .count(),
        },
    }
}

/// The JSON report as a value (for callers that compare or edit it).
pub fn json(store: &Store, results: &[ObligationResult]) -> Value {
    serde_json::to_value(report(store, results)).expect("a report serializes")
}

/// Past this width a counterexample table is printed one row per
/// proposition (when that is the narrower way).
const TERMINAL_COLUMNS: usize = 120;

fn tick_name(t: Option<Tick>) -> &'static str {
    match t {
        Some(Tick::Success) => "SUCCESS",
        Some(Tick::Failure) => "FAILURE",
        Some(Tick::Running) => "RUNNING",
        None => "-",
    }
}

/// The counterexample of `r` as a table, one row per step: the root's
/// status and the leaves that return RUNNING first, then the spec's, the
/// contracts' and the environment's propositions (with `verbose`, btltl's
/// own after them), then the leaves the tick went through.
fn counterexample_table(
    store: &Store,
    r: &ObligationResult,
    verbose: bool,
    shown: &dyn Fn(&str) -> String,
) -> String {
    let Some(c) = &r.counterexample else {
        return String::new();
    };
    let len = c.lasso.len();
    // Columns of text, each a header and a cell per step; `left` aligns
    // names, propositions' 1 and . go under the end of their name.
    struct Column {
        header: String,
        cells: Vec<String>,
        left: bool,
    }
    let mut columns = vec![Column {
        header: "step".into(),
        cells: (0..len)
            .map(|i| {
                let mark = if i == c.lasso.prefix.len() { "*" } else { "" };
                format!("{i}{mark}")
            })
            .collect(),
        left: false,
    }];
    if c.trace.is_some() {
        columns.push(Column {
            header: "root".into(),
            cells: (0..len)
                .map(|i| tick_name(c.root.get(i).copied().flatten()).to_string())
                .collect(),
            left: true,
        });
        columns.push(Column {
            header: "running".into(),
            cells: (0..len)
                .map(|i| match c.running.get(i) {
                    Some(r) if !r.is_empty() => clean(&shown(&r.join(", "))).into_owned(),
                    _ => "-".into(),
                })
                .collect(),
            left: true,
        });
    }
    let props = c
        .shown
        .iter()
        .chain(if verbose { &c.hidden[..] } else { &[] });
    for &p in props {
        columns.push(Column {
            header: clean(&shown(store.ap_name(p))).into_owned(),
            cells: (0..len)
                .map(|i| {
                    let on = c.lasso.letter(i).binary_search(&p).is_ok();
                    (if on { "1" } else { "." }).to_string()
                })
                .collect(),
            left: false,
        });
    }
    let widths: Vec<usize> = columns
        .iter()
        .map(|col| {
            col.cells
                .iter()
                .chain([&col.header])
                .map(|x| super::columns(x))
                .max()
                .unwrap_or(0)
        })
        .collect();
    let cell = |out: &mut String, text: &str, width: usize, left: bool| {
        out.push_str("  ");
        if left {
            out.push_str(text);
            out.push_str(&" ".repeat(width.saturating_sub(super::columns(text))));
        } else {
            out.push_str(&super::right(text, width));
        }
    };
    // The leaves ticked on the way, with what they returned: why the tick
    // went where it went.
    let via: Vec<String> = (0..len)
        .map(|i| {
            let leaves: Vec<String> = c
                .ticked
                .get(i)
                .map(|step| {
                    step.iter()
                        .filter(|(p, st)| {
                            *st != Tick::Running && c.leaf_paths.iter().any(|l| l == p)
                        })
                        .map(|(p, st)| {
                            let p = shown(p);
                            let name = p.rsplit('/').next().unwrap_or(&p);
                            format!("{}={}", clean(name), tick_name(Some(*st)))
                        })
                        .collect()
                })
                .unwrap_or_default();
            leaves.join(", ")
        })
        .collect();
    let mut lines = Vec::new();
    let wide = 4 + widths.iter().map(|w| w + 2).sum::<usize>() > TERMINAL_COLUMNS;
    if wide && len < columns.len() {
        // Too wide for a terminal, and more columns than steps: one row per
        // column, one column per step.
        let name_width = columns
            .iter()
            .map(|c| super::columns(&c.header))
            .max()
            .unwrap_or(0);
        let step_widths: Vec<usize> = (0..len)
            .map(|i| {
                columns
                    .iter()
                    .map(|c| super::columns(&c.cells[i]))
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for col in &columns {
            let mut out = String::from("    ");
            cell(&mut out, &col.header, name_width, true);
            for (i, &w) in step_widths.iter().enumerate() {
                cell(&mut out, &col.cells[i], w, col.left);
            }
            lines.push(out.trim_end().to_string());
        }
        for (i, v) in via.iter().enumerate().filter(|(_, v)| !v.is_empty()) {
            lines.push(format!("      step {i} via {v}"));
        }
    } else {
        let mut out = String::from("    ");
        for (col, &w) in columns.iter().zip(&widths) {
            cell(&mut out, &col.header, w, col.left);
        }
        lines.push(out.trim_end().to_string());
        for (i, step_via) in via.iter().enumerate() {
            let mut out = String::from("    ");
            for (col, &w) in columns.iter().zip(&widths) {
                cell(&mut out, &col.cells[i], w, col.left);
            }
            if !step_via.is_empty() {
                out.push_str(&format!("  (via {step_via})"));
            }
            lines.push(out.trim_end().to_string());
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    let hidden = if !verbose && !c.hidden.is_empty() {
        format!(
            "; {} propositions of btltl's own (node state, free choices) with --verbose",
            c.hidden.len()
        )
    } else {
        String::new()
    };
    out.push_str(&format!(
        "    (* the cycle starts here and repeats forever; 1 = true, . = false{hidden})\n"
    ));
    out
}

/// The text report. A tree's notes (its abstractions and leaves without a
/// contract) are the same for every obligation on it: they are listed per
/// obligation with `verbose`, and otherwise summarised once per tree at the
/// end; `quiet` prints failures and the summary line only.
pub fn text(store: &Store, results: &[ObligationResult], quiet: bool, verbose: bool) -> String {
    let mut out = String::new();
    for r in results {
        // Node paths as a person reads them (`name=` segments).
        let shown = |s: &str| super::with_display_paths(s, &r.tree_notes.display);
        let status = match r.status {
            Status::Holds => "holds",
            Status::Fails => "FAILS",
            Status::Vacuous => "VACUOUS",
            Status::Error => "ERROR",
            Status::Timeout => "TIMEOUT",
        };
        // Times only with `verbose`: the same input then gives the same
        // bytes, and two runs' logs can be diffed.
        let how = match &r.source {
            Source::Decided if verbose => format!("  ({:.1} ms)", r.millis),
            Source::Decided => String::new(),
            Source::Cache => "  (cached)".to_string(),
            Source::Refinement(by) => format!("  (carried by {by})"),
        };
        if quiet && r.status == Status::Holds {
            continue;
        }
        out.push_str(&format!("{status:<8} {}{}\n", clean(&r.id), clean(&how)));
        if r.status != Status::Holds || !quiet {
            if let Some(pos) = &r.pos
                && r.status != Status::Holds
            {
                out.push_str(&format!("         at {}\n", clean(&pos.to_string())));
            }
            if r.status != Status::Holds {
                out.push_str(&format!("         {}\n", clean(&shown(&r.message))));
            }
        }
        if !quiet {
            for n in &r.notes {
                out.push_str(&format!("         note: {}\n", clean(&shown(n))));
            }
            if verbose {
                for n in &r.tree_notes.lines {
                    out.push_str(&format!("         note: {}\n", clean(&shown(&n.text))));
                }
            }
        }
        if r.counterexample.is_some() {
            out.push_str("         counterexample (a logical run of the composed behaviors):\n");
            out.push_str(&counterexample_table(store, r, verbose, &shown));
        }
    }
    if !quiet && !verbose {
        // Once per tree, in the order the trees first appear.
        let mut seen = std::collections::BTreeSet::new();
        for r in results {
            let t = &r.tree_notes;
            if t.summary.is_empty() || !seen.insert(t.tree.as_str()) {
                continue;
            }
            out.push_str(&format!(
                "tree {}: {} (listed by --verbose, or by `btltl behavior`)\n",
                clean(&t.tree),
                clean(&t.summary)
            ));
        }
    }
    let count = |s: Status| results.iter().filter(|r| r.status == s).count();
    let decided = results
        .iter()
        .filter(|r| r.source == Source::Decided)
        .count();
    out.push_str(&format!(
        "{} obligations: {} hold, {} fail, {} vacuous, {} error, {} timeout ({} decided, {} from the cache)\n",
        results.len(),
        count(Status::Holds),
        count(Status::Fails),
        count(Status::Vacuous),
        count(Status::Error),
        count(Status::Timeout),
        decided,
        results.len() - decided,
    ));
    out
}
