//! SARIF 2.1.0 for `check --format sarif` and `verify --format sarif`, so that
//! code-scanning tools (GitHub, editors with a SARIF viewer) show failed
//! obligations at the line of the spec or contract that declares them.
//!
//! One run, one rule per obligation kind (the prefix of the obligation id), one
//! result per obligation that does not hold. A counterexample's RUNNING leaves
//! and the tree become `relatedLocations`: as XML positions when the forest is
//! at hand (the results carry node *paths*, not positions), and always as
//! logical locations named by the path.

use crate::ltl::Store;
use crate::obligation::{Counterexample, ObligationResult, Status};
use crate::source::{InputErrors, SourcePos};
use crate::tree::{Forest, Kind};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

pub const SCHEMA: &str = "https://json.schemastore.org/sarif-2.1.0.json";

/// The base URI id result locations are relative to.
pub const SRCROOT: &str = "%SRCROOT%";

/// The rules, one per obligation kind (INTERFACE.md's three and the derived
/// ones), in a fixed order so that `ruleIndex` is stable.
const RULES: [(&str, &str, &str); 5] = [
    (
        "spec",
        "Specification",
        "Every logical run of the tree in its environment satisfies the LTL specification.",
    ),
    (
        "refinement",
        "Refinement",
        "The implementation tree refines the abstract contract.",
    ),
    (
        "contract",
        "ContractSanity",
        "A contract's success and failure conditions are disjoint and its guarantee is satisfiable.",
    ),
    (
        "interface",
        "InterfaceRefinement",
        "A tree refines the interface contract keyed by its ID.",
    ),
    (
        "pre",
        "Precondition",
        "A SubTree whose interface refinement is weak eventually always meets its precondition (Theorem 5.7).",
    ),
];

/// What the report needs besides the results.
pub struct Context<'a> {
    /// The folder `%SRCROOT%` stands for: the manifest's folder (`check`), the
    /// current folder (`verify`).
    pub root: &'a Path,
    /// The trees, to turn node paths into XML positions; `None` gives logical
    /// locations only.
    pub forest: Option<&'a Forest>,
    /// The location of results that have no position of their own (`verify`:
    /// the tree).
    pub fallback: Option<SourcePos>,
}

/// The SARIF log of `results`.
pub fn sarif(store: &Store, results: &[ObligationResult], ctx: &Context<'_>) -> Value {
    let root = absolute(ctx.root);
    let out: Vec<Value> = results
        .iter()
        .filter(|r| r.status != Status::Holds)
        .map(|r| result(store, r, ctx, &root))
        .collect();
    let mut log = log(&root, out);
    log["runs"][0]["invocations"] = json!([{
        "executionSuccessful": true,
        "exitCode": crate::report::check::exit_code(results),
    }]);
    log
}

/// The SARIF log of a run that stopped at bad input: no results, the run
/// marked unsuccessful, one error notification per input error.
pub fn input_errors(errors: &InputErrors, root: &Path) -> Value {
    let root = absolute(root);
    let notes: Vec<Value> = errors
        .0
        .iter()
        .map(|e| {
            let mut n = json!({"level": "error", "message": {"text": e.message}});
            if let Some(pos) = &e.pos {
                n["locations"] = json!([physical(pos, &root)]);
            }
            n
        })
        .collect();
    let mut log = log(&root, Vec::new());
    log["runs"][0]["invocations"] = json!([{
        "executionSuccessful": false,
        "exitCode": crate::report::exit::BAD_INPUT,
        "toolExecutionNotifications": notes,
    }]);
    log
}

fn log(root: &Path, results: Vec<Value>) -> Value {
    let rules: Vec<Value> = RULES
        .iter()
        .map(|(id, name, text)| json!({"id": id, "name": name, "shortDescription": {"text": text}}))
        .collect();
    json!({
        "$schema": SCHEMA,
        "version": "2.1.0",
        "runs": [{
            "tool": {"driver": {
                "name": "btltl",
                "version": env!("CARGO_PKG_VERSION"),
                "rules": rules,
            }},
            "originalUriBaseIds": {SRCROOT: {"uri": dir_uri(root)}},
            "columnKind": "unicodeCodePoints",
            "results": results,
        }]
    })
}

