//! Proofs carried across edits (the flexibility theorem, `check::flex`) are
//! never wrong: on random trees and random leaf edits, every verdict of an
//! incremental run — carried, cached or decided — equals a `--no-cache` run's,
//! and strongly refining edits really are carried.

mod common;
use common::copy_dir;

use btltl::ltl::Store;
use btltl::ltl::random::{FormulaGen, OpSet, Rng};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const PROPS: [&str; 4] = ["a", "b", "c", "d"];

struct Repo {
    root: PathBuf,
}

impl Repo {
    fn new(name: &str) -> Repo {
        let root = std::env::temp_dir().join(format!("btltl-flex-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(root.join("trees")).unwrap();
        Repo { root }
    }

    fn write(&self, manifest: &str, tree: &str) {
        std::fs::write(self.root.join("btltl.toml"), manifest).unwrap();
        std::fs::write(self.root.join("trees/t.xml"), tree).unwrap();
    }

    fn check(&self, cache: bool) -> Value {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_btltl"));
        cmd.args(["--format", "json", "--timeout", "20", "check"])
            .arg(&self.root)
            .env("BTLTL_SECRET_DIR", self.root.join("secret"));
        if cache {
            cmd.arg("--cache").arg(self.root.join("cache"));
        } else {
            cmd.arg("--no-cache");
        }
        let out = cmd.output().unwrap();
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
            panic!(
                "{e}: {}\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            )
        })
    }
}

impl Drop for Repo {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

fn statuses(j: &Value) -> BTreeMap<String, (String, String)> {
    j["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["id"].as_str().unwrap().to_string(),
                (
                    o["status"].as_str().unwrap().to_string(),
                    o["source"].as_str().unwrap().to_string(),
                ),
            )
        })
        .collect()
}

/// A random reactive tree (XML), depth-bounded, whose leaves are numbered
/// placeholders `<L0/>`, `<L1/>`, ... in order; returns how many.
fn random_tree(rng: &mut Rng, depth: u32, out: &mut String) -> usize {
    let mut leaves = 0;
    tree_into(rng, depth, out, &mut leaves);
    leaves
}

fn tree_into(rng: &mut Rng, depth: u32, out: &mut String, leaves: &mut usize) {
    if depth == 0 || rng.below(3) == 0 {
        out.push_str(&format!("<L{leaves}/>"));
        *leaves += 1;
        return;
    }
    let tag = match rng.below(4) {
        0 => "ReactiveSequence",
        1 => "ReactiveFallback",
        2 => "Inverter",
        _ => "ReactiveSequence",
    };
    out.push_str(&format!("<{tag}>"));
    let n = if tag == "Inverter" {
        1
    } else {
        2 + rng.below(2)
    };
    for _ in 0..n {
        tree_into(rng, depth - 1, out, leaves);
    }
    out.push_str(&format!("</{tag}>"));
}

fn formula(rng: &mut Rng, size: usize, ops: OpSet) -> String {
    let mut s = Store::new();
    let g = FormulaGen {
        aps: PROPS.len(),
        size,
        ops,
    };
    let f = g.generate(&mut s, rng);
    // The generator names propositions p0, p1, ...; use ours.
    let mut text = s.to_text(f);
    for (i, p) in PROPS.iter().enumerate() {
        text = text.replace(&format!("p{i}"), p);
    }
    text
}

/// Contracts `Ki` and, for each, `Ki_strong` with the same success and
/// failure and a stronger guarantee (so swapping one for the other is a
/// strong refinement), plus the manifest around them.
fn contracts(rng: &mut Rng, kinds: usize) -> (String, Vec<String>) {
    let mut toml = String::new();
    let mut guarantees = Vec::new();
    for i in 0..kinds {
        let p = PROPS[rng.below(PROPS.len())];
        let q = PROPS[rng.below(PROPS.len())];
        let (s, f) = match rng.below(3) {
            0 => (p.to_string(), format!("!{p}")),
            1 => (p.to_string(), format!("!{p} & {q}")),
            _ => ("false".to_string(), "false".to_string()),
        };
        let g = formula(rng, 4, OpSet::Full);
        let extra = formula(rng, 3, OpSet::Full);
        for (name, guarantee) in [
            (format!("K{i}"), g.clone()),
            (format!("K{i}_strong"), format!("({g}) & ({extra})")),
        ] {
            toml.push_str(&format!(
                "[contracts.{name}]\nsuccess = \"{s}\"\nfailure = \"{f}\"\nguarantee = \"{guarantee}\"\n\n"
            ));
        }
        guarantees.push(g);
    }
    (toml, guarantees)
}

