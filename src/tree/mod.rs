//! The behavior-tree model: what a BehaviorTree.CPP file says, kept faithfully.
//!
//! A [`Document`] is one XML file: its `<BehaviorTree>`s, the node models of its
//! `<TreeNodesModel>`, its `<include>`s. A [`Tree`] is one `<BehaviorTree ID>`:
//! an arena of [`Node`]s, each with its [`Kind`], the XML tag, all attributes
//! (ports are data, nothing is interpreted beyond the kind), its source position
//! and a [path](#paths). A [`Forest`] gathers the documents of a project and
//! resolves tree IDs across files. An [`Outline`] is what a document says
//! about itself without its trees' nodes (IDs, models, includes): a forest can
//! hold a document as its outline and its text, and parse the text only when
//! one of its trees is asked for (see `read::memo`).
//!
//! Nothing here knows about behaviors: the model records, and `lower` decides
//! what can be given a semantics.
//!
//! # Paths
//!
//! Every node has a path, unique within its tree and stable under edits that
//! do not touch its ancestors or its same-named siblings:
//! - the first segment is the tree ID; then one segment per node from the
//!   tree's root node down;
//! - a node's segment is its *ID*: the tag for built-in and tag-form nodes
//!   (`ReactiveSequence`, `GetData`), the `ID` attribute for the Groot forms
//!   `<Action ID="X">`/`<Condition ID="X">`/`<Control ID="X">`/`<Decorator
//!   ID="X">`, and the *target tree's ID* for `<SubTree ID="X">`. The instance
//!   `name` attribute is not used (it is free text and often repeated);
//! - when two or more siblings have the same segment, each gets `[i]`, its
//!   0-based index among those siblings (`ReactiveSequence[1]`); a segment
//!   unique among its siblings gets no index;
//! - the characters `%`, `/`, `[` and `]` in an ID are written `%25`, `%2F`,
//!   `%5B` and `%5D`, so that a path splits unambiguously on `/`.
//!
//! Example: `MarsRover/ReactiveFallback/ReactiveSequence[1]/Hibernate`.
//! Paths name propositions and cache entries, so a rename must not change
//! them; text reports show them with `name=` segments instead
//! (`lower::Lowered::display_paths`).
//! When `lower` inlines a SubTree, the nodes of the target tree get the
//! SubTree node's path followed by their path in the target tree without its
//! first segment (`.../G/ReactiveFallback/...` for `<SubTree ID="G"/>`).

use crate::source::{InputError, InputErrors, SourcePos};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The index of a node in its [`Tree`].
pub type NodeId = usize;

/// What the XML (tag form, Groot form or `<TreeNodesModel>`) says a leaf is.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum LeafRole {
    Action,
    Condition,
    /// Nothing says which (a tag-form leaf without a model entry).
    Unknown,
}

/// The kind of a node. Built-in BehaviorTree.CPP nodes that the algebra can
/// model exactly, or that must be recognised to be refused, get their own
/// variant; every other node keeps its ID.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// Reactive: ticks its children from the first on every tick.
    ReactiveSequence,
    /// Reactive: ticks its children from the first on every tick.
    ReactiveFallback,
    /// Stateful (remembers the running child): not the paper's sequence.
    Sequence,
    /// Stateful (remembers the running child): not the paper's fallback.
    Fallback,
    /// BehaviorTree.CPP's Parallel (stateful: it remembers finished children),
    /// with its thresholds when they are given as integer literals (v4
    /// `success_count`/`failure_count`, v3 `success_threshold`/
    /// `failure_threshold`, older v3 `threshold`).
    Parallel {
        success: Option<i64>,
        failure: Option<i64>,
    },
    Inverter,
    ForceSuccess,
    ForceFailure,
    KeepRunningUntilFailure,
    /// `<SubTree ID="X">` (also v3's `SubTreePlus`): the tree `X`.
    SubTree {
        id: String,
    },
    /// An action or condition, by its registration ID.
    Leaf {
        id: String,
        role: LeafRole,
    },
    /// Any other control node (known by name, declared in a model, in Groot
    /// form, or an unknown element with two or more children).
    Control {
        id: String,
    },
    /// Any other decorator (known by name, declared, in Groot form, or an
    /// unknown element with exactly one child).
    Decorator {
        id: String,
    },
}

