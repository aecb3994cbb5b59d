//! The engines on composed formulas: the scalable families as trees through
//! the whole `btltl check --no-cache` process (`synth::families`), beside
//! their flat formulas decided in process (`ltl::families`). The issue's
//! floors: tree-shaped patrol(32) and sticky(64) under 0.5 s each,
//! patrol(64) under 2 s.
//!
//! `cargo bench --bench families` prints a table of medians (never
//! asserted: timing is reported, not tested), then criterion's measurements
//! of the smaller members. `BTLTL_BENCH_FAMILY_MAX=N` stops the table at n.

use btltl::decide::{Limits, satisfiable};
use btltl::ltl::{Store, families, parse};
use btltl::synth::families::{Files, patrol_tree, patrol_tree_with_specs, sticky_tree, write};
use criterion::Criterion;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");

/// The per-obligation timeout of the table's runs (a member past it shows
/// as "limit").
const TIMEOUT_SECONDS: &str = "30";

/// `check --no-cache` of the project in `dir`: its wall time, or `None`
/// when it gave no verdict (exit 3). Any other outcome than "everything
/// holds" is a bug in the family or in btltl, and stops the benchmark.
fn check(dir: &Path) -> Option<Duration> {
    let t = Instant::now();
    let out = Command::new(BIN)
        .args([
            "check",
            "--no-cache",
            "--quiet",
            "--timeout",
            TIMEOUT_SECONDS,
        ])
        .arg(dir)
        .output()
        .expect("run btltl");
    let took = t.elapsed();
    match out.status.code() {
        Some(0) => Some(took),
        Some(3) => None,
        other => panic!(
            "{}: exit {other:?}: {}",
            dir.display(),
            String::from_utf8_lossy(&out.stdout)
        ),
    }
}

/// The flat formula decided once, in process (unsatisfiable, for every n).
fn flat(text: &str) -> Duration {
    let mut store = Store::new();
    let f = parse(&mut store, text).expect("a family formula parses");
    let t = Instant::now();
    let outcome = satisfiable(&mut store, f, &Limits::default()).expect("decided");
    assert!(
        !outcome.verdict.is_sat(),
        "the flat family is unsatisfiable"
    );
    t.elapsed()
}

fn project(root: &Path, name: &str, files: &Files) -> PathBuf {
    let dir = root.join(name);
    write(&dir, files).expect("write the family's project");
    dir
}

fn median(mut xs: Vec<Option<Duration>>) -> Option<Duration> {
    xs.sort();
    xs[xs.len() / 2]
}

fn shown(d: Option<Duration>) -> String {
    d.map_or("limit".to_string(), |d| {
        format!("{:.0} ms", d.as_secs_f64() * 1e3)
    })
}

/// `check --no-cache --jobs N` of `dir`, median of 3 wall times.
fn check_jobs(dir: &Path, jobs: &str) -> Duration {
    let mut times: Vec<Duration> = (0..3)
        .map(|_| {
            let t = Instant::now();
            let out = Command::new(BIN)
                .args(["check", "--no-cache", "--quiet", "--jobs", jobs])
                .arg(dir)
                .output()
                .expect("run btltl");
            assert_eq!(out.status.code(), Some(0), "every spec holds");
            t.elapsed()
        })
        .collect();
    times.sort();
    times[1]
}

/// The engines' issue's `--jobs` floor: 40 specs on the tree-shaped
/// patrol(16), `--jobs 2` against `--jobs 1` on an idle machine (at least
/// 1.7x) and while two CPU-bound processes this bench starts itself run
/// (never slower).
fn jobs_on_a_busy_machine(root: &Path) {
    let dir = project(root, "patrol16-40-specs", &patrol_tree_with_specs(16, 39));
    let idle = [check_jobs(&dir, "1"), check_jobs(&dir, "2")];
    let busy: Vec<std::process::Child> = (0..2)
        .map(|_| {
            Command::new("sh")
                .args(["-c", "while :; do :; done"])
                .spawn()
                .expect("start a busy process")
        })
        .collect();
    let loaded = [check_jobs(&dir, "1"), check_jobs(&dir, "2")];
    for mut b in busy {
        let _ = b.kill();
        let _ = b.wait();
    }
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!();
    println!("| 40 specs on patrol(16), `check --no-cache` | --jobs 1 | --jobs 2 | speed-up |");
    println!("|---|---|---|---|");
    for (what, [one, two]) in [("idle", idle), ("two busy processes", loaded)] {
        println!(
            "| {what} | {:.0} ms | {:.0} ms | {:.2}x |",
            ms(one),
            ms(two),
            one.as_secs_f64() / two.as_secs_f64()
        );
    }
    println!();
}

fn main() {
    let root = std::env::temp_dir().join(format!("btltl-bench-families-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    // `cargo test --all-targets` runs this binary without `--bench`: there,
    // only the smallest members, once, as a check that they hold.
    if !std::env::args().any(|a| a == "--bench") {
        for (name, files) in [("patrol", patrol_tree(8)), ("sticky", sticky_tree(8))] {
            let dir = project(&root, &format!("{name}8"), &files);
            assert!(check(&dir).is_some(), "{name}(8) gave no verdict");
        }
        // (`flat` asserts the flat forms unsatisfiable.)
        flat(&families::patrol(8));
        flat(&families::sticky(8));
        println!(
            "families bench: patrol(8), sticky(8) hold as trees and their flat forms are unsatisfiable; run `cargo bench --bench families`"
        );
        let _ = std::fs::remove_dir_all(&root);
        return;
    }
    let max: usize = std::env::var("BTLTL_BENCH_FAMILY_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    println!("| family | n | tree through `check` (median of 3) | flat formula (`sat`) |");
    println!("|---|---|---|---|");
    for n in [8, 16, 32, 64].into_iter().filter(|&n| n <= max) {
        let members: [(&str, Files, String); 2] = [
            ("patrol", patrol_tree(n), families::patrol(n)),
            ("sticky", sticky_tree(n), families::sticky(n)),
        ];
        for (name, files, text) in members {
            let dir = project(&root, &format!("{name}{n}"), &files);
            let tree = median((0..3).map(|_| check(&dir)).collect());
            println!(
                "| {name} | {n} | {} | {:.1} ms |",
                shown(tree),
                flat(&text).as_secs_f64() * 1e3
            );
        }
    }

    jobs_on_a_busy_machine(&root);

    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("families through check");
    for n in [8, 16] {
        let patrol = project(&root, &format!("c-patrol{n}"), &patrol_tree(n));
        g.bench_function(format!("patrol({n})"), |b| b.iter(|| check(&patrol)));
        let sticky = project(&root, &format!("c-sticky{n}"), &sticky_tree(n));
        g.bench_function(format!("sticky({n})"), |b| b.iter(|| check(&sticky)));
    }
    g.finish();
    c.final_summary();
    let _ = std::fs::remove_dir_all(&root);
}
