//! The verdict cache is never a source of truth: whatever is done to its file
//! — entries flipped byte by byte, swapped between keys, written under another
//! user's secret, forged, the file replaced by garbage — every verdict stays
//! what a `--no-cache` run says, and the tampering is reported.

mod common;
use common::{copy_dir, statuses};

use btltl::ltl::random::Rng;
use btltl::store::{DB_FILE, Stored};
use redb::{ReadableTable, TableDefinition};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const VERDICTS: TableDefinition<&[u8], &[u8]> = TableDefinition::new("verdicts");

struct Project {
    root: PathBuf,
}

impl Project {
    /// A private copy of the Mars rover fixture (it has a failing spec, so a
    /// forged "holds" would show).
    fn new(name: &str) -> Project {
        let root = std::env::temp_dir().join(format!("btltl-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        copy_dir(Path::new("fixtures/mars_rover"), &root);
        let _ = std::fs::remove_dir_all(root.join(".btltl"));
        Project { root }
    }

    fn cache(&self) -> PathBuf {
        self.root.join("cache")
    }

    fn secret(&self, user: &str) -> PathBuf {
        self.root.join(format!("secret-{user}"))
    }

    /// `check --format json` as `user`, without a team key; (json, stderr).
    fn check(&self, user: &str, cache: bool) -> (Value, String) {
        self.check_with(user, cache, &[])
    }

    /// [`Project::check`] with `env` set (a team key) after both team key
    /// variables are cleared.
    fn check_with(&self, user: &str, cache: bool, env: &[(&str, &str)]) -> (Value, String) {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_btltl"));
        cmd.args(["--format", "json", "check"])
            .arg(&self.root)
            .env("BTLTL_SECRET_DIR", self.secret(user))
            .env_remove("BTLTL_CACHE_KEY")
            .env_remove("BTLTL_CACHE_KEY_FILE")
            .envs(env.iter().copied());
        if cache {
            cmd.arg("--cache").arg(self.cache());
        } else {
            cmd.arg("--no-cache");
        }
        let out = cmd.output().expect("run btltl");
        let json: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
            panic!(
                "not JSON ({e}): {}\n{}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            )
        });
        (json, String::from_utf8_lossy(&out.stderr).into_owned())
    }

    /// Rewrite every entry of the database with `edit(index, key, value)`.
    fn edit_entries(&self, edit: impl Fn(usize, &[u8], &[u8]) -> Vec<u8>) {
        let db = redb::Database::builder()
            .set_concurrency_mode(redb::ConcurrencyMode::MultiWriter)
            .create(self.cache().join(DB_FILE))
            .expect("open the cache");
        let entries = entries(&db);
        let tx = db.begin_write().unwrap();
        {
            let mut table = tx.open_table(VERDICTS).unwrap();
            for (i, (k, v)) in entries.iter().enumerate() {
                let new = edit(i, k, v);
                table.insert(k.as_slice(), new.as_slice()).unwrap();
            }
        }
        tx.commit().unwrap();
    }

    fn entries(&self) -> Vec<(Vec<u8>, Vec<u8>)> {
        let db = redb::Database::builder()
            .set_concurrency_mode(redb::ConcurrencyMode::MultiWriter)
            .create(self.cache().join(DB_FILE))
            .expect("open the cache");
        entries(&db)
    }
}

impl Drop for Project {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

fn entries(db: &redb::Database) -> Vec<(Vec<u8>, Vec<u8>)> {
    use redb::ReadableDatabase;
    let tx = db.begin_read().unwrap();
    let table = tx.open_table(VERDICTS).unwrap();
    table
        .iter()
        .unwrap()
        .map(|e| {
            let (k, v) = e.unwrap();
            (k.value().to_vec(), v.value().to_vec())
        })
        .collect()
}

fn cached(json: &Value) -> u64 {
    json["summary"]["cached"].as_u64().unwrap()
}

fn total(json: &Value) -> u64 {
    json["summary"]["total"].as_u64().unwrap()
}

#[test]
fn a_warm_cache_answers_everything_with_the_same_verdicts() {
    let p = Project::new("warm");
    let (fresh, _) = p.check("alice", false);
    assert!(!p.cache().exists(), "--no-cache must not create a cache");
    let (cold, _) = p.check("alice", true);
    assert_eq!(cached(&cold), 0);
    let (warm, err) = p.check("alice", true);
    assert_eq!(cached(&warm), total(&warm), "{err}");
    assert_eq!(statuses(&fresh), statuses(&cold));
    assert_eq!(statuses(&fresh), statuses(&warm));
    assert!(
        statuses(&fresh).values().any(|s| s == "fails"),
        "the fixture must have a failing obligation for these tests to mean anything"
    );
    // The cached counterexample is the one the run that stored it found,
    // explained the same way. (A `--no-cache` run may find another: the
    // portfolio's engines race.)
    let cx = |j: &Value| {
        j["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["status"] == "fails")
            .unwrap()["counterexample"]
            .clone()
    };
    assert_eq!(cx(&cold), cx(&warm));
}

#[test]
fn entries_flipped_byte_by_byte_are_rejected() {
    let p = Project::new("flip");
    let (fresh, _) = p.check("alice", false);
    p.check("alice", true);
    let shortest = p.entries().iter().map(|(_, v)| v.len()).min().unwrap();
    assert!(shortest > 32, "an entry is a MAC and a value");
    for byte in 0..shortest {
        p.edit_entries(|_, _, v| {
            let mut v = v.to_vec();
            v[byte] ^= 0x01;
            v
        });
        let (j, err) = p.check("alice", true);
        assert_eq!(statuses(&j), statuses(&fresh), "byte {byte}");
        assert_eq!(cached(&j), 0, "byte {byte}: a flipped entry was believed");
        assert!(err.contains("ignored"), "byte {byte}: no warning: {err}");
        // That run rewrote every entry correctly; flip the next byte of those.
    }
}

#[test]
fn entries_swapped_between_keys_are_rejected() {
    let p = Project::new("swap");
    let (fresh, _) = p.check("alice", false);
    p.check("alice", true);
    let all = p.entries();
    let n = all.len();
    assert!(n > 1);
    p.edit_entries(|i, _, _| all[(i + 1) % n].1.clone());
    let (j, err) = p.check("alice", true);
    assert_eq!(statuses(&j), statuses(&fresh));
    assert_eq!(cached(&j), 0, "{err}");
    assert!(err.contains("ignored"), "{err}");
}

#[test]
fn a_cache_from_another_user_is_ignored_with_a_warning() {
    let p = Project::new("other-user");
    let (fresh, _) = p.check("alice", false);
    p.check("mallory", true);
    let (j, err) = p.check("alice", true);
    assert_eq!(statuses(&j), statuses(&fresh));
    assert_eq!(cached(&j), 0);
    assert!(err.contains("not made under this run's secret"), "{err}");
    // Alice's run re-decided and re-signed everything: now it is hers.
    let (j, _) = p.check("alice", true);
    assert_eq!(cached(&j), total(&j));
}

#[test]
fn a_forged_holds_for_a_failing_spec_is_not_believed() {
    let p = Project::new("forge");
    let (fresh, _) = p.check("alice", false);
    p.check("alice", true);
    let failing: Vec<String> = fresh["obligations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["status"] == "fails")
        .map(|o| o["id"].as_str().unwrap().to_string())
        .collect();
    assert!(!failing.is_empty());
    // Mallory knows the format and the keys, but not Alice's secret: the
    // forged entry says "holds" under a MAC of Mallory's own.
    let mallory = [7u8; 32];
    let holds = Stored::Holds.encode();
    p.edit_entries(|_, k, _| {
        let mut h = blake3::Hasher::new_keyed(&mallory);
        h.update(b"btltl cache entry\0verdicts\0");
        h.update(k);
        h.update(&holds);
        let mut v = h.finalize().as_bytes().to_vec();
        v.extend_from_slice(&holds);
        v
    });
    let (j, err) = p.check("alice", true);
    assert_eq!(statuses(&j), statuses(&fresh), "{err}");
    for id in &failing {
        assert_eq!(statuses(&j)[id], "fails", "{id} was turned into a pass");
    }
}

#[test]
fn a_garbage_or_truncated_file_is_rebuilt() {
    let p = Project::new("garbage");
    let (fresh, _) = p.check("alice", false);
    p.check("alice", true);
    let db = p.cache().join(DB_FILE);
    let len = std::fs::metadata(&db).unwrap().len() as usize;
    // Deterministic noise: no random crate needed.
    let noise: Vec<u8> = (0..len as u64)
        .map(|i| {
            (i.wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407)
                >> 33) as u8
        })
        .collect();
    for damage in ["garbage", "truncated", "empty"] {
        match damage {
            "garbage" => std::fs::write(&db, &noise).unwrap(),
            "truncated" => {
                let f = std::fs::OpenOptions::new().write(true).open(&db).unwrap();
                f.set_len((len / 3) as u64).unwrap();
            }
            _ => std::fs::write(&db, b"").unwrap(),
        }
        let (j, err) = p.check("alice", true);
        assert_eq!(statuses(&j), statuses(&fresh), "{damage}: {err}");
        let (j, err) = p.check("alice", true);
        assert_eq!(statuses(&j), statuses(&fresh), "{damage}");
        assert_eq!(cached(&j), total(&j), "{damage}: not rebuilt: {err}");
        // Restore a full-size file for the next kind of damage.
        p.check("alice", true);
    }
}

/// A team key (`BTLTL_CACHE_KEY`, or the file `BTLTL_CACHE_KEY_FILE` names)
/// lets machines with different user secrets (CI runners restoring one
/// `.btltl/`) answer from each other's entries; another key, no key, or a
/// key that cannot be used (then a warning, and the user's own secret)
/// answers nothing from them. Every verdict is the `--no-cache` one.
#[test]
fn a_team_key_shares_verdicts_between_machines() {
    let p = Project::new("team-key");
    let key = "0123456789abcdef0123456789abcdef-team";
    let (fresh, _) = p.check("alice", false);
    let (written, err) = p.check_with("alice", true, &[("BTLTL_CACHE_KEY", key)]);
    assert_eq!(cached(&written), 0, "{err}");
    assert_eq!(statuses(&written), statuses(&fresh));
    let snapshot = p.root.join("cache-snapshot");
    copy_dir(&p.cache(), &snapshot);
    let restore = || {
        std::fs::remove_dir_all(p.cache()).unwrap();
        copy_dir(&snapshot, &p.cache());
    };
    let key_file = p.root.join("team.key");
    std::fs::write(&key_file, format!("{key}\n")).unwrap();
    let open_file = p.root.join("open.key");
    std::fs::write(&open_file, key).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let private = std::fs::Permissions::from_mode(0o600);
        std::fs::set_permissions(&key_file, private).unwrap();
        let open = std::fs::Permissions::from_mode(0o666);
        std::fs::set_permissions(&open_file, open).unwrap();
    }
    #[cfg(unix)]
    let link = {
        let link = p.root.join("link.key");
        std::os::unix::fs::symlink(&key_file, &link).unwrap();
        link
    };
    #[cfg(unix)]
    let link_file = link.to_str().unwrap();
    // A key file in the folder btltl runs from (a checkout) is refused: the
    // test binary runs from the crate's root.
    let inside = std::env::current_dir()
        .unwrap()
        .join(format!("target/btltl-team-key-{}.key", std::process::id()));
    // (`target/` is missing when CARGO_TARGET_DIR points elsewhere.)
    std::fs::create_dir_all(inside.parent().unwrap()).unwrap();
    std::fs::write(&inside, key).unwrap();
    let inside_file = inside.to_str().unwrap();
    let key_file = key_file.to_str().unwrap();
    let open_file = open_file.to_str().unwrap();
    // (env, answered from the cache, a warning that must be printed)
    type Run<'a> = (Vec<(&'a str, &'a str)>, bool, Option<&'a str>);
    let runs: Vec<Run> = vec![
        (vec![("BTLTL_CACHE_KEY", key)], true, None),
        // The file's trailing newline is not part of the key.
        (vec![("BTLTL_CACHE_KEY_FILE", key_file)], true, None),
        (
            vec![("BTLTL_CACHE_KEY", "0123456789abcdef-other")],
            false,
            None,
        ),
        (vec![], false, None),
        (
            vec![("BTLTL_CACHE_KEY", "0123456789abcdef")],
            false,
            Some("the team cache key has 16 bytes; at least 32 are needed"),
        ),
        (
            vec![("BTLTL_CACHE_KEY", key), ("BTLTL_CACHE_KEY_FILE", key_file)],
            false,
            Some("both BTLTL_CACHE_KEY and BTLTL_CACHE_KEY_FILE are set"),
        ),
        #[cfg(unix)]
        (
            vec![("BTLTL_CACHE_KEY_FILE", open_file)],
            false,
            Some("other users may write it"),
        ),
        (
            vec![("BTLTL_CACHE_KEY_FILE", "/nonexistent/team.key")],
            false,
            Some("BTLTL_CACHE_KEY_FILE /nonexistent/team.key"),
        ),
        (
            vec![("BTLTL_CACHE_KEY_FILE", "team.key")],
            false,
            Some("not an absolute path"),
        ),
        #[cfg(unix)]
        (
            vec![("BTLTL_CACHE_KEY_FILE", link_file)],
            false,
            Some("a symbolic link"),
        ),
        (
            vec![("BTLTL_CACHE_KEY_FILE", inside_file)],
            false,
            Some("inside the current folder"),
        ),
    ];
    for (env, shared, warning) in runs {
        restore();
        let (j, err) = p.check_with("bob", true, &env);
        assert_eq!(statuses(&j), statuses(&fresh), "{env:?}: {err}");
        let expected = if shared { total(&j) } else { 0 };
        assert_eq!(cached(&j), expected, "{env:?}: {err}");
        if let Some(w) = warning {
            assert!(err.contains(w), "{env:?}: {err}");
            assert!(err.contains("this user's own secret instead"), "{err}");
        }
    }
    let _ = std::fs::remove_file(&inside);
}

#[test]
fn bad_input_writes_nothing() {
    let p = Project::new("bad-input");
    let manifest = p.root.join("btltl.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, format!("{text}\n[[specs]]\nname = \"broken\"\n")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(["check"])
        .arg(&p.root)
        .arg("--cache")
        .arg(p.cache())
        .env("BTLTL_SECRET_DIR", p.secret("alice"))
        .env_remove("BTLTL_CACHE_KEY")
        .env_remove("BTLTL_CACHE_KEY_FILE")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!p.cache().exists(), "a bad-input run created the cache");
}

