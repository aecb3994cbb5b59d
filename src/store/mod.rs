//! The content-addressed store: verdicts kept between runs, by obligation key.
//!
//! One redb file (`verdicts.redb`) in the cache folder, opened in redb's
//! multi-writer mode so that a pre-commit hook, a `watch` and a CI job can use
//! one cache at once. Values are postcard-encoded [`entry::Stored`] outcomes,
//! each prefixed with a MAC under this user's [`secret::Secret`].
//!
//! The store is never a source of truth. A value that fails its MAC (written
//! by someone else, moved between keys, flipped bytes) or fails to decode is
//! dropped with a warning and the obligation is decided again; a file redb
//! cannot open, or that makes it panic, is moved aside and rebuilt (every
//! redb call runs under [`guarded`], which also keeps the panic's message off
//! the terminal). A stored counterexample is re-evaluated on the
//! formula it refutes before it is believed.

pub mod entry;
mod error;
pub mod key;
pub mod secret;

pub use entry::Stored;
pub use error::CacheError;
pub use key::{Key, SEMANTICS_VERSION, obligation_key};

use redb::{ConcurrencyMode, Database, ReadableDatabase, ReadableTable, TableDefinition};
use secret::Secret;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// The tables, each a map from a 32-byte key to a MAC'd postcard value.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Table {
    /// Obligation key → [`Stored`] outcome.
    Verdicts,
    /// A spec's question without its tree → the shape of the tree it was
    /// proved on, with its parts' behaviors (see `check::flex`).
    Proofs,
    /// A spec (without its tree) → what its planning read and produced
    /// (see `check::memo`).
    Plans,
    /// A file's name, text and the build → what reading it produced (see
    /// `read::memo`).
    Parsed,
}

/// Tables of earlier builds, deleted with the other builds' entries.
/// (`behaviors`: parts' behaviors as text, now inside the proof records.)
const LEGACY_TABLES: [&str; 1] = ["behaviors"];

impl Table {
    pub const ALL: [Table; 4] = [Table::Verdicts, Table::Proofs, Table::Plans, Table::Parsed];

    /// The position in [`Table::ALL`].
    fn index(self) -> usize {
        self as usize
    }

    pub fn name(self) -> &'static str {
        match self {
            Table::Verdicts => "verdicts",
            Table::Proofs => "proofs",
            Table::Plans => "plans",
            Table::Parsed => "parsed",
        }
    }

    fn definition(self) -> TableDefinition<'static, &'static [u8], &'static [u8]> {
        TableDefinition::new(self.name())
    }

    /// The previous generation of the table (see [`GENERATION_BYTES`]).
    fn old_definition(self) -> TableDefinition<'static, &'static [u8], &'static [u8]> {
        TableDefinition::new(match self {
            Table::Verdicts => "verdicts.old",
            Table::Proofs => "proofs.old",
            Table::Plans => "plans.old",
            Table::Parsed => "parsed.old",
        })
    }
}

/// The cache's size bound. Each table keeps two generations: entries are
/// written to the current one. A lookup reads the current generation, then
/// the previous one, and an entry found there is copied into the current
/// one by the run's next write: what runs use survives, what no run asked
/// for within two generations goes. Once what was written to the current
/// generation (keys, MACs and payloads actually inserted) passes twice
/// what was copied into it, and at least this many bytes, the next write
/// drops the previous generation and the current one becomes it. So with a
/// live set of L bytes (what the runs ask for), a table holds about 2L in
/// each generation at most (the copies and as many new bytes), plus one
/// run's writes, or twice this minimum; each entry is copied once per
/// generation, after at least L new bytes were written. The file is
/// compacted when a generation goes or it is mostly free space.
pub const GENERATION_BYTES: u64 = 8 << 20;

/// Compact the file when it is larger than this many times what its live
/// generations hold (plus [`COMPACT_SLACK`]).
const COMPACT_RATIO: u64 = 2;
const COMPACT_SLACK: u64 = 4 << 20;

/// An entry found in a previous generation: its table, key and the stored
/// bytes as found (MAC included).
type Found = (Table, [u8; 32], Vec<u8>);

/// Entries for one table: key and (un-MAC'd) payload.
pub type Batch = (Table, Vec<([u8; 32], Vec<u8>)>);

/// The file name of the database inside the cache folder.
pub const DB_FILE: &str = "verdicts.redb";

