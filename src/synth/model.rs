//! The generated repository as values, and how it is written to disk.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// The control nodes the generator uses (see the module doc for why these).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Ctl {
    ReactiveSequence,
    ReactiveFallback,
    Sequence,
    Fallback,
    Inverter,
}

impl Ctl {
    pub fn tag(self) -> &'static str {
        match self {
            Ctl::ReactiveSequence => "ReactiveSequence",
            Ctl::ReactiveFallback => "ReactiveFallback",
            Ctl::Sequence => "Sequence",
            Ctl::Fallback => "Fallback",
            Ctl::Inverter => "Inverter",
        }
    }

    /// Keeps state between ticks: lowered with fresh `child@done` propositions.
    pub fn is_memory(self) -> bool {
        matches!(self, Ctl::Sequence | Ctl::Fallback)
    }
}

/// How a leaf is written in the XML (all three give the same node ID).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum LeafForm {
    /// `<ID name=".."/>`
    Tag,
    /// `<Action ID="ID" name=".."/>`
    Action,
    /// `<Condition ID="ID" name=".."/>`
    Condition,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Node {
    Leaf {
        id: String,
        name: String,
        form: LeafForm,
    },
    Control {
        kind: Ctl,
        name: String,
        children: Vec<Node>,
    },
    Sub {
        target: String,
        name: String,
    },
}

impl Node {
    /// The node's ID, as a path segment is made of.
    pub fn segment_id(&self) -> &str {
        match self {
            Node::Leaf { id, .. } => id,
            Node::Control { kind, .. } => kind.tag(),
            Node::Sub { target, .. } => target,
        }
    }

    pub fn name_mut(&mut self) -> &mut String {
        match self {
            Node::Leaf { name, .. } | Node::Control { name, .. } | Node::Sub { name, .. } => name,
        }
    }

    /// The node at child-index path `at` below this one.
    pub fn at(&self, at: &[usize]) -> &Node {
        match at.split_first() {
            None => self,
            Some((&i, rest)) => match self {
                Node::Control { children, .. } => children[i].at(rest),
                _ => panic!("no child {i} under a leaf"),
            },
        }
    }

    pub fn at_mut(&mut self, at: &[usize]) -> &mut Node {
        match at.split_first() {
            None => self,
            Some((&i, rest)) => match self {
                Node::Control { children, .. } => children[i].at_mut(rest),
                _ => panic!("no child {i} under a leaf"),
            },
        }
    }

    /// Every node's child-index path, preorder.
    pub fn positions(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        let mut stack = vec![(self, Vec::new())];
        while let Some((n, at)) = stack.pop() {
            if let Node::Control { children, .. } = n {
                for (i, c) in children.iter().enumerate().rev() {
                    let mut a = at.clone();
                    a.push(i);
                    stack.push((c, a));
                }
            }
            out.push(at);
        }
        out
    }

    /// Number of nodes written in this tree (SubTree references count one).
    pub fn count(&self) -> usize {
        match self {
            Node::Control { children, .. } => 1 + children.iter().map(Node::count).sum::<usize>(),
            _ => 1,
        }
    }

    /// The same node with every `name` attribute blanked and every leaf in
    /// tag form: equality of what the node means.
    pub fn unnamed(&self) -> Node {
        match self {
            Node::Leaf { id, .. } => Node::Leaf {
                id: id.clone(),
                name: String::new(),
                form: LeafForm::Tag,
            },
            Node::Control { kind, children, .. } => Node::Control {
                kind: *kind,
                name: String::new(),
                children: children.iter().map(Node::unnamed).collect(),
            },
            Node::Sub { target, .. } => Node::Sub {
                target: target.clone(),
                name: String::new(),
            },
        }
    }