#[test]
fn carried_and_cached_verdicts_equal_fresh_ones() {
    let mut rng = Rng::new(0xF1E7);
    let mut carried_total = 0;
    let mut compared = 0;
    for round in 0..40 {
        let repo = Repo::new(&format!("r{round}"));
        let kinds = 4;
        let (contract_toml, _) = contracts(&mut rng, kinds);
        // Leaf Li is an instance of contract K(i mod kinds): edits change
        // which contract a leaf uses.
        let mut body = String::new();
        let leaves = random_tree(&mut rng, 3, &mut body);
        let mut leaf_contract: Vec<String> = (0..leaves)
            .map(|_| format!("K{}", rng.below(kinds)))
            .collect();
        let specs: Vec<String> = (0..3)
            .map(|_| formula(&mut rng, 4, OpSet::Full))
            .chain(["G(a | !a)".to_string()])
            .collect();
        for step in 0..4 {
            let mut xml = String::from("<root BTCPP_format=\"4\"><BehaviorTree ID=\"T\">");
            let mut tree = body.clone();
            for (i, k) in leaf_contract.iter().enumerate().rev() {
                // Placeholders are unique (`<L1/>` is not inside `<L12/>`).
                tree = tree.replace(&format!("<L{i}/>"), &format!("<{k}/>"));
            }
            xml.push_str(&tree);
            xml.push_str("</BehaviorTree></root>");
            let mut manifest = String::from("[project]\ntrees = [\"trees/*.xml\"]\n\n");
            manifest.push_str(&contract_toml);
            for (i, f) in specs.iter().enumerate() {
                manifest.push_str(&format!(
                    "[[specs]]\nname = \"s{i}\"\ntree = \"T\"\nformula = \"{f}\"\n\n"
                ));
            }
            repo.write(&manifest, &xml);
            let incremental = repo.check(true);
            let fresh = repo.check(false);
            let (inc, fr) = (statuses(&incremental), statuses(&fresh));
            assert_eq!(inc.len(), fr.len());
            for (id, (status, source)) in &inc {
                let (want, _) = &fr[id];
                if want == "timeout" || status == "timeout" {
                    continue;
                }
                compared += 1;
                assert_eq!(
                    status, want,
                    "round {round} step {step}: {id} is {status} ({source}) incrementally but {want} afresh\n{manifest}\n{xml}"
                );
                if source == "refinement" {
                    carried_total += 1;
                }
            }
            // The next edit: one leaf to a stronger version of its contract
            // (always a strong refinement), or to another contract.
            let leaf = rng.below(leaves);
            let base = leaf_contract[leaf].trim_end_matches("_strong").to_string();
            leaf_contract[leaf] = if rng.below(3) > 0 {
                format!("{base}_strong")
            } else {
                format!("K{}", rng.below(kinds))
            };
        }
    }
    eprintln!("compared {compared} verdicts; {carried_total} specs were carried by refinement");
    assert!(
        carried_total >= 10,
        "too few carried specs ({carried_total}) for this test to say anything"
    );
}

/// A hand-made edit: GetData's guarantee strengthened in the fixed Mars rover
/// tree. The spec is carried, and says by what.
#[test]
fn a_strongly_refining_leaf_edit_carries_the_spec() {
    let repo = Repo::new("rover");
    copy_dir(Path::new("fixtures/mars_rover"), &repo.root);
    let _ = std::fs::remove_dir_all(repo.root.join(".btltl"));
    repo.check(true);
    let tree = repo.root.join("trees/rover.xml");
    let xml = std::fs::read_to_string(&tree).unwrap();
    let fixed = xml.find("<BehaviorTree ID=\"MarsRoverFixed\">").unwrap();
    let at = fixed + xml[fixed..].find("<GetData/>").unwrap();
    let edited = format!(
        "{}<GetData2/>{}",
        &xml[..at],
        &xml[at + "<GetData/>".len()..]
    );
    std::fs::write(&tree, edited).unwrap();
    let manifest = repo.root.join("btltl.toml");
    let mut m = std::fs::read_to_string(&manifest).unwrap();
    m.push_str("\n[contracts.GetData2]\nsuccess = \"data\"\nguarantee = \"F data & G !dead\"\n");
    std::fs::write(&manifest, m).unwrap();
    let j = repo.check(true);
    let spec = j["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:rover-fixed")
        .unwrap()
        .clone();
    assert_eq!(spec["status"], "holds");
    assert_eq!(spec["source"], "refinement", "{spec}");
    assert!(
        spec["carried_by"]
            .as_str()
            .unwrap()
            .starts_with("carry:rover-fixed:MarsRoverFixed/"),
        "{spec}"
    );
    assert_eq!(statuses(&j).len(), statuses(&repo.check(false)).len());
}
