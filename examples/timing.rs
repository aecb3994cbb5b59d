use btltl::decide::{Limits, satisfiable};
use btltl::ltl::{Store, parse};
use std::time::Instant;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let mut times = vec![];
    let total = Instant::now();
    for line in text.lines() {
        let (_, formula) = line.split_once('\t').unwrap();
        let mut s = Store::new();
        let f = parse(&mut s, formula).unwrap();
        let t = Instant::now();
        let o = satisfiable(&mut s, f, &Limits::default()).unwrap();
        times.push((
            t.elapsed().as_secs_f64() * 1e3,
            o.stats.states,
            o.stats.edges,
            o.stats.bdd_nodes,
            formula.to_string(),
        ));
    }
    eprintln!("total {:?}", total.elapsed());
    times.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    let med = times[times.len() / 2].0;
    eprintln!("median {med:.3} ms");
    for t in times.iter().take(15) {
        eprintln!(
            "{:9.1} ms st={} ed={} bdd={} {}",
            t.0,
            t.1,
            t.2,
            t.3,
            &t.4[..t.4.len().min(150)]
        );
    }
}
