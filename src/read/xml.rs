//! Reader for BehaviorTree.CPP XML (format 3 and 4) into the [`crate::tree`]
//! model.
//!
//! Accepted: `<root BTCPP_format=".." main_tree_to_execute="..">` holding any
//! number of `<BehaviorTree ID="..">` (each with exactly one root node),
//! `<TreeNodesModel>` (recorded as node models, never read as a tree) and
//! `<include path=".." ros_pkg="..">` (recorded here, followed by
//! [`super::include`]). Nodes are written by tag
//! (`<GetData/>`, `<ReactiveSequence>`), in Groot form (`<Action ID="GetData"/>`,
//! `<Condition ID=..>`, `<Control ID=..>`, `<Decorator ID=..>`), or as
//! `<SubTree ID="..">` / v3's `<SubTreePlus ID="..">`.
//!
//! How an element becomes a [`Kind`]: SubTree forms first; then the built-in
//! names the model distinguishes (`ReactiveSequence`, `Sequence`, `Parallel`,
//! `Inverter`, ...); then other built-in controls and decorators known by name
//! (`SequenceWithMemory`, `RetryUntilSuccessful`, `Repeat`, Nav2's
//! `PipelineSequence`, ...); then what the Groot form or this file's
//! `<TreeNodesModel>` declares; failing all that, an element without child
//! elements is a leaf, one with one child a decorator, one with more a control.
//!
//! Every node records its line and column. Malformed XML, a `<BehaviorTree>`
//! without an ID or without exactly one root node, a `<SubTree>` without an ID,
//! a leaf with children, an unexpected element under `<root>`, or nesting deeper
//! than [`MAX_DEPTH`] is an [`InputError`] at the offending position. So is
//! hostile input: a `<!DOCTYPE>` (no DTD, hence no entity expansion), more
//! than [`MAX_NODES`] nodes, and (through [`crate::source::read_text`]) a
//! file over 16 MiB, invalid UTF-8 or a NUL character.

use crate::source::{InputError, SourcePos};
use crate::tree::catalogue::Builtin;
use crate::tree::{
    Attribute, Category, Document, Include, Kind, LeafRole, NodeModel, Port, TreeBuilder,
};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Trees nested deeper than this are refused: later passes recurse on depth.
pub const MAX_DEPTH: usize = 500;

/// The most XML nodes (elements, text, comments) one file may have: far above
/// any real tree (a few thousand), low enough to bound the reader's memory.
pub const MAX_NODES: u32 = 1_000_000;

/// Read and parse the file at `path` (named in positions as given), within
/// [`crate::source::MAX_FILE_BYTES`]. Its `<include>`s are recorded, not
/// followed: [`super::include`] follows them.
pub fn read_file(path: &Path) -> Result<Document, InputError> {
    let file: Arc<str> = Arc::from(path.to_string_lossy().as_ref());
    let text = crate::source::read_text(path, &file)?;
    parse_document(&text, &file)
}

/// Stands in for a raw `<` inside an attribute value while roxmltree parses
/// (one character for one: every position stays where it was).
const RAW_LT: char = '\u{E000}';

/// `text` with each raw `<` inside an attribute value replaced by
/// [`RAW_LT`], and the byte offsets of those `<`; `None` when there is none
/// (or the text already holds a `RAW_LT`, which would then be ambiguous).
/// tinyxml2, BehaviorTree.CPP's parser, accepts such a `<` (`code="x <
/// 3"` in a script); XML forbids it. Comments, CDATA sections and
/// processing instructions are skipped.
fn raw_less_than(text: &str) -> Option<(String, Vec<usize>)> {
    if !text.contains('<') || text.contains(RAW_LT) {
        return None;
    }
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        let skip_to = |end: &str| rest.find(end).map_or(bytes.len(), |k| i + k + end.len());
        if rest.starts_with("<!--") {
            i = skip_to("-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to("]]>");
        } else if rest.starts_with("<?") {
            i = skip_to("?>");
        } else {
            // A tag: up to its `>` outside quotes.
            let mut quote = None;
            i += 1;
            while i < bytes.len() {
                match (quote, bytes[i]) {
                    (None, b'>') => break,
                    (None, q @ (b'"' | b'\'')) => quote = Some(q),
                    (Some(q), c) if c == q => quote = None,
                    (Some(_), b'<') => found.push(i),
                    _ => {}
                }
                i += 1;
            }
        }
    }
    if found.is_empty() {
        return None;
    }
    let mut fixed = String::with_capacity(text.len() + 2 * found.len());
    let mut last = 0;
    for &at in &found {
        fixed.push_str(&text[last..at]);
        fixed.push(RAW_LT);
        last = at + 1;
    }
    fixed.push_str(&text[last..]);
    Some((fixed, found))
}

