//! Building a [`Repo`] from [`Params`].

use super::Rng;
use super::model::{
    Contract, Ctl, LeafForm, LeafShape, Node, Repo, Spec, TreeDef, TreeRole, leaf_guarantee,
};
use std::collections::BTreeMap;

/// What to generate. Node counts are targets: a tree reaches its size only if
/// `depth` allows.
#[derive(Clone, Debug)]
pub struct Params {
    pub seed: u64,
    /// Trees with a spec each (`trees/tree_NNNN.xml`).
    pub trees: usize,
    /// Nodes per tree and per shared subtree body (target).
    pub nodes_per_tree: usize,
    /// Shared subtrees (`trees/shared/sub_NNN.xml`): most with a strong
    /// interface contract, every eighth with a weak one, every third inlined.
    pub shared: usize,
    /// Maximum depth of a generated tree below its root.
    pub depth: usize,
    /// Leaf groups: each has two actions with the same success and failure
    /// (twins, different guarantees) and one condition.
    pub groups: usize,
    /// How many specs are generated to fail.
    pub failing: usize,
    /// Also one tree `Big` of about this many nodes (SubTrees expanded),
    /// split into shared subtrees that carry strong interface contracts.
    pub big_tree: Option<usize>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            seed: 1,
            trees: 500,
            nodes_per_tree: 8,
            shared: 40,
            depth: 4,
            groups: 24,
            failing: 3,
            big_tree: None,
        }
    }
}

struct Gen {
    rng: Rng,
    serial: usize,
    groups: usize,
    /// Leaves are drawn from groups `first_group..first_group + groups`.
    first_group: usize,
}

const REACTIVE: [Ctl; 2] = [Ctl::ReactiveSequence, Ctl::ReactiveFallback];
const ALL: [Ctl; 4] = [
    Ctl::ReactiveSequence,
    Ctl::ReactiveFallback,
    Ctl::Sequence,
    Ctl::Fallback,
];

impl Gen {
    fn name(&mut self) -> String {
        self.serial += 1;
        format!("n{}", self.serial)
    }

    fn leaf(&mut self, id: String, form: LeafForm) -> Node {
        Node::Leaf {
            name: self.name(),
            id,
            form,
        }
    }

    /// A leaf of a random group, or a reference to one of `refs`.
    fn slot(&mut self, refs: &[String], p_ref: f64) -> Node {
        if !refs.is_empty() && self.rng.chance(p_ref) {
            let target = self.rng.pick(refs).clone();
            return Node::Sub {
                target,
                name: self.name(),
            };
        }
        let g = self.first_group + self.rng.below(self.groups);
        if self.rng.chance(0.3) {
            let form = if self.rng.chance(0.5) {
                LeafForm::Condition
            } else {
                LeafForm::Tag
            };
            self.leaf(format!("Is{g}"), form)
        } else {
            let twin = if self.rng.chance(0.5) { 'A' } else { 'B' };
            let form = if self.rng.chance(0.5) {
                LeafForm::Action
            } else {
                LeafForm::Tag
            };
            self.leaf(format!("Act{g}{twin}"), form)
        }
    }

    /// A random tree of about `size` nodes.
    fn tree(
        &mut self,
        size: usize,
        depth: usize,
        kinds: &[Ctl],
        refs: &[String],
        p_ref: f64,
    ) -> Node {
        self.node(size, depth, kinds, refs, p_ref, true)
    }

    fn node(
        &mut self,
        size: usize,
        depth: usize,
        kinds: &[Ctl],
        refs: &[String],
        p_ref: f64,
        inverter_ok: bool,
    ) -> Node {
        if size <= 1 || depth == 0 {
            return self.slot(refs, p_ref);
        }
        if size == 2 || (inverter_ok && self.rng.chance(0.12)) {
            let child = self.node(size - 1, depth - 1, kinds, refs, p_ref, false);
            if inverter_ok {
                return Node::Control {
                    kind: Ctl::Inverter,
                    name: self.name(),
                    children: vec![child],
                };
            }
            return child;
        }
        let kind = *self.rng.pick(kinds);
        let k = (2 + self.rng.below(3)).min(size - 1);
        let children = self
            .split(size - 1, k)
            .into_iter()
            .map(|s| self.node(s, depth - 1, kinds, refs, p_ref, true))
            .collect();
        Node::Control {
            kind,
            name: self.name(),
            children,
        }
    }

