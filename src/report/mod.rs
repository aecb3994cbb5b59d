//! Rendering results for people (text) and for scripts (JSON, as INTERFACE.md
//! specifies). Nothing here decides anything.

pub mod check;
pub mod sarif;

use crate::ltl::{Lasso, Store};
use serde_json::{Map, Value, json};

/// Exit codes of INTERFACE.md.
pub mod exit {
    /// Everything checked holds.
    pub const HOLDS: i32 = 0;
    /// Something checked does not hold.
    pub const FAILS: i32 = 1;
    /// Bad input or usage.
    pub const BAD_INPUT: i32 = 2;
    /// A resource limit was hit or an internal error occurred: no verdict.
    pub const NO_VERDICT: i32 = 3;
}

/// Whether `c` prints as itself: not a control character, and not one of the
/// invisible formatting characters (the soft hyphen, zero-width spaces and
/// joiners, the Arabic letter mark, line and paragraph separators, the
/// bidirectional overrides and isolates, the byte-order mark, interlinear
/// annotations, tag characters) with which a name could rewrite what a
/// terminal shows.
fn printable(c: char) -> bool {
    !(c.is_control()
        || matches!(
            c,
            '\u{ad}'
                | '\u{61c}'
                | '\u{180e}'
                | '\u{200b}'..='\u{200f}'
                | '\u{2028}'..='\u{202e}'
                | '\u{2060}'..='\u{2069}'
                | '\u{feff}'
                | '\u{fff9}'..='\u{fffb}'
                | '\u{e0000}'..='\u{e007f}'
        ))
}

fn escape(s: &str, keep: impl Fn(char) -> bool) -> std::borrow::Cow<'_, str> {
    if s.chars().all(&keep) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if keep(c) {
            out.push(c);
        } else {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        }
    }
    std::borrow::Cow::Owned(out)
}

/// A user-supplied string (a name, a path, a proposition, a message that
/// quotes them) as text output shows it: every non-printing character,
/// newlines included, written as `\u{..}`, so that no name can move the
/// cursor, clear a line or start a line of its own (a spec named
/// `"s\u{1b}[2K\rholds ..."` would otherwise print as a pass).
pub fn clean(s: &str) -> std::borrow::Cow<'_, str> {
    escape(s, printable)
}

/// The last pass over text output: every non-printing character but the
/// newlines btltl writes itself escaped (whatever a report forgot
/// to [`clean`] cannot reach the terminal raw).
pub fn clean_lines(s: &str) -> std::borrow::Cow<'_, str> {
    escape(s, |c| c == '\n' || printable(c))
}

/// `text` with every node path of `shown` (path → how a person reads it, see
/// `Lowered::display_paths`) written as shown, hidden suffixes (`@done`) and
/// descendants' segments kept. One pass: a path is the longest run of
/// characters up to a space, comma, parenthesis, quote, colon or semicolon,
/// and its longest prefix (at a `/` or `@`) that is a known path is replaced.
pub fn with_display_paths(
    text: &str,
    shown: &std::collections::BTreeMap<String, String>,
) -> String {
    if shown.is_empty() {
        return text.to_string();
    }
    let delimiter =
        |c: char| c.is_whitespace() || matches!(c, ',' | '(' | ')' | '"' | '\'' | ':' | ';');
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        let end = rest.find(delimiter).unwrap_or(rest.len());
        let (token, after) = rest.split_at(end);
        // The token's longest prefix, cut at a `/` or `@`, that is a path.
        let mut cut = token.len();
        let replaced = loop {
            if let Some(display) = shown.get(&token[..cut]) {
                break Some((display, &token[cut..]));
            }
            match token[..cut].rfind(['/', '@']) {
                Some(i) if i > 0 => cut = i,
                _ => break None,
            }
        };
        match replaced {
            Some((display, tail)) => {
                out.push_str(display);
                out.push_str(tail);
            }
            None => out.push_str(token),
        }
        let mut chars = after.chars();
        if let Some(d) = chars.next() {
            out.push(d);
        }
        rest = chars.as_str();
    }
    out
}