/// Parse `text`, the contents of `file`.
pub fn parse_document(text: &str, file: &Arc<str>) -> Result<Document, InputError> {
    let Some((fixed, raw)) = raw_less_than(text) else {
        return parse_strict(text, file);
    };
    let mut doc = parse_strict(&fixed, file)?;
    doc.content = content_hash(file, text);
    doc.notes = raw
        .into_iter()
        .map(|at| {
            (
                SourcePos::at_offset(file, text, at),
                "a raw '<' inside an attribute value: BehaviorTree.CPP (tinyxml2) reads it \
                 as '<', XML forbids it (write &lt;)"
                    .to_string(),
            )
        })
        .collect();
    Ok(doc)
}

/// [`parse_document`] of well-formed XML.
fn parse_strict(text: &str, file: &Arc<str>) -> Result<Document, InputError> {
    // No DTD: BehaviorTree.CPP files need none, and a DTD's entities are how
    // a small file expands without bound (billion laughs) or names other
    // files (external entities). roxmltree refuses one when `allow_dtd` is
    // false; the predefined entities (`&lt;` ...) and character references
    // still work.
    let options = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        entity_resolver: None,
    };
    let xml = roxmltree::Document::parse_with_options(text, options).map_err(|e| {
        if let roxmltree::Error::DtdDetected = e {
            let at = text.find("<!DOCTYPE").unwrap_or(0);
            return InputError::at(
                SourcePos::at_offset(file, text, at),
                "a <!DOCTYPE> is not accepted: BehaviorTree.CPP files need none, and its \
                 entity declarations could expand without bound or read other files",
            );
        }
        if let roxmltree::Error::NodesLimitReached = e {
            return InputError::in_file(
                file,
                format!("more than {MAX_NODES} XML nodes, the limit for one file"),
            );
        }
        let p = e.pos();
        let mut message = e.to_string();
        if let Some(stripped) = message.strip_suffix(&format!(" at {p}")) {
            message = stripped.to_string();
        }
        // BehaviorTree.CPP's own parser accepts a raw `<` inside an
        // attribute value (`code="x < 3"`); strict XML does not, and neither
        // do we: the file is rejected with a hint.
        if message.contains("not '<'") {
            message.push_str(
                " (a raw '<' inside an attribute value, which BehaviorTree.CPP tolerates but \
                 XML forbids: write &lt;)",
            );
        }
        InputError::at(
            SourcePos::new(file, p.row as usize, p.col as usize),
            format!("malformed XML: {message}"),
        )
    })?;
    let positions = Positions::new(xml.input_text());
    let mut doc = Reader {
        xml: &xml,
        file,
        positions,
    }
    .document()?;
    doc.content = content_hash(file, text);
    Ok(doc)
}

/// [`Document::content`] of `text` read as `file`.
pub fn content_hash(file: &str, text: &str) -> [u8; 32] {
    let mut h = blake3::Hasher::new();
    h.update(file.as_bytes());
    h.update(b"\0");
    h.update(text.as_bytes());
    *h.finalize().as_bytes()
}

struct Reader<'a, 'input> {
    xml: &'a roxmltree::Document<'input>,
    file: &'a Arc<str>,
    positions: Positions<'input>,
}

/// Line and column (1-based, the column in characters) of byte offsets of
/// a text, as roxmltree's `text_pos_at` gives them, but resumed from the
/// last offset asked for: a pass in document order costs one scan of the
/// text. (`text_pos_at` scans from the start at every call: quadratic, 5.9
/// s to read a one-line file of 40,000 leaves.)
struct Positions<'t> {
    text: &'t str,
    /// The last offset asked for, with its line and column.
    last: std::cell::Cell<(usize, usize, usize)>,
}

impl<'t> Positions<'t> {
    fn new(text: &'t str) -> Self {
        Positions {
            text,
            last: std::cell::Cell::new((0, 1, 1)),
        }
    }

    fn at(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let (mut from, mut line, mut column) = self.last.get();
        if offset < from || !self.text.is_char_boundary(offset) {
            (from, line, column) = (0, 1, 1);
        }
        // (Not a boundary: counted up to the character it falls in.)
        let end = (0..=offset)
            .rev()
            .find(|&i| self.text.is_char_boundary(i))
            .unwrap_or(0);
        for c in self.text[from..end].chars() {
            if c == '\n' {
                line += 1;
                column = 1;
            } else {
                column += 1;
            }
        }
        self.last.set((end, line, column));
        (line, column)
    }
}

