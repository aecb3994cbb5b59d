//! Following `<include path="...">` in BehaviorTree.CPP XML, confined to the
//! project folder.
//!
//! [`read_documents`] reads the given tree files and, depth first, every file
//! they include; an included file's `<BehaviorTree>`s join the forest as if the
//! file were listed in the manifest's `trees`. A path is relative to the
//! folder of the file that includes it, as in BehaviorTree.CPP. Each file is
//! read once, however often it is listed or included (files are compared by
//! canonical path). An included file's `main_tree_to_execute` is ignored, as
//! BehaviorTree.CPP ignores it, unless the file is also listed itself.
//!
//! Refused, each an [`InputError`] at the `<include>` (file, line, column):
//! - an absolute path, and a path that resolves outside the project root
//!   (through `..` or a symbolic link: the check is on the canonical path), so
//!   that a tree file cannot make btltl read arbitrary files;
//! - `ros_pkg="..."` (v4): the path is inside a ROS package, which only a ROS
//!   installation can locate. Silently skipping it would leave SubTrees
//!   unresolved with a less helpful message, so it is an error; such a file
//!   can be verified by listing the package's tree files in `trees` and
//!   removing the `<include>`;
//! - a cycle of includes (BehaviorTree.CPP would recurse without end);
//! - a missing or unreadable file, and more than [`MAX_FILES`] files in all.

use super::memo::{self, Memo};
use crate::source::{InputError, InputErrors};
use crate::tree::{Forest, Include, Part, Placement};
use std::collections::{HashMap, HashSet};
use std::ffi::OsString;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// The most tree files one project may read, listed and included together: a
/// bound on the work a chain of includes can cause.
pub const MAX_FILES: usize = 10_000;

/// Read `files` and every file they include (confined to `root`) into a
/// [`Forest`].
pub fn read_forest(files: &[PathBuf], root: &Path) -> Result<Forest, InputErrors> {
    read_forest_with(files, root, &mut Memo::off())
}

/// [`read_forest`], keeping listed files that `memo` has seen (same name,
/// same text, this build) as outlines, parsed only if one of their trees is
/// needed; the outlines of files parsed now go to `memo.fresh`.
pub fn read_forest_with(
    files: &[PathBuf],
    root: &Path,
    memo: &mut Memo<'_>,
) -> Result<Forest, InputErrors> {
    let (parts, placements) = read_parts(files, root, memo)?;
    Forest::placed(parts, placements)
}

/// Read `files` (in order) and, after each, the files it includes, depth
/// first; every error of every file is reported.
fn read_parts(
    files: &[PathBuf],
    root: &Path,
    memo: &mut Memo<'_>,
) -> Result<(Vec<Part>, Vec<Placement>), InputErrors> {
    let root_dir = if root.as_os_str().is_empty() {
        Path::new(".")
    } else {
        root
    };
    let root = std::fs::canonicalize(root_dir).map_err(|e| {
        InputError::general(format!(
            "cannot read the project folder {}: {e}",
            root_dir.display()
        ))
    })?;
    // The listed files are read and parsed in parallel up front (a large
    // repository has hundreds); includes are then followed in order.
    use rayon::prelude::*;
    let canonical_of = canonical_paths(files);
    let texts: Vec<(PathBuf, Arc<str>, Result<String, InputError>)> = files
        .par_iter()
        .zip(&canonical_of)
        .filter_map(|(f, canonical)| {
            let canonical = canonical.clone()?;
            let file: Arc<str> = Arc::from(f.to_string_lossy().as_ref());
            let text = crate::source::read_text(&canonical, &file);
            Some((canonical, file, text))
        })
        .collect();
    // A file this build has parsed before, with this name and text, comes
    // back as its outline; the others are parsed now, in parallel.
    let contents: Vec<Option<[u8; 32]>> = texts
        .par_iter()
        .map(|(_, file, text)| {
            let text = text.as_ref().ok().filter(|_| memo.is_on())?;
            Some(crate::read::xml::content_hash(file, text))
        })
        .collect();
    let keys: Vec<Option<[u8; 32]>> = contents
        .iter()
        .map(|c| c.as_ref().map(memo::outline_key))
        .collect();
    let recalled = memo.recall(&keys);
    let read: Vec<(PathBuf, Result<Part, InputError>, Fresh)> = texts
        .into_par_iter()
        .zip(recalled)
        .zip(&contents)
        .map(|(((canonical, file, text), bytes), content)| {
            let text = match text {
                Ok(t) => t,
                Err(e) => return (canonical, Err(e), Fresh::Nothing),
            };
            let outline = bytes
                .as_ref()
                .map(|b| memo::recall_outline(b, &file, content));
            match outline {
                Some(Some(outline)) => {
                    let part = Part::Outlined {
                        outline,
                        text: Arc::from(text),
                        parse: |text, file| crate::read::xml::parse_document(text, file).ok(),
                    };
                    (canonical, Ok(part), Fresh::Nothing)
                }
                unusable => {
                    let doc = crate::read::xml::parse_document(&text, &file);
                    let fresh = match (&doc, content) {
                        (Ok(doc), Some(c)) => Fresh::Entry(
                            memo::outline_key(c),
                            memo::remember_outline(&doc.outline()),
                        ),
                        _ => Fresh::Nothing,
                    };
                    let fresh = match (unusable, fresh) {
                        (Some(None), Fresh::Entry(k, v)) => Fresh::Replacing(k, v),
                        (_, f) => f,
                    };
                    (canonical, doc.map(Part::Parsed), fresh)
                }
            }
        })
        .collect();
    let mut prefetched = Vec::with_capacity(read.len());
    for (canonical, part, fresh) in read {
        match fresh {
            Fresh::Nothing => {}
            Fresh::Entry(k, v) => memo.fresh.push((k, v)),
            Fresh::Replacing(k, v) => {
                memo.unusable += 1;
                memo.fresh.push((k, v));
            }
        }
        if matches!(part, Ok(Part::Outlined { .. })) {
            memo.recalled += 1;
        }
        prefetched.push((canonical, part));
    }
    let listed: HashSet<OsString> = prefetched
        .iter()
        .map(|(c, _)| c.as_os_str().to_owned())
        .collect();
    let mut loader = Loader {
        root,
        listed,
        seen: HashSet::new(),
        docs: Vec::new(),
        placements: Vec::new(),
        doc_of: HashMap::new(),
        errors: InputErrors::default(),
        prefetched: prefetched
            .into_iter()
            .map(|(c, part)| (c.into_os_string(), part))
            .collect(),
    };
    for (file, canonical) in files.iter().zip(canonical_of) {
        loader.read_listed(file, canonical);
    }
    loader.errors.into_result((loader.docs, loader.placements))
}

