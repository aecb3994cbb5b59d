//! A BehaviorTree.CPP-faithful physical simulator (memory, counters, halting
//! of children, timers driven by a random oracle) for the stateful nodes,
//! and the soundness test of their lowering: on random trees and words,
//! every simulated physical run is a logical run of the lowered behavior.
//! The simulator also produces the witness the soundness argument
//! promises: the value of every fresh proposition at every instant (its
//! hidden state), so the check is exact.

use super::Status;
use crate::behavior::Behavior;
use crate::lower::{Options, lower};
use crate::ltl::lasso::{evaluate, evaluate_all};
use crate::ltl::{F, Lasso, Store, parse};
use crate::read::xml::parse_document;
use crate::testing::{self, Rng};
use crate::tree::{Forest, NodeId, Tree};
use std::collections::BTreeMap;
use std::sync::Arc;

#[derive(Clone, Default)]
struct State {
    idx: usize,
    count: usize,
    started: bool,
    wait: usize,
}

struct Sim<'a> {
    tree: &'a Tree,
    /// Per leaf ID: success, failure, guarantee per word position.
    leaves: &'a BTreeMap<String, [Vec<bool>; 3]>,
    state: Vec<State>,
    pos: usize,
    rng: Rng,
    /// Fresh proposition -> true at the current instant.
    witness: Vec<String>,
    running_ok: bool,
}