fn elements<'a, 'input>(
    node: roxmltree::Node<'a, 'input>,
) -> impl Iterator<Item = roxmltree::Node<'a, 'input>> {
    node.children().filter(|c| c.is_element())
}

fn tag<'a>(node: roxmltree::Node<'a, '_>) -> &'a str {
    node.tag_name().name()
}

fn attributes(node: roxmltree::Node) -> Vec<Attribute> {
    node.attributes()
        .map(|a| Attribute {
            name: a.name().to_string(),
            value: a.value().replace(RAW_LT, "<"),
        })
        .collect()
}

fn integer(node: roxmltree::Node, names: &[&str]) -> Option<i64> {
    names
        .iter()
        .find_map(|n| node.attribute(*n))
        .and_then(|v| v.trim().parse().ok())
}

impl Reader<'_, '_> {
    fn pos(&self, node: roxmltree::Node) -> SourcePos {
        let (line, column) = self.positions.at(node.range().start);
        SourcePos::new(self.file, line, column)
    }

    fn error(&self, node: roxmltree::Node, message: impl Into<String>) -> InputError {
        InputError::at(self.pos(node), message)
    }

    fn document(&self) -> Result<Document, InputError> {
        let root = self.xml.root_element();
        if tag(root) != "root" {
            return Err(self.error(
                root,
                format!(
                    "expected a <root> element (BehaviorTree.CPP XML), found <{}>",
                    tag(root)
                ),
            ));
        }
        let mut doc = Document {
            file: Arc::clone(self.file),
            format: root.attribute("BTCPP_format").map(str::to_string),
            main_tree: root.attribute("main_tree_to_execute").map(str::to_string),
            trees: Vec::new(),
            models: BTreeMap::new(),
            includes: Vec::new(),
            content: [0; 32],
            notes: Vec::new(),
        };
        // Models first: the trees of this file are classified with them.
        for child in elements(root).filter(|c| tag(*c) == "TreeNodesModel") {
            self.models(child, &mut doc.models)?;
        }
        for child in elements(root) {
            match tag(child) {
                "TreeNodesModel" => {}
                "include" => {
                    let Some(path) = child.attribute("path") else {
                        return Err(self.error(child, "<include> without a path attribute"));
                    };
                    doc.includes.push(Include {
                        path: path.to_string(),
                        ros_pkg: child.attribute("ros_pkg").map(str::to_string),
                        pos: self.pos(child),
                    });
                }
                "BehaviorTree" => {
                    let tree = self.tree(child, &doc.models)?;
                    if let Some(first) = doc.tree(&tree.id) {
                        return Err(self.error(
                            child,
                            format!(
                                "BehaviorTree ID \"{}\" is already defined at {}",
                                tree.id, first.pos
                            ),
                        ));
                    }
                    doc.trees.push(tree);
                }
                other => {
                    return Err(self.error(
                        child,
                        format!(
                            "unexpected element <{other}> in <root> (expected <BehaviorTree>, \
                             <TreeNodesModel> or <include>)"
                        ),
                    ));
                }
            }
        }
        Ok(doc)
    }

    fn models(
        &self,
        model: roxmltree::Node,
        out: &mut BTreeMap<String, NodeModel>,
    ) -> Result<(), InputError> {
        for entry in elements(model) {
            let category = match tag(entry) {
                "Action" => Category::Action,
                "Condition" => Category::Condition,
                "Control" => Category::Control,
                "Decorator" => Category::Decorator,
                "SubTree" => Category::SubTree,
                other => {
                    return Err(self.error(
                        entry,
                        format!("unexpected element <{other}> in <TreeNodesModel>"),
                    ));
                }
            };
            let Some(id) = entry.attribute("ID") else {
                return Err(self.error(
                    entry,
                    format!("<{}> in <TreeNodesModel> without an ID", tag(entry)),
                ));
            };
            let ports = elements(entry)
                .filter(|p| tag(*p).ends_with("_port"))
                .map(|p| Port {
                    direction: tag(p).to_string(),
                    name: p.attribute("name").unwrap_or_default().to_string(),
                    default: p.attribute("default").map(str::to_string),
                })
                .collect();
            out.entry(id.to_string()).or_insert(NodeModel {
                id: id.to_string(),
                category,
                ports,
                pos: self.pos(entry),
            });
        }
        Ok(())
    }

