//! LTL engine benchmarks: the scalable families of the LTL-engine issue, the
//! labelled corpus, Rozier–Vardi counters, the 55 Dwyer patterns, and the Mars
//! rover obligations end to end.

use btltl::decide::portfolio::Portfolio;
use btltl::decide::{Engine, Explicit, Limits, Symbolic, satisfiable_with};
use btltl::ltl::{Store, families, parse};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

const LABELLED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");

fn decide(engine: &dyn Engine, text: &str) -> bool {
    let mut store = Store::new();
    let f = parse(&mut store, text).expect("benchmark formula parses");
    satisfiable_with(engine, &mut store, f, &Limits::default())
        .expect("decided")
        .verdict
        .is_sat()
}

fn engines() -> Vec<(&'static str, Box<dyn Engine>)> {
    vec![
        ("explicit", Box::new(Explicit)),
        ("symbolic", Box::new(Symbolic)),
        (
            "portfolio",
            Box::new(Portfolio {
                engines: vec![Arc::new(Explicit), Arc::new(Symbolic)],
            }),
        ),
    ]
}

/// Family sizes per engine: the explicit engine stops where it needs seconds.
fn sizes(engine: &str, explicit: &[usize], symbolic: &[usize]) -> Vec<usize> {
    if engine == "explicit" {
        explicit.to_vec()
    } else {
        symbolic.to_vec()
    }
}

fn labelled() -> Vec<String> {
    std::fs::read_to_string(LABELLED)
        .map(|t| {
            t.lines()
                .filter_map(|l| l.split_once('\t').map(|(_, f)| f.to_string()))
                .collect()
        })
        .unwrap_or_default()
}

/// The Dwyer et al. specification patterns: the block of the labelled corpus
/// that starts with `G!p0` (55 patterns, each followed by its negation).
fn dwyer() -> Vec<String> {
    let all = labelled();
    let Some(start) = all.iter().position(|f| f == "G!p0") else {
        return Vec::new();
    };
    all[start..].iter().take(110).step_by(2).cloned().collect()
}

fn families_bench(c: &mut Criterion) {
    for (name, engine) in engines() {
        let mut g = c.benchmark_group(format!("sticky/{name}"));
        g.sample_size(10).measurement_time(Duration::from_secs(5));
        for n in sizes(name, &[4, 8, 12, 14], &[4, 8, 14, 16, 32, 64]) {
            let f = families::sticky(n);
            g.bench_with_input(BenchmarkId::from_parameter(n), &f, |b, f| {
                b.iter(|| assert!(!decide(engine.as_ref(), black_box(f))))
            });
        }
        g.finish();
        let mut g = c.benchmark_group(format!("patrol/{name}"));
        g.sample_size(10).measurement_time(Duration::from_secs(5));
        for n in sizes(name, &[2, 4, 5], &[2, 4, 6, 8, 16, 32]) {
            let f = families::patrol(n);
            g.bench_with_input(BenchmarkId::from_parameter(n), &f, |b, f| {
                b.iter(|| assert!(!decide(engine.as_ref(), black_box(f))))
            });
        }
        g.finish();
        let mut g = c.benchmark_group(format!("counter/{name}"));
        g.sample_size(10).measurement_time(Duration::from_secs(5));
        for n in [2, 4, 6, 8] {
            let f = families::counter(n);
            g.bench_with_input(BenchmarkId::from_parameter(n), &f, |b, f| {
                b.iter(|| assert!(decide(engine.as_ref(), black_box(f))))
            });
        }
        g.finish();
    }
}

fn corpus_bench(c: &mut Criterion) {
    let all = labelled();
    let dac = dwyer();
    for (name, engine) in engines() {
        let mut g = c.benchmark_group(format!("corpus/{name}"));
        g.sample_size(10).measurement_time(Duration::from_secs(20));
        if !all.is_empty() {
            g.bench_function("labelled", |b| {
                b.iter(|| all.iter().filter(|f| decide(engine.as_ref(), f)).count())
            });
        }
        if dac.len() == 55 {
            g.bench_function("dwyer55", |b| {
                b.iter(|| dac.iter().filter(|f| decide(engine.as_ref(), f)).count())
            });
        }
        g.finish();
    }
}

fn mars_rover_bench(c: &mut Criterion) {
    use btltl::lower::Options;
    use btltl::obligation::{plan_project, run_all};
    use btltl::read::manifest::Project;
    let manifest = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/mars_rover/btltl.toml"
    );
    let mut g = c.benchmark_group("check");
    // The obligations are decided with the default engine (the portfolio).
    g.sample_size(20);
    g.bench_function("mars_rover", |b| {
        b.iter(|| {
            let mut store = Store::new();
            let project = Project::load(manifest.as_ref(), &mut store).expect("fixture loads");
            let plan = plan_project(&project, &mut store, &Options::default());
            run_all(&store, &plan.obligations, &Limits::default()).len()
        })
    });
    g.finish();
}

criterion_group!(benches, families_bench, corpus_bench, mars_rover_bench);
criterion_main!(benches);
