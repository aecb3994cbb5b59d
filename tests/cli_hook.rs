//! `btltl hook install` in throw-away git repositories: a fresh install, an
//! existing hook refused / chained / replaced, idempotence, `core.hooksPath`,
//! and a commit that the installed hook blocks because a spec fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const TREE: &str = r#"<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <IsReady/>
      <Work/>
    </ReactiveSequence>
  </BehaviorTree>
</root>
"#;

fn manifest(formula: &str) -> String {
    format!(
        r#"[project]
trees = ["tree.xml"]

[contracts.IsReady]
condition = "ready"

[contracts.Work]
success = "done"
guarantee = "F done"

[[specs]]
name = "s"
tree = "Main"
formula = "{formula}"
"#
    )
}

const HOLDS: &str = "G(ready -> F(done | !ready))";
const FAILS: &str = "G !done";

/// git, isolated from the user's and the system's configuration (which may set
/// `core.hooksPath` or signing).
fn git(dir: &Path, args: &[&str]) -> Output {
    Command::new("git")
        .args(args)
        .current_dir(dir)
        .env("GIT_CONFIG_GLOBAL", "/dev/null")
        .env("GIT_CONFIG_NOSYSTEM", "1")
        .env("GIT_AUTHOR_NAME", "t")
        .env("GIT_AUTHOR_EMAIL", "t@example.org")
        .env("GIT_COMMITTER_NAME", "t")
        .env("GIT_COMMITTER_EMAIL", "t@example.org")
        .output()
        .expect("git runs")
}

fn have_git() -> bool {
    Command::new("git").arg("--version").output().is_ok()
}

/// A fresh repository holding a project whose spec holds.
fn repo(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-hook-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    assert!(git(&dir, &["init", "-q"]).status.success());
    std::fs::write(dir.join("tree.xml"), TREE).unwrap();
    std::fs::write(dir.join("btltl.toml"), manifest(HOLDS)).unwrap();
    dir
}

fn install(dir: &Path, flags: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(["hook", "install"])
        .args(flags)
        .current_dir(dir)
        .env("GIT_CONFIG_GLOBAL", "/dev/null")
        .env("GIT_CONFIG_NOSYSTEM", "1")
        .output()
        .expect("run btltl")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(p).unwrap().permissions().mode() & 0o111 == 0o111
}

/// Run the installed hook as git would: from the top level, by path.
fn run_hook(dir: &Path) -> Output {
    Command::new(".git/hooks/pre-commit")
        .current_dir(dir)
        .env("GIT_CONFIG_GLOBAL", "/dev/null")
        .env("GIT_CONFIG_NOSYSTEM", "1")
        .output()
        .expect("run the hook")
}

const FOREIGN: &str = "#!/bin/sh\necho ran > foreign-hook-ran\n";

fn foreign_hook(dir: &Path) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let hook = dir.join(".git/hooks/pre-commit");
    std::fs::create_dir_all(hook.parent().unwrap()).unwrap();
    std::fs::write(&hook, FOREIGN).unwrap();
    std::fs::set_permissions(&hook, std::fs::Permissions::from_mode(0o755)).unwrap();
    hook
}