    fn tree(
        &self,
        element: roxmltree::Node,
        models: &BTreeMap<String, NodeModel>,
    ) -> Result<crate::tree::Tree, InputError> {
        let Some(id) = element.attribute("ID") else {
            return Err(self.error(element, "<BehaviorTree> without an ID attribute"));
        };
        let roots: Vec<_> = elements(element).collect();
        let root = match roots.as_slice() {
            [one] => *one,
            [] => {
                return Err(self.error(element, format!("BehaviorTree \"{id}\" has no root node")));
            }
            many => {
                return Err(self.error(
                    many[1],
                    format!(
                        "BehaviorTree \"{id}\" has {} root nodes; it must have exactly one",
                        many.len()
                    ),
                ));
            }
        };
        let mut builder = TreeBuilder::new(id, self.pos(element));
        // Pre-order with an explicit stack: (element, parent, depth).
        let mut stack = vec![(root, None, 1usize)];
        while let Some((node, parent, depth)) = stack.pop() {
            if depth > MAX_DEPTH {
                return Err(self.error(node, format!("tree nested deeper than {MAX_DEPTH} levels")));
            }
            let kind = self.kind(node, models)?;
            let takes_children = !matches!(kind, Kind::SubTree { .. });
            if kind.is_leaf() && elements(node).next().is_some() {
                return Err(self.error(
                    node,
                    format!(
                        "<{}> is a leaf (action or condition \"{}\") but has child elements",
                        tag(node),
                        kind.id()
                    ),
                ));
            }
            let id = builder.add(parent, kind, tag(node), attributes(node), self.pos(node));
            if takes_children {
                let kids: Vec<_> = elements(node).collect();
                for k in kids.into_iter().rev() {
                    stack.push((k, Some(id), depth + 1));
                }
            }
        }
        Ok(builder.finish())
    }

    fn kind(
        &self,
        node: roxmltree::Node,
        models: &BTreeMap<String, NodeModel>,
    ) -> Result<Kind, InputError> {
        let t = tag(node);
        if t == "SubTree" || t == "SubTreePlus" {
            return match node.attribute("ID") {
                Some(id) => Ok(Kind::SubTree { id: id.to_string() }),
                None => Err(self.error(node, format!("<{t}> without an ID attribute"))),
            };
        }
        let groot = match t {
            "Action" => Some(Category::Action),
            "Condition" => Some(Category::Condition),
            "Control" => Some(Category::Control),
            "Decorator" => Some(Category::Decorator),
            _ => None,
        };
        let name = match groot {
            Some(_) => match node.attribute("ID") {
                Some(id) => id,
                None => return Err(self.error(node, format!("<{t}> without an ID attribute"))),
            },
            None => t,
        };
        let kind = match name {
            "ReactiveSequence" => Kind::ReactiveSequence,
            "ReactiveFallback" => Kind::ReactiveFallback,
            "Sequence" => Kind::Sequence,
            "Fallback" => Kind::Fallback,
            "Parallel" => Kind::Parallel {
                success: integer(node, &["success_count", "success_threshold", "threshold"]),
                failure: integer(node, &["failure_count", "failure_threshold"]),
            },
            "Inverter" => Kind::Inverter,
            "ForceSuccess" => Kind::ForceSuccess,
            "ForceFailure" => Kind::ForceFailure,
            "KeepRunningUntilFailure" => Kind::KeepRunningUntilFailure,
            _ => match Builtin::from_id(name).map(Builtin::category) {
                Some(Category::Control) => Kind::Control { id: name.into() },
                Some(Category::Decorator) => Kind::Decorator { id: name.into() },
                // Built-in leaves, and nodes that are not built in.
                _ => {
                    let declared = groot.or_else(|| models.get(name).map(|m| m.category));
                    let id = name.to_string();
                    match declared {
                        Some(Category::Action) => Kind::Leaf {
                            id,
                            role: LeafRole::Action,
                        },
                        Some(Category::Condition) => Kind::Leaf {
                            id,
                            role: LeafRole::Condition,
                        },
                        Some(Category::Control) => Kind::Control { id },
                        Some(Category::Decorator) => Kind::Decorator { id },
                        Some(Category::SubTree) => Kind::SubTree { id },
                        None => match elements(node).count() {
                            0 => Kind::Leaf {
                                id,
                                role: LeafRole::Unknown,
                            },
                            1 => Kind::Decorator { id },
                            _ => Kind::Control { id },
                        },
                    }
                }
            },
        };
        Ok(kind)
    }
}

#[cfg(test)]
mod tests;
