//! `btltl watch` on a temporary copy of fixtures/mars_rover: the first check,
//! then only what an edit changes; bad input is reported and watching goes on;
//! Ctrl-C ends it with exit 0.

mod common;
use common::copy_dir;

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

/// Generous: the machine may be busy; nothing here measures time.
const WAIT: Duration = Duration::from_secs(120);

fn rover_copy(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-watch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mars_rover"),
        &dir,
    );
    dir
}

/// Replace `file` at once (write beside it, rename), so that no check can see
/// it half written.
fn replace(file: &Path, text: &str) {
    let tmp = file.with_extension("tmp");
    std::fs::write(&tmp, text).unwrap();
    std::fs::rename(&tmp, file).unwrap();
}

fn edit(file: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.contains(from), "{from} not in {}", file.display());
    replace(file, &text.replacen(from, to, 1));
}

struct Watch {
    child: Child,
    lines: Receiver<String>,
}

impl Watch {
    fn start(dir: &Path, args: &[&str]) -> Watch {
        let mut child = Command::new(env!("CARGO_BIN_EXE_btltl"))
            .arg("watch")
            .arg(dir)
            .args(["--no-cache"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("start btltl watch");
        let out = child.stdout.take().unwrap();
        let (tx, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Watch { child, lines }
    }

    fn line(&self) -> String {
        self.lines
            .recv_timeout(WAIT)
            .expect("btltl watch printed nothing more")
    }

    /// The next JSON object that reports something: a change or an error (an
    /// edit seen as two events may give a re-check with nothing new first).
    fn next_news(&self) -> Value {
        loop {
            let v: Value = serde_json::from_str(&self.line()).expect("one JSON object a line");
            let quiet = v["errors"].is_null()
                && v["changed"].as_array().is_some_and(|c| c.is_empty())
                && v["gone"].as_array().is_some_and(|g| g.is_empty());
            if !quiet {
                return v;
            }
        }
    }
}

impl Watch {
    /// The exit code, once the process has ended by itself.
    fn exit_code(&mut self) -> Option<i32> {
        let deadline = std::time::Instant::now() + WAIT;
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.code();
            }
            assert!(
                std::time::Instant::now() < deadline,
                "btltl watch did not end"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn ids(v: &Value) -> Vec<String> {
    v["changed"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["id"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn json_rechecks_print_only_what_changed_and_survive_bad_input() {
    let dir = rover_copy("json");
    let w = Watch::start(&dir, &["--format", "json"]);
    let first: Value = serde_json::from_str(&w.line()).unwrap();
    assert_eq!(first["run"], 0);
    // The first check: every obligation is new.
    let all = ids(&first);
    assert_eq!(
        all.len() as u64,
        first["summary"]["total"].as_u64().unwrap()
    );
    assert!(first["changed"][0]["was"].is_null());

    // Files no pattern can match are not watched: no re-check (which would
    // be run 1, with nothing changed). The pause lets one happen if it would.
    std::fs::create_dir_all(dir.join("build/deep")).unwrap();
    std::fs::write(dir.join("build/deep/other.toml"), "x = 1\n").unwrap();
    std::fs::write(dir.join("build/deep/other.xml"), "<root/>\n").unwrap();
    std::thread::sleep(Duration::from_millis(800));

    // SendData never sends: the fixed rover no longer satisfies `F sent`.
    edit(
        &dir.join("btltl.toml"),
        "guarantee = \"F(sent & !data)\"",
        "guarantee = \"G !sent\"",
    );
    let v = w.next_news();
    assert_eq!(v["run"], 1, "{v}");
    let changed = ids(&v);
    assert!(changed.contains(&"spec:rover-fixed".to_string()), "{v}");
    let o = v["changed"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "spec:rover-fixed")
        .unwrap();
    assert_eq!(
        (&o["status"], &o["was"]),
        (&"fails".into(), &"holds".into())
    );
    // Unchanged ones are not printed: the rover failed before and still does;
    // the contracts and the refinement are untouched.
    for id in [
        "spec:rover",
        "contract:Analyse",
        "refinement:G refines GetData",
    ] {
        assert!(!changed.contains(&id.to_string()), "{id} printed: {v}");
    }
    assert_eq!(
        v["unchanged"].as_u64().unwrap() + changed.len() as u64,
        all.len() as u64
    );

    // A contract file that does not parse: the error, and watching goes on.
    let contracts = dir.join("contracts/get_data.toml");
    let good = std::fs::read_to_string(&contracts).unwrap();
    replace(&contracts, &format!("{good}\n[contracts.Broken\n"));
    let v = w.next_news();
    let errors = v["errors"].as_array().expect("errors");
    assert!(
        errors.iter().any(|e| e["file"]
            .as_str()
            .is_some_and(|f| f.ends_with("get_data.toml"))
            && e["line"].is_u64()),
        "{v}"
    );

    // Still watching: a contract edit in that file is seen, and compared with
    // the last good check.
    replace(
        &contracts,
        &good.replacen("guarantee = \"F holding\"", "guarantee = \"G !holding\"", 1),
    );
    let v = w.next_news();
    let changed = ids(&v);
    assert_eq!(
        changed,
        vec!["refinement:G refines GetData".to_string()],
        "{v}"
    );
    assert!(v["errors"].is_null());

    // The contracts folder removed (bad input: the refinement's environment
    // is gone), then made again: its new files are seen.
    std::fs::remove_dir_all(dir.join("contracts")).unwrap();
    let v = w.next_news();
    assert!(v["errors"].is_array(), "{v}");
    std::fs::create_dir_all(dir.join("contracts")).unwrap();
    replace(&contracts, &good);
    let v = w.next_news();
    assert!(v["errors"].is_null(), "{v}");
    let o = &v["changed"][0];
    assert_eq!(o["id"], "refinement:G refines GetData", "{v}");
    assert_eq!(
        (&o["status"], &o["was"]),
        (&"holds".into(), &"fails".into())
    );
    assert_eq!(v["changed"].as_array().unwrap().len(), 1, "{v}");
    drop(w);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn text_rechecks_and_the_limit() {
    let dir = rover_copy("text");
    let mut w = Watch::start(&dir, &["--max-rechecks", "1"]);
    loop {
        if w.line().contains("obligations:") {
            break;
        }
    }
    edit(
        &dir.join("btltl.toml"),
        "guarantee = \"F(sent & !data)\"",
        "guarantee = \"G !sent\"",
    );
    let mut printed = Vec::new();
    loop {
        let line = w.line();
        let done = line.starts_with("re-checked in");
        printed.push(line);
        if done {
            break;
        }
    }
    let text = printed.join("\n");
    assert!(text.contains("FAILS    spec:rover-fixed"), "{text}");
    assert!(text.contains("(was holds)"), "{text}");
    assert!(
        !text.contains("spec:rover "),
        "unchanged, yet printed: {text}"
    );
    assert!(
        !text.contains("contract:"),
        "unchanged, yet printed: {text}"
    );
    assert!(text.contains("changed, "), "{text}");
    // One re-check was allowed: it ends by itself, with exit 0.
    assert_eq!(w.exit_code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn ctrl_c_exits_zero() {
    let dir = rover_copy("sigint");
    let mut w = Watch::start(&dir, &["--format", "json"]);
    let _ = w.line();
    let pid = w.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-INT", &pid])
            .status()
            .unwrap()
            .success()
    );
    assert_eq!(w.exit_code(), Some(0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_included_file_outside_the_patterns_is_watched_too() {
    let dir = rover_copy("include");
    // G's file moves out of `trees/` (the only pattern) and is included by
    // the rover's file instead.
    std::fs::create_dir_all(dir.join("lib")).unwrap();
    std::fs::rename(dir.join("trees/get_data.xml"), dir.join("lib/get_data.xml")).unwrap();
    edit(
        &dir.join("trees/rover.xml"),
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"MarsRoverFixed\">",
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"MarsRoverFixed\">\n  <include path=\"../lib/get_data.xml\"/>",
    );
    let w = Watch::start(&dir, &["--format", "json"]);
    let first: Value = serde_json::from_str(&w.line()).unwrap();
    assert_eq!(first["run"], 0, "{first}");
    assert!(first["errors"].is_null(), "the include is read: {first}");
    let id = "refinement:G refines GetData";
    let before = first["changed"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == id)
        .unwrap_or_else(|| panic!("{id} in {first}"))["status"]
        .clone();
    // Without Analyse, G's success no longer equals GetData's.
    edit(
        &dir.join("lib/get_data.xml"),
        "<Action ID=\"Analyse\"/>",
        "",
    );
    let v = w.next_news();
    let o = v["changed"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == id)
        .unwrap_or_else(|| panic!("{id} re-checked after the included file changed: {v}"));
    assert_eq!((&o["was"], &o["status"]), (&before, &"fails".into()), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The status of `id` in a report, if the report lists it as changed.
fn changed_status(v: &Value, id: &str) -> Option<String> {
    v["changed"]
        .as_array()?
        .iter()
        .find(|o| o["id"] == id)
        .and_then(|o| o["status"].as_str().map(str::to_string))
}

/// Read reports until `id` is listed with `status` (a deleted project gives
/// bad-input reports first; an edit may be seen as two events).
fn until_status(w: &Watch, id: &str, status: &str) -> Value {
    loop {
        let v: Value = serde_json::from_str(&w.line()).expect("one JSON object a line");
        if changed_status(&v, id).as_deref() == Some(status) {
            return v;
        }
    }
}

#[test]
fn a_project_folder_deleted_and_made_again_or_moved_away_and_back_is_still_watched() {
    let dir = rover_copy("replaced");
    let w = Watch::start(&dir, &["--format", "json"]);
    let first: Value = serde_json::from_str(&w.line()).unwrap();
    assert_eq!(
        changed_status(&first, "spec:rover-fixed").as_deref(),
        Some("holds")
    );
    // `rm -rf` and a fresh copy: the old folder's watch is gone with it.
    std::fs::remove_dir_all(&dir).unwrap();
    copy_dir(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mars_rover"),
        &dir,
    );
    edit(
        &dir.join("btltl.toml"),
        "guarantee = \"F(sent & !data)\"",
        "guarantee = \"G !sent\"",
    );
    until_status(&w, "spec:rover-fixed", "fails");
    // Renamed away and back at once: same folder, same identity.
    let away = dir.with_extension("away");
    std::fs::rename(&dir, &away).unwrap();
    std::fs::rename(&away, &dir).unwrap();
    edit(
        &dir.join("btltl.toml"),
        "guarantee = \"G !sent\"",
        "guarantee = \"F(sent & !data)\"",
    );
    until_status(&w, "spec:rover-fixed", "holds");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `git checkout` of another branch replaces the manifest (git unlinks and
/// writes it anew) and adds a file the first branch lacks: the next report
/// has the other branch's verdicts, and checking the first branch out again
/// (which deletes that file) brings its verdicts back.
#[test]
fn a_git_checkout_of_another_branch_is_rechecked() {
    let git_found = Command::new("git").arg("--version").output().is_ok();
    if !git_found {
        eprintln!("SKIPPED a_git_checkout_of_another_branch_is_rechecked: no `git` on PATH");
        return;
    }
    let dir = rover_copy("checkout");
    let git = |args: &[&str]| {
        let out = Command::new("git")
            .args([
                "-c",
                "user.name=btltl",
                "-c",
                "user.email=btltl@example.invalid",
            ])
            .args(["-c", "commit.gpgsign=false"])
            .args(args)
            .current_dir(&dir)
            .output()
            .expect("git runs");
        assert!(out.status.success(), "git {args:?}: {out:?}");
    };
    git(&["init", "-q"]);
    git(&["add", "-A"]);
    git(&["commit", "-q", "-m", "rover"]);
    // (Whatever this git's default branch is called.)
    git(&["branch", "-M", "main"]);
    git(&["checkout", "-q", "-b", "broken"]);
    edit(
        &dir.join("btltl.toml"),
        "guarantee = \"F(sent & !data)\"",
        "guarantee = \"G !sent\"",
    );
    std::fs::write(dir.join("NOTES.txt"), "only on this branch\n").unwrap();
    git(&["add", "-A"]);
    git(&["commit", "-q", "-m", "broken"]);
    git(&["checkout", "-q", "main"]);

    let w = Watch::start(&dir, &["--format", "json"]);
    let first: Value = serde_json::from_str(&w.line()).unwrap();
    assert_eq!(
        changed_status(&first, "spec:rover-fixed").as_deref(),
        Some("holds")
    );
    git(&["checkout", "-q", "broken"]);
    until_status(&w, "spec:rover-fixed", "fails");
    git(&["checkout", "-q", "main"]);
    until_status(&w, "spec:rover-fixed", "holds");
    let _ = std::fs::remove_dir_all(&dir);
}
