//! Whole-process `btltl check` on generated repositories (`btltl::synth`):
//! the incremental-check floors of the cache issue.
//!
//! | measurement | floor |
//! |---|---|
//! | cold check of a 500-tree repo, `--no-cache`, and with an empty cache dir | (reference) |
//! | no-change check, warm cache | < 50 ms |
//! | one-leaf edit (a leaf used by one tree gets a new guarantee), warm cache | < 5% of cold |
//! | cold `--jobs 1` vs `--jobs 2` | ≥ 1.7× speed-up |
//! | cold check of one 2,000-node tree whose SubTrees carry interface contracts | < 1 s |
//!
//! `cargo bench --bench check` prints a table of medians against the floors
//! first (never asserted: timing is reported, not tested), then criterion's
//! measurements. `BTLTL_BENCH_TREES=N` makes the repo smaller for a quick run.

use btltl::synth::{Edit, Params, Repo, generate};
use criterion::{BatchSize, Criterion};
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");

/// CPU seconds (user + system) of this process's waited-for children, from
/// `/proc/self/stat` (clock ticks, assumed 100 per second); `None` elsewhere.
/// The machine these figures come from is shared, so wall time alone
/// overstates what a check costs.
fn children_cpu() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    // Fields 16 and 17 of proc(5) (cutime, cstime), counted from `state` (3).
    let cutime: f64 = fields.get(13)?.parse().ok()?;
    let cstime: f64 = fields.get(14)?.parse().ok()?;
    Some((cutime + cstime) / 100.0)
}

