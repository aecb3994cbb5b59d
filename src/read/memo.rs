//! Parsed files remembered between runs, by content.
//!
//! Reading a contract file is a pure function of its name, its text and this
//! build of btltl: TOML, then every formula parsed into the store. So what a
//! parse produced can be kept under a key hashing exactly those three
//! ([`contracts_key`]) and brought back instead of parsing again; a file that
//! changed by one byte, or was renamed, has another key. Only files that read
//! without an error are remembered (errors are always reported afresh, from
//! the text), and an entry that cannot be used (it does not decode, or its
//! formulas are not a well-formed export) is dropped and the file parsed.
//!
//! The reader does not know where entries are kept: a caller hands it a
//! [`Recall`] (the cache, in `check`) and takes the [`Memo::fresh`] entries
//! to keep once the whole input is known to be good.

use super::manifest::ContractSet;
use crate::ltl::portable::{Exporter, Portable};
use crate::ltl::{F, Store};
use crate::source::SourcePos;
use crate::store::key::{Domain, KeyBuilder};
use crate::tree::Outline;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Where remembered parses come from.
pub trait Recall: Sync {
    /// The bytes kept under each key, `None` where there are none.
    fn recall(&self, keys: &[[u8; 32]]) -> Vec<Option<Vec<u8>>>;
}

/// A run's use of remembered parses.
#[derive(Default)]
pub struct Memo<'a> {
    source: Option<&'a dyn Recall>,
    /// Entries parsed in this run, to keep under their keys.
    pub fresh: Vec<([u8; 32], Vec<u8>)>,
    /// Entries that were found but could not be used (and were parsed again).
    pub unusable: usize,
    /// Files brought back instead of parsed.
    pub recalled: usize,
}

impl<'a> Memo<'a> {
    pub fn new(source: &'a dyn Recall) -> Self {
        Memo {
            source: Some(source),
            ..Memo::default()
        }
    }

    /// A memo that remembers nothing and keeps nothing.
    pub fn off() -> Self {
        Memo::default()
    }

    /// A memo with the same source and nothing recorded yet (for work on
    /// another thread; [`Memo::absorb`] it afterwards).
    pub fn sibling(&self) -> Memo<'a> {
        Memo {
            source: self.source,
            ..Memo::default()
        }
    }

    /// Take over what `other` recorded.
    pub fn absorb(&mut self, mut other: Memo<'_>) {
        self.fresh.append(&mut other.fresh);
        self.unusable += other.unusable;
        self.recalled += other.recalled;
    }

    pub fn is_on(&self) -> bool {
        self.source.is_some()
    }

    /// What is kept under each key, in one lookup; `None` where there is no
    /// key (a file that could not be read) or nothing kept.
    pub(crate) fn recall(&self, keys: &[Option<[u8; 32]>]) -> Vec<Option<Vec<u8>>> {
        let wanted: Vec<[u8; 32]> = keys.iter().flatten().copied().collect();
        let mut found = match self.source {
            Some(s) if !wanted.is_empty() => s.recall(&wanted),
            _ => Vec::new(),
        }
        .into_iter();
        keys.iter()
            .map(|k| k.and_then(|_| found.next().flatten()))
            .collect()
    }
}

/// The key of a contract file's parse: its name as shown, its text, and the
/// build.
pub fn contracts_key(file: &str, contents: &str) -> [u8; 32] {
    let mut h = KeyBuilder::new(Domain::ParsedContracts);
    h.text(file).text(contents);
    h.finish()
}

/// The key of a tree file's outline: its content hash (of its name and text,
/// [`crate::tree::Document::content`]) and the build.
pub fn outline_key(content: &[u8; 32]) -> [u8; 32] {
    let mut h = KeyBuilder::new(Domain::Outline);
    h.bytes(content);
    h.finish()
}

/// Every position of an outline (all in its own file).
fn outline_positions(o: &mut Outline, f: &mut dyn FnMut(&mut SourcePos)) {
    o.trees.iter_mut().for_each(|(_, p)| f(p));
    o.models.values_mut().for_each(|m| f(&mut m.pos));
    o.includes.iter_mut().for_each(|i| f(&mut i.pos));
    o.node_ids.values_mut().for_each(|u| f(&mut u.pos));
    o.notes.iter_mut().for_each(|(p, _)| f(p));
}

pub fn remember_outline(outline: &Outline) -> Vec<u8> {
    // Positions are kept without the file name: they are all in this file.
    let mut outline = outline.clone();
    let none: Arc<str> = Arc::from("");
    outline_positions(&mut outline, &mut |p| p.file = Arc::clone(&none));
    postcard::to_stdvec(&outline).expect("plain data encodes")
}