impl Kind {
    /// The node's ID: what its path segment is made of and what contracts are
    /// keyed by (for leaves). For a SubTree, the target tree's ID.
    pub fn id(&self) -> &str {
        match self {
            Kind::ReactiveSequence => "ReactiveSequence",
            Kind::ReactiveFallback => "ReactiveFallback",
            Kind::Sequence => "Sequence",
            Kind::Fallback => "Fallback",
            Kind::Parallel { .. } => "Parallel",
            Kind::Inverter => "Inverter",
            Kind::ForceSuccess => "ForceSuccess",
            Kind::ForceFailure => "ForceFailure",
            Kind::KeepRunningUntilFailure => "KeepRunningUntilFailure",
            Kind::SubTree { id }
            | Kind::Leaf { id, .. }
            | Kind::Control { id }
            | Kind::Decorator { id } => id,
        }
    }

    /// Whether this is an action or condition leaf.
    pub fn is_leaf(&self) -> bool {
        matches!(self, Kind::Leaf { .. })
    }
}

/// One XML attribute, as written (entities decoded).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Attribute {
    pub name: String,
    pub value: String,
}

/// One node of a tree.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Node {
    pub kind: Kind,
    /// The XML element name as written (`Action` for `<Action ID="X">`).
    pub tag: String,
    /// Every attribute, in document order (ports included).
    pub attributes: Vec<Attribute>,
    /// Where the element starts (its `<`).
    pub pos: SourcePos,
    pub children: Vec<NodeId>,
    pub parent: Option<NodeId>,
    /// See [the module documentation](self#paths).
    pub path: String,
}

impl Node {
    /// The value of attribute `name`, if present.
    pub fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.value.as_str())
    }

    /// The instance name (the `name` attribute), if any.
    pub fn instance_name(&self) -> Option<&str> {
        self.attribute("name")
    }
}

/// One `<BehaviorTree ID>`: its nodes in document order (the root node first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tree {
    pub id: String,
    /// Where the `<BehaviorTree>` element starts.
    pub pos: SourcePos,
    nodes: Vec<Node>,
    by_path: BTreeMap<String, NodeId>,
}

impl Tree {
    /// The root node (the `<BehaviorTree>`'s one child).
    pub fn root(&self) -> NodeId {
        0
    }

    /// Node `id`.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id]
    }

    /// All nodes in document order (pre-order).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The node with path `path`, if any.
    pub fn find(&self, path: &str) -> Option<NodeId> {
        self.by_path.get(path).copied()
    }
}

/// Builds a [`Tree`] top-down; paths are assigned by [`TreeBuilder::finish`].
#[derive(Debug)]
pub struct TreeBuilder {
    id: String,
    pos: SourcePos,
    nodes: Vec<Node>,
}

impl TreeBuilder {
    /// A builder for tree `id`, whose `<BehaviorTree>` is at `pos`.
    pub fn new(id: &str, pos: SourcePos) -> Self {
        TreeBuilder {
            id: id.to_string(),
            pos,
            nodes: Vec::new(),
        }
    }

    /// Add a node under `parent` (the first node added, with `parent = None`,
    /// is the root; every later node needs a parent added before it).
    pub fn add(
        &mut self,
        parent: Option<NodeId>,
        kind: Kind,
        tag: &str,
        attributes: Vec<Attribute>,
        pos: SourcePos,
    ) -> NodeId {
        assert_eq!(
            parent.is_none(),
            self.nodes.is_empty(),
            "exactly the first node is the root"
        );
        let id = self.nodes.len();
        if let Some(p) = parent {
            self.nodes[p].children.push(id);
        }
        self.nodes.push(Node {
            kind,
            tag: tag.to_string(),
            attributes,
            pos,
            children: Vec::new(),
            parent,
            path: String::new(),
        });
        id
    }