    fn xml(&self, indent: usize, out: &mut String) {
        let pad = "  ".repeat(indent);
        match self {
            Node::Leaf { id, name, form } => {
                let _ = match form {
                    LeafForm::Tag => writeln!(out, "{pad}<{id} name=\"{name}\"/>"),
                    LeafForm::Action => writeln!(out, "{pad}<Action ID=\"{id}\" name=\"{name}\"/>"),
                    LeafForm::Condition => {
                        writeln!(out, "{pad}<Condition ID=\"{id}\" name=\"{name}\"/>")
                    }
                };
            }
            Node::Control {
                kind,
                name,
                children,
            } => {
                let _ = writeln!(out, "{pad}<{} name=\"{name}\">", kind.tag());
                for c in children {
                    c.xml(indent + 1, out);
                }
                let _ = writeln!(out, "{pad}</{}>", kind.tag());
            }
            Node::Sub { target, name } => {
                let _ = writeln!(out, "{pad}<SubTree ID=\"{target}\" name=\"{name}\"/>");
            }
        }
    }
}

/// What a tree is for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum TreeRole {
    /// A tree with a spec of its own.
    Top,
    /// A shared subtree with an interface contract (`[contracts.ID]`).
    Interface { weak: bool },
    /// A shared subtree without one: inlined wherever it is used.
    Plain,
}

#[derive(Clone, Debug)]
pub struct TreeDef {
    pub id: String,
    /// Relative to the project root; never changes (a rename edits the file).
    pub file: String,
    pub role: TreeRole,
    pub root: Node,
    /// For interface trees: whether the body is known to refine its contract
    /// (`None` after an edit whose effect on refinement is not predicted).
    pub refines: Option<bool>,
}

impl TreeDef {
    pub fn xml(&self) -> String {
        let mut out = String::from("<?xml version=\"1.0\"?>\n<root BTCPP_format=\"4\">\n");
        let _ = writeln!(out, "  <BehaviorTree ID=\"{}\">", self.id);
        self.root.xml(2, &mut out);
        out.push_str("  </BehaviorTree>\n</root>\n");
        out
    }
}

/// A `[contracts.KEY]` entry.
#[derive(Clone, Debug)]
pub struct Contract {
    pub key: String,
    /// The contract file it is written in.
    pub file: String,
    pub success: String,
    pub failure: String,
    pub guarantee: String,
    /// For a leaf: the proposition its guarantee variants are about, whether it
    /// is an action, and which variant ([`leaf_guarantee`]) it has now.
    pub leaf: Option<LeafShape>,
    /// For an interface contract: weak (`true`) or strong refinement.
    pub interface: Option<bool>,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LeafShape {
    /// Action: its success proposition; condition: its condition.
    pub prop: String,
    /// Action: its failure proposition.
    pub aux: Option<String>,
    pub variant: usize,
}

/// The guarantee of a leaf in variant `v`. Every variant implies `ok` (the
/// invariant the holding specs rely on); variants from 4 on mention a
/// proposition of their own, so each is new content.
pub fn leaf_guarantee(shape: &LeafShape) -> String {
    let p = &shape.prop;
    match (&shape.aux, shape.variant) {
        (Some(_), 0) => format!("ok & F {p}"),
        (Some(q), 1) => format!("ok & F({p} | {q})"),
        (Some(q), 2) => format!("ok & ({q} -> F {p})"),
        (Some(_), 3) => format!("ok & X(ok U {p})"),
        (None, 0) => "ok".into(),
        (None, 1) => format!("ok & ({p} -> X ok)"),
        (None, 2) => format!("ok & F !{p}"),
        (None, 3) => "ok & X ok".to_string(),
        (_, v) => format!("ok & F({p} | x{v})"),
    }
}

#[derive(Clone, Debug)]
pub struct Spec {
    pub name: String,
    /// The BehaviorTree ID it is about (follows renames).
    pub tree: String,
    pub environment: Option<String>,
    pub formula: String,
    /// Generated to fail.
    pub fails: bool,
}

/// A synthetic project.
#[derive(Clone, Debug)]
pub struct Repo {
    pub trees: Vec<TreeDef>,
    pub contracts: BTreeMap<String, Contract>,
    pub environments: BTreeMap<String, String>,
    pub specs: Vec<Spec>,
    /// Counter for fresh node names and tree IDs.
    pub serial: usize,
}

fn toml_str(s: &str) -> String {
    serde_json::to_string(s).expect("a string serialises")
}

impl Repo {
    pub fn tree(&self, id: &str) -> Option<&TreeDef> {
        self.trees.iter().find(|t| t.id == id)
    }