    /// `total` split into `k` random positive parts.
    fn split(&mut self, total: usize, k: usize) -> Vec<usize> {
        let mut parts = vec![1; k];
        for _ in 0..total - k {
            let i = self.rng.below(k);
            parts[i] += 1;
        }
        parts
    }
}

/// The three leaf contracts of group `k`.
fn add_group(contracts: &mut BTreeMap<String, Contract>, k: usize) {
    let file = format!("contracts/group_{k:02}.toml");
    let (p, q, c) = (format!("p{k}"), format!("q{k}"), format!("c{k}"));
    contracts.insert(
        format!("Act{k}A"),
        action(&format!("Act{k}A"), &file, &p, &q, 0),
    );
    contracts.insert(
        format!("Act{k}B"),
        action(&format!("Act{k}B"), &file, &p, &q, 1),
    );
    contracts.insert(format!("Is{k}"), condition(&format!("Is{k}"), &file, &c));
}

fn condition(key: &str, file: &str, prop: &str) -> Contract {
    let shape = LeafShape {
        prop: prop.to_string(),
        aux: None,
        variant: 0,
    };
    Contract {
        key: key.to_string(),
        file: file.to_string(),
        success: format!("{prop} & ok"),
        failure: format!("!{prop} & ok"),
        guarantee: leaf_guarantee(&shape),
        leaf: Some(shape),
        interface: None,
    }
}

fn action(key: &str, file: &str, p: &str, q: &str, variant: usize) -> Contract {
    let shape = LeafShape {
        prop: p.to_string(),
        aux: Some(q.to_string()),
        variant,
    };
    Contract {
        key: key.to_string(),
        file: file.to_string(),
        success: format!("{p} & ok"),
        failure: format!("!{p} & {q} & ok"),
        guarantee: leaf_guarantee(&shape),
        leaf: Some(shape),
        interface: None,
    }
}

/// Success and failure of a composition, as formula text (the algebra of
/// SEMANTICS.md, for the reactive nodes and the inverter only).
pub(super) fn success_failure(
    contracts: &BTreeMap<String, Contract>,
    n: &Node,
) -> (String, String) {
    match n {
        Node::Leaf { id, .. } | Node::Sub { target: id, .. } => {
            let c = &contracts[id];
            (format!("({})", c.success), format!("({})", c.failure))
        }
        Node::Control { kind, children, .. } => {
            let mut it = children.iter().map(|c| success_failure(contracts, c));
            let (mut s, mut f) = it.next().expect("a child");
            match kind {
                Ctl::Inverter => (f, s),
                Ctl::ReactiveSequence => {
                    for (bs, bf) in it {
                        f = format!("({f} | ({s} & {bf}))");
                        s = format!("({s} & {bs})");
                    }
                    (s, f)
                }
                Ctl::ReactiveFallback => {
                    for (bs, bf) in it {
                        s = format!("({s} | ({f} & {bs}))");
                        f = format!("({f} & {bf})");
                    }
                    (s, f)
                }
                Ctl::Sequence | Ctl::Fallback => {
                    unreachable!("interface bodies are reactive")
                }
            }
        }
    }
}

/// The interface contract of `body`: its exact success and failure; the
/// guarantee `ok` (strong: every RUNNING of the body runs a leaf whose
/// guarantee implies `ok`) or `ok & X ok` (weak only: the next instant's `ok`
/// follows from the runs, not from the guarantee).
fn interface_contract(
    contracts: &BTreeMap<String, Contract>,
    key: &str,
    body: &Node,
    weak: bool,
) -> Contract {
    let (success, failure) = success_failure(contracts, body);
    Contract {
        key: key.to_string(),
        file: "contracts/interfaces.toml".into(),
        success,
        failure,
        guarantee: if weak {
            "ok & X ok".into()
        } else {
            "ok".into()
        },
        leaf: None,
        interface: Some(weak),
    }
}