/// The canonical path of each file (`None` where there is none), resolving
/// each folder once: a repository lists hundreds of files in a few folders,
/// and `canonicalize` costs a system call per path component.
fn canonical_paths(files: &[PathBuf]) -> Vec<Option<PathBuf>> {
    let mut dirs: std::collections::HashMap<PathBuf, Option<PathBuf>> = Default::default();
    files
        .iter()
        .map(|f| {
            let is_link = std::fs::symlink_metadata(f).ok()?.file_type().is_symlink();
            match (f.parent(), f.file_name()) {
                (Some(dir), Some(name)) if !is_link => {
                    let dir = dir.to_path_buf();
                    let canonical_dir = dirs
                        .entry(dir.clone())
                        .or_insert_with(|| {
                            let d = if dir.as_os_str().is_empty() {
                                Path::new(".")
                            } else {
                                &dir
                            };
                            std::fs::canonicalize(d).ok()
                        })
                        .clone()?;
                    Some(canonical_dir.join(name))
                }
                _ => std::fs::canonicalize(f).ok(),
            }
        })
        .collect()
}

/// What reading one listed file leaves for the memo.
enum Fresh {
    Nothing,
    Entry([u8; 32], Vec<u8>),
    /// An entry that was there but could not be used, parsed again.
    Replacing([u8; 32], Vec<u8>),
}

struct Loader {
    /// Canonical project root.
    root: PathBuf,
    /// Canonical paths of the listed files. (Paths as plain strings: a
    /// canonical path has one spelling, and string hashing is much cheaper
    /// than `Path`'s component-wise hashing and comparison.)
    listed: HashSet<OsString>,
    /// Canonical paths of the files read (or being read).
    seen: HashSet<OsString>,
    docs: Vec<Part>,
    /// Per document: its name in the project and what it includes.
    placements: Vec<Placement>,
    /// Canonical path -> document index.
    doc_of: HashMap<OsString, usize>,
    errors: InputErrors,
    /// Listed files already read, by canonical path (taken when read).
    prefetched: HashMap<OsString, Result<Part, InputError>>,
}

/// A file being read: its document's index, its canonical path and folder
/// name as shown, and the next include to follow.
struct Frame {
    doc: usize,
    canonical: PathBuf,
    shown_dir: PathBuf,
    next: usize,
}