    /// Assign paths and return the tree. Panics if no node was added.
    pub fn finish(mut self) -> Tree {
        assert!(!self.nodes.is_empty(), "a tree has a root node");
        let root_segment = escape_segment(self.nodes[0].kind.id());
        self.nodes[0].path = format!("{}/{}", escape_segment(&self.id), root_segment);
        for parent in 0..self.nodes.len() {
            let children = self.nodes[parent].children.clone();
            let segments = sibling_segments(children.iter().map(|&c| self.nodes[c].kind.id()));
            for (&c, seg) in children.iter().zip(segments) {
                self.nodes[c].path = format!("{}/{}", self.nodes[parent].path, seg);
            }
        }
        let by_path = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.path.clone(), i))
            .collect::<BTreeMap<_, _>>();
        debug_assert_eq!(by_path.len(), self.nodes.len(), "paths are unique");
        Tree {
            id: self.id,
            pos: self.pos,
            nodes: self.nodes,
            by_path,
        }
    }
}

/// A path segment for an ID: `%`, `/`, `[`, `]` percent-escaped.
pub fn escape_segment(id: &str) -> String {
    let mut out = String::with_capacity(id.len());
    for c in id.chars() {
        match c {
            '%' => out.push_str("%25"),
            '/' => out.push_str("%2F"),
            '[' => out.push_str("%5B"),
            ']' => out.push_str("%5D"),
            _ => out.push(c),
        }
    }
    out
}

/// The segments of siblings with the given IDs, in order: the escaped ID,
/// followed by `[i]` (0-based among the siblings with that ID) when more than
/// one sibling has it.
pub fn sibling_segments<'a>(ids: impl Iterator<Item = &'a str>) -> Vec<String> {
    let ids: Vec<String> = ids.map(escape_segment).collect();
    let mut total: BTreeMap<&str, usize> = BTreeMap::new();
    for id in &ids {
        *total.entry(id.as_str()).or_default() += 1;
    }
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    ids.iter()
        .map(|id| {
            if total[id.as_str()] > 1 {
                let k = seen.entry(id.as_str()).or_default();
                let seg = format!("{id}[{k}]");
                *k += 1;
                seg
            } else {
                id.clone()
            }
        })
        .collect()
}

/// What a `<TreeNodesModel>` entry declares a node ID to be.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Category {
    Action,
    Condition,
    Control,
    Decorator,
    SubTree,
}

/// A declared port of a node model.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Port {
    /// `input_port`, `output_port` or `inout_port`.
    pub direction: String,
    pub name: String,
    pub default: Option<String>,
}

/// One entry of a `<TreeNodesModel>`.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NodeModel {
    pub id: String,
    pub category: Category,
    pub ports: Vec<Port>,
    pub pos: SourcePos,
}

/// One `<include path="...">` of a document.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Include {
    pub path: String,
    /// v4's `ros_pkg` attribute: `path` is then inside that ROS package.
    pub ros_pkg: Option<String>,
    pub pos: SourcePos,
}

/// One BehaviorTree.CPP XML file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Document {
    pub file: Arc<str>,
    /// The `BTCPP_format` attribute of `<root>` (`"4"`; absent in v3 files).
    pub format: Option<String>,
    /// The `main_tree_to_execute` attribute of `<root>`.
    pub main_tree: Option<String>,
    pub trees: Vec<Tree>,
    /// The `<TreeNodesModel>` entries by ID.
    pub models: BTreeMap<String, NodeModel>,
    /// `<include>`s as written; `read::include` follows them.
    pub includes: Vec<Include>,
    /// blake3 of the file's name and text: everything a lowering can read
    /// from this document (nodes, attributes, positions, models).
    pub content: [u8; 32],
    /// What the reader tolerated and the user should hear about (a raw `<`
    /// in an attribute value), with where.
    pub notes: Vec<(SourcePos, String)>,
}

impl Document {
    /// The tree with ID `id` in this file.
    pub fn tree(&self, id: &str) -> Option<&Tree> {
        self.trees.iter().find(|t| t.id == id)
    }

