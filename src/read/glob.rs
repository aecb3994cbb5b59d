//! File patterns of the manifest (`trees = ["behavior_trees/**/*.xml"]`).
//!
//! A small glob, written here rather than pulled in as a dependency because the
//! manifest needs only this much: patterns are `/`-separated and relative to a
//! base folder (or absolute); in a segment `*` matches any run of characters
//! and `?` exactly one; a whole segment `**` matches zero or more folders. No
//! character classes, braces or escapes: every other character is literal.
//! Wildcards do not match a leading `.` (hidden files and folders, such as
//! `.git` or the `.btltl` cache, are skipped unless the pattern spells the dot),
//! and `**` does not descend more than [`MAX_DEPTH`] folders (symbolic links
//! are followed, but no folder is walked again for the same rest of the
//! pattern unless it is now met less deep, with more of the depth bound
//! left: a link back up the tree, or two links to one folder, would
//! otherwise walk 2^32 paths). A file may be matched through whichever way
//! to it the walk takes first, so callers compare matches by canonical
//! path. Matches are files only, returned sorted and without duplicates.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// How deep `**` descends below the folder where it starts.
pub const MAX_DEPTH: usize = 32;

/// Whether `pattern` has any wildcard (otherwise it names one path).
pub fn has_wildcards(pattern: &str) -> bool {
    pattern.contains(['*', '?'])
}

/// Whether one path segment `name` matches the segment pattern `pattern`.
pub fn segment_matches(pattern: &str, name: &str) -> bool {
    if name.starts_with('.') && !pattern.starts_with('.') {
        return false;
    }
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    // Iterative matcher with one backtrack point (the last `*`).
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) && p[i] != '*' {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

/// The files under `base` that `pattern` matches, sorted. Folders that cannot
/// be read are skipped.
pub fn expand(base: &Path, pattern: &str) -> Vec<PathBuf> {
    let (start, rest) = match pattern.strip_prefix('/') {
        Some(rest) => (PathBuf::from("/"), rest),
        None => (base.to_path_buf(), pattern),
    };
    let segments: Vec<&str> = rest.split('/').filter(|s| !s.is_empty()).collect();
    let mut out = Vec::new();
    if !segments.is_empty() {
        let mut walked = HashMap::new();
        walk(&start, &segments, 0, &mut walked, &mut out);
    }
    out.sort();
    out.dedup();
    out
}

/// What a directory entry is, from the directory listing where it says
/// (no system call per entry), following symbolic links otherwise.
#[derive(Copy, Clone, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Kind {
    File,
    Dir,
    Other,
}

fn kind_of(path: &Path, listed: Option<std::fs::FileType>) -> Kind {
    match listed {
        Some(t) if t.is_file() => Kind::File,
        Some(t) if t.is_dir() => Kind::Dir,
        Some(t) if !t.is_symlink() => Kind::Other,
        _ if path.is_file() => Kind::File,
        _ if path.is_dir() => Kind::Dir,
        _ => Kind::Other,
    }
}

fn sorted_entries(dir: &Path) -> Vec<(String, PathBuf, Kind)> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<(String, PathBuf, Kind)> = rd
        .filter_map(Result::ok)
        .map(|e| {
            let path = e.path();
            let kind = kind_of(&path, e.file_type().ok());
            (e.file_name().to_string_lossy().into_owned(), path, kind)
        })
        .collect();
    v.sort();
    v
}

/// Folders already walked (by their canonical path, or the path itself
/// where it has none) with the rest of the pattern they were walked for,
/// and the least depth they were walked at.
type Walked = HashMap<(PathBuf, String), usize>;

