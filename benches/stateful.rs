//! Whole-process `btltl check` on stateful trees: the floors of the exact
//! state issue.
//!
//! | measurement | floor |
//! |---|---|
//! | `fixtures/nav2_navigator` (Nav2's NavigateToPose), cold | < 1 s |
//! | a generated 2,000-node tree of memory Sequence/Fallback, Retry and RecoveryNode nodes, one liveness spec, cold | < 5 s |
//! | `fixtures/mars_rover` (reactive), cold | < 50 ms |
//!
//! `cargo bench --bench stateful` prints the medians against the floors
//! (never asserted: timing is reported, not tested), then criterion's
//! measurements. `BTLTL_BENCH_KEEP=1` keeps the generated project.

use criterion::Criterion;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");

/// `btltl check DIR --no-cache`: wall time and exit code.
fn check(dir: &Path) -> (Duration, Option<i32>) {
    let t = Instant::now();
    let out = Command::new(BIN)
        .arg("check")
        .arg(dir)
        .args(["--no-cache", "--quiet", "--timeout", "300"])
        .stdout(std::process::Stdio::null())
        .output()
        .expect("run btltl");
    (t.elapsed(), out.status.code())
}

/// A deterministic generator (a 64-bit LCG): the same tree every run.
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) as usize) % n
    }
}

/// Eight action types, each with its own success and error propositions.
const ACTIONS: usize = 8;

/// A subtree of `depth` levels: memory Sequences and Fallbacks,
/// `RetryUntilSuccessful` and `RecoveryNode` over actions; `count` counts
/// the nodes written.
fn subtree(rng: &mut Lcg, depth: usize, count: &mut usize, out: &mut String) {
    *count += 1;
    if depth == 0 {
        out.push_str(&format!("<Act{}/>", rng.below(ACTIONS)));
        return;
    }
    let (open, close, children) = match rng.below(6) {
        0 | 1 => ("<Sequence>".to_string(), "</Sequence>", 2 + rng.below(3)),
        2 => ("<Fallback>".to_string(), "</Fallback>", 2 + rng.below(2)),
        3 => (
            "<RetryUntilSuccessful num_attempts=\"3\">".to_string(),
            "</RetryUntilSuccessful>",
            1,
        ),
        _ => (
            format!("<RecoveryNode number_of_retries=\"{}\">", 1 + rng.below(3)),
            "</RecoveryNode>",
            2,
        ),
    };
    out.push_str(&open);
    for _ in 0..children {
        subtree(rng, depth - 1, count, out);
    }
    out.push_str(close);
}

/// The generated project: a root `Sequence` of subtrees until 2,000 nodes;
/// actions that eventually succeed while they run and fail only on their
/// error; the environment "errors eventually stop"; the liveness spec "the
/// tree eventually completes".
fn stateful_project(dir: &Path) -> usize {
    let mut rng = Lcg(12);
    let mut count = 1;
    let mut body = String::new();
    while count < 2000 {
        subtree(&mut rng, 5, &mut count, &mut body);
    }
    let xml = format!(
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Big\">\n<BehaviorTree ID=\"Big\">\
         <Sequence>{body}</Sequence></BehaviorTree>\n</root>\n"
    );
    let mut toml = String::from("[project]\ntrees = [\"tree.xml\"]\n\n");
    for k in 0..ACTIONS {
        toml.push_str(&format!(
            "[contracts.Act{k}]\nsuccess = \"done{k}\"\nfailure = \"error{k} & !done{k}\"\n\
             guarantee = \"F done{k}\"\n\n"
        ));
    }
    let errors: Vec<String> = (0..ACTIONS).map(|k| format!("error{k}")).collect();
    toml.push_str(&format!(
        "[environments.errors-stop]\nguarantee = \"F G !({})\"\n\n",
        errors.join(" | ")
    ));
    toml.push_str(
        "[[specs]]\nname = \"completes\"\ntree = \"Big\"\nenvironment = \"errors-stop\"\n\
         formula = \"F (\\\"Big:success\\\" | \\\"Big:failure\\\")\"\n",
    );
    std::fs::create_dir_all(dir).expect("bench dir");
    std::fs::write(dir.join("tree.xml"), xml).expect("tree.xml");
    std::fs::write(dir.join("btltl.toml"), toml).expect("btltl.toml");
    count
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(name)
}

fn median(mut xs: Vec<(Duration, Option<i32>)>) -> (Duration, Option<i32>) {
    xs.sort_by_key(|x| x.0);
    xs[xs.len() / 2]
}

fn main() {
    let dir = std::env::temp_dir().join(format!("btltl-bench-stateful-{}", std::process::id()));
    let nodes = stateful_project(&dir);
    // `cargo test --all-targets` runs this binary without `--bench`: the
    // generated project is checked to exist and the timing is left out.
    if !std::env::args().any(|a| a == "--bench") {
        println!("stateful bench: {nodes} nodes generated; run `cargo bench --bench stateful`");
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    let cases: [(&str, PathBuf, f64); 3] = [
        ("nav2_navigator, cold", fixture("nav2_navigator"), 1.0),
        ("2,000-node stateful tree, cold", dir.clone(), 5.0),
        ("mars_rover, cold", fixture("mars_rover"), 0.05),
    ];
    println!("\n== stateful floors (median wall of 3 runs; generated tree: {nodes} nodes) ==");
    for (what, path, floor) in &cases {
        let (d, code) = median((0..3).map(|_| check(path)).collect());
        let verdict = if d.as_secs_f64() < *floor {
            "meets the floor"
        } else {
            "MISSES the floor"
        };
        println!(
            "{what:<34} {:10.1} ms  exit {code:?}  floor < {} ms: {verdict}",
            d.as_secs_f64() * 1000.0,
            floor * 1000.0
        );
    }
    println!();
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(1))
        .configure_from_args();
    {
        let mut g = c.benchmark_group("stateful");
        for (what, path, _) in &cases {
            g.bench_function(*what, |b| b.iter(|| check(path)));
        }
        g.finish();
    }
    c.final_summary();
    // (`BTLTL_BENCH_KEEP=1` keeps the generated project, to look at it.)
    if std::env::var_os("BTLTL_BENCH_KEEP").is_some() {
        println!("generated project kept in {}", dir.display());
    } else {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
