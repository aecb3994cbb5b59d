//! The cache at real scale (issue 14): a cold `btltl check` with the default
//! cache against `--no-cache` on trees whose behaviors are large shared
//! formula graphs.
//!
//! | input | bar |
//! |---|---|
//! | a nested `<Sequence>` (BT.CPP's memory Sequence) of depth 100, 200, 400 | cold with the cache within 1.5× of `--no-cache` in wall time, within 2× in peak RSS; the cache folder under 10 MB |
//! | a generated tree of the elsabot kind (nested memory Sequences and Fallbacks of `BlackboardCheck` decorators and actions) | the same |
//!
//! `cargo bench --bench cache_scale` prints each measurement against its bar
//! (never asserted: timing is reported, not tested). Under `cargo test` the
//! binary checks the smallest input only: both runs give the same verdicts and
//! the cache folder stays under 10 MB (sizes, not times).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");

/// One `btltl check` of `dir`: wall time, peak RSS (bytes), exit code and
/// the JSON report.
// (The child is reaped by `wait4`, which also gives its own peak RSS; the
// lint does not see that call.)
#[allow(clippy::zombie_processes)]
fn check(dir: &Path, args: &[&str]) -> (Duration, u64, Option<i32>, String) {
    let start = Instant::now();
    let child = Command::new(BIN)
        .arg("check")
        .arg(dir)
        .args(["--format", "json", "--timeout", "300"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run btltl");
    let pid = child.id() as libc::pid_t;
    let mut stdout = child.stdout.expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).ok();
        s
    });
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value, and wait4 writes into
    // the two locals only.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, once.
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(waited, pid, "wait4");
    let wall = start.elapsed();
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    // (ru_maxrss is in KiB on Linux.)
    let rss = usage.ru_maxrss as u64 * 1024;
    (wall, rss, code, reader.join().unwrap_or_default())
}