/// The bytes of every file under `dir`.
fn folder_size(dir: &Path) -> u64 {
    let mut total = 0;
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let meta = entry.metadata().expect("metadata");
        total += if meta.is_dir() {
            folder_size(&entry.path())
        } else {
            meta.len()
        };
    }
    total
}

/// A proof record keeps its parts' behaviors as one shared formula graph:
/// a 70-deep nested Sequence (whose behaviors, printed as text, are
/// exponential in the depth; the records of the text cache took 7.6 MB at
/// depth 70 and 21 MB at depth 100, against 0.46 and 0.84 MB now) leaves a
/// cache folder under 2 MB, answers warm from it, and with the same verdict
/// as `--no-cache`. (Depth 100 is not decided here: its vacuity check
/// reaches the BDD node limit with this contract, an engine issue.)
#[test]
fn a_deep_tree_leaves_a_small_cache() {
    let root = std::env::temp_dir().join(format!("btltl-cache-deep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let depth = 70;
    let body: String = (0..depth)
        .map(|i| format!("<Sequence><L{i}/>"))
        .collect::<String>()
        + "<A/>"
        + &"</Sequence>".repeat(depth);
    std::fs::write(
        root.join("tree.xml"),
        format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"Deep\">{body}</BehaviorTree></root>"),
    )
    .unwrap();
    std::fs::write(
        root.join("btltl.toml"),
        "[project]\ntrees = [\"tree.xml\"]\n\n[contracts.A]\nsuccess = \"p\"\nfailure = \"!p\"\n\n\
         [[specs]]\nname = \"s\"\ntree = \"Deep\"\nformula = \"G (p | !p)\"\n",
    )
    .unwrap();
    let project = Project { root };
    let (fresh, _) = project.check("me", false);
    let (cold, err) = project.check("me", true);
    assert_eq!(statuses(&cold), statuses(&fresh), "{err}");
    assert_eq!(statuses(&cold)["spec:s"], "holds", "{cold}");
    let size = folder_size(&project.cache());
    assert!(size < 2 << 20, "cache folder of {size} bytes");
    let (warm, err) = project.check("me", true);
    assert_eq!(statuses(&warm), statuses(&fresh), "{err}");
    assert_eq!(cached(&warm), total(&warm), "{warm}");
}

/// No byte of the cache file can crash btltl or change a verdict: hundreds
/// of random corruptions (bytes flipped, runs zeroed, the file cut short),
/// each followed by two checks that must exit 0–3, print no panic, and give
/// the verdicts of `--no-cache`. (Before redb's panics were kept quiet and a
/// file that made redb panic was set aside, about one trial in five printed
/// a panic, and one in sixty exited 101.)
#[test]
fn random_corruption_never_crashes_nor_changes_a_verdict() {
    let p = Project::new("corruption");
    let (fresh, _) = p.check("carol", false);
    let want = statuses(&fresh);
    let db = p.cache().join(DB_FILE);
    let mut rng = Rng::new(7);
    let trials = 200;
    for trial in 0..trials {
        p.check("carol", true);
        let Ok(mut bytes) = std::fs::read(&db) else {
            panic!("trial {trial}: no cache file after a check");
        };
        let len = bytes.len();
        match rng.below(5) {
            0 => bytes.truncate(rng.below(len)),
            1 => {
                let at = rng.below(len);
                let end = (at + 1 + rng.below(4096)).min(len);
                bytes[at..end].fill(0);
            }
            _ => {
                for _ in 0..1 + rng.below(8) {
                    let at = rng.below(len);
                    bytes[at] ^= 1 + rng.below(255) as u8;
                }
            }
        }
        std::fs::write(&db, &bytes).unwrap();
        for run in 0..2 {
            let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
                .args(["--format", "json", "check", "--cache"])
                .arg(p.cache())
                .arg(&p.root)
                .env("BTLTL_SECRET_DIR", p.secret("carol"))
                .env_remove("BTLTL_CACHE_KEY")
                .env_remove("BTLTL_CACHE_KEY_FILE")
                .output()
                .expect("run btltl");
            let err = String::from_utf8_lossy(&out.stderr);
            let code = out.status.code();
            assert!(
                matches!(code, Some(0..=3)) && !err.contains("panicked"),
                "trial {trial}, run {run}: exit {code:?}: {err}"
            );
            let json: Value = serde_json::from_slice(&out.stdout)
                .unwrap_or_else(|e| panic!("trial {trial}, run {run}: not JSON ({e}): {err}"));
            assert_eq!(statuses(&json), want, "trial {trial}, run {run}: {err}");
        }
    }
}

/// `check` on `root` with the default cache, killed after 20 s: (exit code,
/// stderr); `None` for the code when it had to be killed.
fn check_default(root: &Path, envs: &[(&str, &std::ffi::OsStr)]) -> (Option<i32>, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_btltl"));
    cmd.args(["check", "--quiet"])
        .arg(root)
        .env_remove("BTLTL_CACHE_KEY")
        .env_remove("BTLTL_CACHE_KEY_FILE");
    for (k, v) in envs {
        cmd.env(k, v);
    }
    let mut child = cmd
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run btltl");
    let start = std::time::Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status.code();
        }
        if start.elapsed() > std::time::Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut err);
    }
    (code, err)
}