    /// What this document says about itself, without its trees' nodes.
    pub fn outline(&self) -> Outline {
        Outline {
            file: Arc::clone(&self.file),
            format: self.format.clone(),
            main_tree: self.main_tree.clone(),
            trees: self
                .trees
                .iter()
                .map(|t| (t.id.clone(), t.pos.clone()))
                .collect(),
            models: self.models.clone(),
            includes: self.includes.clone(),
            content: self.content,
            notes: self.notes.clone(),
            node_ids: {
                let mut ids: BTreeMap<String, NodeUse> = BTreeMap::new();
                for n in self.trees.iter().flat_map(|t| t.nodes()) {
                    let leaf = matches!(n.kind, Kind::Leaf { .. });
                    ids.entry(n.kind.id().to_string())
                        .and_modify(|u| u.leaf |= leaf)
                        .or_insert_with(|| NodeUse {
                            pos: n.pos.clone(),
                            leaf,
                        });
                }
                ids
            },
        }
    }
}

/// How a document uses a node ID: where first, and whether as a leaf
/// anywhere.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NodeUse {
    pub pos: SourcePos,
    pub leaf: bool,
}

/// A [`Document`] without its trees' nodes: everything a project needs of a
/// file it does not lower (which trees it defines, and where; its models and
/// includes; the hash of its text).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Outline {
    pub file: Arc<str>,
    pub format: Option<String>,
    pub main_tree: Option<String>,
    /// Each `<BehaviorTree>`'s ID and position, in document order.
    pub trees: Vec<(String, SourcePos)>,
    pub models: BTreeMap<String, NodeModel>,
    pub includes: Vec<Include>,
    pub content: [u8; 32],
    /// [`Document::notes`].
    pub notes: Vec<(SourcePos, String)>,
    /// Every node ID of its trees (for warnings about contracts that no node
    /// uses, without parsing the file again).
    pub node_ids: BTreeMap<String, NodeUse>,
}

/// How a forest parses a document it holds as outline and text.
pub type Parser = fn(&str, &Arc<str>) -> Option<Document>;

/// A document of a forest: parsed, or outlined with its text (parsed the
/// first time one of its trees is asked for).
#[derive(Clone, Debug)]
pub enum Part {
    Parsed(Document),
    /// The outline of `text`'s parse, as a parse of it would give; `parse`
    /// makes the document.
    Outlined {
        outline: Outline,
        text: Arc<str>,
        parse: Parser,
    },
}

impl Part {
    pub fn file(&self) -> &Arc<str> {
        match self {
            Part::Parsed(d) => &d.file,
            Part::Outlined { outline, .. } => &outline.file,
        }
    }

    pub fn includes(&self) -> &[Include] {
        match self {
            Part::Parsed(d) => &d.includes,
            Part::Outlined { outline, .. } => &outline.includes,
        }
    }

    /// Forget `main_tree_to_execute` (BehaviorTree.CPP ignores it in an
    /// included file).
    pub fn drop_main_tree(&mut self) {
        match self {
            Part::Parsed(d) => d.main_tree = None,
            Part::Outlined { outline, .. } => outline.main_tree = None,
        }
    }
}

#[derive(Clone, Debug)]
struct Held {
    outline: Outline,
    document: std::sync::OnceLock<Option<Document>>,
    /// The text and parser of a document not parsed yet.
    deferred: Option<(Arc<str>, Parser)>,
}

impl Held {
    fn document(&self) -> Option<&Document> {
        self.document
            .get_or_init(|| {
                let (text, parse) = self.deferred.as_ref()?;
                let mut doc = parse(text, &self.outline.file)?;
                // As the reader left it (an included file's main tree is
                // dropped, for one).
                doc.main_tree = self.outline.main_tree.clone();
                Some(doc)
            })
            .as_ref()
    }
}

/// Where a document sits in its project: its name relative to the project
/// folder (what `FILE#ID` names it by) and the documents it includes
/// (indices into the forest's documents).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Placement {
    pub name: String,
    pub includes: Vec<usize>,
}

