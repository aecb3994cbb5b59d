use btltl::decide::{Limits, satisfiable};
use btltl::ltl::{Store, parse};
use std::time::Instant;
fn main() {
    let text = std::env::args().nth(1).unwrap();
    let mut s = Store::new();
    let f = parse(&mut s, &text).unwrap();
    let t = Instant::now();
    match satisfiable(&mut s, f, &Limits::default()) {
        Ok(o) => eprintln!(
            "{:?} {:.1} ms states={} edges={} bdd={}",
            o.verdict.is_sat(),
            t.elapsed().as_secs_f64() * 1e3,
            o.stats.states,
            o.stats.edges,
            o.stats.bdd_nodes
        ),
        Err(e) => eprintln!("error {e} after {:?}", t.elapsed()),
    }
}