pub struct Cache {
    secret: Secret,
    dir: PathBuf,
    /// The build whose entries this file is for (see [`Cache::put_raw`]).
    build: String,
    /// The handle reads go through, opened by the first read and kept for
    /// the others of the run (each open costs reading the file's header).
    reader: std::sync::Mutex<Option<Reader>>,
    /// Set when a read failed or the file was replaced in this run: then what
    /// the file held is gone, and the run writes back everything it knows.
    damaged: std::sync::atomic::AtomicBool,
    /// [`GENERATION_BYTES`], smaller in tests.
    generation_bytes: u64,
    /// Entries this run found in a previous generation (table, key, the
    /// stored bytes as found): written into the current one by the next
    /// write.
    promoted: std::sync::Mutex<Vec<Found>>,
}

/// A read-only handle, or a writable one where the file needed repair.
enum Reader {
    ReadOnly(Quiet<redb::ReadOnlyDatabase>),
    Writable(Quiet<Database>),
}

/// A redb handle whose drop is guarded too: closing a database flushes and
/// walks its allocator state, and redb panics there on a damaged file.
struct Quiet<T>(Option<T>);

impl<T> Quiet<T> {
    fn new(x: T) -> Self {
        Quiet(Some(x))
    }
}

impl<T> std::ops::Deref for Quiet<T> {
    type Target = T;
    fn deref(&self) -> &T {
        self.0.as_ref().expect("present until dropped")
    }
}

impl<T> std::ops::DerefMut for Quiet<T> {
    fn deref_mut(&mut self) -> &mut T {
        self.0.as_mut().expect("present until dropped")
    }
}

impl<T> Drop for Quiet<T> {
    fn drop(&mut self) {
        if let Some(x) = self.0.take() {
            let _ = guarded("closing the cache", || {
                drop(x);
                Ok(())
            });
        }
    }
}

impl Reader {
    fn begin_read(&self) -> Result<redb::ReadTransaction, redb::TransactionError> {
        match self {
            Reader::ReadOnly(db) => db.begin_read(),
            Reader::Writable(db) => db.begin_read(),
        }
    }
}

/// What a redb call inside [`guarded`] reported, in the words of the
/// specific error type it returned (`?` converts any of them). Kept as that
/// text, not as a `redb::Error`: the conversion could word it otherwise.
struct RedbMessage(String);

impl<E: std::error::Error> From<E> for RedbMessage {
    fn from(e: E) -> Self {
        RedbMessage(e.to_string())
    }
}

thread_local! {
    /// Set while this thread runs a guarded call: its panics are expected
    /// (a damaged file) and reported as a warning, not as a crash.
    static GUARDED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Once per process: a panic hook that stays silent for guarded calls and
/// hands every other panic (a bug of btltl) to the previous hook.
fn quiet_guarded_panics() {
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !GUARDED.with(|g| g.get()) {
                previous(info);
            }
        }));
    });
}