impl Loader {
    /// Read one listed file and everything it includes (an explicit stack, so
    /// that a long chain of includes cannot overflow the call stack).
    fn read_listed(&mut self, file: &Path, canonical: Option<PathBuf>) {
        let canonical = canonical.unwrap_or_else(|| file.to_path_buf());
        if self.seen.contains(canonical.as_os_str()) {
            return;
        }
        let Some(first) = self.read(file, canonical, true) else {
            return;
        };
        let mut stack = vec![first];
        while let Some(top) = stack.last_mut() {
            let Some(include) = self.docs[top.doc].includes().get(top.next).cloned() else {
                stack.pop();
                continue;
            };
            top.next += 1;
            let from = top.doc;
            let Some((canonical, shown)) = self.resolve(&include, &top.shown_dir) else {
                continue;
            };
            if let Some(i) = stack.iter().position(|f| f.canonical == canonical) {
                let chain: Vec<String> = stack[i..]
                    .iter()
                    .map(|f| self.docs[f.doc].file().to_string())
                    .chain([shown.to_string_lossy().into_owned()])
                    .collect();
                self.errors.push(InputError::at(
                    include.pos.clone(),
                    format!("include cycle: {}", chain.join(" -> ")),
                ));
                continue;
            }
            if self.seen.contains(canonical.as_os_str()) {
                if let Some(&d) = self.doc_of.get(canonical.as_os_str()) {
                    self.placements[from].includes.push(d);
                }
                continue;
            }
            let listed = self.listed.contains(canonical.as_os_str());
            if let Some(frame) = self.read(&shown, canonical, listed) {
                self.placements[from].includes.push(frame.doc);
                stack.push(frame);
            }
        }
    }

    /// Read the file at `shown` (canonical path `canonical`) as a document.
    fn read(&mut self, shown: &Path, canonical: PathBuf, listed: bool) -> Option<Frame> {
        if self.seen.len() >= MAX_FILES {
            let file: Arc<str> = Arc::from(shown.to_string_lossy().as_ref());
            self.errors.push(InputError::in_file(
                &file,
                format!("more than {MAX_FILES} tree files (listed and included) in one project"),
            ));
            return None;
        }
        self.seen.insert(canonical.as_os_str().to_owned());
        // Read through the canonical path (the one checked), named as shown.
        let file: Arc<str> = Arc::from(shown.to_string_lossy().as_ref());
        let result = match self.prefetched.remove(canonical.as_os_str()) {
            // Parsed ahead, under the name it is listed as (an include may
            // reach a listed file first; it is then named as listed).
            Some(r) => r,
            None => crate::source::read_text(&canonical, &file)
                .and_then(|text| crate::read::xml::parse_document(&text, &file))
                .map(Part::Parsed),
        };
        match result {
            Ok(mut doc) => {
                if !listed {
                    doc.drop_main_tree();
                }
                self.docs.push(doc);
                // Named relative to the project folder, as `FILE#ID` is.
                let name = canonical
                    .strip_prefix(&self.root)
                    .unwrap_or(shown)
                    .to_string_lossy()
                    .into_owned();
                self.placements.push(Placement {
                    name,
                    includes: Vec::new(),
                });
                self.doc_of
                    .insert(canonical.as_os_str().to_owned(), self.docs.len() - 1);
                Some(Frame {
                    doc: self.docs.len() - 1,
                    canonical,
                    shown_dir: shown.parent().map(Path::to_path_buf).unwrap_or_default(),
                    next: 0,
                })
            }
            Err(e) => {
                self.errors.push(e);
                None
            }
        }
    }

    /// The canonical path of an include and its name as shown (relative to
    /// the including file's folder), or `None` with an error recorded.
    fn resolve(&mut self, include: &Include, shown_dir: &Path) -> Option<(PathBuf, PathBuf)> {
        let refuse = |errors: &mut InputErrors, message: String| {
            errors.push(InputError::at(include.pos.clone(), message));
            None
        };
        let written = &include.path;
        if let Some(pkg) = &include.ros_pkg {
            return refuse(
                &mut self.errors,
                format!(
                    "<include ros_pkg=\"{pkg}\" path=\"{written}\">: a ROS package cannot be \
                     located without ROS; list its tree files in the manifest's `trees` and \
                     remove this include"
                ),
            );
        }
        let relative = Path::new(written);
        if relative.has_root() || relative.is_absolute() {
            return refuse(
                &mut self.errors,
                format!(
                    "include \"{written}\" is an absolute path; includes must be relative and \
                     stay inside the project folder {}",
                    self.root.display()
                ),
            );
        }
        let shown = normalize(&shown_dir.join(relative));
        let canonical = match std::fs::canonicalize(&shown) {
            Ok(c) => c,
            Err(e) => {
                return refuse(
                    &mut self.errors,
                    format!(
                        "included file \"{written}\" ({}) cannot be read: {e}",
                        shown.display()
                    ),
                );
            }
        };
        if !canonical.starts_with(&self.root) {
            return refuse(
                &mut self.errors,
                format!(
                    "include \"{written}\" resolves to {}, outside the project folder {}: \
                     refused",
                    canonical.display(),
                    self.root.display()
                ),
            );
        }
        if !canonical.is_file() {
            return refuse(
                &mut self.errors,
                format!("included path \"{written}\" is not a file"),
            );
        }
        Some((canonical, shown))
    }
}

/// `path` with `.` segments dropped and `dir/..` folded (for display only: the
/// canonical path is what is checked and read).
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if matches!(out.components().next_back(), Some(Component::Normal(_))) {
                    out.pop();
                } else {
                    out.push("..");
                }
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests;
