//! The secret that binds cache entries to whoever may vouch for them.
//!
//! A cache directory can come from anywhere: committed to the repository,
//! copied from another machine, edited by hand. A "holds" cannot be re-checked
//! cheaply, so every entry carries a keyed blake3 MAC under a secret that lives
//! outside any repository: by default this user's, in the user's config
//! folder; with a *team key* (`BTLTL_CACHE_KEY`, or the file named by
//! `BTLTL_CACHE_KEY_FILE`: what a CI secret store provides), one shared by
//! every machine that has it, so CI runners that restore each other's
//! `.btltl/` reuse each other's verdicts. Entries written under another
//! secret do not verify and are ignored.

use super::CacheError;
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
/// refused, not read for ever). `Err` from the OS when there is no file (the
/// caller then creates one), the inner `Err` when the file cannot be used.
fn read_secret(path: &std::path::Path) -> std::io::Result<Result<Secret, CacheError>> {
    use std::io::Read;
    // Looked at before it is opened: opening a FIFO blocks.
    if !std::fs::metadata(path)?.is_file() {
        return Ok(Err(CacheError::SecretNotRegularFile(path.to_path_buf())));
    }
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Ok(Err(CacheError::SecretNotRegularFile(path.to_path_buf())));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if meta.permissions().mode() & 0o022 != 0 {
            return Ok(Err(CacheError::SecretWritableByOthers(path.to_path_buf())));
        }
    }
    let mut bytes = Vec::with_capacity(33);
    file.take(33).read_to_end(&mut bytes)?;
    Ok(<[u8; 32]>::try_from(bytes.as_slice())
        .map(Secret)
        .map_err(|_| CacheError::SecretWrongSize(path.to_path_buf())))
}

/// The fewest bytes a team key may have: it is all that stands between a
/// forged "holds" and a CI run that trusts it, and blake3 is fast enough to
/// guess a short one offline from one leaked entry (`openssl rand -hex 32`
/// gives 64).
pub(super) const MIN_TEAM_KEY_BYTES: usize = 32;

/// The most bytes a team key file is read for.
pub(super) const MAX_TEAM_KEY_BYTES: u64 = 4096;

/// The team key, if one is configured: `Ok(None)` when neither variable is
/// set (or both are empty), `Err` naming the problem when one is set but
/// cannot be used (then the caller says so and goes on with the user's own
/// secret: a misconfigured CI loses its cache hits, never its soundness).
pub fn team_key() -> Result<Option<Secret>, CacheError> {
    let inline = std::env::var_os("BTLTL_CACHE_KEY").filter(|v| !v.is_empty());
    let file = std::env::var_os("BTLTL_CACHE_KEY_FILE").filter(|v| !v.is_empty());
    let bytes = match (inline, file) {
        (None, None) => return Ok(None),
        (Some(_), Some(_)) => {
            return Err(CacheError::BothTeamKeys);
        }
        (Some(v), None) => v.into_encoded_bytes(),
        (None, Some(path)) => read_key_file(&PathBuf::from(path))?,
    };
    // (One line end, as `echo` or a secrets file leaves it, is not key.)
    let trimmed = bytes
        .strip_suffix(b"\r\n")
        .or_else(|| bytes.strip_suffix(b"\n"))
        .unwrap_or(&bytes);
    if trimmed.len() < MIN_TEAM_KEY_BYTES {
        return Err(CacheError::TeamKeyTooShort {
            bytes: trimmed.len(),
        });
    }
    // Domain-separated, so the same bytes used as a key elsewhere give
    // another MAC key here.
    Ok(Some(Secret(blake3::derive_key(
        "btltl 2026-12 team cache key",
        trimmed,
    ))))
}

/// A team key file: an absolute path, not a symbolic link, outside the
/// current folder (a repository checkout: a pull request could commit a
/// file there, on a run where the CI step that writes the real one was
/// skipped), a regular file owned by this user that others may not write,
/// read up to [`MAX_TEAM_KEY_BYTES`]. The checks are made on the opened file
/// (opened without following a link and without blocking on a FIFO), so a
/// file swapped in between cannot pass them.
fn read_key_file(path: &std::path::Path) -> Result<Vec<u8>, CacheError> {
    use std::io::Read;
    let path_buf = || path.to_path_buf();
    let io = |source| CacheError::KeyFileIo {
        path: path_buf(),
        source,
    };
    if !path.is_absolute() {
        return Err(CacheError::KeyFileNotAbsolute(path_buf()));
    }
    if std::fs::symlink_metadata(path)
        .map_err(io)?
        .file_type()
        .is_symlink()
    {
        return Err(CacheError::KeyFileSymlink(path_buf()));
    }
    let here = std::env::current_dir().and_then(|h| h.canonicalize());
    if let (Ok(file), Ok(here)) = (path.canonicalize(), here)
        && file.starts_with(here)
    {
        return Err(CacheError::KeyFileInCheckout(path_buf()));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::custom_flags(
        &mut options,
        libc::O_NOFOLLOW | libc::O_NONBLOCK,
    );
    let file = options.open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if !meta.is_file() {
        return Err(CacheError::KeyFileNotRegularFile(path_buf()));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::{MetadataExt, PermissionsExt};
        if meta.permissions().mode() & 0o022 != 0 {
            return Err(CacheError::KeyFileWritableByOthers(path_buf()));
        }
        // SAFETY: geteuid has no preconditions and cannot fail.
        if meta.uid() != unsafe { libc::geteuid() } {
            return Err(CacheError::KeyFileNotOwned(path_buf()));
        }
    }
    if meta.len() > MAX_TEAM_KEY_BYTES {
        return Err(CacheError::KeyFileTooLarge {
            path: path_buf(),
            bytes: meta.len(),
        });
    }
    let mut bytes = Vec::new();
    file.take(MAX_TEAM_KEY_BYTES)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    Ok(bytes)
}

impl Secret {
    /// This user's secret, created on first use (32 bytes from the OS's
    /// random source, readable by the user only).
    pub fn load_or_create() -> Result<Secret, CacheError> {
        // (Every I/O error names the path it happened on.)
        let io = |path: &std::path::Path| {
            let path = path.to_path_buf();
            move |source| CacheError::Io { path, source }
        };
        let dir = secret_dir().ok_or(CacheError::NoSecretDir)?;
        let path = dir.join("cache-secret");
        if let Ok(secret) = read_secret(&path) {
            return secret;
        }
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        let mut key = [0u8; 32];
        let urandom = std::path::Path::new("/dev/urandom");
        let mut random = std::fs::File::open(urandom).map_err(io(urandom))?;
        std::io::Read::read_exact(&mut random, &mut key).map_err(io(urandom))?;
        // Written to a temporary name and renamed, so that two first runs at
        // once end with one secret, never a torn one.
        let tmp = dir.join(format!("cache-secret.{}", std::process::id()));
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
        let mut file = options.open(&tmp).map_err(io(&tmp))?;
        file.write_all(&key)
            .and_then(|_| file.sync_all())
            .map_err(io(&tmp))?;
        // If another process won the race, keep its secret.
        if std::fs::hard_link(&tmp, &path).is_err() && !path.exists() {
            std::fs::rename(&tmp, &path).map_err(io(&path))?;
        }
        let _ = std::fs::remove_file(&tmp);
        read_secret(&path).map_err(io(&path))?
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
