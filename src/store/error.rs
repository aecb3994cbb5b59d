//! What can go wrong in the cache layer, as one typed error.
//!
//! Every failure of [`super::Cache`] and of its secrets is a [`CacheError`]:
//! callers match on what went wrong (a file redb panicked on is set aside
//! and rebuilt, every other error is reported), and the user sees its
//! [`Display`](std::fmt::Display), worded as the cache has always worded it.
//! The text includes the cause (the I/O error, redb's message), so
//! [`std::error::Error::source`] repeats what the text already says: it is
//! there for code that walks the chain, not for printing.

use super::secret::{MAX_TEAM_KEY_BYTES, MIN_TEAM_KEY_BYTES};
use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Debug)]
pub enum CacheError {
    // The cache folder and its database file.
    /// A path the cache would use is a symbolic link.
    SymbolicLink(PathBuf),
    /// A path the cache would use exists and is neither a regular file nor
    /// a folder (a FIFO would block a read for ever).
    NotFileOrFolder(PathBuf),
    /// An I/O error on a path (a folder, a file, `/dev/urandom`).
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The database file exists and this user may not write it: it is not
    /// damaged, so it is kept.
    ReadOnly {
        path: PathBuf,
        source: std::io::Error,
    },
    /// redb reported an error while the cache was `doing` something
    /// ("reading the cache", ...). redb's own text, as its specific error
    /// type words it.
    Redb {
        doing: &'static str,
        message: String,
    },
    /// redb panicked while the cache was `doing` something: it does on a
    /// file altered behind its back, and nothing in such a file can be
    /// trusted (the caller sets it aside and builds a fresh one).
    Corrupt { doing: &'static str },
    /// A file that could not be trusted (`why`) could not be moved aside
    /// either.
    CannotSetAside {
        path: PathBuf,
        why: Box<CacheError>,
        source: std::io::Error,
    },

    // This user's own secret.
    /// Neither an absolute `HOME` nor `XDG_CONFIG_HOME`: nowhere to keep it.
    NoSecretDir,
    /// The secret is not a regular file.
    SecretNotRegularFile(PathBuf),
    /// Other users may write the secret, so it cannot vouch for anything.
    SecretWritableByOthers(PathBuf),
    /// The secret is not exactly 32 bytes.
    SecretWrongSize(PathBuf),
    /// No secret to bind entries with (why in the box): no cache at all.
    NoSecret(Box<CacheError>),

    // The team key (`BTLTL_CACHE_KEY`, `BTLTL_CACHE_KEY_FILE`).
    /// Both variables are set.
    BothTeamKeys,
    /// The key (without its line end) has this many bytes, too few.
    TeamKeyTooShort { bytes: usize },
    /// The key file's path is relative.
    KeyFileNotAbsolute(PathBuf),
    /// The key file is a symbolic link.
    KeyFileSymlink(PathBuf),
    /// The key file is inside the current folder (a checkout).
    KeyFileInCheckout(PathBuf),
    /// The key file is not a regular file.
    KeyFileNotRegularFile(PathBuf),
    /// Other users may write the key file.
    KeyFileWritableByOthers(PathBuf),
    /// The key file belongs to another user.
    KeyFileNotOwned(PathBuf),
    /// The key file has this many bytes, more than a key file may.
    KeyFileTooLarge { path: PathBuf, bytes: u64 },
    /// An I/O error on the key file.
    KeyFileIo {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl fmt::Display for CacheError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use CacheError::*;
        match self {
            SymbolicLink(path) => write!(
                f,
                "{} is a symbolic link, which a cache does not follow; running without the cache",
                path.display()
            ),
            NotFileOrFolder(path) => write!(
                f,
                "{} is not a regular file or folder; running without the cache",
                path.display()
            ),
            Io { path, source } => write!(f, "{}: {source}", path.display()),
            ReadOnly { path, source } => {
                write!(f, "{}: {source} (a read-only cache)", path.display())
            }
            Redb { doing, message } => write!(f, "{doing}: {message}"),
            Corrupt { doing } => write!(f, "{doing}: the cache file is corrupt"),
            CannotSetAside { path, why, source } => write!(
                f,
                "{}: {why}, and it cannot be moved aside ({source})",
                path.display()
            ),
            NoSecretDir => {
                f.write_str("no absolute HOME or XDG_CONFIG_HOME to keep the cache secret in")
            }
            SecretNotRegularFile(path) => write!(f, "{}: not a regular file", path.display()),
            SecretWritableByOthers(path) => write!(
                f,
                "{}: other users may write it, so it cannot vouch for anything (chmod 600 it)",
                path.display()
            ),
            SecretWrongSize(path) => write!(f, "{}: not a 32-byte secret", path.display()),
            NoSecret(why) => write!(f, "no cache secret ({why}); running without a cache"),
            BothTeamKeys => {
                f.write_str("both BTLTL_CACHE_KEY and BTLTL_CACHE_KEY_FILE are set; set one")
            }
            TeamKeyTooShort { bytes } => write!(
                f,
                "the team cache key has {bytes} bytes; at least {MIN_TEAM_KEY_BYTES} are needed"
            ),
            KeyFileNotAbsolute(path) => key_file(f, path, "not an absolute path"),
            KeyFileSymlink(path) => key_file(f, path, "a symbolic link"),
            KeyFileInCheckout(path) => key_file(
                f,
                path,
                "inside the current folder (a checkout); keep the key outside it",
            ),
            KeyFileNotRegularFile(path) => key_file(f, path, "not a regular file"),
            KeyFileWritableByOthers(path) => key_file(
                f,
                path,
                "other users may write it, so it cannot vouch for anything (chmod 600 it)",
            ),
            KeyFileNotOwned(path) => key_file(f, path, "owned by another user"),
            KeyFileTooLarge { path, bytes } => key_file(
                f,
                path,
                format_args!("{bytes} bytes; a key file has at most {MAX_TEAM_KEY_BYTES}"),
            ),
            KeyFileIo { path, source } => key_file(f, path, source),
        }
    }
}

/// A team key file's problem, after the variable and the path it names.
fn key_file(f: &mut fmt::Formatter<'_>, path: &Path, why: impl fmt::Display) -> fmt::Result {
    write!(f, "BTLTL_CACHE_KEY_FILE {}: {why}", path.display())
}

impl std::error::Error for CacheError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CacheError::Io { source, .. }
            | CacheError::ReadOnly { source, .. }
            | CacheError::CannotSetAside { source, .. }
            | CacheError::KeyFileIo { source, .. } => Some(source),
            CacheError::NoSecret(why) => Some(why),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::CacheError::*;
    use super::*;

