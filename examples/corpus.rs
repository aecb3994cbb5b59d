//! Times one engine over a `label<TAB>formula` file and lists the slowest:
//! `cargo run --release --example corpus -- FILE [explicit|symbolic] [--timeout S] [--top N]
//!  [--order groups|last|dfs] [--relation iff|implies] [--no-invariants] [--cluster NODES] [--reach NODES] [--no-split]`.

use btltl::decide::symbolic::{Config, Order, Relation, SymbolicWith};
use btltl::decide::{Engine, Explicit, Limits, satisfiable_with};
use btltl::ltl::{Store, parse};
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().expect("file");
    let text_flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .map(|i| args[i + 1].clone())
    };
    let flag = |name: &str| text_flag(name).map(|v| v.parse::<f64>().expect("number"));
    let mut config = Config::default();
    if let Some(order) = text_flag("--order") {
        config.order = match order.as_str() {
            "groups" => Order::Groups,
            "last" => Order::GroupsLast,
            "dfs" => Order::Dfs,
            other => panic!("unknown order {other}"),
        };
    }
    if let Some(relation) = text_flag("--relation") {
        config.relation = match relation.as_str() {
            "iff" => Relation::Iff,
            "implies" => Relation::Implies,
            other => panic!("unknown relation {other}"),
        };
    }
    if args.iter().any(|a| a == "--no-invariants") {
        config.invariants = false;
    }
    if args.iter().any(|a| a == "--no-split") {
        config.split_disjunctions = false;
    }
    if let Some(r) = flag("--reach") {
        config.reach_nodes = r as usize;
    }
    if let Some(c) = flag("--cluster") {
        config.cluster_nodes = c as usize;
    }
    let symbolic = SymbolicWith(config);
    let engine: &dyn Engine = match args.get(1).map(String::as_str) {
        Some("explicit") => &Explicit,
        _ => &symbolic,
    };
    let timeout = flag("--timeout").map(Duration::from_secs_f64);
    let top = flag("--top").unwrap_or(15.0) as usize;
    let text = std::fs::read_to_string(path).expect("readable");
    let mut times = Vec::new();
    let mut failures = 0;
    let total = Instant::now();
    for (n, line) in text.lines().enumerate() {
        let Some((label, formula)) = line.split_once('\t') else {
            continue;
        };
        let mut s = Store::new();
        let f = parse(&mut s, formula).expect("parses");
        let limits = Limits {
            timeout,
            ..Limits::default()
        };
        let t = Instant::now();
        let verdict = match satisfiable_with(engine, &mut s, f, &limits) {
            Ok(o) if o.verdict.is_sat() == (label == "sat") => "ok".to_string(),
            Ok(_) => {
                failures += 1;
                "WRONG".to_string()
            }
            Err(e) => {
                failures += 1;
                e.to_string()
            }
        };
        times.push((
            t.elapsed().as_secs_f64() * 1e3,
            n + 1,
            verdict,
            formula.to_string(),
        ));
    }
    let total = total.elapsed();
    times.sort_by(|a, b| b.0.partial_cmp(&a.0).expect("finite"));
    println!(
        "{}: {} formulas in {total:.2?}, median {:.3} ms, {failures} wrong or unfinished",
        engine.name(),
        times.len(),
        times[times.len() / 2].0
    );
    for (ms, line, verdict, formula) in times.iter().take(top) {
        println!(
            "{ms:10.1} ms line {line:5} {verdict} {}",
            &formula[..formula.len().min(120)]
        );
    }
}