#[test]
fn fresh_install_is_executable_and_idempotent() {
    if !have_git() {
        eprintln!("git is not installed: skipped");
        return;
    }
    let dir = repo("fresh");
    let out = install(&dir, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let hook = dir.join(".git/hooks/pre-commit");
    let script = std::fs::read_to_string(&hook).unwrap();
    assert!(script.starts_with("#!/bin/sh\n"));
    assert!(script.contains("check --quiet"), "{script}");
    assert!(is_executable(&hook));
    let run = run_hook(&dir);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stdout));

    let again = install(&dir, &[]);
    assert_eq!(again.status.code(), Some(0), "{}", text(&again.stderr));
    assert!(text(&again.stdout).contains("already installed"));
    assert_eq!(std::fs::read_to_string(&hook).unwrap(), script);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_existing_hook_is_refused_then_chained() {
    if !have_git() {
        return;
    }
    let dir = repo("chain");
    let hook = foreign_hook(&dir);
    let out = install(&dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains(".git/hooks/pre-commit"), "{err}");
    assert!(err.contains("--chain") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read_to_string(&hook).unwrap(), FOREIGN);

    let out = install(&dir, &["--chain"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("pre-commit.btltl-chained"));
    let chained = dir.join(".git/hooks/pre-commit.btltl-chained");
    assert_eq!(std::fs::read_to_string(&chained).unwrap(), FOREIGN);
    // Both run: the old hook leaves its marker, btltl's check decides.
    let run = run_hook(&dir);
    assert_eq!(run.status.code(), Some(0), "{}", text(&run.stderr));
    assert!(dir.join("foreign-hook-ran").exists());
    std::fs::remove_file(dir.join("foreign-hook-ran")).unwrap();
    std::fs::write(dir.join("btltl.toml"), manifest(FAILS)).unwrap();
    let run = run_hook(&dir);
    assert_eq!(run.status.code(), Some(1), "{}", text(&run.stdout));
    assert!(dir.join("foreign-hook-ran").exists());

    // A failing chained hook stops the commit before btltl runs.
    std::fs::write(&chained, "#!/bin/sh\nexit 7\n").unwrap();
    assert_eq!(run_hook(&dir).status.code(), Some(7));
    // Installing again is idempotent, also with --chain.
    let again = install(&dir, &["--chain"]);
    assert_eq!(again.status.code(), Some(0));
    assert!(text(&again.stdout).contains("already installed"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn force_replaces_and_keeps_a_copy() {
    if !have_git() {
        return;
    }
    let dir = repo("force");
    let hook = foreign_hook(&dir);
    let out = install(&dir, &["--force"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let said = text(&out.stdout);
    assert!(said.contains("replaced"), "{said}");
    let script = std::fs::read_to_string(&hook).unwrap();
    assert!(script.contains("check --quiet"));
    let copy = dir.join(".git/hooks/pre-commit.btltl-replaced");
    assert_eq!(std::fs::read_to_string(copy).unwrap(), FOREIGN);
    let run = run_hook(&dir);
    assert_eq!(run.status.code(), Some(0));
    assert!(
        !dir.join("foreign-hook-ran").exists(),
        "the old hook no longer runs"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn core_hooks_path_is_respected_and_no_manifest_is_refused() {
    if !have_git() {
        return;
    }
    let dir = repo("hookspath");
    assert!(
        git(&dir, &["config", "core.hooksPath", "my-hooks"])
            .status
            .success()
    );
    let out = install(&dir, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(dir.join("my-hooks/pre-commit").is_file());
    assert!(!dir.join(".git/hooks/pre-commit").exists());

    std::fs::remove_file(dir.join("btltl.toml")).unwrap();
    let bare = std::env::temp_dir().join(format!("btltl-hook-{}-none", std::process::id()));
    let _ = std::fs::remove_dir_all(&bare);
    std::fs::create_dir_all(&bare).unwrap();
    assert!(git(&bare, &["init", "-q"]).status.success());
    let out = install(&bare, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no btltl.toml"));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&bare);
}

#[test]
fn the_installed_hook_blocks_a_commit_whose_spec_fails() {
    if !have_git() {
        return;
    }
    let dir = repo("commit");
    let out = install(&dir, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(git(&dir, &["add", "."]).status.success());
    let ok = git(&dir, &["commit", "-q", "-m", "holds"]);
    assert!(ok.status.success(), "{}", text(&ok.stderr));

    std::fs::write(dir.join("btltl.toml"), manifest(FAILS)).unwrap();
    assert!(git(&dir, &["add", "."]).status.success());
    let blocked = git(&dir, &["commit", "-q", "-m", "fails"]);
    assert!(!blocked.status.success(), "the commit went through");
    // git sends a hook's standard output to its standard error.
    let said = text(&blocked.stdout) + &text(&blocked.stderr);
    assert!(said.contains("FAILS") && said.contains("spec:s"), "{said}");
    let count = git(&dir, &["rev-list", "--count", "HEAD"]);
    assert_eq!(text(&count.stdout).trim(), "1");

    // A linked worktree shares the hooks: installing from it finds btltl's.
    let linked = dir.with_extension("linked");
    let _ = std::fs::remove_dir_all(&linked);
    let add = git(&dir, &["worktree", "add", "-q", linked.to_str().unwrap()]);
    assert!(add.status.success(), "{}", text(&add.stderr));
    let out = install(&linked, &[]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("already installed"),
        "{}",
        text(&out.stdout)
    );
    // ... and blocks a failing commit there too (the hook checks that worktree).
    std::fs::write(linked.join("btltl.toml"), manifest(FAILS)).unwrap();
    assert!(git(&linked, &["add", "."]).status.success());
    assert!(
        !git(&linked, &["commit", "-q", "-m", "fails"])
            .status
            .success()
    );
    let _ = std::fs::remove_dir_all(&linked);
    let _ = std::fs::remove_dir_all(&dir);
}