/// Each obligation's id and status, from a JSON report.
fn statuses(json: &str) -> Vec<(String, String)> {
    let v: serde_json::Value = serde_json::from_str(json.lines().next().unwrap_or("{}"))
        .unwrap_or(serde_json::Value::Null);
    v["obligations"]
        .as_array()
        .map(|obs| {
            obs.iter()
                .map(|o| {
                    (
                        o["id"].as_str().unwrap_or_default().to_string(),
                        o["status"].as_str().unwrap_or_default().to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

fn folder_size(dir: &Path) -> u64 {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .map(|e| match e.metadata() {
            Ok(m) if m.is_dir() => folder_size(&e.path()),
            Ok(m) => m.len(),
            Err(_) => 0,
        })
        .sum()
}

/// A project of one tree and one spec `G (p | !p)`.
fn project(dir: &Path, body: &str, contracts: &str) {
    std::fs::create_dir_all(dir).expect("bench dir");
    std::fs::write(
        dir.join("tree.xml"),
        format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"Main\">{body}</BehaviorTree></root>"),
    )
    .expect("tree.xml");
    std::fs::write(
        dir.join("btltl.toml"),
        format!(
            "[project]\ntrees = [\"tree.xml\"]\n\n{contracts}\n[[specs]]\nname = \"s\"\n\
             tree = \"Main\"\nformula = \"G (p | !p)\"\n"
        ),
    )
    .expect("btltl.toml");
}

/// `<Sequence><L0/><Sequence><L1/>...<A/></Sequence>...</Sequence>`.
fn nested(dir: &Path, depth: usize) {
    let body: String = (0..depth)
        .map(|i| format!("<Sequence><L{i}/>"))
        .collect::<String>()
        + "<A/>"
        + &"</Sequence>".repeat(depth);
    project(
        dir,
        &body,
        "[contracts.A]\nsuccess = \"p\"\nfailure = \"!p\"\n",
    );
}

/// A tree of the kind of `rshorton/elsabot_bt`'s game trees (generated, not
/// copied): memory Sequences and Fallbacks, `depth` levels, each level a
/// `BlackboardCheckString` guard over the next level and a few actions.
fn elsabot_like(dir: &Path, depth: usize) {
    fn level(out: &mut String, depth: usize, at: usize) {
        let (open, close) = if at.is_multiple_of(2) {
            ("<Sequence>", "</Sequence>")
        } else {
            ("<Fallback>", "</Fallback>")
        };
        out.push_str(open);
        out.push_str(&format!("<Say{at}/>"));
        if at < depth {
            out.push_str(&format!(
                "<BlackboardCheckString value_A=\"{{state}}\" value_B=\"s{at}\" \
                 return_on_mismatch=\"FAILURE\">"
            ));
            level(out, depth, at + 1);
            out.push_str("</BlackboardCheckString>");
        }
        out.push_str(&format!("<Move{at}/><A/>"));
        out.push_str(close);
    }
    let mut body = String::new();
    level(&mut body, depth, 0);
    let mut contracts = String::from("[contracts.A]\nsuccess = \"p\"\nfailure = \"!p\"\n\n");
    for at in 0..=depth {
        contracts.push_str(&format!(
            "[contracts.Say{at}]\nsuccess = \"said{at}\"\nguarantee = \"F said{at}\"\n\n\
             [contracts.Move{at}]\nsuccess = \"at{at}\"\nfailure = \"stuck{at} & !at{at}\"\n\
             guarantee = \"F (at{at} | stuck{at})\"\n\n"
        ));
    }
    project(dir, &body, &contracts);
}

fn main() {
    let base = std::env::temp_dir().join(format!("btltl-bench-cache-{}", std::process::id()));
    let benching = std::env::args().any(|a| a == "--bench");
    let mut cases: Vec<(String, PathBuf)> = Vec::new();
    let depths: &[usize] = if benching { &[100, 200, 400] } else { &[100] };
    for &d in depths {
        let dir = base.join(format!("nested-{d}"));
        nested(&dir, d);
        cases.push((format!("nested Sequence, depth {d}"), dir));
    }
    if benching {
        let dir = base.join("elsabot-like");
        elsabot_like(&dir, 14);
        cases.push(("elsabot-like, 14 levels".into(), dir));
    }
    println!("\n== the cache at scale: cold check with the default cache against --no-cache ==");
    println!(
        "{:<28} {:>10} {:>10} {:>6} {:>9} {:>9} {:>6} {:>9}  bars: 1.5x wall, 2x RSS, 10 MB",
        "input", "no-cache", "cache", "wall", "RSS nc", "RSS c", "RSS", "folder"
    );
    for (what, dir) in &cases {
        let cache = dir.join(".btltl");
        let _ = std::fs::remove_dir_all(&cache);
        let (plain_wall, plain_rss, plain_code, plain) = check(dir, &["--no-cache"]);
        let (wall, rss, code, cached) = check(dir, &[]);
        let size = folder_size(&cache);
        let wall_ratio = wall.as_secs_f64() / plain_wall.as_secs_f64();
        let rss_ratio = rss as f64 / plain_rss as f64;
        println!(
            "{what:<28} {:>8.0}ms {:>8.0}ms {:>5.2}x {:>7}MB {:>7}MB {:>5.2}x {:>7.2}MB  exit {plain_code:?}/{code:?}",
            plain_wall.as_secs_f64() * 1e3,
            wall.as_secs_f64() * 1e3,
            wall_ratio,
            plain_rss >> 20,
            rss >> 20,
            rss_ratio,
            size as f64 / (1 << 20) as f64,
        );
        // Sizes and verdicts, not times, are what a test may assert.
        assert_eq!(statuses(&plain), statuses(&cached), "{what}: verdicts");
        assert_eq!(plain_code, code, "{what}: exit codes");
        assert!(size < 10 << 20, "{what}: a cache folder of {size} bytes");
    }
    let _ = std::fs::remove_dir_all(&base);
}
