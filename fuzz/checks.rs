//! What each fuzz target checks on one input, shared by the targets in
//! `fuzz_targets/` and by `tests/fuzz_replay.rs` (which replays the committed
//! corpus through these same functions), so that a replayed seed is checked
//! exactly as the fuzzer checked it.
//!
//! Every function panics on a violation; returning is success.

use btltl::lower::{Options, lower};
use btltl::ltl::parse::MAX_DEPTH;
use btltl::ltl::{Store, parse};
use btltl::read::manifest::{ContractSet, Manifest};
use btltl::read::xml::parse_document;
use btltl::source::{InputError, InputErrors, decode};
use btltl::tree::Forest;
use std::collections::BTreeMap;
use std::sync::Arc;

/// `ltl::parse` on arbitrary UTF-8: a success is no deeper than `MAX_DEPTH`
/// and prints to text that parses back to the same formula; an error points at
/// a line and column inside the input.
pub fn ltl_parse(data: &[u8]) {
    let Ok(src) = std::str::from_utf8(data) else {
        return;
    };
    let mut store = Store::new();
    match parse(&mut store, src) {
        Ok(f) => {
            assert!(store.depth(f) <= MAX_DEPTH);
            let text = store.to_text(f);
            let again = parse(&mut store, &text)
                .unwrap_or_else(|e| panic!("{src:?} printed as {text:?}, which fails: {e}"));
            assert_eq!(again, f, "{src:?} printed as {text:?}");
        }
        Err(e) => assert_inside(src, e.line, e.column, &e.to_string()),
    }
}

/// The name the fuzzed file goes by in positions.
const FILE: &str = "fuzz.input";

/// The BehaviorTree.CPP reader on arbitrary bytes, then the forest, then the
/// lowering of every tree with default contracts: each step either succeeds
/// or fails with positions inside the input.
pub fn xml_read(data: &[u8]) {
    let file: Arc<str> = Arc::from(FILE);
    let text = match decode(data.to_vec(), &file) {
        Ok(t) => t,
        Err(e) => {
            // Not text: the position counts lines in the raw bytes.
            let lossy = String::from_utf8_lossy(data);
            return assert_error_inside(&lossy, &e);
        }
    };
    let doc = match parse_document(&text, &file) {
        Ok(d) => d,
        Err(e) => return assert_error_inside(&text, &e),
    };
    let forest = match Forest::new(vec![doc]) {
        Ok(f) => f,
        Err(e) => return assert_errors_inside(&text, &e),
    };
    let ids: Vec<String> = forest.tree_ids().map(str::to_string).collect();
    for id in ids {
        let mut store = Store::new();
        match lower(
            &mut store,
            &forest,
            &BTreeMap::new(),
            &id,
            &Options::default(),
        ) {
            Ok(l) => {
                let b = l.behavior();
                for f in [b.success, b.failure, b.guarantee] {
                    let _ = store.to_text(f);
                }
            }
            Err(btltl::lower::LowerError::Input(e)) => assert_errors_inside(&text, &e),
            // (No timeout is set, and no memory budget.)
            Err(
                e @ (btltl::lower::LowerError::Timeout(_)
                | btltl::lower::LowerError::MemoryLimit(_)),
            ) => panic!("{e}"),
        }
    }
}

/// A fixed tree whose leaves and SubTree the fuzzed manifest's contracts may
/// name.
const TREE: &str = r#"<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <ReactiveFallback>
      <ReactiveSequence><A/><B/></ReactiveSequence>
      <Sequence><C/><SubTree ID="Sub"/></Sequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="Sub"><Parallel success_count="1"><A/><D/></Parallel></BehaviorTree>
</root>"#;

/// The manifest reader (without touching the file system) and the contracts
/// file reader on arbitrary bytes; a manifest that reads is checked against a
/// fixed tree and its contracts lower it. Errors point inside the input.
pub fn manifest_read(data: &[u8]) {
    let file: Arc<str> = Arc::from(FILE);
    let text = match decode(data.to_vec(), &file) {
        Ok(t) => t,
        Err(e) => {
            let lossy = String::from_utf8_lossy(data);
            return assert_error_inside(&lossy, &e);
        }
    };
    let mut store = Store::new();
    if let Err(e) = ContractSet::parse(&text, &file, &mut store) {
        assert_errors_inside(&text, &e);
    }
    let mut manifest = match Manifest::parse_text(&text, &file, &mut store) {
        Ok(m) => m,
        Err(e) => return assert_errors_inside(&text, &e),
    };
    let tree_file: Arc<str> = Arc::from("fixed.xml");
    let forest = Forest::new(vec![parse_document(TREE, &tree_file).expect("fixed tree")])
        .expect("fixed forest");
    if let Err(e) = manifest.check_references(&forest) {
        return assert_errors_inside(&text, &e);
    }
    let behaviors = manifest.contracts.behaviors();
    for id in ["Main", "Sub"] {
        let options = Options {
            strict: false,
            ..Default::default()
        };
        if let Err(e) = lower(&mut store, &forest, &behaviors, id, &options) {
            // The tree is fixed and every contract may be anything: lowering
            // has nothing to refuse.
            panic!("lowering the fixed tree {id} failed: {e}");
        }
    }
}

