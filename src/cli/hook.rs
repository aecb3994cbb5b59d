//! `btltl hook install`: a git pre-commit hook that runs `btltl check --quiet`
//! on the repository's manifest and so blocks a commit unless every obligation
//! holds.
//!
//! The hooks folder is whatever `git rev-parse --git-path hooks` says, so
//! `core.hooksPath` and linked worktrees work. An existing hook is never
//! replaced silently: without a flag the install is refused (exit 2); `--chain`
//! moves it to `pre-commit.btltl-chained`, which btltl's hook runs first;
//! `--force` replaces it, keeping a copy. btltl's own hook is recognised by a
//! marker line, so installing twice is "already installed".
//!
//! The hook calls the executable that installed it, by absolute path, and
//! `btltl` on `PATH` when that file is gone: git often runs hooks with a
//! reduced `PATH` (GUI clients), where a bare `btltl` would not be found.

use super::{errln, outln};
use crate::read::manifest::Manifest;
use crate::report::exit;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The line that marks a hook as btltl's.
const MARKER: &str = "# btltl-pre-commit-hook (installed by `btltl hook install`)";

/// The name the existing hook is moved to by `--chain`.
pub const CHAINED: &str = "pre-commit.btltl-chained";

/// How to treat a hook that is already there.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Existing {
    Refuse,
    Chain,
    Force,
}

fn fail(message: impl std::fmt::Display) -> i32 {
    errln!("error: {message}");
    exit::BAD_INPUT
}

/// `git -C dir ARGS`, its first line of output.
fn git(dir: &Path, args: &[&str]) -> Result<String, String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .map_err(|e| format!("cannot run git: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{}: not in a git repository ({})",
            dir.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim_end().to_string())
}

/// `s` as one single-quoted shell word.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The hook script: runs the chained hook (if any, and executable, as git
/// would), then `btltl check --quiet` on the manifest folder `target`
/// (relative to the repository's top level, or absolute).
fn script(exe: &Path, target: &str) -> String {
    format!(
        r#"#!/bin/sh
{MARKER}
# Blocks the commit unless every obligation of the btltl.toml in {target} holds
# (exit 1: something fails; 2: bad input; 3: no verdict). It checks the files
# as they are in the working tree. Bypass once with `git commit --no-verify`.
BTLTL={exe}
[ -x "$BTLTL" ] || BTLTL=btltl
HOOK_DIR=$(cd "$(dirname "$0")" && pwd) || exit 1
if [ -x "$HOOK_DIR/{CHAINED}" ]; then
    "$HOOK_DIR/{CHAINED}" "$@" || exit $?
fi
cd "$(git rev-parse --show-toplevel)" || exit 1
exec "$BTLTL" check --quiet {target_q}
"#,
        exe = sh_quote(&exe.to_string_lossy()),
        target_q = sh_quote(target),
    )
}

/// A name beside `file` that does not exist yet: `NAME.btltl-replaced`, then
/// `.1`, `.2`, ...
fn free_name(file: &Path, suffix: &str) -> PathBuf {
    let base = format!("{}.{suffix}", file.display());
    let mut candidate = PathBuf::from(&base);
    let mut i = 1;
    while candidate.exists() {
        candidate = PathBuf::from(format!("{base}.{i}"));
        i += 1;
    }
    candidate
}

fn write_executable(file: &Path, text: &str) -> std::io::Result<()> {
    std::fs::write(file, text)?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(file, std::fs::Permissions::from_mode(0o755))?;
    }
    Ok(())
}

/// `btltl hook install [PATH]`.
pub fn install(path: Option<&Path>, existing: Existing) -> i32 {
    let start = path.unwrap_or(Path::new("."));
    let dir = if start.is_file() {
        start.parent().unwrap_or(Path::new(".")).to_path_buf()
    } else {
        start.to_path_buf()
    };
    let dir = if dir.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        dir
    };
    if !dir.is_dir() {
        return fail(format!("{}: no such folder", dir.display()));
    }
    let Some(manifest) = Manifest::find(&dir) else {
        return fail(format!(
            "no btltl.toml in {} or any parent folder: the hook would have nothing to check",
            dir.display()
        ));
    };
    let (top, hooks) = match (
        git(&dir, &["rev-parse", "--show-toplevel"]),
        git(&dir, &["rev-parse", "--git-path", "hooks"]),
    ) {
        (Ok(t), Ok(h)) => (PathBuf::from(t), dir.join(h)),
        (Err(e), _) | (_, Err(e)) => return fail(e),
    };
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let manifest_dir = canon(manifest.parent().unwrap_or(Path::new(".")));
    let target = match manifest_dir.strip_prefix(canon(&top)) {
        Ok(rel) if rel.as_os_str().is_empty() => ".".to_string(),
        Ok(rel) => rel.to_string_lossy().into_owned(),
        Err(_) => manifest_dir.to_string_lossy().into_owned(),
    };
    let exe = match std::env::current_exe() {
        Ok(e) => canon(&e),
        Err(e) => return fail(format!("cannot find btltl's own executable: {e}")),
    };
    let text = script(&exe, &target);
    if let Err(e) = std::fs::create_dir_all(&hooks) {
        return fail(format!("{}: {e}", hooks.display()));
    }
    let hook = hooks.join("pre-commit");
    let io = |e: std::io::Error| fail(format!("{}: {e}", hook.display()));
    let mut said = Vec::new();
    if hook.exists() {
        let old = std::fs::read(&hook).unwrap_or_default();
        let ours = String::from_utf8_lossy(&old).contains(MARKER);
        match (ours, existing) {
            (true, _) if old == text.as_bytes() => {
                outln!(
                    "btltl's pre-commit hook is already installed: {}",
                    hook.display()
                );
                return exit::HOLDS;
            }
            (true, Existing::Force) => said.push("rewrote btltl's earlier hook".to_string()),
            (true, _) => {
                outln!(
                    "btltl's pre-commit hook is already installed: {} (written by another \
                     btltl or for another folder; --force rewrites it)",
                    hook.display()
                );
                return exit::HOLDS;
            }
            (false, Existing::Refuse) => {
                return fail(format!(
                    "{} already exists and is not btltl's; keep it and run it first with \
                     --chain, or replace it with --force",
                    hook.display()
                ));
            }
            (false, Existing::Chain) => {
                let chained = hooks.join(CHAINED);
                if chained.exists() {
                    return fail(format!(
                        "{} already exists: cannot chain {} as well",
                        chained.display(),
                        hook.display()
                    ));
                }
                if let Err(e) = std::fs::rename(&hook, &chained) {
                    return io(e);
                }
                said.push(format!(
                    "the existing hook is now {} and runs first",
                    chained.display()
                ));
            }
            (false, Existing::Force) => {
                let copy = free_name(&hook, "btltl-replaced");
                if let Err(e) = std::fs::rename(&hook, &copy) {
                    return io(e);
                }
                said.push(format!(
                    "replaced the existing hook (it is kept as {}, and no longer runs)",
                    copy.display()
                ));
            }
        }
    }
    if let Err(e) = write_executable(&hook, &text) {
        return io(e);
    }
    outln!(
        "installed {}: every commit runs `{} check --quiet {}`",
        hook.display(),
        exe.display(),
        target
    );
    for s in said {
        outln!("{s}");
    }
    exit::HOLDS
}
