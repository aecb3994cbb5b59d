//! Total and median time per formula of a `label<TAB>formula` file, per engine,
//! with the slowest formulas: `cargo run --release --example timing -- FILE
//! [explicit|symbolic|portfolio]`.

use btltl::decide::{EngineChoice, Limits, satisfiable};
use btltl::ltl::{Store, parse};
use std::time::Instant;

fn main() {
    let path = std::env::args().nth(1).expect("a label<TAB>formula file");
    let engine = match std::env::args().nth(2).as_deref() {
        Some("explicit") => EngineChoice::Explicit,
        Some("symbolic") => EngineChoice::Symbolic,
        _ => EngineChoice::Portfolio,
    };
    let limits = Limits {
        engine,
        ..Limits::default()
    };
    let text = std::fs::read_to_string(path).expect("readable");
    let mut times = vec![];
    let total = Instant::now();
    for line in text.lines() {
        let Some((_, formula)) = line.split_once('\t') else {
            continue;
        };
        let mut s = Store::new();
        let f = parse(&mut s, formula).expect("parses");
        let t = Instant::now();
        let o = satisfiable(&mut s, f, &limits).expect("decided");
        times.push((
            t.elapsed().as_secs_f64() * 1e3,
            o.stats.engine,
            formula.to_string(),
        ));
    }
    let total = total.elapsed();
    times.sort_by(|a, b| b.0.partial_cmp(&a.0).expect("finite"));
    let median = times[times.len() / 2].0;
    println!(
        "{engine:?}: {} formulas, total {:.3} s, median {:.4} ms",
        times.len(),
        total.as_secs_f64(),
        median
    );
    for (ms, by, f) in times.iter().take(5) {
        println!("{ms:9.1} ms  {by:<9} {}", &f[..f.len().min(110)]);
    }
}