/// The documents of a project, with tree IDs resolved across files.
///
/// A tree is named by its ID when no other file defines that ID, and by
/// `FILE#ID` (FILE as in its [`Placement`]) when several do: one application
/// per file, each with its own `MainTree`, as Nav2 ships its navigators.
/// `FILE#ID` also names a tree whose ID is unique. One file defining an ID
/// twice is an error.
#[derive(Clone, Debug, Default)]
pub struct Forest {
    documents: Vec<Held>,
    placements: Vec<Placement>,
    /// Tree name -> (document index, tree index).
    trees: BTreeMap<String, (usize, usize)>,
    /// Tree ID -> every definition, in document order.
    definitions: BTreeMap<String, Vec<(usize, usize)>>,
}

impl Forest {
    /// Gather documents; a tree ID defined twice in one file is an error
    /// naming both places. Each document is named as its file is shown.
    pub fn new(documents: Vec<Document>) -> Result<Forest, InputErrors> {
        Forest::from_parts(documents.into_iter().map(Part::Parsed).collect())
    }

    /// [`Forest::new`] for documents some of which are only outlined.
    pub fn from_parts(parts: Vec<Part>) -> Result<Forest, InputErrors> {
        let placements = parts
            .iter()
            .map(|p| Placement {
                name: p.file().to_string(),
                includes: Vec::new(),
            })
            .collect();
        Forest::placed(parts, placements)
    }

    /// [`Forest::from_parts`] with each document's [`Placement`].
    pub fn placed(parts: Vec<Part>, placements: Vec<Placement>) -> Result<Forest, InputErrors> {
        debug_assert_eq!(parts.len(), placements.len());
        let documents: Vec<Held> = parts
            .into_iter()
            .map(|p| match p {
                Part::Parsed(doc) => Held {
                    outline: doc.outline(),
                    document: std::sync::OnceLock::from(Some(doc)),
                    deferred: None,
                },
                Part::Outlined {
                    outline,
                    text,
                    parse,
                } => Held {
                    outline,
                    document: std::sync::OnceLock::new(),
                    deferred: Some((text, parse)),
                },
            })
            .collect();
        let mut errors = InputErrors::default();
        let mut definitions: BTreeMap<String, Vec<(usize, usize)>> = BTreeMap::new();
        for (d, doc) in documents.iter().enumerate() {
            for (t, (id, pos)) in doc.outline.trees.iter().enumerate() {
                let defs = definitions.entry(id.clone()).or_default();
                if let Some(&(_, t0)) = defs.iter().find(|&&(d0, _)| d0 == d) {
                    let first = &doc.outline.trees[t0].1;
                    errors.push(InputError::at(
                        pos.clone(),
                        format!("BehaviorTree ID \"{id}\" is already defined at {first}"),
                    ));
                } else {
                    defs.push((d, t));
                }
            }
        }
        let mut forest = Forest {
            documents,
            placements,
            trees: BTreeMap::new(),
            definitions,
        };
        let named: Vec<(String, (usize, usize))> = forest
            .definitions
            .values()
            .flatten()
            .map(|&at| (forest.name_of(at), at))
            .collect();
        forest.trees.extend(named);
        errors.into_result(forest)
    }

    /// The name of the tree at `(document, tree)`.
    fn name_of(&self, (d, t): (usize, usize)) -> String {
        let id = &self.documents[d].outline.trees[t].0;
        if self.definitions[id].len() == 1 {
            id.clone()
        } else {
            format!("{}#{id}", self.placements[d].name)
        }
    }

    /// Where the tree `name` (a tree name, or `FILE#ID`) is defined.
    fn locate(&self, name: &str) -> Option<(usize, usize)> {
        if let Some(&at) = self.trees.get(name) {
            return Some(at);
        }
        let (file, id) = name.rsplit_once('#')?;
        self.definitions
            .get(id)?
            .iter()
            .copied()
            .find(|&(d, _)| self.placements[d].name == file)
    }

