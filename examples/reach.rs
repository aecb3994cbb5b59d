//! How far each benchmark family goes within a time budget: `cargo run --release
//! --example reach -- [SECONDS]` (default 10). For each family, n grows until
//! one decision takes longer than the budget (or hits a resource limit).

use btltl::decide::{Limits, satisfiable};
use btltl::ltl::{Store, families, parse};
use std::time::{Duration, Instant};

fn main() {
    let budget: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("seconds"))
        .unwrap_or(10.0);
    let limits = Limits {
        timeout: Some(Duration::from_secs_f64(budget)),
        ..Limits::default()
    };
    type Family = fn(usize) -> String;
    let all: [(&str, Family, usize); 3] = [
        ("sticky", families::sticky, 2),
        ("patrol", families::patrol, 1),
        ("counter", families::counter, 1),
    ];
    for (name, family, first) in all {
        let mut best = None;
        for n in first.. {
            let mut store = Store::new();
            let f = parse(&mut store, &family(n)).expect("family parses");
            let start = Instant::now();
            match satisfiable(&mut store, f, &limits) {
                Ok(o) => {
                    let t = start.elapsed();
                    println!(
                        "{name}({n}): {} in {:.3} s ({} states)",
                        if o.verdict.is_sat() { "sat" } else { "unsat" },
                        t.as_secs_f64(),
                        o.stats.states
                    );
                    best = Some(n);
                }
                Err(e) => {
                    println!(
                        "{name}({n}): {e} after {:.1} s",
                        start.elapsed().as_secs_f64()
                    );
                    break;
                }
            }
        }
        println!("{name}: largest n decided within {budget} s: {best:?}");
    }
}
