//! `btltl sat` and `btltl entails`: one query from the arguments, or one per line
//! of a file, decided in parallel and reported in input order.

use super::{Format, Global, errln, jsonln, out, outln};
use crate::decide::{DecideError, Limits, Outcome, Verdict, entails, satisfiable};
use crate::ltl::{F, ParseError, Store, parse};
use crate::report::{exit, lasso_json, lasso_table};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Files larger than this are refused rather than read into memory.
const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Where a formula's text came from, to name it in errors.
#[derive(Clone, Debug)]
struct Origin {
    source: String,
    line: usize,
    /// Column (1-based, characters) of the formula's first character.
    column: usize,
}

#[derive(Clone, Debug)]
struct Query {
    formulas: Vec<(String, Origin)>,
}

enum Answer {
    Decided {
        outcome: Outcome,
        store: Box<Store>,
        aps: Vec<u32>,
    },
    BadInput(String),
    NoVerdict(DecideError),
}

fn locate(e: &ParseError, origin: &Origin) -> String {
    let column = if e.line == 1 {
        origin.column + e.column - 1
    } else {
        e.column
    };
    format!(
        "{}:{}:{}: {}",
        origin.source,
        origin.line + e.line - 1,
        column,
        e.message
    )
}

fn decide(query: &Query, limits: &Limits, is_entails: bool) -> Answer {
    let mut store = Store::new();
    let mut fs: Vec<F> = Vec::new();
    for (text, origin) in &query.formulas {
        match parse(&mut store, text) {
            Ok(f) => fs.push(f),
            Err(e) => return Answer::BadInput(locate(&e, origin)),
        }
    }
    let mut aps: Vec<u32> = fs.iter().flat_map(|&f| store.aps_of(f)).collect();
    aps.sort_by(|a, b| store.ap_name(*a).cmp(store.ap_name(*b)));
    aps.dedup();
    let result = if is_entails {
        entails(&mut store, fs[0], fs[1], limits)
    } else {
        satisfiable(&mut store, fs[0], limits)
    };
    match result {
        Ok(outcome) => Answer::Decided {
            outcome,
            store: Box::new(store),
            aps,
        },
        Err(e) => Answer::NoVerdict(e),
    }
}

fn read_input(path: &Path) -> Result<String, String> {
    let name = path.display();
    let mut bytes = Vec::new();
    let read = if path == Path::new("-") {
        std::io::stdin()
            .take(MAX_INPUT_BYTES + 1)
            .read_to_end(&mut bytes)
    } else {
        std::fs::File::open(path).and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes))
    };
    read.map_err(|e| format!("{name}: {e}"))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!("{name}: larger than {} MiB", MAX_INPUT_BYTES >> 20));
    }
    // A UTF-8 byte-order mark (as some Windows editors write) is no formula.
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let valid = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let text = String::from_utf8_lossy(valid);
        let (line, column) = crate::ltl::parse::line_column(&text, text.len());
        format!("{name}:{line}:{column}: invalid UTF-8")
    })
}

/// The queries of a batch file: one per non-blank line that is not a `#` comment.
fn file_queries(path: &Path, is_entails: bool) -> Result<Vec<Query>, String> {
    let text = read_input(path)?;
    let source = path.display().to_string();
    let mut queries = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with('#') {
            continue;
        }
        let at = |column: usize| Origin {
            source: source.clone(),
            line: i + 1,
            column,
        };
        let formulas = if is_entails {
            let Some((lhs, rhs)) = line.split_once('\t') else {
                return Err(format!("{source}:{}:1: expected LHS<TAB>RHS", i + 1));
            };
            let rhs_column = lhs.chars().count() + 2;
            vec![(lhs.to_string(), at(1)), (rhs.to_string(), at(rhs_column))]
        } else {
            vec![(line.to_string(), at(1))]
        };
        queries.push(Query { formulas });
    }
    if queries.is_empty() {
        return Err(format!("{source}: no formulas"));
    }
    Ok(queries)
}

fn argument(text: &str, name: &str) -> (String, Origin) {
    (
        text.to_string(),
        Origin {
            source: format!("<{name}>"),
            line: 1,
            column: 1,
        },
    )
}