fn walk(dir: &Path, segments: &[&str], depth: usize, walked: &mut Walked, out: &mut Vec<PathBuf>) {
    let Some((&seg, rest)) = segments.split_first() else {
        return;
    };
    let real = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    // (Each key is walked at most MAX_DEPTH + 1 times, each time less deep.)
    match walked.entry((real, segments.join("/"))) {
        std::collections::hash_map::Entry::Occupied(e) if *e.get() <= depth => return,
        std::collections::hash_map::Entry::Occupied(mut e) => {
            e.insert(depth);
        }
        std::collections::hash_map::Entry::Vacant(e) => {
            e.insert(depth);
        }
    }
    let last = rest.is_empty();
    if seg == "**" {
        if last {
            // `dir/**` means every file below `dir`.
            walk(dir, &["*"], depth, walked, out);
        } else {
            walk(dir, rest, depth, walked, out);
        }
        if depth < MAX_DEPTH {
            for (name, path, kind) in sorted_entries(dir) {
                if !name.starts_with('.') && kind == Kind::Dir {
                    walk(&path, segments, depth + 1, walked, out);
                }
            }
        }
        return;
    }
    if !has_wildcards(seg) {
        let path = dir.join(seg);
        if last {
            if path.is_file() {
                out.push(path);
            }
        } else if path.is_dir() {
            walk(&path, rest, depth, walked, out);
        }
        return;
    }
    for (name, path, kind) in sorted_entries(dir) {
        if !segment_matches(seg, &name) {
            continue;
        }
        if last {
            if kind == Kind::File {
                out.push(path);
            }
        } else if kind == Kind::Dir {
            walk(&path, rest, depth, walked, out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An empty folder of this test's own under the system's temporary one.
    fn scratch(name: &str) -> PathBuf {
        let root = std::env::temp_dir().join(format!("btltl-glob-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        root
    }

    #[test]
    fn segments() {
        assert!(segment_matches("*.xml", "a.xml"));
        assert!(!segment_matches("*.xml", ".xml"));
        assert!(segment_matches(".*", ".hidden"));
        assert!(segment_matches("a?c", "abc"));
        assert!(!segment_matches("a?c", "ac"));
        assert!(segment_matches("*a*b*", "xxaxxbxx"));
        assert!(!segment_matches("*a*b", "xxaxxbxxc"));
        assert!(segment_matches("**", "anything"));
        assert!(segment_matches("tree.xml", "tree.xml"));
        assert!(!segment_matches("tree.xml", "tree.xmlx"));
        assert!(segment_matches("ü*", "über"));
    }

    #[test]
    fn expands_patterns_in_a_folder() {
        let root = scratch("patterns");
        for f in [
            "trees/a.xml",
            "trees/b.txt",
            "trees/sub/c.xml",
            "trees/sub/deeper/d.xml",
            "trees/.hidden/e.xml",
            "top.xml",
        ] {
            let p = root.join(f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(&p, "x").unwrap();
        }
        let rel = |v: Vec<PathBuf>| -> Vec<String> {
            v.iter()
                .map(|p| {
                    p.strip_prefix(&root)
                        .unwrap()
                        .to_string_lossy()
                        .into_owned()
                })
                .collect()
        };
        assert_eq!(
            rel(expand(&root, "trees/**/*.xml")),
            ["trees/a.xml", "trees/sub/c.xml", "trees/sub/deeper/d.xml"]
        );
        assert_eq!(rel(expand(&root, "trees/*.xml")), ["trees/a.xml"]);
        assert_eq!(rel(expand(&root, "*/?.txt")), ["trees/b.txt"]);
        assert_eq!(rel(expand(&root, "top.xml")), ["top.xml"]);
        assert_eq!(rel(expand(&root, "trees")), Vec::<String>::new());
        assert_eq!(
            rel(expand(&root, "**/*.xml")),
            [
                "top.xml",
                "trees/a.xml",
                "trees/sub/c.xml",
                "trees/sub/deeper/d.xml"
            ]
        );
        assert_eq!(
            rel(expand(&root, "trees/**")),
            [
                "trees/a.xml",
                "trees/b.txt",
                "trees/sub/c.xml",
                "trees/sub/deeper/d.xml"
            ]
        );
        assert_eq!(
            rel(expand(&root, "trees/.hidden/*.xml")),
            ["trees/.hidden/e.xml"]
        );
        assert!(expand(&root, "missing/*.xml").is_empty());
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// Links back up the tree and two links to one folder: each folder is
    /// walked once per rest of the pattern (this took over a minute before,
    /// 2^32 paths), and a file seen through a link is matched once.
    #[cfg(unix)]
    #[test]
    fn symbolic_link_loops_are_walked_once() {
        let root = scratch("loop");
        std::fs::create_dir_all(root.join("trees/sub")).unwrap();
        std::fs::write(root.join("trees/a.xml"), "x").unwrap();
        std::fs::write(root.join("trees/sub/b.xml"), "x").unwrap();
        for (link, to) in [
            ("trees/up1", ".."),
            ("trees/up2", ".."),
            ("trees/here", "."),
        ] {
            std::os::unix::fs::symlink(to, root.join(link)).unwrap();
        }
        std::os::unix::fs::symlink("sub", root.join("trees/same")).unwrap();
        let found = expand(&root, "trees/**/*.xml");
        let names: Vec<String> = found
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a.xml", "b.xml"], "{found:?}");
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// A folder first met deeper (through a link) is walked again where it
    /// is met less deep: a file at the depth bound is still found.
    #[cfg(unix)]
    #[test]
    fn a_folder_met_again_less_deep_is_walked_again() {
        let root = scratch("depth");
        let mut deep = root.join("trees/z");
        for i in 1..MAX_DEPTH {
            deep.push(format!("d{i}"));
        }
        std::fs::create_dir_all(&deep).unwrap();
        std::fs::write(deep.join("f.xml"), "x").unwrap();
        std::fs::create_dir_all(root.join("trees/a")).unwrap();
        std::os::unix::fs::symlink("../z", root.join("trees/a/l")).unwrap();
        assert_eq!(expand(&root, "trees/**/*.xml"), [deep.join("f.xml")]);
        std::fs::remove_dir_all(&root).unwrap();
    }
}