impl Sim<'_> {
    fn halt(&mut self, id: NodeId) {
        self.state[id] = State::default();
        for &c in &self.tree.node(id).children {
            self.halt(c);
        }
    }

    fn halt_from(&mut self, id: NodeId, from: usize) {
        let kids = self.tree.node(id).children.clone();
        for &c in &kids[from.min(kids.len())..] {
            self.halt(c);
        }
    }

    fn path(&self, id: NodeId) -> String {
        self.tree.node(id).path.clone()
    }

    fn mark(&mut self, name: String, value: bool) {
        if value {
            self.witness.push(name);
        }
    }

    fn tick(&mut self, id: NodeId) -> Status {
        let node = self.tree.node(id);
        let kids = node.children.clone();
        let n = kids.len();
        let tag = node.kind.id().to_string();
        let path = self.path(id);
        match tag.as_str() {
            "Inverter" => match self.tick(kids[0]) {
                Status::Success => Status::Failure,
                Status::Failure => Status::Success,
                Status::Running => Status::Running,
            },
            "ReactiveSequence" | "ReactiveFallback" => {
                let (go, _) = if tag == "ReactiveSequence" {
                    (Status::Success, Status::Failure)
                } else {
                    (Status::Failure, Status::Success)
                };
                for (j, &c) in kids.iter().enumerate() {
                    let st = self.tick(c);
                    if st == Status::Running {
                        self.halt_from(id, j + 1);
                        return st;
                    }
                    if st != go {
                        self.halt_from(id, 0);
                        return st;
                    }
                }
                self.halt_from(id, 0);
                go
            }
            "Sequence" | "SequenceWithMemory" | "Fallback" => {
                let go = if tag == "Fallback" {
                    Status::Failure
                } else {
                    Status::Success
                };
                let k = self.state[id].idx;
                for (j, &c) in kids.iter().enumerate().take(n - 1) {
                    let p = self.path(c);
                    self.mark(format!("{p}@done"), j < k);
                }
                let mut j = k;
                while j < n {
                    let st = self.tick(kids[j]);
                    if st == Status::Running {
                        self.state[id].idx = j;
                        return st;
                    }
                    if st != go {
                        self.halt_from(id, 0);
                        self.state[id].idx = if tag == "SequenceWithMemory" { j } else { 0 };
                        return st;
                    }
                    j += 1;
                }
                self.halt_from(id, 0);
                self.state[id].idx = 0;
                go
            }
            "PipelineSequence" => {
                let last = self.state[id].idx;
                for (j, &c) in kids.iter().enumerate().take(n - 1) {
                    let p = self.path(c);
                    self.mark(format!("{p}@pipe"), j < last);
                }
                for (j, &c) in kids.iter().enumerate() {
                    match self.tick(c) {
                        Status::Failure => {
                            self.halt_from(id, 0);
                            self.state[id].idx = 0;
                            return Status::Failure;
                        }
                        Status::Running if j >= last => {
                            self.state[id].idx = j;
                            return Status::Running;
                        }
                        _ => {}
                    }
                }
                self.halt_from(id, 0);
                self.state[id].idx = 0;
                Status::Success
            }
            "RoundRobin" => {
                let mut last = None;
                let mut result = Status::Failure;
                while self.state[id].count < n {
                    let j = self.state[id].idx;
                    let st = self.tick(kids[j]);
                    if st != Status::Running {
                        self.state[id].idx = (j + 1) % n;
                    }
                    match st {
                        Status::Success => {
                            self.state[id].count = 0;
                            self.halt_from(id, 0);
                            (last, result) = (Some(j), st);
                            break;
                        }
                        Status::Running => {
                            (last, result) = (Some(j), st);
                            break;
                        }
                        Status::Failure => self.state[id].count += 1,
                    }
                }
                if result == Status::Failure {
                    self.halt(id);
                }
                for (j, &c) in kids.iter().enumerate() {
                    let p = self.path(c);
                    self.mark(format!("{p}@done"), last != Some(j));
                }
                result
            }
            "RecoveryNode" => {
                let retries = 2;
                let mut last_first = true;
                let mut result = Status::Failure;
                while self.state[id].idx < 2 && self.state[id].count <= retries {
                    if self.state[id].idx == 0 {
                        last_first = true;
                        match self.tick(kids[0]) {
                            Status::Success => {
                                self.halt(id);
                                result = Status::Success;
                                break;
                            }
                            Status::Running => {
                                result = Status::Running;
                                break;
                            }
                            Status::Failure => {
                                if self.state[id].count < retries {
                                    self.halt(kids[0]);
                                    self.state[id].idx = 1;
                                } else {
                                    self.halt(id);
                                    result = Status::Failure;
                                    break;
                                }
                            }
                        }
                    } else {
                        last_first = false;
                        match self.tick(kids[1]) {
                            Status::Running => {
                                result = Status::Running;
                                break;
                            }
                            Status::Success => {
                                self.halt(kids[1]);
                                self.state[id].count += 1;
                                self.state[id].idx = 0;
                            }
                            Status::Failure => {
                                self.halt(id);
                                result = Status::Failure;
                                break;
                            }
                        }
                    }
                }
                self.mark(format!("{path}@last"), last_first);
                result
            }
            "RetryUntilSuccessful" => {
                let attempts = 3;
                loop {
                    match self.tick(kids[0]) {
                        Status::Success => {
                            self.state[id].count = 0;
                            self.halt(kids[0]);
                            return Status::Success;
                        }
                        Status::Running => return Status::Running,
                        Status::Failure => {
                            self.state[id].count += 1;
                            self.halt(kids[0]);
                            if self.state[id].count >= attempts {
                                self.state[id].count = 0;
                                return Status::Failure;
                            }
                            // An asynchronous child: BT.CPP returns RUNNING
                            // to stay interruptible.
                            if self.rng.chance(1, 2) {
                                self.mark(format!("{path}@wait"), true);
                                return Status::Running;
                            }
                        }
                    }
                }
            }
            "Timeout" => {
                if self.state[id].started && self.rng.chance(1, 3) {
                    self.halt(id);
                    self.mark(format!("{path}@timeout"), true);
                    return Status::Failure;
                }
                self.state[id].started = true;
                let st = self.tick(kids[0]);
                if st != Status::Running {
                    self.state[id].started = false;
                }
                st
            }
            "Delay" => {
                if !self.state[id].started {
                    self.state[id].started = true;
                    self.state[id].wait = self.rng.below(3);
                }
                if self.state[id].wait > 0 {
                    self.state[id].wait -= 1;
                    self.mark(format!("{path}@wait"), true);
                    return Status::Running;
                }
                let st = self.tick(kids[0]);
                if st != Status::Running {
                    self.state[id].started = false;
                }
                st
            }
            leaf => {
                let [s, f, g] = &self.leaves[leaf];
                if s[self.pos] {
                    Status::Success
                } else if f[self.pos] {
                    Status::Failure
                } else {
                    self.running_ok &= g[self.pos];
                    Status::Running
                }
            }
        }
    }
}