fn result(store: &Store, r: &ObligationResult, ctx: &Context<'_>, root: &Path) -> Value {
    // The id's prefix names the kind; one without a rule of its own (a kind
    // added later) is reported under its obligation's kind.
    let prefix = r.id.split(':').next().unwrap_or_default();
    let rule = if RULES.iter().any(|(id, _, _)| *id == prefix) {
        prefix
    } else {
        r.kind.name()
    };
    let level = match r.status {
        Status::Fails | Status::Error => "error",
        Status::Timeout | Status::Vacuous | Status::Holds => "warning",
    };
    let mut text = format!("{} {}: {}", r.id, r.status.name(), r.message);
    if let Some(c) = &r.counterexample {
        text.push_str(". ");
        text.push_str(&summary(store, c));
    }
    let mut v = json!({
        "ruleId": rule,
        "level": level,
        "kind": "fail",
        "message": {"text": text},
        "partialFingerprints": {"btltlObligation/v1": r.id},
        "properties": {"obligation": r.id, "status": r.status.name(), "source": r.source.name()},
    });
    if let Some(i) = RULES.iter().position(|(id, _, _)| *id == rule) {
        v["ruleIndex"] = json!(i);
    }
    if rule != prefix {
        v["properties"]["kind"] = json!(prefix);
    }
    if let Some(pos) = r.pos.as_ref().or(ctx.fallback.as_ref()) {
        v["locations"] = json!([physical(pos, root)]);
    }
    if let Some(c) = &r.counterexample {
        let related = related(c, &r.tree_notes.tree, ctx, root);
        if !related.is_empty() {
            v["relatedLocations"] = Value::Array(related);
        }
    }
    v
}

/// The counterexample in one line: per step, the propositions that are true
/// and the leaves that return RUNNING.
fn summary(store: &Store, c: &Counterexample) -> String {
    let steps: Vec<String> = (0..c.lasso.len())
        .map(|i| {
            let letter = c.lasso.letter(i);
            let on: Vec<&str> = c
                .shown
                .iter()
                .filter(|p| letter.binary_search(p).is_ok())
                .map(|&p| store.ap_name(p))
                .collect();
            let mut s = format!("{i}: {{{}}}", on.join(", "));
            if let Some(running) = c.running.get(i) {
                let leaves: Vec<&str> = running.iter().map(|p| short(p)).collect();
                if leaves.is_empty() {
                    s.push_str(" no leaf running");
                } else {
                    s.push_str(&format!(" running {}", leaves.join(", ")));
                }
            }
            s
        })
        .collect();
    format!(
        "Counterexample (a logical run; from step {} on it repeats forever): {}",
        c.lasso.prefix.len(),
        steps.join("; ")
    )
}

