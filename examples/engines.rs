//! Times the engines on the benchmark families, one line per (n, engine):
//!
//! `cargo run --release --example engines -- FAMILY N... [--explicit] [--timeout S]
//!  [--repeat K] [--order groups|last|dfs] [--relation iff|implies] [--no-invariants]
//!  [--cluster NODES] [--reach NODES] [--no-split]`
//!
//! FAMILY is `sticky`, `patrol` or `counter`. The symbolic engine always runs
//! (with its default configuration unless flags change it); `--explicit` adds
//! the explicit engine. With `--repeat K` each run is repeated and the fastest
//! and median times are shown.

use btltl::decide::symbolic::{Config, Order, Relation, SymbolicWith};
use btltl::decide::{Engine, Explicit, Limits, satisfiable_with};
use btltl::ltl::{Store, families, parse};
use std::time::{Duration, Instant};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let family = args.first().expect("family").clone();
    let mut sizes = Vec::new();
    let mut timeout = 10.0;
    let mut repeat = 1;
    let mut explicit = false;
    let mut config = Config::default();
    let mut i = 1;
    while i < args.len() {
        let value = |i: usize| args.get(i + 1).expect("flag value").clone();
        match args[i].as_str() {
            "--timeout" => timeout = value(i).parse().expect("seconds"),
            "--repeat" => repeat = value(i).parse().expect("count"),
            "--cluster" => config.cluster_nodes = value(i).parse().expect("nodes"),
            "--reach" => config.reach_nodes = value(i).parse().expect("nodes"),
            "--order" => {
                config.order = match value(i).as_str() {
                    "groups" => Order::Groups,
                    "last" => Order::GroupsLast,
                    "dfs" => Order::Dfs,
                    other => panic!("unknown order {other}"),
                }
            }
            "--relation" => {
                config.relation = match value(i).as_str() {
                    "iff" => Relation::Iff,
                    "implies" => Relation::Implies,
                    other => panic!("unknown relation {other}"),
                }
            }
            "--explicit" => {
                explicit = true;
                i += 1;
                continue;
            }
            "--no-invariants" => {
                config.invariants = false;
                i += 1;
                continue;
            }
            "--no-split" => {
                config.split_disjunctions = false;
                i += 1;
                continue;
            }
            n => {
                sizes.push(n.parse::<usize>().expect("size"));
                i += 1;
                continue;
            }
        }
        i += 2;
    }
    let symbolic = SymbolicWith(config);
    for n in sizes {
        let text = match family.as_str() {
            "sticky" => families::sticky(n),
            "patrol" => families::patrol(n),
            "counter" => families::counter(n),
            other => panic!("unknown family {other}"),
        };
        let mut engines: Vec<(&str, &dyn Engine)> = Vec::new();
        if explicit {
            engines.push(("explicit", &Explicit));
        }
        engines.push(("symbolic", &symbolic));
        for (name, engine) in engines {
            let mut times = Vec::new();
            let mut line = String::new();
            for _ in 0..repeat {
                let mut store = Store::new();
                let f = parse(&mut store, &text).expect("family formulas parse");
                let limits = Limits {
                    timeout: Some(Duration::from_secs_f64(timeout)),
                    ..Limits::default()
                };
                let t = Instant::now();
                let outcome = satisfiable_with(engine, &mut store, f, &limits);
                times.push(t.elapsed().as_secs_f64() * 1e3);
                line = match outcome {
                    Ok(o) => format!(
                        "{:5} states={} steps={} bdd_nodes={}",
                        if o.verdict.is_sat() { "sat" } else { "unsat" },
                        o.stats.states,
                        o.stats.edges,
                        o.stats.bdd_nodes
                    ),
                    Err(e) => {
                        let line = format!("{e}");
                        println!("{family}({n}) {name:8} {:>10.1} ms  {line}", times[0]);
                        times.clear();
                        break;
                    }
                };
            }
            if times.is_empty() {
                continue;
            }
            times.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
            let median = times[times.len() / 2];
            if repeat > 1 {
                println!(
                    "{family}({n}) {name:8} {:>10.1} ms (median of {repeat}; min {:.1})  {line}",
                    median, times[0]
                );
            } else {
                println!("{family}({n}) {name:8} {median:>10.1} ms  {line}");
            }
        }
    }
}