fn assert_errors_inside(text: &str, errors: &InputErrors) {
    assert!(!errors.is_empty(), "an empty error list");
    for e in &errors.0 {
        assert_error_inside(text, e);
    }
}

/// An error about the fuzzed file has a position inside it.
fn assert_error_inside(text: &str, e: &InputError) {
    let Some(pos) = &e.pos else {
        return;
    };
    if &*pos.file != FILE {
        return;
    }
    assert_inside(text, pos.line, pos.column, &e.to_string());
}

/// Line `line` exists in `text` and column `column` is on it (or just past
/// its end).
pub fn assert_inside(text: &str, line: usize, column: usize, message: &str) {
    let lines: Vec<&str> = text.split('\n').collect();
    assert!(
        (1..=lines.len()).contains(&line),
        "line out of range: {message}"
    );
    let width = lines[line - 1].chars().count();
    assert!(
        (1..=width + 1).contains(&column),
        "column out of range: {message}"
    );
}

/// Whether `c` must never reach a terminal raw. Not only Cc: format
/// characters, line and paragraph separators, the bidirectional controls
/// and tag characters move or hide text too (a list of our own, not
/// `report`'s).
fn hidden(c: char) -> bool {
    c.is_control()
        || matches!(
            c,
            '\u{ad}'
                | '\u{61c}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2066}'..='\u{2069}'
                | '\u{feff}'
                | '\u{e0000}'..='\u{e007f}'
        )
}

/// Text output on arbitrary names (`report`): the input, split at `|`, gives
/// proposition names and a node path with its display name. Nothing panics,
/// however long or strange a name; `clean` leaves no non-printing character
/// (cleaning again changes nothing) and `clean_lines` none but the newlines;
/// the lasso table's rows are all as wide as its header; its JSON names
/// every proposition exactly; display paths rewrite only the path.
pub fn text_output(data: &[u8]) {
    use btltl::ltl::Lasso;
    use btltl::report::{clean, clean_lines, lasso_json, lasso_table, with_display_paths};
    let text = String::from_utf8_lossy(data);
    let cleaned = clean(&text);
    assert!(
        !cleaned.chars().any(hidden),
        "{text:?} cleaned as {cleaned:?}"
    );
    assert_eq!(clean(&cleaned), cleaned, "cleaning {text:?} twice");
    let lines = clean_lines(&text);
    assert!(
        !lines.chars().any(|c| c != '\n' && hidden(c)),
        "{text:?} as lines: {lines:?}"
    );
    assert_eq!(lines.matches('\n').count(), text.matches('\n').count());

    let mut names: Vec<&str> = text.split('|').filter(|n| !n.is_empty()).collect();
    names.sort_unstable();
    names.dedup();
    names.truncate(8);
    let mut store = Store::new();
    let mut aps: Vec<u32> = names
        .iter()
        .map(|n| {
            let f = store.ap(n);
            match store.node(f) {
                btltl::ltl::Node::Ap(i) => *i,
                _ => unreachable!("ap() is a proposition"),
            }
        })
        .collect();
    aps.sort_unstable();
    // Each proposition true at some step: the table and the JSON show all.
    let letters: Vec<Vec<u32>> = (0..aps.len().max(1))
        .map(|i| aps.get(i).map(|&p| vec![p]).unwrap_or_default())
        .collect();
    let lasso = Lasso {
        prefix: letters[..letters.len() / 2].to_vec(),
        cycle: letters[letters.len() / 2..].to_vec(),
    };
    let table = lasso_table(&store, &aps, &lasso);
    assert!(!table.chars().any(|c| c != '\n' && hidden(c)), "{table:?}");
    let rows: Vec<usize> = table
        .lines()
        .take(1 + lasso.prefix.len() + lasso.cycle.len())
        .map(btltl::report::columns)
        .collect();
    assert!(
        rows.windows(2).all(|w| w[0] == w[1]),
        "ragged table {table:?}"
    );
    let json = lasso_json(&store, &aps, &lasso);
    let back: serde_json::Value = serde_json::from_str(&json.to_string()).expect("JSON parses");
    for name in &names {
        assert!(back["cycle"][0].get(*name).is_some(), "{name:?} in {back}");
    }

    let path = names.first().copied().unwrap_or("T/A");
    let shown: BTreeMap<String, String> = [(path.to_string(), "T/name=A".to_string())].into();
    let line = format!("at {path}@done, (x)");
    let out = with_display_paths(&line, &shown);
    if !path.contains(|c: char| c.is_whitespace() || ",()\"':;".contains(c)) {
        assert!(out.contains("T/name=A@done"), "{line:?} shown as {out:?}");
    }
    let plain = "nothing to rewrite here";
    if !shown.keys().any(|k| plain.contains(k.as_str())) {
        assert_eq!(with_display_paths(plain, &shown), plain);
    }
}