/// The last segment of a node path.
fn short(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// The RUNNING leaves of the counterexample (each once, with the steps it
/// runs at), then the tree.
fn related(c: &Counterexample, tree: &str, ctx: &Context<'_>, root: &Path) -> Vec<Value> {
    let mut leaves: Vec<(&str, Vec<usize>)> = Vec::new();
    for (i, step) in c.running.iter().enumerate() {
        for p in step {
            match leaves.iter_mut().find(|(q, _)| q == p) {
                Some((_, at)) => at.push(i),
                None => leaves.push((p, vec![i])),
            }
        }
    }
    let mut out = Vec::new();
    for (path, at) in &leaves {
        let steps: Vec<String> = at.iter().map(usize::to_string).collect();
        let text = format!(
            "{} returns RUNNING at step{} {}",
            path,
            if at.len() == 1 { "" } else { "s" },
            steps.join(", ")
        );
        out.push(location(out.len(), tree, path, text, ctx, root));
    }
    let tree_root = c
        .leaf_paths
        .first()
        .or_else(|| c.ticked.iter().flatten().map(|(p, _)| p).next());
    if let Some(any) = tree_root {
        let id = any.split('/').next().unwrap_or(any);
        let text = format!("the tree {}", decode(id));
        out.push(location(out.len(), tree, id, text, ctx, root));
    }
    out
}

fn location(
    id: usize,
    tree: &str,
    path: &str,
    text: String,
    ctx: &Context<'_>,
    root: &Path,
) -> Value {
    let mut v = match ctx.forest.and_then(|f| node_position(f, tree, path)) {
        Some(pos) => physical(&pos, root),
        None => json!({}),
    };
    v["id"] = json!(id);
    v["message"] = json!({"text": text});
    v["logicalLocations"] = json!([{"fullyQualifiedName": path, "kind": "element"}]);
    v
}

/// Where the node with (lowered) path `path` of the tree named `tree`
/// (`ID` or `FILE#ID`; empty: the path's first segment) is in the XML:
/// SubTrees are followed into their target trees as BehaviorTree.CPP
/// resolves them (`Forest::subtree_target`), a synthetic part
/// (`child@suffix`) is its node's position, a bare tree ID is its
/// `<BehaviorTree>`.
pub fn node_position(forest: &Forest, tree: &str, path: &str) -> Option<SourcePos> {
    let path = path.split('@').next().unwrap_or(path);
    let mut segments = path.split('/');
    let first = segments.next()?;
    let mut name = if tree.is_empty() {
        decode(first)
    } else {
        tree.to_string()
    };
    let mut tree = forest.tree(&name)?;
    let mut pos = tree.pos.clone();
    let mut prefix = first.to_string();
    let mut descend: Option<String> = None;
    for seg in segments {
        if let Some(target) = descend.take() {
            name = forest.subtree_target(&name, &target)?;
            tree = forest.tree(&name)?;
            // The inlined nodes continue the target tree's own paths.
            let root_path = &tree.node(tree.root()).path;
            prefix = root_path.split('/').next()?.to_string();
        }
        prefix = format!("{prefix}/{seg}");
        let node = tree.node(tree.find(&prefix)?);
        pos = node.pos.clone();
        if let Kind::SubTree { id } = &node.kind {
            descend = Some(id.clone());
        }
    }
    Some(pos)
}

/// A path segment with `%25 %2F %5B %5D` decoded (see [`crate::tree`]).
fn decode(segment: &str) -> String {
    segment
        .replace("%2F", "/")
        .replace("%5B", "[")
        .replace("%5D", "]")
        .replace("%25", "%")
}

fn physical(pos: &SourcePos, root: &Path) -> Value {
    let file = absolute(Path::new(&*pos.file));
    let artifact = match file.strip_prefix(root) {
        Ok(rel) => json!({"uri": encode(&slashes(rel)), "uriBaseId": SRCROOT}),
        Err(_) => json!({"uri": file_uri(&file)}),
    };
    json!({"physicalLocation": {
        "artifactLocation": artifact,
        "region": {"startLine": pos.line, "startColumn": pos.column},
    }})
}

/// `path` made absolute against the current folder, and canonical when it
/// exists, so that a file and its root compare whatever way they were named.
fn absolute(path: &Path) -> PathBuf {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    joined.canonicalize().unwrap_or(joined)
}

fn slashes(rel: &Path) -> String {
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

fn file_uri(abs: &Path) -> String {
    let s = slashes(abs);
    let s = s.trim_start_matches('/');
    format!("file:///{}", encode(s))
}

fn dir_uri(abs: &Path) -> String {
    let mut u = file_uri(abs);
    if !u.ends_with('/') {
        u.push('/');
    }
    u
}

/// Percent-encode everything but RFC 3986's unreserved characters and `/`.
fn encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris_are_encoded_and_relative() {
        assert_eq!(encode("a b/c%d.toml"), "a%20b/c%25d.toml");
        let root = Path::new("/r/project");
        let pos = SourcePos::new(&std::sync::Arc::from("/r/project/trees/x.xml"), 3, 5);
        let v = physical(&pos, root);
        let loc = &v["physicalLocation"];
        assert_eq!(loc["artifactLocation"]["uri"], "trees/x.xml");
        assert_eq!(loc["artifactLocation"]["uriBaseId"], SRCROOT);
        assert_eq!(loc["region"]["startLine"], 3);
        let outside = SourcePos::new(&std::sync::Arc::from("/elsewhere/y.xml"), 1, 1);
        let v = physical(&outside, root);
        assert_eq!(
            v["physicalLocation"]["artifactLocation"]["uri"],
            "file:///elsewhere/y.xml"
        );
        assert!(v["physicalLocation"]["artifactLocation"]["uriBaseId"].is_null());
    }

    #[test]
    fn segments_decode() {
        assert_eq!(decode("a%2Fb%5B0%5D%25"), "a/b[0]%");
    }
}
