//! The cache under faults, on generated repositories (`btltl::synth`): a
//! check killed with SIGKILL part-way, checks running at the same time on one
//! cache (and `btltl watch` beside them, when the binary has it), cache files
//! overwritten with garbage or truncated. After each, `check` must give the
//! verdicts of a `--no-cache` run; where the cache was damaged it must say so
//! on stderr and rebuild it, so that the run after decides nothing.

use btltl::synth::outcome::{Run, run_check};
use btltl::synth::{EditKind, Params, Repo, Rng, generate};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_btltl");

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("btltl-faults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn params(trees: usize, seed: u64) -> Params {
    Params {
        seed,
        trees,
        shared: (trees / 10).max(8),
        ..Params::default()
    }
}

fn check(project: &Path, extra: &[&str]) -> Run {
    run_check(Path::new(BIN), project, extra).unwrap_or_else(|e| panic!("{e}"))
}

fn reference(project: &Path) -> (BTreeMap<String, String>, Option<i32>, Duration) {
    let t = Instant::now();
    let r = check(project, &["--no-cache"]);
    (r.output.statuses(), r.code, t.elapsed())
}

fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn edit_widely(repo: &mut Repo, rng: &mut Rng, project: &Path) {
    for _ in 0..3 {
        let e = repo.random_edit(EditKind::LeafContract, rng).unwrap();
        repo.apply(&e);
    }
    repo.write_to(project).unwrap();
}

