//! Helpers shared by the integration tests: proptest strategies for formulas and
//! lassos (proptest is a dev-dependency, so they live here, not in `src/`), and the
//! equivalence check every law test goes through.

#![allow(dead_code)]

pub mod oracle;

use btltl::ltl::lasso::evaluate_all;
use btltl::ltl::random::OpSet;
use btltl::ltl::{F, Lasso, Store};
use proptest::prelude::*;

/// A formula as an owned syntax tree, so proptest can generate and shrink it
/// without a store. [`Syn::build`] interns it.
#[derive(Clone, Debug)]
pub enum Syn {
    True,
    False,
    /// Proposition `p{i}`.
    Ap(u8),
    Un(Unary, Box<Syn>),
    Bin(Binary, Box<Syn>, Box<Syn>),
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Unary {
    Not,
    Next,
    Finally,
    Globally,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Binary {
    And,
    Or,
    Xor,
    Implies,
    Equiv,
    Until,
    Release,
    WeakUntil,
    StrongRelease,
}

impl Syn {
    pub fn build(&self, s: &mut Store) -> F {
        match self {
            Syn::True => s.tt(),
            Syn::False => s.ff(),
            Syn::Ap(i) => s.ap(&format!("p{i}")),
            Syn::Un(op, a) => {
                let a = a.build(s);
                match op {
                    Unary::Not => s.not(a),
                    Unary::Next => s.next(a),
                    Unary::Finally => s.finally(a),
                    Unary::Globally => s.globally(a),
                }
            }
            Syn::Bin(op, a, b) => {
                let (a, b) = (a.build(s), b.build(s));
                match op {
                    Binary::And => s.and2(a, b),
                    Binary::Or => s.or2(a, b),
                    Binary::Xor => s.xor(a, b),
                    Binary::Implies => s.implies(a, b),
                    Binary::Equiv => s.equiv(a, b),
                    Binary::Until => s.until(a, b),
                    Binary::Release => s.release(a, b),
                    Binary::WeakUntil => s.weak_until(a, b),
                    Binary::StrongRelease => s.strong_release(a, b),
                }
            }
        }
    }
}

fn unary_ops(ops: OpSet) -> Vec<Unary> {
    match ops {
        OpSet::Full => vec![Unary::Not, Unary::Next, Unary::Finally, Unary::Globally],
        OpSet::NextFree => vec![Unary::Not, Unary::Finally, Unary::Globally],
        OpSet::Propositional => vec![Unary::Not],
    }
}

fn binary_ops(ops: OpSet) -> Vec<Binary> {
    let mut v = vec![
        Binary::And,
        Binary::Or,
        Binary::Xor,
        Binary::Implies,
        Binary::Equiv,
    ];
    if ops != OpSet::Propositional {
        v.extend([
            Binary::Until,
            Binary::Release,
            Binary::WeakUntil,
            Binary::StrongRelease,
        ]);
    }
    v
}

/// Formulas over `p0 .. p{aps-1}` using the operators of `ops`, nested at most
/// `depth` operators deep.
pub fn formula(aps: u8, depth: u32, ops: OpSet) -> impl Strategy<Value = Syn> {
    assert!(aps > 0);
    let leaf = prop_oneof![
        1 => Just(Syn::True),
        1 => Just(Syn::False),
        8 => (0..aps).prop_map(Syn::Ap),
    ];
    let unary = unary_ops(ops);
    let binary = binary_ops(ops);
    leaf.prop_recursive(depth, 48, 2, move |inner| {
        prop_oneof![
            (proptest::sample::select(unary.clone()), inner.clone())
                .prop_map(|(op, a)| Syn::Un(op, Box::new(a))),
            (
                proptest::sample::select(binary.clone()),
                inner.clone(),
                inner
            )
                .prop_map(|(op, a, b)| Syn::Bin(op, Box::new(a), Box::new(b))),
        ]
    })
}

/// Lassos over proposition indices `0..aps`, with a prefix of at most
/// `max_prefix` letters and a non-empty cycle of at most `max_cycle` letters.
pub fn lasso(aps: u32, max_prefix: usize, max_cycle: usize) -> impl Strategy<Value = Lasso> {
    let letter = proptest::collection::btree_set(0..aps, 0..=aps as usize)
        .prop_map(|set| set.into_iter().collect::<Vec<u32>>());
    (
        proptest::collection::vec(letter.clone(), 0..=max_prefix),
        proptest::collection::vec(letter, 1..=max_cycle.max(1)),
    )
        .prop_map(|(prefix, cycle)| Lasso { prefix, cycle })
}

/// The first lasso (by index) on which `f` and `g` differ at some position, if any.
/// Comparing every position of the lasso checks each of its suffixes too.
pub fn distinguishing(s: &Store, f: F, g: F, words: &[Lasso]) -> Option<usize> {
    words
        .iter()
        .position(|w| evaluate_all(s, f, w) != evaluate_all(s, g, w))
}

/// Describe a lasso with proposition names, for failure messages.
pub fn show_lasso(s: &Store, w: &Lasso) -> String {
    let letter = |l: &Vec<u32>| {
        let names: Vec<&str> = l.iter().map(|&p| s.ap_name(p)).collect();
        format!("{{{}}}", names.join(","))
    };
    let prefix: Vec<String> = w.prefix.iter().map(letter).collect();
    let cycle: Vec<String> = w.cycle.iter().map(letter).collect();
    format!("{} ({})^w", prefix.join(" "), cycle.join(" "))
}

/// `btltl check --format json --no-cache DIR`: the exit code and the report.
pub fn check_json(dir: &std::path::Path) -> (i32, serde_json::Value) {
    check_json_with(dir, &[])
}

/// [`check_json`] with more arguments.
pub fn check_json_with(dir: &std::path::Path, extra: &[&str]) -> (i32, serde_json::Value) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(["check", "--format", "json", "--no-cache"])
        .args(extra)
        .arg(dir)
        .output()
        .expect("btltl runs");
    let json = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not JSON ({e}): {}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code().expect("exit code"), json)
}

/// Each obligation's status in a `check --format json` report, by id.
pub fn statuses(report: &serde_json::Value) -> std::collections::BTreeMap<String, String> {
    report["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["id"].as_str().unwrap().to_string(),
                o["status"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// Copy a folder recursively (a fixture into a private scratch project).
pub fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}