/// A repository, deterministically from `params.seed`.
pub fn generate(params: &Params) -> Repo {
    let mut g = Gen {
        rng: Rng::new(params.seed),
        serial: 0,
        groups: params.groups.max(2),
        first_group: 0,
    };
    let mut contracts = BTreeMap::new();
    for k in 0..g.groups {
        let file = format!("contracts/group_{k:02}.toml");
        let (p, q, c) = (format!("p{k}"), format!("q{k}"), format!("c{k}"));
        contracts.insert(
            format!("Act{k}A"),
            action(&format!("Act{k}A"), &file, &p, &q, 0),
        );
        contracts.insert(
            format!("Act{k}B"),
            action(&format!("Act{k}B"), &file, &p, &q, 1),
        );
        contracts.insert(format!("Is{k}"), condition(&format!("Is{k}"), &file, &c));
    }
    contracts.insert("Go".into(), condition("Go", "contracts/entry.toml", "go"));
    let mut trees = Vec::new();
    let mut environments = BTreeMap::new();
    let mut specs = Vec::new();

    // Shared subtrees, each starting with a condition of its own so that no
    // two have the same success and failure.
    let size = params.nodes_per_tree.max(2);
    let mut interface_refs: Vec<String> = Vec::new();
    let mut any_refs: Vec<String> = Vec::new();
    let mut weak_ids: Vec<String> = Vec::new();
    for j in 0..params.shared {
        let id = format!("Sub{j}");
        let entry = format!("Entry{j}");
        contracts.insert(
            entry.clone(),
            condition(&entry, "contracts/entry.toml", &format!("e{j}")),
        );
        let role = if j % 8 == 7 {
            TreeRole::Interface { weak: true }
        } else if j % 3 == 2 {
            TreeRole::Plain
        } else {
            TreeRole::Interface { weak: false }
        };
        let (kinds, refs): (&[Ctl], Vec<String>) = match role {
            TreeRole::Plain => (&ALL, any_refs.clone()),
            _ => (&REACTIVE, interface_refs.clone()),
        };
        let first = g.leaf(entry, LeafForm::Condition);
        let rest = g.tree(size - 1, params.depth.max(1), kinds, &refs, 0.15);
        let root = Node::Control {
            kind: *g.rng.pick(&REACTIVE),
            name: g.name(),
            children: vec![first, rest],
        };
        if let TreeRole::Interface { weak } = role {
            let c = interface_contract(&contracts, &id, &root, weak);
            contracts.insert(id.clone(), c);
        }
        trees.push(TreeDef {
            id: id.clone(),
            file: format!("trees/shared/sub_{j:03}.xml"),
            role,
            root,
            refines: matches!(role, TreeRole::Interface { .. }).then_some(true),
        });
        match role {
            TreeRole::Interface { weak: true } => weak_ids.push(id),
            TreeRole::Interface { weak: false } => {
                interface_refs.push(id.clone());
                any_refs.push(id);
            }
            TreeRole::Plain | TreeRole::Top => any_refs.push(id),
        }
    }
    if !weak_ids.is_empty() {
        environments.insert("settled".to_string(), "F G go".to_string());
    }

    // Which specs fail: `failing` distinct trees.
    let mut failing = std::collections::BTreeSet::new();
    while failing.len() < params.failing.min(params.trees) {
        failing.insert(g.rng.below(params.trees));
    }
    for i in 0..params.trees {
        let id = format!("T{i}");
        let ready = format!("Ready{i}");
        let r = format!("r{i}");
        contracts.insert(ready.clone(), condition(&ready, "contracts/ready.toml", &r));
        let first = g.leaf(ready, LeafForm::Condition);
        let body = g.tree(
            size.saturating_sub(1).max(1),
            params.depth.max(1),
            &ALL,
            &any_refs,
            0.2,
        );
        // Trees that use a weak interface have it right after `Go`, so that
        // pre(W) = go & ok and the environment `F G go` makes F G pre hold.
        let uses_weak = !weak_ids.is_empty() && i % 10 == 5;
        let root = if uses_weak {
            let w = weak_ids[(i / 10) % weak_ids.len()].clone();
            Node::Control {
                kind: Ctl::ReactiveSequence,
                name: g.name(),
                children: vec![
                    g.leaf("Go".into(), LeafForm::Condition),
                    Node::Sub {
                        target: w,
                        name: g.name(),
                    },
                    first,
                    body,
                ],
            }
        } else {
            Node::Control {
                kind: *g.rng.pick(&ALL),
                name: g.name(),
                children: vec![first, body],
            }
        };
        let fails = failing.contains(&i);
        let formula = if fails {
            if i % 2 == 0 {
                "F !ok".to_string()
            } else {
                format!("G({r} -> X !ok)")
            }
        } else {
            match g.rng.below(4) {
                0 => "G ok".to_string(),
                1 => format!("G({r} -> ok)"),
                2 => "G F ok".to_string(),
                _ => "G(ok | X ok)".to_string(),
            }
        };
        specs.push(Spec {
            name: format!("tree{i}"),
            tree: id.clone(),
            environment: uses_weak.then(|| "settled".to_string()),
            formula,
            fails,
        });
        trees.push(TreeDef {
            id,
            file: format!("trees/tree_{i:04}.xml"),
            role: TreeRole::Top,
            root,
            refines: None,
        });
    }

    if let Some(big) = params.big_tree {
        big_tree(
            &mut g,
            &mut contracts,
            &mut trees,
            &mut specs,
            big,
            params.depth,
        );
    }

    Repo {
        trees,
        contracts,
        environments,
        specs,
        serial: g.serial,
    }
}