/// One step of a witness as a JSON object: every proposition of `aps` (store
/// indices) with its value.
fn step_json(store: &Store, aps: &[u32], letter: &[u32]) -> Value {
    let mut m = Map::new();
    for &p in aps {
        m.insert(
            store.ap_name(p).to_string(),
            Value::Bool(letter.binary_search(&p).is_ok()),
        );
    }
    Value::Object(m)
}

/// `{"prefix": [...], "cycle": [...]}` over the propositions `aps`.
pub fn lasso_json(store: &Store, aps: &[u32], lasso: &Lasso) -> Value {
    let steps =
        |v: &[Vec<u32>]| -> Vec<Value> { v.iter().map(|l| step_json(store, aps, l)).collect() };
    json!({"prefix": steps(&lasso.prefix), "cycle": steps(&lasso.cycle)})
}

/// How many terminal columns `s` takes: a CJK character or an emoji two, a
/// combining mark none (counting `char`s put the columns of a table after a
/// name such as `到達` out of line).
pub fn columns(s: &str) -> usize {
    unicode_width::UnicodeWidthStr::width(s)
}

/// `s` right-aligned in `width` columns. (`format!`'s `{:>w$}` panics on a
/// width of 65,536 or more, and a proposition's name may be that long.)
pub(crate) fn right(s: &str, width: usize) -> String {
    let pad = width.saturating_sub(columns(s));
    let mut out = " ".repeat(pad);
    out.push_str(s);
    out
}

/// A lasso as a table: one row per step, one column per proposition, the cycle
/// marked.
pub fn lasso_table(store: &Store, aps: &[u32], lasso: &Lasso) -> String {
    let names: Vec<std::borrow::Cow<'_, str>> =
        aps.iter().map(|&p| clean(store.ap_name(p))).collect();
    let width: Vec<usize> = names.iter().map(|n| columns(n).max(1)).collect();
    let mut out = String::new();
    out.push_str("  step  ");
    for (n, w) in names.iter().zip(&width) {
        out.push(' ');
        out.push_str(&right(n, *w));
    }
    out.push('\n');
    let row = |out: &mut String, label: String, letter: &[u32]| {
        out.push_str(&format!("  {label:<6}"));
        for (&p, w) in aps.iter().zip(&width) {
            let v = if letter.binary_search(&p).is_ok() {
                "1"
            } else {
                "."
            };
            out.push(' ');
            out.push_str(&right(v, *w));
        }
        out.push('\n');
    };
    for (i, l) in lasso.prefix.iter().enumerate() {
        row(&mut out, format!("{i}"), l);
    }
    for (i, l) in lasso.cycle.iter().enumerate() {
        let label = if i == 0 {
            format!("{}*", lasso.prefix.len() + i)
        } else {
            format!("{}", lasso.prefix.len() + i)
        };
        row(&mut out, label, l);
    }
    out.push_str("  (* the cycle starts here and repeats forever; 1 = true, . = false)\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ltl::parse;

    /// Every row of a lasso's table ends in the same terminal column, with
    /// names two columns wide (CJK), none wide (a combining accent) and
    /// plain ASCII.
    #[test]
    fn tables_align_by_terminal_columns() {
        let mut store = Store::new();
        let f = parse(&mut store, "\"到達\" & \"e\u{301}\" & plain").unwrap();
        let aps = store.aps_of(f);
        let lasso = Lasso {
            prefix: vec![aps.clone()],
            cycle: vec![vec![]],
        };
        let table = lasso_table(&store, &aps, &lasso);
        // (The header and the two steps; the legend line below is text.)
        let ends: Vec<usize> = table.lines().take(3).map(columns).collect();
        assert_eq!(ends.len(), 3, "{table}");
        assert!(ends.iter().all(|&e| e == ends[0]), "{ends:?}\n{table}");
        assert_eq!(columns("到達"), 4);
        assert_eq!(columns("e\u{301}"), 1);
    }
}