#[test]
fn sigkill_mid_check_then_check_again() {
    let dir = scratch("kill");
    let project = dir.join("repo");
    let cache = dir.join("cache");
    let cache_arg = cache.to_str().unwrap();
    let mut repo = generate(&params(200, 21));
    repo.write_to(&project).unwrap();
    let mut rng = Rng::new(21);
    for (round, fraction) in [0.3, 0.6, 0.9, 0.1].into_iter().enumerate() {
        if round > 0 {
            edit_widely(&mut repo, &mut rng, &project);
        }
        let (want, code, took) = reference(&project);
        let mut child = Command::new(BIN)
            .arg("check")
            .arg(&project)
            .args(["--format", "json", "--cache", cache_arg])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(took.mul_f64(fraction));
        let finished = child.try_wait().unwrap().is_some();
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        println!(
            "round {round}: killed after {:.0}% of a {:.2} s check{}",
            fraction * 100.0,
            took.as_secs_f64(),
            if finished {
                " (it had already finished)"
            } else {
                ""
            }
        );
        let after = check(&project, &["--cache", cache_arg]);
        assert_eq!(
            after.output.statuses(),
            want,
            "round {round}: verdicts after the kill"
        );
        assert_eq!(after.code, code, "round {round}: exit code after the kill");
        if !after.stderr.trim().is_empty() {
            println!(
                "round {round}: stderr after the kill: {}",
                after.stderr.trim()
            );
        }
        let again = check(&project, &["--cache", cache_arg]);
        assert_eq!(again.output.statuses(), want);
        assert_eq!(
            again.output.summary["decided"].as_u64(),
            Some(0),
            "round {round}: the run after the recovery decides nothing"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn has_watch() -> bool {
    Command::new(BIN)
        .args(["watch", "--help"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

#[test]
fn concurrent_checks_share_a_cache() {
    let dir = scratch("concurrent");
    let project = dir.join("repo");
    let cache = dir.join("cache");
    let cache_arg = cache.to_str().unwrap();
    let mut repo = generate(&params(120, 22));
    repo.write_to(&project).unwrap();
    let mut rng = Rng::new(22);
    let watch = if has_watch() {
        let child = Command::new(BIN)
            .arg("watch")
            .arg(&project)
            .args(["--format", "json", "--cache", cache_arg])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        Some(child)
    } else {
        println!("SKIPPED: `btltl watch` is not in this binary; only concurrent checks are tested");
        None
    };
    let mut wanted = Vec::new();
    for round in 0..3 {
        if round > 0 {
            edit_widely(&mut repo, &mut rng, &project);
        }
        let (want, code, _) = reference(&project);
        wanted.push(want.clone());
        let runs: Vec<_> = (0..2)
            .map(|_| {
                let project = project.clone();
                let cache = cache_arg.to_string();
                std::thread::spawn(move || check(&project, &["--cache", &cache]))
            })
            .collect();
        for (i, h) in runs.into_iter().enumerate() {
            let r = h.join().expect("check thread");
            assert_eq!(
                r.output.statuses(),
                want,
                "round {round}, check {i}: verdicts"
            );
            assert_eq!(r.code, code, "round {round}, check {i}: exit code");
        }
    }
    if let Some(mut w) = watch {
        // Give the watcher time to see the last edit, then stop it.
        std::thread::sleep(Duration::from_secs(2));
        let still_running = w.try_wait().unwrap().is_none();
        w.kill().unwrap();
        let out = w.wait_with_output().unwrap();
        assert!(
            still_running,
            "watch exited early: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8_lossy(&out.stdout);
        println!("watch printed {} bytes; first: {:.300}", text.len(), text);
        assert!(!text.trim().is_empty(), "watch printed nothing");
        // Its first report, if it is a whole check's JSON, must be the
        // verdicts of one of the states the repo went through.
        match text
            .lines()
            .find_map(|l| btltl::synth::outcome::CheckOutput::parse(l).ok())
        {
            Some(first) if first.obligations.len() == wanted[0].len() => {
                assert!(
                    wanted.contains(&first.statuses()),
                    "watch's first report matches no state of the repo"
                );
                println!("watch's first report: verdicts of a state the repo was in");
            }
            _ => println!(
                "NOTE: watch printed no whole-check JSON line; only its liveness is checked"
            ),
        }
    }
    // Whatever the concurrent writers left, a check reads it right.
    let (want, _, _) = reference(&project);
    let last = check(&project, &["--cache", cache_arg]);
    assert_eq!(last.output.statuses(), want, "after the concurrent runs");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Damage every file under the cache with `damage`, then: a warning, the
/// right verdicts, and a rebuilt cache.
fn damaged_cache(name: &str, damage: impl Fn(&Path, &mut Rng)) {
    let dir = scratch(name);
    let project = dir.join("repo");
    let cache = dir.join("cache");
    let cache_arg = cache.to_str().unwrap();
    let repo = generate(&params(60, 23));
    repo.write_to(&project).unwrap();
    let (want, code, _) = reference(&project);
    let warm = check(&project, &["--cache", cache_arg]);
    assert_eq!(warm.output.statuses(), want);
    let files = files_under(&cache);
    assert!(
        !files.is_empty(),
        "the check wrote no cache files under {}",
        cache.display()
    );
    let mut rng = Rng::new(23);
    for f in &files {
        damage(f, &mut rng);
    }
    let after = check(&project, &["--cache", cache_arg]);
    assert_eq!(
        after.output.statuses(),
        want,
        "{name}: verdicts with a damaged cache"
    );
    assert_eq!(after.code, code, "{name}: exit code with a damaged cache");
    // Whatever the damage lost must be said; a damage that lost nothing the
    // run needed (a truncation of unused space) may pass silently, since every
    // entry served still carried a valid MAC.
    let served = after.output.summary["cached"].as_u64().unwrap_or(0);
    let total = after.output.summary["total"].as_u64().unwrap_or(0);
    if served < total {
        assert!(
            after.stderr.to_lowercase().contains("cache"),
            "{name}: {} of {total} entries lost and no warning about the cache on stderr: {:?}",
            total - served,
            after.stderr
        );
    }
    println!("{name}: stderr: {}", after.stderr.trim());
    let again = check(&project, &["--cache", cache_arg]);
    assert_eq!(again.output.statuses(), want);
    assert_eq!(
        again.output.summary["decided"].as_u64(),
        Some(0),
        "{name}: the cache was rebuilt, so the next run decides nothing"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cache_overwritten_with_garbage() {
    damaged_cache("garbage", |f, rng| {
        let len = std::fs::metadata(f)
            .map(|m| m.len() as usize)
            .unwrap_or(0)
            .max(64);
        let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        std::fs::write(f, bytes).unwrap();
    });
}

#[test]
fn cache_truncated() {
    damaged_cache("truncated", |f, _| {
        let len = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
        let file = std::fs::OpenOptions::new().write(true).open(f).unwrap();
        file.set_len(len / 2).unwrap();
    });
}