const CONTROLS: &[&str] = &[
    "Sequence",
    "SequenceWithMemory",
    "Fallback",
    "PipelineSequence",
    "RoundRobin",
    "ReactiveSequence",
    "ReactiveFallback",
];
const DECORATORS: &[&str] = &["RetryUntilSuccessful", "Timeout", "Delay", "Inverter"];

fn random_xml(rng: &mut Rng, depth: usize, out: &mut String) {
    if depth == 0 || rng.chance(1, 3) {
        out.push_str(["<A/>", "<B/>", "<C/>"][rng.below(3)]);
        return;
    }
    if rng.chance(1, 3) {
        let d = DECORATORS[rng.below(DECORATORS.len())];
        out.push_str(&format!("<{d}>"));
        random_xml(rng, depth - 1, out);
        out.push_str(&format!("</{d}>"));
    } else if rng.chance(1, 6) {
        out.push_str("<RecoveryNode>");
        random_xml(rng, depth - 1, out);
        random_xml(rng, depth - 1, out);
        out.push_str("</RecoveryNode>");
    } else {
        let c = CONTROLS[rng.below(CONTROLS.len())];
        out.push_str(&format!("<{c}>"));
        for _ in 0..2 + rng.below(2) {
            random_xml(rng, depth - 1, out);
        }
        out.push_str(&format!("</{c}>"));
    }
}