    /// The name of the tree that `name` means: a tree name, `FILE#ID`, or
    /// `FILE` alone (the file's `main_tree_to_execute`, or its only tree).
    /// An ID that several files define is an error listing them.
    pub fn resolve(&self, name: &str) -> Result<String, String> {
        if let Some(at) = self.locate(name) {
            return Ok(self.name_of(at));
        }
        if let Some(defs) = self.definitions.get(name) {
            let places: Vec<String> = defs
                .iter()
                .map(|&(d, t)| {
                    let pos = &self.documents[d].outline.trees[t].1;
                    format!("{}#{name} ({pos})", self.placements[d].name)
                })
                .collect();
            return Err(format!(
                "BehaviorTree ID \"{name}\" is defined in {} files; name one as FILE#ID: {}",
                defs.len(),
                places.join(", ")
            ));
        }
        if let Some(d) = self.placements.iter().position(|p| p.name == name) {
            let outline = &self.documents[d].outline;
            let id = match (&outline.main_tree, &outline.trees[..]) {
                (Some(main), _) => main.clone(),
                (None, [(only, _)]) => only.clone(),
                (None, _) => {
                    return Err(format!(
                        "{name} defines {} trees and no main_tree_to_execute: name one as \
                         {name}#ID",
                        outline.trees.len()
                    ));
                }
            };
            return self
                .locate(&format!("{name}#{id}"))
                .map(|at| self.name_of(at))
                .ok_or_else(|| format!("{name}: main_tree_to_execute \"{id}\" is not defined"));
        }
        Err(if self.trees.is_empty() {
            format!("no BehaviorTree with ID \"{name}\" (no tree was read)")
        } else {
            format!(
                "no BehaviorTree with ID \"{name}\" (known trees: {})",
                self.some_names(8)
            )
        })
    }

    /// The first `n` tree names, and how many more there are.
    pub fn some_names(&self, n: usize) -> String {
        let mut shown: Vec<&str> = self.tree_ids().take(n).collect();
        let more = self.trees.len().saturating_sub(n);
        let rest = format!("and {more} more");
        if more > 0 {
            shown.push(&rest);
        }
        shown.join(", ")
    }

    /// The tree that `<SubTree ID="id">` in tree `from` refers to: the one
    /// of `from`'s own file, else of the files it includes (depth first),
    /// else the one tree of the project with that ID. This is
    /// BehaviorTree.CPP's namespace (`XMLParser`'s `tree_roots` in
    /// `src/xml_parsing.cpp`: a file and its includes, loaded by one parser),
    /// widened to the project for a tree registered from another file.
    pub fn subtree_target(&self, from: &str, id: &str) -> Option<String> {
        let defs = self.definitions.get(id)?;
        if let [only] = defs[..] {
            return Some(self.name_of(only));
        }
        let (start, _) = self.locate(from)?;
        let mut seen = vec![false; self.documents.len()];
        let mut stack = vec![start];
        while let Some(d) = stack.pop() {
            if std::mem::replace(&mut seen[d], true) {
                continue;
            }
            if let Some(&at) = defs.iter().find(|&&(d0, _)| d0 == d) {
                return Some(self.name_of(at));
            }
            stack.extend(self.placements[d].includes.iter().rev());
        }
        None
    }

    /// The documents that decide what `name` (a tree name, `FILE#ID` or an
    /// ID) resolves to: every one that defines its ID, with its name (what
    /// a cached lowering that looked `name` up depends on).
    pub fn defining(&self, name: &str) -> Vec<(&str, &Outline)> {
        let id = name.rsplit_once('#').map_or(name, |(_, id)| id);
        self.definitions
            .get(id)
            .into_iter()
            .flatten()
            .map(|&(d, _)| (self.placements[d].name.as_str(), &self.documents[d].outline))
            .collect()
    }

    /// Whether some file defines a tree with ID `id`.
    pub fn defines(&self, id: &str) -> bool {
        self.definitions.contains_key(id)
    }