thread_local! {
    static CPU: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

struct Fixture {
    dir: PathBuf,
    project: PathBuf,
    cache: PathBuf,
    repo: Repo,
    /// The leaf the edit benchmark changes, and the next new variant.
    leaf: String,
    variant: usize,
}

impl Fixture {
    fn new(name: &str, params: &Params, leaf: &str) -> Fixture {
        let dir = std::env::temp_dir().join(format!("btltl-bench-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let project = dir.join("repo");
        let repo = generate(params);
        repo.write_to(&project).expect("write the generated repo");
        Fixture {
            cache: dir.join("cache"),
            dir,
            project,
            repo,
            leaf: leaf.to_string(),
            variant: 100,
        }
    }

    fn check(&self, extra: &[&str]) -> Duration {
        let cpu0 = children_cpu();
        let t = Instant::now();
        // The report goes nowhere (as `> /dev/null` would send it): reading
        // 700 KB of JSON through a pipe is the harness's cost, not btltl's.
        let out = Command::new(BIN)
            .arg("check")
            .arg(&self.project)
            .args(["--format", "json", "--quiet"])
            .args(extra)
            .stdout(std::process::Stdio::null())
            .output()
            .expect("run btltl");
        let took = t.elapsed();
        if let (Some(a), Some(b)) = (cpu0, children_cpu()) {
            CPU.with(|c| c.set(b - a));
        }
        // 1: the generated failing specs fail; anything else is not a verdict.
        assert!(
            matches!(out.status.code(), Some(0 | 1)),
            "check {extra:?}: exit {:?}: {}",
            out.status.code(),
            String::from_utf8_lossy(&out.stderr)
        );
        took
    }

    fn cached(&self, extra: &[&str]) -> Duration {
        let mut args = vec!["--cache", self.cache.to_str().unwrap()];
        args.extend_from_slice(extra);
        self.check(&args)
    }

    fn clear_cache(&self) {
        let _ = std::fs::remove_dir_all(&self.cache);
    }

    /// Give the benchmark leaf a guarantee no earlier run has seen.
    fn edit_leaf(&mut self) {
        self.variant += 1;
        self.repo.apply(&Edit::LeafContract {
            key: self.leaf.clone(),
            variant: self.variant,
        });
        self.repo.write_to(&self.project).expect("write the edit");
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn repo_params() -> Params {
    let trees = std::env::var("BTLTL_BENCH_TREES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500);
    Params {
        trees,
        shared: (trees / 12).max(8),
        ..Params::default()
    }
}

fn big_params() -> Params {
    Params {
        trees: 0,
        shared: 0,
        big_tree: Some(2000),
        ..Params::default()
    }
}

/// Median wall time, and the CPU time of that run.
fn median(xs: Vec<(Duration, f64)>) -> (Duration, f64) {
    let mut xs = xs;
    xs.sort_by_key(|a| a.0);
    xs[xs.len() / 2]
}

fn timed(d: Duration) -> (Duration, f64) {
    (d, CPU.with(|c| c.get()))
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

/// Medians of a few runs each, printed against the floors.
fn floors(repo: &mut Fixture, big: &Fixture) {
    const N: usize = 5;
    let cold = median((0..N).map(|_| timed(repo.check(&["--no-cache"]))).collect());
    let cold_cache = median(
        (0..N)
            .map(|_| {
                repo.clear_cache();
                timed(repo.cached(&[]))
            })
            .collect(),
    );
    let warm = median((0..N).map(|_| timed(repo.cached(&[]))).collect());
    let edit = median(
        (0..N)
            .map(|_| {
                repo.edit_leaf();
                timed(repo.cached(&[]))
            })
            .collect(),
    );
    let j1 = median(
        (0..N)
            .map(|_| timed(repo.check(&["--no-cache", "--jobs", "1"])))
            .collect(),
    );
    let j2 = median(
        (0..N)
            .map(|_| timed(repo.check(&["--no-cache", "--jobs", "2"])))
            .collect(),
    );
    let big_cold = median((0..N).map(|_| timed(big.check(&["--no-cache"]))).collect());
    let verdict = |ok: bool| {
        if ok {
            "meets the floor"
        } else {
            "MISSES the floor"
        }
    };
    let row = |what: &str, (d, cpu): (Duration, f64), floor: String| {
        println!(
            "{what:<28} {:9.1} ms wall {:9.0} ms cpu   {floor}",
            ms(d),
            cpu * 1000.0
        )
    };
    println!(
        "\n== btltl check floors ({} trees, {} nodes; big tree {} nodes; median wall of {N} runs, \
         cpu = user+sys of that run, 10 ms ticks) ==",
        repo.repo.specs.len(),
        repo.repo.node_count(),
        big.repo.expanded_count("Big")
    );
    row("cold --no-cache", cold, String::new());
    row("cold, empty cache dir", cold_cache, String::new());
    row(
        "no change, warm cache",
        warm,
        format!("floor < 50 ms: {}", verdict(ms(warm.0) < 50.0)),
    );
    row(
        "one-leaf edit, warm cache",
        edit,
        format!(
            "floor < 5% of cold ({:.1} ms): {}",
            ms(cold.0) * 0.05,
            verdict(edit.0.as_secs_f64() < 0.05 * cold.0.as_secs_f64())
        ),
    );
    let speedup = j1.0.as_secs_f64() / j2.0.as_secs_f64();
    row("cold --jobs 1", j1, String::new());
    row(
        "cold --jobs 2",
        j2,
        format!(
            "speed-up {speedup:.2}x, floor >= 1.7x: {}",
            verdict(speedup >= 1.7)
        ),
    );
    row(
        "2,000-node tree, cold",
        big_cold,
        format!("floor < 1 s: {}", verdict(big_cold.0.as_secs_f64() < 1.0)),
    );
    println!();
}

fn main() {
    let mut repo = Fixture::new("repo", &repo_params(), "Ready0");
    let big = Fixture::new("big", &big_params(), "ReadyBig");
    floors(&mut repo, &big);

    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    {
        let mut g = c.benchmark_group("check");
        g.bench_function("cold --no-cache", |b| {
            b.iter(|| repo.check(&["--no-cache"]))
        });
        g.bench_function("cold, empty cache", |b| {
            b.iter_batched(
                || repo.clear_cache(),
                |_| repo.cached(&[]),
                BatchSize::PerIteration,
            )
        });
        repo.cached(&[]);
        g.bench_function("no change, warm cache", |b| b.iter(|| repo.cached(&[])));
        let cell = std::cell::RefCell::new(&mut repo);
        g.bench_function("one-leaf edit, warm cache", |b| {
            b.iter_batched(
                || cell.borrow_mut().edit_leaf(),
                |_| cell.borrow().cached(&[]),
                BatchSize::PerIteration,
            )
        });
        let repo = cell.into_inner();
        for jobs in ["1", "2"] {
            g.bench_function(format!("cold --jobs {jobs}"), |b| {
                b.iter(|| repo.check(&["--no-cache", "--jobs", jobs]))
            });
        }
        g.bench_function("2,000-node tree, cold", |b| {
            b.iter(|| big.check(&["--no-cache"]))
        });
        g.finish();
    }
    c.final_summary();
}