    fn io(text: &str) -> std::io::Error {
        std::io::Error::other(text.to_string())
    }

    /// Each variant's text, written out as the `format!`s that built these
    /// messages before the error was typed wrote it.
    #[test]
    fn the_text_is_the_cache_s_wording() {
        let p = || PathBuf::from("/c/verdicts.redb");
        let k = || PathBuf::from("/k/team.key");
        let corrupt = || {
            Box::new(Corrupt {
                doing: "reading the cache",
            })
        };
        let cases: Vec<(CacheError, &str)> = vec![
            (
                SymbolicLink(p()),
                "/c/verdicts.redb is a symbolic link, which a cache does not follow; running without the cache",
            ),
            (
                NotFileOrFolder(p()),
                "/c/verdicts.redb is not a regular file or folder; running without the cache",
            ),
            (
                Io {
                    path: p(),
                    source: io("boom"),
                },
                "/c/verdicts.redb: boom",
            ),
            (
                ReadOnly {
                    path: p(),
                    source: io("Permission denied (os error 13)"),
                },
                "/c/verdicts.redb: Permission denied (os error 13) (a read-only cache)",
            ),
            (
                Redb {
                    doing: "opening the cache",
                    message: "DB corrupted: x".into(),
                },
                "opening the cache: DB corrupted: x",
            ),
            (*corrupt(), "reading the cache: the cache file is corrupt"),
            (
                CannotSetAside {
                    path: p(),
                    why: corrupt(),
                    source: io("busy"),
                },
                "/c/verdicts.redb: reading the cache: the cache file is corrupt, and it cannot be moved aside (busy)",
            ),
            (
                NoSecretDir,
                "no absolute HOME or XDG_CONFIG_HOME to keep the cache secret in",
            ),
            (
                SecretNotRegularFile(p()),
                "/c/verdicts.redb: not a regular file",
            ),
            (
                SecretWritableByOthers(p()),
                "/c/verdicts.redb: other users may write it, so it cannot vouch for anything (chmod 600 it)",
            ),
            (
                SecretWrongSize(p()),
                "/c/verdicts.redb: not a 32-byte secret",
            ),
            (
                NoSecret(Box::new(NoSecretDir)),
                "no cache secret (no absolute HOME or XDG_CONFIG_HOME to keep the cache secret in); running without a cache",
            ),
            (
                BothTeamKeys,
                "both BTLTL_CACHE_KEY and BTLTL_CACHE_KEY_FILE are set; set one",
            ),
            (
                TeamKeyTooShort { bytes: 16 },
                "the team cache key has 16 bytes; at least 32 are needed",
            ),
            (
                KeyFileNotAbsolute(PathBuf::from("team.key")),
                "BTLTL_CACHE_KEY_FILE team.key: not an absolute path",
            ),
            (
                KeyFileSymlink(k()),
                "BTLTL_CACHE_KEY_FILE /k/team.key: a symbolic link",
            ),
            (
                KeyFileInCheckout(k()),
                "BTLTL_CACHE_KEY_FILE /k/team.key: inside the current folder (a checkout); keep the key outside it",
            ),
            (
                KeyFileNotRegularFile(k()),
                "BTLTL_CACHE_KEY_FILE /k/team.key: not a regular file",
            ),
            (
                KeyFileWritableByOthers(k()),
                "BTLTL_CACHE_KEY_FILE /k/team.key: other users may write it, so it cannot vouch for anything (chmod 600 it)",
            ),
            (
                KeyFileNotOwned(k()),
                "BTLTL_CACHE_KEY_FILE /k/team.key: owned by another user",
            ),
            (
                KeyFileTooLarge {
                    path: k(),
                    bytes: 5000,
                },
                "BTLTL_CACHE_KEY_FILE /k/team.key: 5000 bytes; a key file has at most 4096",
            ),
            (
                KeyFileIo {
                    path: k(),
                    source: io("No such file or directory (os error 2)"),
                },
                "BTLTL_CACHE_KEY_FILE /k/team.key: No such file or directory (os error 2)",
            ),
        ];
        for (error, text) in cases {
            assert_eq!(error.to_string(), text, "{error:?}");
        }
    }
}
