//! The per-user secret that binds cache entries to this machine and user.
//!
//! A cache directory can come from anywhere: committed to the repository,
//! copied from another machine, edited by hand. A "holds" cannot be re-checked
//! cheaply, so every entry carries a keyed blake3 MAC under a secret that lives
//! outside any repository (in the user's config folder). Entries written under
//! another secret do not verify and are ignored.

use std::io::Write;
use std::path::PathBuf;

/// The MAC key.
pub struct Secret([u8; 32]);

/// Where the secret lives: `$BTLTL_SECRET_DIR` (tests), else
/// `$XDG_CONFIG_HOME/btltl`, else `$HOME/.config/btltl`. Empty and relative
/// values are skipped: a relative folder would put the secret into the
/// current folder, a repository root where it could be committed.
pub fn secret_dir() -> Option<PathBuf> {
    let absolute = |v: std::ffi::OsString| {
        let p = PathBuf::from(v);
        p.is_absolute().then_some(p)
    };
    if let Some(d) = std::env::var_os("BTLTL_SECRET_DIR").and_then(absolute) {
        return Some(d);
    }
    if let Some(d) = std::env::var_os("XDG_CONFIG_HOME").and_then(absolute) {
        return Some(d.join("btltl"));
    }
    std::env::var_os("HOME")
        .and_then(absolute)
        .map(|h| h.join(".config").join("btltl"))
}

/// Read the secret at `path`: a regular file of exactly 32 bytes that only
/// its owner may write (read with a bound: a symlink to `/dev/zero` is
/// refused, not read for ever). `Err` from the OS when there is no file.
fn read_secret(path: &std::path::Path) -> std::io::Result<Result<Secret, String>> {
    use std::io::Read;
    // Looked at before it is opened: opening a FIFO blocks.
    if !std::fs::metadata(path)?.is_file() {
        return Ok(Err(format!("{}: not a regular file", path.display())));
    }
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Ok(Err(format!("{}: not a regular file", path.display())));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if meta.permissions().mode() & 0o022 != 0 {
            return Ok(Err(format!(
                "{}: other users may write it, so it cannot vouch for anything (chmod 600 it)",
                path.display()
            )));
        }
    }
    let mut bytes = Vec::with_capacity(33);
    file.take(33).read_to_end(&mut bytes)?;
    Ok(<[u8; 32]>::try_from(bytes.as_slice())
        .map(Secret)
        .map_err(|_| format!("{}: not a 32-byte secret", path.display())))
}

impl Secret {
    /// This user's secret, created on first use (32 bytes from the OS's
    /// random source, readable by the user only).
    pub fn load_or_create() -> Result<Secret, String> {
        let dir = secret_dir()
            .ok_or("no absolute HOME or XDG_CONFIG_HOME to keep the cache secret in")?;
        let path = dir.join("cache-secret");
        if let Ok(secret) = read_secret(&path) {
            return secret;
        }
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let mut key = [0u8; 32];
        let mut random =
            std::fs::File::open("/dev/urandom").map_err(|e| format!("/dev/urandom: {e}"))?;
        std::io::Read::read_exact(&mut random, &mut key)
            .map_err(|e| format!("/dev/urandom: {e}"))?;
        // Written to a temporary name and renamed, so that two first runs at
        // once end with one secret, never a torn one.
        let tmp = dir.join(format!("cache-secret.{}", std::process::id()));
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
        let mut file = options
            .open(&tmp)
            .map_err(|e| format!("{}: {e}", tmp.display()))?;
        file.write_all(&key)
            .and_then(|_| file.sync_all())
            .map_err(|e| format!("{}: {e}", tmp.display()))?;
        // If another process won the race, keep its secret.
        if std::fs::hard_link(&tmp, &path).is_err() && !path.exists() {
            std::fs::rename(&tmp, &path).map_err(|e| format!("{}: {e}", path.display()))?;
        }
        let _ = std::fs::remove_file(&tmp);
        read_secret(&path).map_err(|e| format!("{}: {e}", path.display()))?
    }

    #[cfg(test)]
    pub fn from_bytes(bytes: [u8; 32]) -> Secret {
        Secret(bytes)
    }

    /// The MAC of a value stored under a key: binds the two, so entries can
    /// neither be forged nor moved between keys.
    pub fn mac(&self, table: &str, key: &[u8; 32], value: &[u8]) -> [u8; 32] {
        let mut h = blake3::Hasher::new_keyed(&self.0);
        h.update(b"btltl cache entry\0");
        h.update(table.as_bytes());
        h.update(b"\0");
        h.update(key);
        h.update(value);
        *h.finalize().as_bytes()
    }
}