pub fn run_sat(
    global: &Global,
    limits: &Limits,
    formula: &Option<String>,
    file: &Option<PathBuf>,
) -> i32 {
    let queries = match (formula, file) {
        (Some(f), None) => Ok(vec![Query {
            formulas: vec![argument(f, "formula")],
        }]),
        (None, Some(path)) => file_queries(path, false),
        _ => Err("give a formula, or -F FILE".to_string()),
    };
    run_queries(global, limits, queries, false, file.is_some())
}

pub fn run_entails(
    global: &Global,
    limits: &Limits,
    lhs: &Option<String>,
    rhs: &Option<String>,
    file: &Option<PathBuf>,
) -> i32 {
    let queries = match (lhs, rhs, file) {
        (Some(l), Some(r), None) => Ok(vec![Query {
            formulas: vec![argument(l, "lhs"), argument(r, "rhs")],
        }]),
        (None, None, Some(path)) => file_queries(path, true),
        _ => Err("give LHS and RHS, or -F FILE".to_string()),
    };
    run_queries(global, limits, queries, true, file.is_some())
}

fn run_queries(
    global: &Global,
    limits: &Limits,
    queries: Result<Vec<Query>, String>,
    is_entails: bool,
    batch: bool,
) -> i32 {
    let queries = match queries {
        Ok(q) => q,
        Err(e) => {
            errln!("error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let answers: Vec<Answer> = queries
        .par_iter()
        .map(|q| decide(q, limits, is_entails))
        .collect();
    let mut code = exit::HOLDS;
    let mut bad = false;
    let mut no_verdict = false;
    for (query, answer) in queries.iter().zip(&answers) {
        let line = query.formulas[0].1.line;
        match answer {
            Answer::Decided { outcome, .. } if outcome.verdict.is_sat() != is_entails => {}
            Answer::Decided { .. } => code = exit::FAILS,
            Answer::BadInput(_) => bad = true,
            Answer::NoVerdict(_) => no_verdict = true,
        }
        match global.format {
            Format::Json | Format::Sarif => {
                let mut v = answer_json(answer, is_entails);
                if batch {
                    v["line"] = json!(line);
                }
                jsonln!("{v}");
            }
            Format::Text => print_text(answer, is_entails, batch.then_some(line), global.quiet),
        }
    }
    if bad {
        exit::BAD_INPUT
    } else if no_verdict {
        exit::NO_VERDICT
    } else {
        code
    }
}

fn result_word(verdict: &Verdict, is_entails: bool) -> &'static str {
    match (verdict.is_sat(), is_entails) {
        (true, false) => "sat",
        (false, false) => "unsat",
        (true, true) => "fails",
        (false, true) => "holds",
    }
}

fn answer_json(answer: &Answer, is_entails: bool) -> Value {
    match answer {
        Answer::Decided {
            outcome,
            store,
            aps,
        } => {
            let mut v = json!({
                "result": result_word(&outcome.verdict, is_entails),
                "stats": {
                    "engine": outcome.stats.engine,
                    "states": outcome.stats.states,
                    "edges": outcome.stats.edges,
                    "bdd_nodes": outcome.stats.bdd_nodes,
                    "millis": (outcome.stats.millis * 1000.0).round() / 1000.0,
                },
            });
            if let Verdict::Sat(lasso) = &outcome.verdict {
                v["witness"] = lasso_json(store, aps, lasso);
            }
            v
        }
        Answer::BadInput(msg) => json!({"result": "error", "error": msg}),
        Answer::NoVerdict(e) => {
            let result = match e {
                DecideError::Timeout => "timeout",
                DecideError::StateLimit(_)
                | DecideError::NodeLimit
                | DecideError::MemoryLimit(_) => "limit",
                _ => "error",
            };
            json!({"result": result, "error": e.to_string()})
        }
    }
}

fn print_text(answer: &Answer, is_entails: bool, line: Option<usize>, quiet: bool) {
    let at = line.map(|l| format!("line {l}: ")).unwrap_or_default();
    match answer {
        Answer::Decided {
            outcome,
            store,
            aps,
        } => {
            outln!("{at}{}", result_word(&outcome.verdict, is_entails));
            if let (Verdict::Sat(lasso), false) = (&outcome.verdict, quiet) {
                let what = if is_entails {
                    "counterexample (a word of LHS that violates RHS)"
                } else {
                    "witness"
                };
                outln!("{what}:");
                out!("{}", lasso_table(store, aps, lasso));
            }
        }
        Answer::BadInput(msg) => errln!("{at}error: {msg}"),
        Answer::NoVerdict(e) => errln!("{at}no verdict: {e}"),
    }
}