    /// Every file of the project, path relative to the root → content.
    pub fn files(&self) -> BTreeMap<String, String> {
        let mut files = BTreeMap::new();
        let mut m = String::from(
            "# Generated by btltl::synth (deterministic from a seed).\n\
             [project]\n\
             trees = [\"trees/*.xml\", \"trees/shared/*.xml\"]\n\
             contracts = [\"contracts/*.toml\"]\n",
        );
        for (name, g) in &self.environments {
            let _ = write!(m, "\n[environments.{name}]\nguarantee = {}\n", toml_str(g));
        }
        for s in &self.specs {
            let _ = write!(
                m,
                "\n[[specs]]\nname = {}\ntree = {}\n",
                toml_str(&s.name),
                toml_str(&s.tree)
            );
            if let Some(e) = &s.environment {
                let _ = writeln!(m, "environment = {}", toml_str(e));
            }
            let _ = writeln!(m, "formula = {}", toml_str(&s.formula));
        }
        files.insert("btltl.toml".to_string(), m);
        let mut by_file: BTreeMap<&str, String> = BTreeMap::new();
        for c in self.contracts.values() {
            let out = by_file.entry(&c.file).or_default();
            let _ = write!(
                out,
                "[contracts.{}]\nsuccess = {}\nfailure = {}\nguarantee = {}\n",
                c.key,
                toml_str(&c.success),
                toml_str(&c.failure),
                toml_str(&c.guarantee)
            );
            if let Some(weak) = c.interface {
                let _ = writeln!(
                    out,
                    "refinement = \"{}\"",
                    if weak { "weak" } else { "strong" }
                );
            }
            out.push('\n');
        }
        for (f, text) in by_file {
            files.insert(f.to_string(), text);
        }
        for t in &self.trees {
            files.insert(t.file.clone(), t.xml());
        }
        files
    }

    /// Write the project under `dir`, creating folders; files whose content
    /// is already right are left alone (their modification time too), and
    /// files the repo no longer has are removed. Returns the files written.
    pub fn write_to(&self, dir: &Path) -> std::io::Result<Vec<String>> {
        let files = self.files();
        let mut written = Vec::new();
        for sub in ["trees/shared", "contracts"] {
            std::fs::create_dir_all(dir.join(sub))?;
        }
        for (rel, text) in &files {
            let path = dir.join(rel);
            if std::fs::read_to_string(&path).ok().as_deref() == Some(text.as_str()) {
                continue;
            }
            std::fs::write(&path, text)?;
            written.push(rel.clone());
        }
        for sub in ["trees", "trees/shared", "contracts"] {
            for entry in std::fs::read_dir(dir.join(sub))? {
                let entry = entry?;
                if !entry.file_type()?.is_file() {
                    continue;
                }
                let rel = format!("{sub}/{}", entry.file_name().to_string_lossy());
                if !files.contains_key(&rel) {
                    std::fs::remove_file(entry.path())?;
                }
            }
        }
        Ok(written)
    }

    /// Nodes written in all tree files.
    pub fn node_count(&self) -> usize {
        self.trees.iter().map(|t| t.root.count()).sum()
    }

    /// Nodes of tree `id` with every SubTree expanded.
    pub fn expanded_count(&self, id: &str) -> usize {
        fn go(repo: &Repo, n: &Node) -> usize {
            match n {
                Node::Control { children, .. } => {
                    1 + children.iter().map(|c| go(repo, c)).sum::<usize>()
                }
                Node::Sub { target, .. } => {
                    1 + repo.tree(target).map(|t| go(repo, &t.root)).unwrap_or(0)
                }
                Node::Leaf { .. } => 1,
            }
        }
        self.tree(id).map(|t| go(self, &t.root)).unwrap_or(0)
    }
}
