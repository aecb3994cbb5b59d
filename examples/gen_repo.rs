//! Write a synthetic BehaviorTree.CPP repository (see `btltl::synth`):
//!
//! ```sh
//! cargo run --release --example gen_repo -- OUT_DIR --trees 500 --seed 1 [--big-tree 2000]
//! ```
//!
//! `--big-tree N` adds one tree `Big` of about N nodes (SubTrees expanded) whose
//! SubTrees carry interface contracts; `--trees 0 --shared 0 --big-tree 2000`
//! gives that tree alone. Other flags: `--nodes N` (per tree and per shared subtree body), `--shared N`,
//! `--depth N`, `--groups N`, `--failing N`. Prints what it wrote and how many
//! obligations of each kind the check will report.

use btltl::synth::{Params, generate};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let mut out: Option<PathBuf> = None;
    let mut p = Params::default();
    while let Some(a) = args.next() {
        let mut num = |name: &str| -> Result<usize, String> {
            args.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{name} needs a number"))
        };
        let r = match a.as_str() {
            "--trees" => num("--trees").map(|n| p.trees = n),
            "--seed" => num("--seed").map(|n| p.seed = n as u64),
            "--big-tree" => num("--big-tree").map(|n| p.big_tree = Some(n)),
            "--nodes" => num("--nodes").map(|n| p.nodes_per_tree = n),
            "--shared" => num("--shared").map(|n| p.shared = n),
            "--depth" => num("--depth").map(|n| p.depth = n),
            "--groups" => num("--groups").map(|n| p.groups = n),
            "--failing" => num("--failing").map(|n| p.failing = n),
            _ if out.is_none() && !a.starts_with("--") => {
                out = Some(PathBuf::from(&a));
                Ok(())
            }
            _ => Err(format!("unknown argument {a}")),
        };
        if let Err(e) = r {
            eprintln!("gen_repo: {e}");
            return ExitCode::from(2);
        }
    }
    let Some(out) = out else {
        eprintln!(
            "usage: gen_repo OUT_DIR [--trees N] [--seed N] [--big-tree N] [--nodes N] \
             [--shared N] [--depth N] [--groups N] [--failing N]"
        );
        return ExitCode::from(2);
    };
    let repo = generate(&p);
    if let Err(e) = repo.write_to(&out) {
        eprintln!("gen_repo: cannot write {}: {e}", out.display());
        return ExitCode::from(2);
    }
    let mut kinds: BTreeMap<String, usize> = BTreeMap::new();
    for o in repo.obligations() {
        let kind = o.id.split(':').next().unwrap_or("?").to_string();
        *kinds.entry(kind).or_default() += 1;
    }
    let files = repo.files().len();
    // Printing stops quietly when the reader goes away (`gen_repo ... | head`).
    let mut w = std::io::stdout().lock();
    let _ = writeln!(
        w,
        "{}: {} files, {} trees, {} nodes, {} contracts, {} specs ({} generated to fail)",
        out.display(),
        files,
        repo.trees.len(),
        repo.node_count(),
        repo.contracts.len(),
        repo.specs.len(),
        repo.specs.iter().filter(|s| s.fails).count()
    );
    if p.big_tree.is_some() {
        let _ = writeln!(
            w,
            "tree Big: {} nodes with SubTrees expanded",
            repo.expanded_count("Big")
        );
    }
    let _ = writeln!(w, "obligations: {kinds:?}");
    ExitCode::SUCCESS
}