    /// Every tree ID, sorted (each once, however many files define it).
    pub fn ids(&self) -> impl Iterator<Item = &str> {
        self.definitions.keys().map(String::as_str)
    }

    /// The documents' outlines, in the order given.
    pub fn outlines(&self) -> impl Iterator<Item = &Outline> {
        self.documents.iter().map(|d| &d.outline)
    }

    /// Whether `name` names a tree (without parsing anything).
    pub fn has_tree(&self, name: &str) -> bool {
        self.locate(name).is_some()
    }

    /// The tree named `name`, from whichever file defines it (parsing that
    /// file now if it was only outlined).
    pub fn tree(&self, name: &str) -> Option<&Tree> {
        let (d, t) = self.locate(name)?;
        self.documents[d].document()?.trees.get(t)
    }

    /// The outline of the document that defines tree `name`.
    pub fn outline_of(&self, name: &str) -> Option<&Outline> {
        let (d, _) = self.locate(name)?;
        Some(&self.documents[d].outline)
    }

    /// Every tree name, sorted.
    pub fn tree_ids(&self) -> impl Iterator<Item = &str> {
        self.trees.keys().map(String::as_str)
    }

    /// The model entry for node ID `id` from any document (the first file that
    /// declares it, in document order).
    pub fn model(&self, id: &str) -> Option<&NodeModel> {
        self.documents.iter().find_map(|d| d.outline.models.get(id))
    }

    /// The main trees named by `main_tree_to_execute`, in document order
    /// (as tree names).
    pub fn main_trees(&self) -> Vec<String> {
        self.placements
            .iter()
            .zip(&self.documents)
            .filter_map(|(p, d)| {
                let id = d.outline.main_tree.as_deref()?;
                let at = self.locate(&format!("{}#{id}", p.name))?;
                Some(self.name_of(at))
            })
            .collect()
    }

    /// How many documents have been parsed (for tests of laziness).
    pub fn parsed_count(&self) -> usize {
        self.documents
            .iter()
            .filter(|d| d.document.get().is_some())
            .count()
    }
}

pub mod catalogue;
pub mod selector;

#[cfg(test)]
mod tests {
    use super::*;

    fn pos() -> SourcePos {
        SourcePos::new(&Arc::from("t.xml"), 1, 1)
    }

    fn leaf(id: &str) -> Kind {
        Kind::Leaf {
            id: id.into(),
            role: LeafRole::Unknown,
        }
    }

    #[test]
    fn paths_index_only_repeated_segments() {
        let mut b = TreeBuilder::new("MarsRover", pos());
        let root = b.add(
            None,
            Kind::ReactiveFallback,
            "ReactiveFallback",
            vec![],
            pos(),
        );
        let mut hibernate = 0;
        for (cond, act) in [("IsLowPower", "UnfoldPanels"), ("IsStorm", "Hibernate")] {
            let seq = b.add(
                Some(root),
                Kind::ReactiveSequence,
                "ReactiveSequence",
                vec![],
                pos(),
            );
            b.add(Some(seq), leaf(cond), cond, vec![], pos());
            let a = b.add(Some(seq), leaf(act), act, vec![], pos());
            if act == "Hibernate" {
                hibernate = a;
            }
        }
        let sub = b.add(
            Some(root),
            Kind::SubTree { id: "G/1".into() },
            "SubTree",
            vec![],
            pos(),
        );
        let t = b.finish();
        assert_eq!(t.node(root).path, "MarsRover/ReactiveFallback");
        assert_eq!(
            t.node(hibernate).path,
            "MarsRover/ReactiveFallback/ReactiveSequence[1]/Hibernate"
        );
        assert_eq!(t.node(sub).path, "MarsRover/ReactiveFallback/G%2F1");
        assert_eq!(
            t.find("MarsRover/ReactiveFallback/ReactiveSequence[0]/IsLowPower"),
            Some(2)
        );
        assert_eq!(t.find("MarsRover/ReactiveFallback/ReactiveSequence"), None);
    }