/// Arbitrary bytes as every name a whole `check` report prints: split at `|`
/// into names for the propositions of three leaf contracts, of the spec and of
/// the environment, for the spec itself and (when XML can carry it) for a
/// node's `name=`. The tree is lowered, planned, decided and reported in text
/// (quiet and verbose), JSON and SARIF: nothing panics, the text shows no
/// non-printing character but newlines (the same list as [`text_output`]'s),
/// no name starts a line of its own, and the JSON gives the spec's name
/// exactly.
pub fn check_report(data: &[u8]) {
    use btltl::behavior::{Behavior, condition};
    use btltl::decide::Limits;
    use btltl::obligation::plan::plan_verify;
    use btltl::obligation::run::run_all;
    use btltl::report::{check, sarif};
    let text = String::from_utf8_lossy(data);
    let mut names: Vec<String> = text.split('|').map(str::to_string).collect();
    for filler in ["p", "q", "r", "s", "t", "u"] {
        if names.len() < 6 {
            names.push(filler.to_string());
        }
    }
    // (A name used twice is one proposition: still a valid project.)
    let mut store = Store::new();
    let ap: Vec<_> = names[..6].iter().map(|n| store.ap(n)).collect();
    let label = names.get(6).map_or("spec", String::as_str);
    let node_name = names.get(7).filter(|n| {
        n.chars()
            .all(|c| !c.is_control() && c != '\u{fffe}' && c != '\u{ffff}')
    });
    let name_attribute = node_name.map_or(String::new(), |n| {
        let escaped = n
            .replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('"', "&quot;");
        format!(" name=\"{escaped}\"")
    });
    let xml = format!(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\"><BehaviorTree ID=\"Main\">\
         <Sequence><Fallback><C/><A{name_attribute}/></Fallback><B/></Sequence>\
         </BehaviorTree></root>"
    );
    let file: Arc<str> = Arc::from(FILE);
    let Ok(doc) = parse_document(&xml, &file) else {
        // Only a name XML refuses; the project without it is checked below.
        return check_report(names[..7.min(names.len())].join("|").as_bytes());
    };
    let forest = Forest::new(vec![doc]).expect("one tree");
    let finally_a = store.finally(ap[0]);
    let contracts: BTreeMap<String, Behavior> = [
        ("A".to_string(), Behavior::new(ap[0], ap[1], finally_a)),
        (
            "B".to_string(),
            Behavior::new(ap[2], store.ff(), store.tt()),
        ),
        ("C".to_string(), condition(&mut store, ap[3])),
    ]
    .into();
    let lowered = lower(&mut store, &forest, &contracts, "Main", &Options::default())
        .expect("the fixed tree lowers");
    let wanted = store.finally(ap[2]);
    let spec = store.implies(ap[4], wanted);
    let phi = store.globally(spec);
    let fair = store.finally(ap[5]);
    let infinitely = store.globally(fair);
    let env = Behavior::new(store.ff(), store.ff(), infinitely);
    let mut plan = plan_verify(&mut store, lowered, phi, Some(env));
    for ob in &mut plan.obligations {
        ob.id = format!("spec:{label}");
    }
    let limits = Limits {
        timeout: Some(std::time::Duration::from_secs(10)),
        ..Limits::default()
    };
    let results = run_all(&store, &plan.obligations, &limits);
    for (quiet, verbose) in [(false, true), (true, false), (false, false)] {
        let out = check::text(&store, &results, quiet, verbose);
        assert!(
            !out.chars().any(|c| c != '\n' && hidden(c)),
            "{names:?} printed as {out:?}"
        );
        // No name starts a line of its own: the one obligation's status line
        // and the summary are the only lines that are not indented.
        let unindented: Vec<&str> = out
            .lines()
            .filter(|l| !l.is_empty() && !l.starts_with(' '))
            .collect();
        let (summary, status) = unindented.split_last().expect("a summary line");
        assert!(summary.starts_with("1 obligations: "), "{out:?}");
        assert!(status.len() <= 1, "{names:?} printed as {out:?}");
        let words = ["holds ", "FAILS ", "VACUOUS ", "ERROR ", "TIMEOUT "];
        assert!(
            status
                .iter()
                .all(|l| words.iter().any(|w| l.starts_with(w))),
            "{out:?}"
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&check::json(&store, &results).to_string()).expect("JSON parses");
    assert_eq!(
        json["obligations"][0]["id"],
        format!("spec:{label}"),
        "{json}"
    );
    let ctx = sarif::Context {
        root: std::path::Path::new("."),
        forest: Some(&forest),
        fallback: None,
    };
    let sarif = sarif::sarif(&store, &results, &ctx).to_string();
    serde_json::from_str::<serde_json::Value>(&sarif).expect("SARIF parses");
}
