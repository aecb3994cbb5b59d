//! The generator's dependency model: for each obligation `btltl check` will
//! report, what it is built from.
//!
//! Two views of the same traversal. [`Deps`] is structural (files, contract
//! keys, inlined subtrees, interfaces used). The fingerprint is the content
//! its formulas are made of, written canonically: leaf contracts (not their
//! IDs), node kinds and child order, an interface's contract instead of its
//! body, and — the one place names matter — the names of the fresh
//! propositions of memory nodes (`CHILD_PATH@done` for every child but the
//! last, paths as in `src/tree`). A `pre:` obligation's formula depends on
//! where the weak SubTree sits (child positions), not on its path, which is
//! only its id. Two obligations with equal fingerprints get
//! equal formulas; an edit that leaves a fingerprint unchanged leaves the
//! formulas unchanged. The converse holds for everything this generator
//! produces except algebraic coincidences (e.g. an inverted sequence and a
//! fallback of inverted children build the same formula), which it avoids
//! making but does not rule out.

use super::model::{Contract, Node, Repo, TreeRole};
use std::collections::BTreeSet;
use std::fmt::Write as _;

#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Deps {
    /// Project files (relative paths) whose content the obligation reads.
    pub files: BTreeSet<String>,
    /// Contract keys used: leaves reached, interfaces used, its own.
    pub contract_keys: BTreeSet<String>,
    /// Shared subtrees whose body is part of the obligation (inlined, or the
    /// body of the interface being checked).
    pub bodies: BTreeSet<String>,
    /// Shared subtrees used through their interface contract.
    pub interfaces: BTreeSet<String>,
}

/// One obligation as the model sees it.
#[derive(Clone, Debug)]
pub struct ObligationModel {
    pub id: String,
    pub fingerprint: String,
    pub deps: Deps,
    /// The status the generator intends (`None`: not predicted, e.g. an
    /// interface after a reorder of its body).
    pub expected: Option<&'static str>,
}

/// Path segments of siblings, as `src/tree` makes them: the ID, with `[i]`
/// when several siblings share it.
fn segments(children: &[Node]) -> Vec<String> {
    let ids: Vec<&str> = children.iter().map(Node::segment_id).collect();
    let mut seen = std::collections::BTreeMap::<&str, usize>::new();
    ids.iter()
        .map(|id| {
            if ids.iter().filter(|x| *x == id).count() > 1 {
                let k = seen.entry(id).or_default();
                let s = format!("{id}[{k}]");
                *k += 1;
                s
            } else {
                id.to_string()
            }
        })
        .collect()
}

fn contract_text(c: &Contract) -> String {
    format!("({})({})({})", c.success, c.failure, c.guarantee)
}

struct Walk<'a> {
    repo: &'a Repo,
    fp: String,
    deps: Deps,
    /// SubTree nodes that use a weak interface: their path (the id of the
    /// pre obligation) and their position as child indices from the root
    /// (what the pre formula is built from).
    weak_paths: Vec<(String, String)>,
    position: Vec<usize>,
}

impl Walk<'_> {
    fn node(&mut self, n: &Node, path: &str, own: Option<&str>) {
        match n {
            Node::Leaf { id, .. } => self.contract_use(id),
            Node::Sub { target, .. }
                if own != Some(target) && self.repo.contracts.contains_key(target) =>
            {
                let c = &self.repo.contracts[target];
                if c.interface == Some(true) {
                    self.weak_paths
                        .push((path.to_string(), format!("{:?}", self.position)));
                }
                self.deps.interfaces.insert(target.clone());
                self.contract_use(target);
            }
            Node::Sub { target, .. } => {
                let t = self.repo.tree(target).expect("SubTree target exists");
                self.deps.bodies.insert(target.clone());
                self.deps.files.insert(t.file.clone());
                let root_path = format!("{path}/{}", t.root.segment_id());
                self.node(&t.root, &root_path, own);
            }
            Node::Control { kind, children, .. } => {
                let segs = segments(children);
                let _ = write!(self.fp, "{}", kind.tag());
                if kind.is_memory() {
                    self.fp.push('{');
                    for s in &segs[..segs.len() - 1] {
                        let _ = write!(self.fp, "{path}/{s}@done;");
                    }
                    self.fp.push('}');
                }
                self.fp.push('[');
                for (i, (c, s)) in children.iter().zip(&segs).enumerate() {
                    self.position.push(i);
                    self.node(c, &format!("{path}/{s}"), own);
                    self.position.pop();
                    self.fp.push(',');
                }
                self.fp.push(']');
            }
        }
    }

    fn contract_use(&mut self, key: &str) {
        let c = &self.repo.contracts[key];
        self.fp.push_str(&contract_text(c));
        self.deps.contract_keys.insert(key.to_string());
        self.deps.files.insert(c.file.clone());
    }
}

impl Repo {
    /// Fingerprint and dependencies of tree `id`'s body; `own` is the
    /// interface being checked (its own contract is not used for itself).
    fn walk(&self, id: &str, own: Option<&str>) -> Walk<'_> {
        let t = self.tree(id).expect("tree exists");
        let mut w = Walk {
            repo: self,
            fp: String::new(),
            deps: Deps::default(),
            weak_paths: Vec::new(),
            position: Vec::new(),
        };
        w.deps.files.insert(t.file.clone());
        let path = format!("{id}/{}", t.root.segment_id());
        w.node(&t.root, &path, own);
        w
    }

    /// Every obligation of the project, in no particular order.
    pub fn obligations(&self) -> Vec<ObligationModel> {
        let mut out = Vec::new();
        for c in self.contracts.values() {
            let mut deps = Deps::default();
            deps.files.insert(c.file.clone());
            deps.contract_keys.insert(c.key.clone());
            out.push(ObligationModel {
                id: format!("contract:{}", c.key),
                fingerprint: format!("contract|{}", contract_text(c)),
                deps,
                expected: Some("holds"),
            });
        }
        for t in &self.trees {
            let TreeRole::Interface { weak } = t.role else {
                continue;
            };
            let c = &self.contracts[&t.id];
            let mut w = self.walk(&t.id, Some(&t.id));
            w.deps.contract_keys.insert(t.id.clone());
            w.deps.files.insert(c.file.clone());
            w.deps.bodies.insert(t.id.clone());
            out.push(ObligationModel {
                id: format!("interface:{}", t.id),
                fingerprint: format!("interface|weak={weak}|{}|{}", contract_text(c), w.fp),
                deps: w.deps,
                expected: t.refines.map(|r| if r { "holds" } else { "fails" }),
            });
        }
        for s in &self.specs {
            let mut w = self.walk(&s.tree, None);
            w.deps.files.insert("btltl.toml".into());
            let env = s
                .environment
                .as_ref()
                .map(|e| self.environments[e].clone())
                .unwrap_or_default();
            for (p, position) in &w.weak_paths {
                out.push(ObligationModel {
                    id: format!("pre:{}:{p}", s.name),
                    fingerprint: format!("pre|{position}|env={env}|{}", w.fp),
                    deps: w.deps.clone(),
                    expected: Some("holds"),
                });
            }
            out.push(ObligationModel {
                id: format!("spec:{}", s.name),
                fingerprint: format!("spec|{}|env={env}|{}", s.formula, w.fp),
                deps: w.deps,
                expected: Some(if s.fails { "fails" } else { "holds" }),
            });
        }
        out
    }
}