/// A redb call that neither errors nor panics: an error it reports is
/// [`CacheError::Redb`], and a panic (redb may panic on a file altered
/// behind its back, a B-tree page that points nowhere) is turned into
/// [`CacheError::Corrupt`], without a panic message.
fn guarded<T>(
    doing: &'static str,
    f: impl FnOnce() -> Result<T, RedbMessage>,
) -> Result<T, CacheError> {
    quiet_guarded_panics();
    let outer = GUARDED.with(|g| g.replace(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    GUARDED.with(|g| g.set(outer));
    match r {
        Ok(r) => r.map_err(|RedbMessage(message)| CacheError::Redb { doing, message }),
        Err(_) => Err(CacheError::Corrupt { doing }),
    }
}

fn builder() -> redb::Builder {
    let mut b = Database::builder();
    b.set_concurrency_mode(ConcurrencyMode::MultiWriter);
    b
}

/// Mark the folder as a cache: backup tools skip it (CACHEDIR.TAG) and git
/// ignores it wherever it is (a `.gitignore` of `*` inside it).
fn mark_cache_dir(dir: &Path) {
    // Created only where nothing is, not even a dangling symlink (which
    // `exists` calls absent, and a plain write would follow out of the
    // folder): `create_new` is `O_EXCL`.
    let create = |name: &str, text: &str| {
        use std::io::Write;
        if let Ok(mut f) = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(dir.join(name))
        {
            let _ = f.write_all(text.as_bytes());
        }
    };
    create(
        "CACHEDIR.TAG",
        "Signature: 8a477f597d28d172789f06886806bc55\n# btltl's verdict cache: safe to delete.\n",
    );
    create(
        ".gitignore",
        "# btltl's cache is per user and machine: never commit it.\n*\n",
    );
}

/// `Err` when `path` is a symlink, or exists and is neither a folder nor a
/// regular file (a FIFO would block a read for ever).
pub fn refuse_links(path: &Path) -> Result<(), CacheError> {
    let Ok(meta) = std::fs::symlink_metadata(path) else {
        return Ok(());
    };
    let kind = meta.file_type();
    if kind.is_symlink() {
        Err(CacheError::SymbolicLink(path.to_path_buf()))
    } else if !kind.is_dir() && !kind.is_file() {
        Err(CacheError::NotFileOrFolder(path.to_path_buf()))
    } else {
        Ok(())
    }
}

/// Which build the entries of a file are for: `"build"` → its id.
const META: TableDefinition<'static, &'static str, &'static [u8]> = TableDefinition::new("meta");

/// Whether a read may repair (rewrite) a file that needs it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Repair {
    Allowed,
    NotNow,
}

/// What a read found.
enum Read {
    Values(Vec<Option<Vec<u8>>>),
    /// The file is missing or has no table yet.
    Empty,
}

impl Cache {
    /// The cache in `dir`. The database file is opened only for the moment
    /// it is read or written, never while obligations are decided, so other
    /// processes wait as little as possible. `Err` when no cache can be used
    /// (no secret to bind entries with). A team key that is set but cannot
    /// be used is a warning, and the user's own secret is used.
    pub fn open(dir: &Path, warnings: &mut Vec<String>) -> Result<Cache, CacheError> {
        // The database may come with the repository: a symlink would make
        // the cache write wherever it points. (The default folder itself is
        // checked by the caller; a `--cache DIR` that is a symlink is the
        // user's choice.)
        refuse_links(&dir.join(DB_FILE))?;
        let team = secret::team_key().unwrap_or_else(|e| {
            warnings.push(format!(
                "{e}: the cache is kept under this user's own secret instead"
            ));
            None
        });
        let secret = match team {
            Some(team) => team,
            None => Secret::load_or_create().map_err(|e| CacheError::NoSecret(Box::new(e)))?,
        };
        Ok(Cache {
            secret,
            dir: dir.to_path_buf(),
            build: crate::BUILD_ID.to_string(),
            reader: std::sync::Mutex::new(None),
            damaged: std::sync::atomic::AtomicBool::new(false),
            generation_bytes: GENERATION_BYTES,
            promoted: std::sync::Mutex::new(Vec::new()),
        })
    }

    /// [`Cache::open`] as if by another build (for tests of eviction).
    #[cfg(test)]
    fn open_as(dir: &Path, build: &str) -> Result<Cache, CacheError> {
        let mut c = Cache::open(dir, &mut Vec::new())?;
        c.build = build.to_string();
        Ok(c)
    }

    fn db_path(&self) -> PathBuf {
        self.dir.join(DB_FILE)
    }

    /// Open for writing, creating the folder and the file; a file redb cannot
    /// open (garbage, truncated, another format) holds nothing we could
    /// trust, so it is replaced.
    fn open_writable(&self, warnings: &mut Vec<String>) -> Result<Quiet<Database>, CacheError> {
        std::fs::create_dir_all(&self.dir).map_err(|source| CacheError::Io {
            path: self.dir.clone(),
            source,
        })?;
        mark_cache_dir(&self.dir);
        let path = self.db_path();
        refuse_links(&path)?;
        // A file this user may not write is not damaged: it is kept.
        if path.exists()
            && let Err(e) = std::fs::OpenOptions::new()
                .read(true)
                .write(true)
                .open(&path)
            && matches!(
                e.kind(),
                std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::ReadOnlyFilesystem
            )
        {
            return Err(CacheError::ReadOnly { path, source: e });
        }
        let open = || {
            guarded("opening the cache", || {
                Ok(Quiet::new(builder().create(&path)?))
            })
        };
        match open() {
            Ok(db) => Ok(db),
            Err(e) if path.exists() => {
                self.set_aside(e, warnings)?;
                open()
            }
            Err(e) => Err(e),
        }
    }

    /// Move a file that cannot be trusted out of the way (to
    /// `verdicts.redb.damaged`, replacing an older one: it is kept for a
    /// bug report, never read), so that the next open builds a fresh one.
    fn set_aside(&self, why: CacheError, warnings: &mut Vec<String>) -> Result<(), CacheError> {
        let path = self.db_path();
        let aside = self.dir.join(format!("{DB_FILE}.damaged"));
        self.mark_damaged();
        match std::fs::rename(&path, &aside) {
            Ok(()) => {
                warnings.push(format!(
                    "{}: {why}; moved aside to {} and rebuilt",
                    path.display(),
                    aside.display()
                ));
                Ok(())
            }
            Err(source) => {
                let e = CacheError::CannotSetAside {
                    path,
                    why: Box::new(why),
                    source,
                };
                warnings.push(format!("{e}; running without the cache"));
                Err(e)
            }
        }
    }

    fn read(
        &self,
        table: Table,
        keys: &[[u8; 32]],
        warnings: &mut Vec<String>,
        repair: Repair,
    ) -> Result<Read, CacheError> {
        let path = self.db_path();
        if !path.exists() {
            return Ok(Read::Empty);
        }
        // Read-only first: it neither writes nor syncs. A file that was not
        // closed cleanly (a killed run) needs the repair a writable open does.
        let lookup = |tx: redb::ReadTransaction| -> Result<Read, RedbMessage> {
            let open = |d| match tx.open_table(d) {
                Ok(t) => Ok(Some(t)),
                Err(redb::TableError::TableDoesNotExist(_)) => Ok(None),
                Err(e) => Err(RedbMessage::from(e)),
            };
            // (The previous generation is opened only for a key the current
            // one lacks: a warm run finds everything in the current one.)
            let current = open(table.definition())?;
            let mut old = None;
            let mut old_opened = false;
            let get = |t: &Option<redb::ReadOnlyTable<&[u8], &[u8]>>, k: &[u8; 32]| match t {
                Some(t) => t
                    .get(k.as_slice())
                    .map(|v| v.map(|v| v.value().to_vec()))
                    .map_err(RedbMessage::from),
                None => Ok(None),
            };
            let mut promoted = Vec::new();
            let mut values = Vec::with_capacity(keys.len());
            for k in keys {
                let mut v = get(&current, k)?;
                if v.is_none() {
                    if !old_opened {
                        old = open(table.old_definition())?;
                        old_opened = true;
                    }
                    v = get(&old, k)?;
                    if let Some(bytes) = &v {
                        promoted.push((table, *k, bytes.clone()));
                    }
                }
                values.push(v);
            }
            self.promoted
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .extend(promoted);
            Ok(Read::Values(values))
        };
        let mut reader = self.reader.lock().unwrap_or_else(|e| e.into_inner());
        if reader.is_none() {
            let read_only = guarded("reading the cache", || {
                Ok(Quiet::new(builder().open_read_only(&path)?))
            });
            *reader = Some(match (read_only, repair) {
                (Ok(db), _) => Reader::ReadOnly(db),
                (Err(_), Repair::Allowed) => Reader::Writable(self.open_writable(warnings)?),
                // Not now: the caller does without (and a later read repairs).
                (Err(_), Repair::NotNow) => return Ok(Read::Empty),
            });
        }
        let handle = reader.as_ref().expect("opened above");
        let r = guarded("reading the cache", || lookup(handle.begin_read()?));
        match r {
            Ok(read) => Ok(read),
            Err(e) => {
                // Do not keep a handle that failed, nor a file that made
                // redb panic: the run's writes go to a fresh one.
                *reader = None;
                // (Not on a read that may not write: a run with bad input
                // leaves the file as it found it. `set_aside` keeps the
                // reason it is given and this read reports it too, so it
                // gets a second `Corrupt`, made from the same `doing`.)
                if let CacheError::Corrupt { doing } = e
                    && repair == Repair::Allowed
                {
                    let _ = self.set_aside(CacheError::Corrupt { doing }, warnings);
                }
                Err(e)
            }
        }
    }

    fn mark_damaged(&self) {
        self.damaged
            .store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether this run found the file damaged (and so must write back all
    /// it knows, not only what it decided).
    pub fn damaged(&self) -> bool {
        self.damaged.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Open the file for writing now (keeping the handle for the write), so
    /// that a file that cannot take writes is found, and replaced, before the
    /// run decides what to write.
    pub fn prepare_write(&self, warnings: &mut Vec<String>) {
        let mut reader = self.reader.lock().unwrap_or_else(|e| e.into_inner());
        if !matches!(*reader, Some(Reader::Writable(_))) {
            *reader = None;
            match self.open_writable(warnings) {
                Ok(db) => *reader = Some(Reader::Writable(db)),
                Err(_) => self.mark_damaged(),
            }
        }
    }

    /// Let go of the read handle (before a long decision phase, so the file
    /// is held open only while it is used).
    pub fn release(&self) {
        self.reader.lock().unwrap_or_else(|e| e.into_inner()).take();
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Whether this run found entries in a previous generation, which its
    /// next write copies forward.
    pub fn has_promotions(&self) -> bool {
        !self
            .promoted
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .is_empty()
    }

    /// Look every key of `table` up in one read transaction; the payloads
    /// whose MAC verifies. An entry that fails is reported and treated as
    /// missing.
    pub fn get_raw(
        &self,
        table: Table,
        keys: &[[u8; 32]],
        warnings: &mut Vec<String>,
    ) -> Vec<Option<Vec<u8>>> {
        self.get_raw_with(table, keys, warnings, Repair::Allowed)
    }

    /// [`Cache::get_raw`] that never writes: a file that needs repair (or
    /// cannot be read) gives nothing, and is left as it is. For reads made
    /// before the run knows its input is good (bad input writes nothing).
    pub fn get_raw_read_only(
        &self,
        table: Table,
        keys: &[[u8; 32]],
        warnings: &mut Vec<String>,
    ) -> Vec<Option<Vec<u8>>> {
        self.get_raw_with(table, keys, warnings, Repair::NotNow)
    }

    fn get_raw_with(
        &self,
        table: Table,
        keys: &[[u8; 32]],
        warnings: &mut Vec<String>,
        repair: Repair,
    ) -> Vec<Option<Vec<u8>>> {
        let raw = match self.read(table, keys, warnings, repair) {
            Ok(Read::Values(v)) => v,
            Ok(Read::Empty) => return keys.iter().map(|_| None).collect(),
            Err(_) if repair == Repair::NotNow => return keys.iter().map(|_| None).collect(),
            Err(e) => {
                warnings.push(format!("{}: {e}; deciding afresh", self.dir.display()));
                self.mark_damaged();
                return keys.iter().map(|_| None).collect();
            }
        };
        let mut rejected = 0usize;
        let values = keys
            .iter()
            .zip(raw)
            .map(|(k, bytes)| {
                let bytes = bytes?;
                let payload = self.verify(table, k, &bytes);
                if payload.is_none() {
                    rejected += 1;
                }
                payload
            })
            .collect();
        if rejected > 0 {
            warnings.push(format!(
                "{}: {rejected} cache entr{} ({}) {} not made under this run's secret (this user's, or the team key), or damaged: ignored and decided again",
                self.dir.display(),
                if rejected == 1 { "y" } else { "ies" },
                table.name(),
                if rejected == 1 { "was" } else { "were" }
            ));
        }
        values
    }

    /// Verdicts by obligation key; a value that does not decode is missing.
    pub fn get_many(&self, keys: &[Key], warnings: &mut Vec<String>) -> Vec<Option<Stored>> {
        let raw: Vec<[u8; 32]> = keys.iter().map(|k| k.0).collect();
        let values = self.get_raw(Table::Verdicts, &raw, warnings);
        let mut undecodable = 0;
        let out = values
            .into_iter()
            .map(|v| {
                let v = v?;
                let d = Stored::decode(&v);
                if d.is_none() {
                    undecodable += 1;
                }
                d
            })
            .collect();
        if undecodable > 0 {
            warnings.push(format!(
                "{}: {undecodable} cached verdict(s) could not be decoded: decided again",
                self.dir.display()
            ));
        }
        out
    }

    /// The payload of an entry if its MAC verifies.
    fn verify(&self, table: Table, key: &[u8; 32], bytes: &[u8]) -> Option<Vec<u8>> {
        if bytes.len() < 32 {
            return None;
        }
        let (mac, payload) = bytes.split_at(32);
        let expected = blake3::Hash::from(self.secret.mac(table.name(), key, payload));
        // blake3::Hash compares in constant time.
        if expected != blake3::Hash::from(<[u8; 32]>::try_from(mac).ok()?) {
            return None;
        }
        Some(payload.to_vec())
    }

    /// Every key hashes the build in, so another build's entries can never
    /// be read by this one: when the file was last written by another build
    /// (or before builds were recorded), its tables are emptied first, so
    /// that rebuilding btltl does not grow the cache by a whole project's
    /// worth each time. Two builds sharing one cache evict each other.
    fn evict_other_builds(&self, tx: &redb::WriteTransaction) -> Result<(), redb::Error> {
        let mut meta = tx.open_table(META)?;
        let ours = self.build.as_bytes();
        if meta.get("build")?.is_some_and(|v| v.value() == ours) {
            return Ok(());
        }
        meta.insert("build", ours)?;
        meta.remove(COMPACTED_KEY)?;
        for t in Table::ALL {
            meta.remove(generation_key(t))?;
            meta.remove(old_generation_key(t))?;
            meta.remove(copied_key(t))?;
        }
        drop(meta);
        for t in Table::ALL {
            tx.delete_table(t.definition())?;
            tx.delete_table(t.old_definition())?;
        }
        for name in LEGACY_TABLES {
            tx.delete_table(TableDefinition::<&[u8], &[u8]>::new(name))?;
        }
        Ok(())
    }

    /// Record verdicts in one write transaction.
    pub fn put_many(&self, entries: &[(Key, Stored)], warnings: &mut Vec<String>) {
        let raw: Vec<([u8; 32], Vec<u8>)> =
            entries.iter().map(|(k, v)| (k.0, v.encode())).collect();
        self.put_raw(&[(Table::Verdicts, raw)], warnings);
    }

    /// Record payloads in several tables in one write transaction (durable
    /// when it returns).
    pub fn put_raw(&self, batches: &[Batch], warnings: &mut Vec<String>) {
        if batches.iter().all(|(_, b)| b.is_empty()) && !self.has_promotions() {
            return;
        }
        // A read handle of this process is let go first: the write must see
        // the file as the other processes do.
        let kept = self.reader.lock().unwrap_or_else(|e| e.into_inner()).take();
        let db = match kept {
            Some(Reader::Writable(db)) => Ok(db),
            _ => self.open_writable(warnings),
        };
        let mut db = match db {
            Ok(db) => db,
            Err(e) => {
                warnings.push(format!("{}: {e}; verdicts not kept", self.dir.display()));
                return;
            }
        };
        match self.write(&mut db, batches) {
            Ok(()) => {}
            Err(e @ CacheError::Corrupt { .. }) => {
                // A file that made redb panic: set it aside and write to a
                // fresh one.
                drop(db);
                if self.set_aside(e, warnings).is_err() {
                    return;
                }
                let again = self
                    .open_writable(warnings)
                    .and_then(|mut db| self.write(&mut db, batches));
                if let Err(e) = again {
                    warnings.push(format!("{}: {e}; verdicts not kept", self.dir.display()));
                }
            }
            Err(e) => warnings.push(format!("{}: {e}; verdicts not kept", self.dir.display())),
        }
    }

    /// `batches`, and the entries promoted from a previous generation, in
    /// one write transaction; then the file compacted if a generation was
    /// dropped or it is mostly free space.
    fn write(&self, db: &mut Database, batches: &[Batch]) -> Result<(), CacheError> {
        let promoted =
            std::mem::take(&mut *self.promoted.lock().unwrap_or_else(|e| e.into_inner()));
        let path = self.db_path();
        let compact = guarded("writing the cache", || {
            let tx = db.begin_write()?;
            self.evict_other_builds(&tx)?;
            let rotated = self.rotate(&tx)?;
            // Bytes actually written, per table (most content-addressed
            // entries are there already).
            let mut written = [0u64; Table::ALL.len()];
            let mut copied = [0u64; Table::ALL.len()];
            for (which, key, bytes) in &promoted {
                let mut table = tx.open_table(which.definition())?;
                if table.get(key.as_slice())?.is_none() {
                    table.insert(key.as_slice(), bytes.as_slice())?;
                    written[which.index()] += 32 + bytes.len() as u64;
                    copied[which.index()] += 32 + bytes.len() as u64;
                }
            }
            for (which, entries) in batches {
                let mut table = tx.open_table(which.definition())?;
                for (k, payload) in entries {
                    let mut bytes = self.secret.mac(which.name(), k, payload).to_vec();
                    bytes.extend_from_slice(payload);
                    // Content-addressed entries are mostly there already:
                    // an insert would still copy the B-tree path it touches.
                    let same = table
                        .get(k.as_slice())?
                        .is_some_and(|v| v.value() == bytes.as_slice());
                    if !same {
                        table.insert(k.as_slice(), bytes.as_slice())?;
                        written[which.index()] += 32 + bytes.len() as u64;
                    }
                }
            }
            let live = account(&tx, &written, &copied)?;
            let compacted = {
                let meta = tx.open_table(META)?;
                meta_u64(&meta, COMPACTED_KEY)?
            };
            tx.commit()?;
            let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
            // (Mostly free space, and grown since the last compaction: a
            // compacted file can stay above the ratio, as pages keep their
            // free room.)
            let free =
                size > COMPACT_RATIO * live + COMPACT_SLACK && size > COMPACT_RATIO * compacted;
            Ok(rotated || free)
        })?;
        if compact {
            // (Best effort: another process's open transaction makes redb
            // refuse, and the next write tries again.)
            let _ = guarded("compacting the cache", || {
                db.compact(redb::CompactionMode::Balanced)?;
                let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
                let tx = db.begin_write()?;
                tx.open_table(META).and_then(|mut meta| {
                    meta.insert(COMPACTED_KEY, size.to_le_bytes().as_slice())
                        .map(|_| ())
                        .map_err(Into::into)
                })?;
                tx.commit()?;
                Ok(())
            });
        }
        Ok(())
    }

    /// Start a new generation of every table whose current one holds more
    /// than twice the previous one (and more than the minimum): the
    /// previous generation is dropped and the current one renamed to it.
    /// Whether any was.
    fn rotate(&self, tx: &redb::WriteTransaction) -> Result<bool, redb::Error> {
        let mut meta = tx.open_table(META)?;
        let mut rotated = false;
        for t in Table::ALL {
            let current = meta_u64(&meta, generation_key(t))?;
            let copied = meta_u64(&meta, copied_key(t))?;
            if current > self.generation_bytes.max(copied.saturating_mul(2)) {
                tx.delete_table(t.old_definition())?;
                match tx.rename_table(t.definition(), t.old_definition()) {
                    Ok(()) | Err(redb::TableError::TableDoesNotExist(_)) => {}
                    Err(e) => return Err(e.into()),
                }
                meta.insert(old_generation_key(t), current.to_le_bytes().as_slice())?;
                meta.insert(generation_key(t), 0u64.to_le_bytes().as_slice())?;
                meta.insert(copied_key(t), 0u64.to_le_bytes().as_slice())?;
                rotated = true;
            }
        }
        Ok(rotated)
    }
}

/// Add what a write put into each table (`written`, of which `copied`
/// from the previous generation, in [`Table::ALL`] order) to its current
/// generation; the bytes the live generations of all tables hold.
fn account(
    tx: &redb::WriteTransaction,
    written: &[u64],
    copied: &[u64],
) -> Result<u64, redb::Error> {
    let mut meta = tx.open_table(META)?;
    let mut live = 0u64;
    for (i, t) in Table::ALL.iter().enumerate() {
        let current = meta_u64(&meta, generation_key(*t))?.saturating_add(written[i]);
        if written[i] > 0 {
            meta.insert(generation_key(*t), current.to_le_bytes().as_slice())?;
        }
        if copied[i] > 0 {
            let total = meta_u64(&meta, copied_key(*t))?.saturating_add(copied[i]);
            meta.insert(copied_key(*t), total.to_le_bytes().as_slice())?;
        }
        let old = meta_u64(&meta, old_generation_key(*t))?;
        live = live.saturating_add(current).saturating_add(old);
    }
    Ok(live)
}

/// A `meta` counter (0 when missing or malformed).
fn meta_u64(meta: &redb::Table<&str, &[u8]>, key: &str) -> Result<u64, redb::Error> {
    Ok(meta
        .get(key)?
        .and_then(|v| <[u8; 8]>::try_from(v.value()).ok())
        .map_or(0, u64::from_le_bytes))
}

/// The `meta` keys of a table's generation sizes (bytes written into its
/// current and its previous generation).
fn generation_key(t: Table) -> &'static str {
    match t {
        Table::Verdicts => "generation:verdicts",
        Table::Proofs => "generation:proofs",
        Table::Plans => "generation:plans",
        Table::Parsed => "generation:parsed",
    }
}

/// The `meta` key of the file's size after its last compaction.
const COMPACTED_KEY: &str = "compacted size";

/// The `meta` key of what was copied into a table's current generation
/// from its previous one.
fn copied_key(t: Table) -> &'static str {
    match t {
        Table::Verdicts => "copied:verdicts",
        Table::Proofs => "copied:proofs",
        Table::Plans => "copied:plans",
        Table::Parsed => "copied:parsed",
    }
}

fn old_generation_key(t: Table) -> &'static str {
    match t {
        Table::Verdicts => "old generation:verdicts",
        Table::Proofs => "old generation:proofs",
        Table::Plans => "old generation:plans",
        Table::Parsed => "old generation:parsed",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("btltl-store-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn get(cache: &Cache, table: Table, key: [u8; 32]) -> Option<Vec<u8>> {
        let mut w = Vec::new();
        let v = cache.get_raw(table, &[key], &mut w).remove(0);
        assert!(w.is_empty(), "{w:?}");
        v
    }

    /// `n` entries of `size` bytes, keys from `first` on.
    fn entries(first: u32, n: u32, size: usize) -> Vec<([u8; 32], Vec<u8>)> {
        (first..first + n)
            .map(|i| {
                let mut k = [0u8; 32];
                k[..4].copy_from_slice(&i.to_le_bytes());
                (k, vec![i as u8; size])
            })
            .collect()
    }

    fn key(i: u32) -> [u8; 32] {
        entries(i, 1, 0)[0].0
    }

    /// Writes of 10 new entries of 100 bytes into 1,000-byte generations:
    /// an entry no run asks for is dropped after a few writes, one that a
    /// run finds (in either generation) before each write is kept.
    #[test]
    fn generations_drop_what_no_run_used() {
        let dir = scratch("generations");
        let mut w = Vec::new();
        let mut gone_at = None;
        for batch in 0..40 {
            let mut c = Cache::open_as(&dir, "gen").unwrap();
            c.generation_bytes = 1000;
            // Key 1 is asked for by every run; key 0 only once written.
            assert!(
                batch == 0 || get(&c, Table::Verdicts, key(1)).is_some(),
                "{batch}"
            );
            c.put_raw(&[(Table::Verdicts, entries(batch * 10, 10, 100))], &mut w);
            let fresh = Cache::open_as(&dir, "gen").unwrap();
            if gone_at.is_none() && get(&fresh, Table::Verdicts, key(0)).is_none() {
                gone_at = Some(batch);
            }
        }
        assert!(gone_at.is_some_and(|b| b > 1), "key 0 gone at {gone_at:?}");
        let c = Cache::open_as(&dir, "gen").unwrap();
        assert!(get(&c, Table::Verdicts, key(1)).is_some(), "used, so kept");
        assert!(get(&c, Table::Verdicts, key(395)).is_some(), "the newest");
        assert!(w.is_empty(), "{w:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Two hundred writes of 20 KB of new entries, none asked for again:
    /// with 64 KiB generations the file stays small (compacted as
    /// generations go); without a bound it holds all 4 MB.
    #[test]
    fn the_file_is_bounded_by_its_generations() {
        let size = |generation: u64, name: &str| {
            let dir = scratch(name);
            let mut c = Cache::open_as(&dir, "bound").unwrap();
            c.generation_bytes = generation;
            let mut w = Vec::new();
            let mut largest = 0;
            for batch in 0..200 {
                c.put_raw(&[(Table::Proofs, entries(batch * 20, 20, 1000))], &mut w);
                largest = largest.max(std::fs::metadata(dir.join(DB_FILE)).unwrap().len());
            }
            assert!(w.is_empty(), "{w:?}");
            let _ = std::fs::remove_dir_all(&dir);
            largest
        };
        let bounded = size(64 << 10, "bounded");
        let unbounded = size(u64::MAX, "unbounded");
        eprintln!("largest file: {bounded} bytes bounded, {unbounded} unbounded");
        assert!(unbounded > 4_000_000, "{unbounded}");
        assert!(bounded < 1_500_000, "{bounded}");
    }

    #[test]
    fn a_write_by_another_build_evicts_this_ones_entries() {
        let dir = scratch("evict");
        let a = Cache::open_as(&dir, "build A").unwrap();
        let mut w = Vec::new();
        a.put_raw(&[(Table::Verdicts, vec![([1; 32], b"a".to_vec())])], &mut w);
        a.put_raw(&[(Table::Plans, vec![([2; 32], b"b".to_vec())])], &mut w);
        assert!(w.is_empty(), "{w:?}");
        drop(a);
        // The same build keeps what it wrote, across writes and opens.
        let a = Cache::open_as(&dir, "build A").unwrap();
        assert_eq!(get(&a, Table::Verdicts, [1; 32]), Some(b"a".to_vec()));
        assert_eq!(get(&a, Table::Plans, [2; 32]), Some(b"b".to_vec()));
        drop(a);
        // Another build's first write empties every table first.
        let b = Cache::open_as(&dir, "build B").unwrap();
        b.put_raw(&[(Table::Parsed, vec![([3; 32], b"c".to_vec())])], &mut w);
        assert!(w.is_empty(), "{w:?}");
        drop(b);
        let b = Cache::open_as(&dir, "build B").unwrap();
        assert_eq!(get(&b, Table::Verdicts, [1; 32]), None);
        assert_eq!(get(&b, Table::Plans, [2; 32]), None);
        assert_eq!(get(&b, Table::Parsed, [3; 32]), Some(b"c".to_vec()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