/// The outline `bytes` hold, if they hold one of this file (`file`, with
/// content hash `content`); `None` when they do not.
pub fn recall_outline(bytes: &[u8], file: &str, content: &Option<[u8; 32]>) -> Option<Outline> {
    let mut outline: Outline = postcard::from_bytes(bytes).ok()?;
    if Some(outline.content) != *content || &*outline.file != file {
        return None;
    }
    let file = Arc::clone(&outline.file);
    outline_positions(&mut outline, &mut |p| p.file = Arc::clone(&file));
    Some(outline)
}

/// A contract file's parse, its formulas named by position in `formulas`.
#[derive(Serialize, Deserialize)]
struct RememberedContracts {
    formulas: Portable,
    set: ContractSet,
}

/// The bytes that bring `set` (read into `store`) back.
pub fn remember_contracts(store: &Store, set: &ContractSet) -> Vec<u8> {
    let mut ex = Exporter::new(store);
    let mut portable = set.clone();
    portable
        .map_formulas(&mut |f| Some(F(ex.export(f))))
        .expect("exporting names every formula");
    // Positions without the file name (the key has it): all are in the file.
    let none: Arc<str> = Arc::from("");
    portable.map_positions(&mut |p| p.file = Arc::clone(&none));
    let entry = RememberedContracts {
        formulas: ex.finish(),
        set: portable,
    };
    postcard::to_stdvec(&entry).expect("plain data encodes")
}

