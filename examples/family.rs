//! One family member, one engine: `family sticky 14 [explicit|symbolic|portfolio]`.
use btltl::decide::{EngineChoice, Limits, satisfiable};
use btltl::ltl::{Store, families, parse};
use std::time::Instant;
fn main() {
    let fam = std::env::args().nth(1).unwrap();
    let n: usize = std::env::args().nth(2).unwrap().parse().unwrap();
    let text = match fam.as_str() {
        "sticky" => families::sticky(n),
        "patrol" => families::patrol(n),
        _ => families::counter(n),
    };
    let mut s = Store::new();
    let f = parse(&mut s, &text).unwrap();
    let t = Instant::now();
    let engine = match std::env::args().nth(3).as_deref() {
        Some("explicit") => EngineChoice::Explicit,
        Some("symbolic") => EngineChoice::Symbolic,
        _ => EngineChoice::Portfolio,
    };
    let limits = Limits {
        engine,
        timeout: Some(std::time::Duration::from_secs(30)),
        ..Limits::default()
    };
    let o = satisfiable(&mut s, f, &limits);
    match o {
        Ok(o) => eprintln!(
            "{fam}({n}) {:?} {:.1} ms states={} edges={} bdd={}",
            o.verdict.is_sat(),
            t.elapsed().as_secs_f64() * 1e3,
            o.stats.states,
            o.stats.edges,
            o.stats.bdd_nodes
        ),
        Err(e) => eprintln!("{fam}({n}) error {e} after {:?}", t.elapsed()),
    }
}