/// Run `trials` random trees; `rename` maps a node tag to the tag lowered in
/// its place (to test a deliberately wrong lowering). Returns how many
/// physical runs were checked and how many were not logical runs.
fn check(trials: usize, seed: u64, rename: &[(&str, &str)]) -> (usize, usize) {
    let mut rng = Rng::new(seed);
    let (mut checked, mut bad) = (0, 0);
    for _ in 0..trials {
        let mut body = String::new();
        random_xml(&mut rng, 3, &mut body);
        let xml = |b: &str| {
            format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">{b}</BehaviorTree></root>")
        };
        let physical = parse_document(&xml(&body), &Arc::from("p.xml")).unwrap();
        // Keep the renaming injective on path segments.
        if rename
            .iter()
            .any(|(_, to)| body.contains(&format!("<{to}>")))
        {
            continue;
        }
        let mut lowered_body = body.clone();
        for (from, to) in rename {
            lowered_body = lowered_body
                .replace(&format!("<{from}>"), &format!("<{to}>"))
                .replace(&format!("</{from}>"), &format!("</{to}>"));
        }
        // Same paths in both documents (renaming changes path segments).
        let mut store = Store::new();
        let mut contracts = BTreeMap::new();
        for (k, s, f, g) in [
            ("A", "a", "!a & x", "F a"),
            ("B", "b", "!b & y", "G(x | b)"),
            ("C", "c & x", "!c", "X c | y"),
        ] {
            let b = Behavior::new(
                parse(&mut store, s).unwrap(),
                parse(&mut store, f).unwrap(),
                parse(&mut store, g).unwrap(),
            );
            contracts.insert(k.to_string(), b);
        }
        let forest = Forest::new(vec![
            parse_document(&xml(&lowered_body), &Arc::from("l.xml")).unwrap(),
        ])
        .unwrap();
        let l = lower(&mut store, &forest, &contracts, "T", &Options::default()).unwrap();
        let root = l.behavior();
        let any = store.or([root.success, root.failure, root.guarantee]);
        let aps: Vec<u32> = ["a", "b", "c", "x", "y"]
            .iter()
            .map(|n| testing::ap_index(&mut store, n))
            .collect();
        let tree = physical.tree("T").unwrap();
        for _ in 0..8 {
            let word = testing::lasso(&mut rng, &aps, 3, 3);
            let leaves: BTreeMap<String, [Vec<bool>; 3]> = contracts
                .iter()
                .map(|(k, b): (&String, &Behavior)| {
                    let e = |f: F| evaluate_all(&store, f, &word);
                    (k.clone(), [e(b.success), e(b.failure), e(b.guarantee)])
                })
                .collect();
            let mut sim = Sim {
                tree,
                leaves: &leaves,
                state: vec![State::default(); tree.nodes().len()],
                pos: 0,
                rng: Rng::new(rng.next_u64()),
                witness: Vec::new(),
                running_ok: true,
            };
            let (np, nc) = (word.prefix.len(), word.cycle.len());
            let mut physical_run = true;
            let mut steps = Vec::new();
            for i in 0..np + 4 * nc {
                let p = if i < np { i } else { np + (i - np) % nc };
                sim.pos = p;
                sim.witness.clear();
                sim.tick(tree.root());
                physical_run &= sim.running_ok;
                steps.push((p, sim.witness.clone()));
            }
            if !physical_run {
                continue;
            }
            checked += 1;
            let ok = steps.iter().all(|(p, fresh)| {
                let mut letter = if *p < np {
                    word.prefix[*p].clone()
                } else {
                    word.cycle[*p - np].clone()
                };
                letter.extend(
                    fresh
                        .iter()
                        .map(|n| testing::ap_index(&mut store, &renamed(n, rename))),
                );
                letter.sort_unstable();
                letter.dedup();
                let mut prefix = vec![letter];
                if *p < np {
                    prefix.extend(word.prefix[p + 1..].iter().cloned());
                    let w = Lasso {
                        prefix,
                        cycle: word.cycle.clone(),
                    };
                    evaluate(&store, any, &w)
                } else {
                    let c = p - np;
                    let w = Lasso {
                        prefix,
                        cycle: word.cycle[c + 1..]
                            .iter()
                            .chain(word.cycle[..=c].iter())
                            .cloned()
                            .collect(),
                    };
                    evaluate(&store, any, &w)
                }
            });
            if !ok {
                bad += 1;
            }
        }
    }
    (checked, bad)
}

/// A witness name with its path segments renamed like the lowered document.
fn renamed(name: &str, rename: &[(&str, &str)]) -> String {
    name.split('/')
        .map(|seg| {
            for (from, to) in rename {
                if seg == *from {
                    return to.to_string();
                }
                if let Some(rest) = seg.strip_prefix(from).filter(|r| r.starts_with(['[', '@'])) {
                    return format!("{to}{rest}");
                }
            }
            seg.to_string()
        })
        .collect::<Vec<_>>()
        .join("/")
}

#[test]
fn physical_runs_of_stateful_nodes_are_logical_runs() {
    let (checked, bad) = check(300, 7, &[]);
    eprintln!("stateful lowering: {checked} physical runs checked, {bad} not logical");
    assert!(checked > 300, "only {checked} physical runs");
    assert_eq!(bad, 0);
}

/// The test can fail: lowering the memory `Sequence`/`Fallback` as if they
/// were reactive is caught.
#[test]
fn reactive_reading_of_memory_nodes_is_caught() {
    let (checked, bad) = check(
        1000,
        7,
        &[
            ("Sequence", "ReactiveSequence"),
            ("Fallback", "ReactiveFallback"),
        ],
    );
    eprintln!("reactive-treated Sequence/Fallback: {checked} runs, {bad} not logical");
    assert!(
        bad > 0,
        "the wrong lowering went unnoticed over {checked} runs"
    );
}