/// The contract set `bytes` hold, its formulas put into `store`; `None` when
/// the bytes are not such an entry.
pub fn recall_contracts(bytes: &[u8], file: &Arc<str>, store: &mut Store) -> Option<ContractSet> {
    let entry: RememberedContracts = postcard::from_bytes(bytes).ok()?;
    let made = entry.formulas.import(store)?;
    let mut set = entry.set;
    set.map_formulas(&mut |F(p)| made.get(p as usize).copied())?;
    set.map_positions(&mut |p| p.file = Arc::clone(file));
    Some(set)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::read::manifest::{Contract, Project};
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    /// A memo kept in memory: what a run recorded, recalled by the next.
    #[derive(Default)]
    struct InMemory {
        entries: Mutex<HashMap<[u8; 32], Vec<u8>>>,
        /// Every recalled value is passed through this first.
        damage: Option<fn(&mut Vec<u8>)>,
    }

    impl Recall for InMemory {
        fn recall(&self, keys: &[[u8; 32]]) -> Vec<Option<Vec<u8>>> {
            let entries = self.entries.lock().unwrap();
            keys.iter()
                .map(|k| {
                    let mut v = entries.get(k).cloned()?;
                    if let Some(d) = self.damage {
                        d(&mut v);
                    }
                    Some(v)
                })
                .collect()
        }
    }

    impl InMemory {
        fn keep(&self, fresh: Vec<([u8; 32], Vec<u8>)>) {
            self.entries.lock().unwrap().extend(fresh);
        }
    }

    fn load(manifest: &Path, memo: &mut Memo<'_>) -> (Store, Project) {
        let mut store = Store::new();
        let p = Project::load_with(manifest, &mut store, memo).unwrap_or_else(|e| panic!("{e}"));
        (store, p)
    }

    /// A contract as content: formulas by content hash, the rest as is.
    fn contract_view(store: &Store, c: &Contract) -> String {
        let h = |f: F| store.hash(f).to_hex();
        let fields = [&c.success, &c.failure, &c.guarantee, &c.condition].map(|x| {
            x.as_ref()
                .map(|x| (h(x.formula), x.text.clone(), x.pos.clone()))
        });
        format!(
            "{} {:?} {} {} {} {:?} {:?} {:?}",
            c.key,
            c.pos,
            h(c.behavior.success),
            h(c.behavior.failure),
            h(c.behavior.guarantee),
            fields,
            c.refinement,
            c.environment
        )
    }

    fn project_view(store: &Store, p: &Project) -> Vec<String> {
        let mut out: Vec<String> = p
            .manifest
            .contracts
            .contracts
            .values()
            .map(|c| contract_view(store, c))
            .collect();
        for e in p.manifest.contracts.environments.values() {
            out.push(format!(
                "env {} {:?} {}",
                e.name,
                e.pos,
                store.hash(e.behavior.guarantee).to_hex()
            ));
        }
        out.extend(p.forest.outlines().map(|o| format!("{o:?}")));
        for id in p.forest.tree_ids() {
            out.push(format!("{:?}", p.forest.tree(id)));
        }
        out
    }

    fn generated(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("btltl-memo-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let repo = crate::synth::generate(&crate::synth::Params {
            trees: 12,
            shared: 4,
            ..crate::synth::Params::default()
        });
        repo.write_to(&dir).unwrap();
        dir
    }

    /// The fixtures, and a generated repository in a folder of its own
    /// (`name`: tests run in parallel).
    fn projects(name: &str) -> Vec<PathBuf> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
        vec![
            root.join("mars_rover/btltl.toml"),
            root.join("nav2/btltl.toml"),
            generated(name).join("btltl.toml"),
        ]
    }

    #[test]
    fn a_recalled_project_is_the_parsed_one_and_parses_trees_only_when_asked() {
        for manifest in projects("recalled") {
            let (fresh_store, fresh) = load(&manifest, &mut Memo::off());
            let kept = InMemory::default();
            let mut first = Memo::new(&kept);
            let (s1, p1) = load(&manifest, &mut first);
            assert_eq!(first.recalled, 0);
            assert!(!first.fresh.is_empty());
            kept.keep(std::mem::take(&mut first.fresh));

            let mut second = Memo::new(&kept);
            let (s2, p2) = load(&manifest, &mut second);
            assert!(
                second.fresh.is_empty(),
                "{}: all remembered",
                manifest.display()
            );
            assert_eq!(second.unusable, 0);
            assert_eq!(
                second.recalled,
                p2.manifest.contract_files.len() + p2.forest.outlines().count()
            );
            // Nothing parsed until a tree is asked for (the typo warnings
            // read the outlines, and agree with a plain parse's)...
            let warned = crate::check::typos::warnings(&s2, &p2);
            assert_eq!(warned, crate::check::typos::warnings(&fresh_store, &fresh));
            assert_eq!(p2.forest.parsed_count(), 0, "{}", manifest.display());
            let one = p2.forest.tree_ids().next().unwrap().to_string();
            assert!(p2.forest.tree(&one).is_some());
            assert_eq!(p2.forest.parsed_count(), 1);
            // ...and then the same as a plain parse, everywhere.
            let want = project_view(&fresh_store, &fresh);
            assert_eq!(project_view(&s1, &p1), want, "{}", manifest.display());
            assert_eq!(project_view(&s2, &p2), want, "{}", manifest.display());
            assert_eq!(p2.manifest.specs.len(), fresh.manifest.specs.len());
        }
    }

    #[test]
    fn damaged_entries_are_parsed_again() {
        for manifest in projects("damaged") {
            let (fresh_store, fresh) = load(&manifest, &mut Memo::off());
            let mut kept = InMemory::default();
            let mut first = Memo::new(&kept);
            load(&manifest, &mut first);
            let n = first.fresh.len();
            kept.keep(std::mem::take(&mut first.fresh));
            // Truncated values: none decodes.
            kept.damage = Some(|v: &mut Vec<u8>| v.truncate(v.len() / 2));
            let mut second = Memo::new(&kept);
            let (s2, p2) = load(&manifest, &mut second);
            assert_eq!(second.unusable, n, "{}", manifest.display());
            assert_eq!(second.recalled, 0);
            assert_eq!(second.fresh.len(), n, "parsed again, and kept again");
            assert_eq!(project_view(&s2, &p2), project_view(&fresh_store, &fresh));
        }
    }

    #[test]
    fn an_edited_file_is_parsed_and_the_others_recalled() {
        let dir = generated("edit");
        let manifest = dir.join("btltl.toml");
        let kept = InMemory::default();
        let mut first = Memo::new(&kept);
        load(&manifest, &mut first);
        kept.keep(std::mem::take(&mut first.fresh));
        // One tree file and one contract file change.
        let tree = dir.join("trees/tree_0000.xml");
        let text = std::fs::read_to_string(&tree).unwrap();
        std::fs::write(&tree, text.replacen("name=\"", "name=\"renamed_", 1)).unwrap();
        let contracts = dir.join("contracts/ready.toml");
        let text = std::fs::read_to_string(&contracts).unwrap();
        std::fs::write(
            &contracts,
            text.replacen("guarantee = \"ok\"", "guarantee = \"ok & X ok\"", 1),
        )
        .unwrap();
        let mut second = Memo::new(&kept);
        let (s2, p2) = load(&manifest, &mut second);
        assert_eq!(second.fresh.len(), 2, "the two edited files");
        let (fresh_store, fresh) = load(&manifest, &mut Memo::off());
        assert_eq!(project_view(&s2, &p2), project_view(&fresh_store, &fresh));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