/// The cache folder comes with the repository, so it is hostile on the write
/// side too: a `.btltl` symlink is not followed (nothing is written where it
/// points), a FIFO as the database does not block, a secret that is a
/// symlink to `/dev/zero` is refused rather than read for ever, and a
/// relative HOME does not put the secret into the current folder.
#[cfg(unix)]
#[test]
fn a_hostile_cache_folder_is_not_followed() {
    let p = Project::new("hostile-folder");
    let secret = p.secret("dave");
    let secret_env = [("BTLTL_SECRET_DIR", secret.as_os_str())];
    let elsewhere = p.root.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, p.root.join(".btltl")).unwrap();
    let (code, err) = check_default(&p.root, &secret_env);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("is a symbolic link"), "{err}");
    assert_eq!(
        std::fs::read_dir(&elsewhere).unwrap().count(),
        0,
        "written through the link"
    );
    std::fs::remove_file(p.root.join(".btltl")).unwrap();

    let cache = p.root.join(".btltl/cache");
    std::fs::create_dir_all(&cache).unwrap();
    let fifo = cache.join(DB_FILE);
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let (code, err) = check_default(&p.root, &secret_env);
    assert_eq!(code, Some(1), "blocked or failed: {err}");
    assert!(err.contains("is not a regular file"), "{err}");
    std::fs::remove_file(&fifo).unwrap();

    let zero_dir = p.root.join("zero-secret");
    std::fs::create_dir_all(&zero_dir).unwrap();
    std::os::unix::fs::symlink("/dev/zero", zero_dir.join("cache-secret")).unwrap();
    let (code, err) = check_default(&p.root, &[("BTLTL_SECRET_DIR", zero_dir.as_os_str())]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not a regular file"), "{err}");

    // A secret other users may write vouches for nothing.
    use std::os::unix::fs::PermissionsExt;
    let open_dir = p.root.join("open-secret");
    std::fs::create_dir_all(&open_dir).unwrap();
    std::fs::write(open_dir.join("cache-secret"), [7u8; 32]).unwrap();
    std::fs::set_permissions(
        open_dir.join("cache-secret"),
        std::fs::Permissions::from_mode(0o666),
    )
    .unwrap();
    let (code, err) = check_default(&p.root, &[("BTLTL_SECRET_DIR", open_dir.as_os_str())]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("other users may write it"), "{err}");

    let (code, err) = check_default(
        &p.root,
        &[
            ("BTLTL_SECRET_DIR", std::ffi::OsStr::new("")),
            ("XDG_CONFIG_HOME", std::ffi::OsStr::new("")),
            ("HOME", std::ffi::OsStr::new("relative-home")),
        ],
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("no absolute HOME"), "{err}");
    assert!(!Path::new("relative-home").exists() && !p.root.join("relative-home").exists());
}

/// A warm run whose verdicts all come from the cache writes nothing, even
/// with a failing spec, which is planned again on every run to explain its
/// counterexample: its plan record, current by its fingerprint, is not
/// written again (before, every such run opened the file for
/// writing: seven syncs on the 500-tree repository).
#[test]
fn a_warm_run_with_a_failing_spec_writes_nothing() {
    let p = Project::new("warm-failing");
    let (first, _) = p.check("me", true);
    assert!(
        first["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .any(|o| o["status"] == "fails"),
        "the fixture has a failing spec"
    );
    let (second, _) = p.check("me", true);
    assert_eq!(cached(&second), total(&second), "{second}");
    let file = p.cache().join("verdicts.redb");
    let before = std::fs::metadata(&file).unwrap();
    // (A write would move the modification time: nanoseconds here.)
    std::thread::sleep(std::time::Duration::from_millis(20));
    let (third, _) = p.check("me", true);
    assert_eq!(statuses(&third), statuses(&first));
    let after = std::fs::metadata(&file).unwrap();
    assert_eq!(before.len(), after.len());
    assert_eq!(before.modified().unwrap(), after.modified().unwrap());
}