    #[test]
    fn sibling_segments_rule() {
        let segs = sibling_segments(["A", "B", "A", "C", "A", "a[0]"].into_iter());
        assert_eq!(segs, ["A[0]", "B", "A[1]", "C", "A[2]", "a%5B0%5D"]);
    }

    /// A document `file` with trees `(ID, SubTree target or leaf)`.
    fn doc(file: &str, trees: &[(&str, Option<&str>)]) -> Document {
        let f: Arc<str> = Arc::from(file);
        let p = SourcePos::new(&f, 2, 3);
        let trees = trees
            .iter()
            .map(|&(id, sub)| {
                let mut b = TreeBuilder::new(id, p.clone());
                match sub {
                    Some(t) => b.add(
                        None,
                        Kind::SubTree { id: t.into() },
                        "SubTree",
                        vec![],
                        p.clone(),
                    ),
                    None => b.add(None, leaf("A"), "A", vec![], p.clone()),
                };
                b.finish()
            })
            .collect();
        Document {
            file: f,
            format: Some("4".into()),
            main_tree: None,
            trees,
            models: BTreeMap::new(),
            includes: vec![],
            content: [0; 32],
            notes: vec![],
        }
    }

    #[test]
    fn an_id_defined_in_two_files_is_named_by_file() {
        let forest = Forest::new(vec![
            doc("a.xml", &[("Main", None)]),
            doc("b.xml", &[("Main", None), ("Other", None)]),
        ])
        .unwrap();
        assert_eq!(
            forest.tree_ids().collect::<Vec<_>>(),
            ["Other", "a.xml#Main", "b.xml#Main"]
        );
        assert!(forest.tree("a.xml#Main").is_some());
        assert!(forest.tree("Main").is_none());
        // FILE#ID names a unique tree too; FILE alone its only tree.
        assert_eq!(forest.resolve("b.xml#Other").unwrap(), "Other");
        assert_eq!(forest.resolve("a.xml").unwrap(), "a.xml#Main");
        let err = forest.resolve("Main").unwrap_err();
        assert!(
            err.contains("defined in 2 files")
                && err.contains("a.xml#Main (a.xml:2:3)")
                && err.contains("b.xml#Main"),
            "{err}"
        );
        assert!(
            forest
                .resolve("b.xml")
                .unwrap_err()
                .contains("2 trees and no main_tree_to_execute")
        );
        // One file defining an ID twice is an error.
        let err = Forest::new(vec![doc("a.xml", &[("Main", None), ("Main", None)])]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "a.xml:2:3: BehaviorTree ID \"Main\" is already defined at a.xml:2:3"
        );
    }

    #[test]
    fn a_subtree_is_looked_up_in_its_file_then_its_includes_then_the_project() {
        let parts = vec![
            doc("a.xml", &[("Main", Some("Helper")), ("Helper", None)]),
            doc("b.xml", &[("Main", Some("Helper"))]),
            doc("c.xml", &[("Helper", None), ("Shared", None)]),
            doc("d.xml", &[("Main", Some("Shared"))]),
        ];
        let placements = vec![
            Placement {
                name: "a.xml".into(),
                includes: vec![],
            },
            Placement {
                name: "b.xml".into(),
                includes: vec![2],
            },
            Placement {
                name: "c.xml".into(),
                includes: vec![],
            },
            Placement {
                name: "d.xml".into(),
                includes: vec![],
            },
        ];
        let parts = parts.into_iter().map(Part::Parsed).collect();
        let forest = Forest::placed(parts, placements).unwrap();
        assert_eq!(
            forest.subtree_target("a.xml#Main", "Helper").as_deref(),
            Some("a.xml#Helper")
        );
        assert_eq!(
            forest.subtree_target("b.xml#Main", "Helper").as_deref(),
            Some("c.xml#Helper")
        );
        // Neither its file nor an include defines it: no choice among two.
        assert_eq!(forest.subtree_target("d.xml#Main", "Helper"), None);
        // A tree the project defines once.
        assert_eq!(
            forest.subtree_target("d.xml#Main", "Shared").as_deref(),
            Some("Shared")
        );
    }
}