/// One tree `Big` of about `total` nodes with SubTrees expanded, almost all
/// of them in shared subtrees (`BigSub{j}`, strong interface, about 24 nodes
/// each): the tree itself is a reactive sequence of chunks, each a reactive
/// node over three SubTrees and a condition. Its spec sees only the chunks
/// and the interface contracts; each body is checked once, by its
/// `interface:` obligation.
fn big_tree(
    g: &mut Gen,
    contracts: &mut BTreeMap<String, Contract>,
    trees: &mut Vec<TreeDef>,
    specs: &mut Vec<Spec>,
    total: usize,
    depth: usize,
) {
    const BODY: usize = 24;
    const PER_CHUNK: usize = 3;
    let mut chunks = vec![g.leaf("ReadyBig".into(), LeafForm::Condition)];
    contracts.insert(
        "ReadyBig".into(),
        condition("ReadyBig", "contracts/ready.toml", "rbig"),
    );
    let mut pending = Vec::new();
    let mut count = 2;
    let mut j = 0;
    let (shared_groups, shared_first) = (g.groups, g.first_group);
    let first_private = contracts.keys().filter(|k| k.starts_with("Is")).count();
    while count < total {
        // Each subtree's leaves come from groups of its own: parts of a big
        // tree sense and act on different things. (With the same few groups
        // shared by all 80 interface contracts, the spec's success and
        // failure conditions become BDDs the engines cannot build in time:
        // seeds 2-5 timed out at 10 s, seed 1 took 0.4 s.)
        g.groups = 3;
        g.first_group = first_private + 3 * j;
        for k in g.first_group..g.first_group + g.groups {
            add_group(contracts, k);
        }
        let id = format!("BigSub{j}");
        let entry = format!("BigEntry{j}");
        contracts.insert(
            entry.clone(),
            condition(&entry, "contracts/entry.toml", &format!("be{j}")),
        );
        let first = g.leaf(entry, LeafForm::Condition);
        let rest = g.tree(BODY - 2, depth.max(4), &REACTIVE, &[], 0.0);
        let root = Node::Control {
            kind: *g.rng.pick(&REACTIVE),
            name: g.name(),
            children: vec![first, rest],
        };
        contracts.insert(id.clone(), interface_contract(contracts, &id, &root, false));
        trees.push(TreeDef {
            id: id.clone(),
            file: format!("trees/shared/big_{j:03}.xml"),
            role: TreeRole::Interface { weak: false },
            root,
            refines: Some(true),
        });
        count += 1 + trees.last().map_or(0, |t| t.root.count());
        pending.push(Node::Sub {
            target: id,
            name: g.name(),
        });
        j += 1;
        if pending.len() == PER_CHUNK || count >= total {
            count += 2;
            let k = g.first_group + g.rng.below(g.groups);
            pending.push(g.leaf(format!("Is{k}"), LeafForm::Condition));
            // Reactive: with memory nodes here (their `@done` propositions)
            // the spec took about 5x longer in the symbolic engine (seed
            // 10: 2.4 s against 0.5 s).
            chunks.push(Node::Control {
                kind: *g.rng.pick(&REACTIVE),
                name: g.name(),
                children: std::mem::take(&mut pending),
            });
        }
    }
    (g.groups, g.first_group) = (shared_groups, shared_first);
    let root = Node::Control {
        kind: Ctl::ReactiveSequence,
        name: g.name(),
        children: chunks,
    };
    trees.push(TreeDef {
        id: "Big".into(),
        file: "trees/big.xml".into(),
        role: TreeRole::Top,
        root,
        refines: None,
    });
    specs.push(Spec {
        name: "big".into(),
        tree: "Big".into(),
        environment: None,
        formula: "G ok".into(),
        fails: false,
    });
}
