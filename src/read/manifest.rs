//! Reader for the project manifest `btltl.toml` and its contract files
//! (INTERFACE.md, "The manifest").
//!
//! The manifest declares where the trees and extra contract files are
//! (`[project] trees`/`contracts`, glob patterns relative to the manifest's
//! folder, see [`super::glob`]), the contracts (`[contracts.ID]`, keyed by a
//! node's XML tag or `ID` attribute; a contract keyed by a `<BehaviorTree ID>`
//! is that tree's interface), the environments, the specs and the explicit
//! refinement obligations. Every formula is parsed into the caller's
//! [`Store`].
//!
//! Everything is checked, and every error carries file, line and column:
//! unknown keys, wrong value types, LTL syntax errors (the formula's own line
//! and column are mapped into the TOML file, through escapes and multi-line
//! strings), temporal operators in a success or failure condition, duplicate
//! contract keys across files, duplicate spec or refinement names, references
//! to environments that do not exist; and, once the trees are read
//! ([`Manifest::check_references`]), references to trees and contracts that do
//! not exist. Whether success and failure are disjoint needs a solver: that is
//! the `contract:KEY` obligation, not checked here.

use super::glob;
use super::memo::{self, Memo};
use crate::behavior::Behavior;
use crate::ltl::{F, FALSE, Store, TRUE, parse};
use crate::source::{InputError, InputErrors, LineIndex, SourcePos};
use crate::tree::Forest;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The manifest's file name.
pub const MANIFEST_NAME: &str = "btltl.toml";

/// A value from a TOML file with the position of its first character.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Located<T> {
    pub value: T,
    pub pos: SourcePos,
}

/// A formula read from a TOML string.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Formula {
    pub formula: F,
    /// The formula's text as written (after TOML unescaping).
    pub text: String,
    /// Where the TOML string starts (its opening quote).
    pub pos: SourcePos,
}

/// Strong (`Ag ⊨ Bg` as well) or weak refinement (Definition 5.5).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RefinementKind {
    Strong,
    Weak,
}

/// One `[contracts.KEY]` table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Contract {
    /// The node ID (XML tag or `ID` attribute) or `<BehaviorTree ID>`.
    pub key: String,
    /// Where the key is written in the table header.
    pub pos: SourcePos,
    /// The behavior, defaults filled in (`false`, `false`, `true`; a
    /// `condition = c` is `(c, !c, true)`).
    pub behavior: Behavior,
    pub success: Option<Formula>,
    pub failure: Option<Formula>,
    pub guarantee: Option<Formula>,
    pub condition: Option<Formula>,
    /// For an interface contract (keyed by a tree ID): how the tree must
    /// refine it; `None` when not written (the default is strong).
    pub refinement: Option<Located<RefinementKind>>,
    /// For an interface contract: the environment of its refinement check.
    pub environment: Option<Located<String>>,
}

/// One `[environments.NAME]` table: an ordinary behavior.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Environment {
    pub name: String,
    pub pos: SourcePos,
    /// Defaults `(false, false, true)`.
    pub behavior: Behavior,
    pub success: Option<Formula>,
    pub failure: Option<Formula>,
    pub guarantee: Option<Formula>,
}

/// One `[[specs]]` entry.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Spec {
    pub name: String,
    /// Where the `[[specs]]` entry starts.
    pub pos: SourcePos,
    /// A `<BehaviorTree ID>`.
    pub tree: Located<String>,
    pub environment: Option<Located<String>>,
    pub formula: Formula,
}

/// One `[[refinements]]` entry: `implementation` (a tree) refines `abstract`
/// (a contract).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Refinement {
    pub name: String,
    pub pos: SourcePos,
    /// A `<BehaviorTree ID>`.
    pub implementation: Located<String>,
    /// A contract key.
    pub abstract_contract: Located<String>,
    pub environment: Option<Located<String>>,
    /// Default strong.
    pub kind: RefinementKind,
}

/// The contracts and environments of one TOML file without a `[project]`
/// (a `contracts` file of the manifest, or `verify --contracts FILE`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ContractSet {
    pub contracts: BTreeMap<String, Contract>,
    pub environments: BTreeMap<String, Environment>,
}

impl ContractSet {
    /// Replace every formula id by `f` of it (for [`super::memo`], which
    /// moves sets between stores); `None` as soon as `f` gives `None`.
    pub(crate) fn map_formulas(&mut self, f: &mut dyn FnMut(F) -> Option<F>) -> Option<()> {
        fn behavior(b: &mut Behavior, f: &mut dyn FnMut(F) -> Option<F>) -> Option<()> {
            b.success = f(b.success)?;
            b.failure = f(b.failure)?;
            b.guarantee = f(b.guarantee)?;
            Some(())
        }
        fn formula(x: &mut Option<Formula>, f: &mut dyn FnMut(F) -> Option<F>) -> Option<()> {
            if let Some(x) = x {
                x.formula = f(x.formula)?;
            }
            Some(())
        }
        for c in self.contracts.values_mut() {
            behavior(&mut c.behavior, f)?;
            for x in [
                &mut c.success,
                &mut c.failure,
                &mut c.guarantee,
                &mut c.condition,
            ] {
                formula(x, f)?;
            }
        }
        for e in self.environments.values_mut() {
            behavior(&mut e.behavior, f)?;
            for x in [&mut e.success, &mut e.failure, &mut e.guarantee] {
                formula(x, f)?;
            }
        }
        Some(())
    }

    /// Apply `f` to every source position (for [`super::memo`], which keeps
    /// them without their file name).
    pub(crate) fn map_positions(&mut self, f: &mut dyn FnMut(&mut SourcePos)) {
        fn formula(x: &mut Option<Formula>, f: &mut dyn FnMut(&mut SourcePos)) {
            if let Some(x) = x {
                f(&mut x.pos);
            }
        }
        for c in self.contracts.values_mut() {
            f(&mut c.pos);
            for x in [
                &mut c.success,
                &mut c.failure,
                &mut c.guarantee,
                &mut c.condition,
            ] {
                formula(x, f);
            }
            if let Some(r) = &mut c.refinement {
                f(&mut r.pos);
            }
            if let Some(e) = &mut c.environment {
                f(&mut e.pos);
            }
        }
        for e in self.environments.values_mut() {
            f(&mut e.pos);
            for x in [&mut e.success, &mut e.failure, &mut e.guarantee] {
                formula(x, f);
            }
        }
    }

    /// The behavior of every contract, by key: what `lower` takes.
    pub fn behaviors(&self) -> BTreeMap<String, Behavior> {
        self.contracts
            .iter()
            .map(|(k, c)| (k.clone(), c.behavior))
            .collect()
    }

    /// Read a TOML file holding only `[contracts.*]` and `[environments.*]`.
    pub fn read_file(path: &Path, store: &mut Store) -> Result<ContractSet, InputErrors> {
        let file = file_name(path);
        let text = read_text(path, &file)?;
        ContractSet::parse(&text, &file, store)
    }

    /// Parse `text`, the contents of the contracts file `file`.
    pub fn parse(
        text: &str,
        file: &Arc<str>,
        store: &mut Store,
    ) -> Result<ContractSet, InputErrors> {
        let mut set = ContractSet::default();
        let mut errors = InputErrors::default();
        let mut r = FileReader::new(file, text, &mut errors);
        if let Some(doc) = r.parse() {
            r.check_keys(&doc, &["contracts", "environments"], "the file");
            r.contract_tables(&doc, store, &mut set);
        }
        check_environment_refs(&set, &[], &[], &mut errors);
        errors.into_result(set)
    }
}

/// A parsed manifest with its contract files and expanded file lists.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Manifest {
    /// The manifest file as named.
    pub file: Arc<str>,
    /// The folder patterns are relative to.
    pub dir: PathBuf,
    /// The tree files, sorted, from every `trees` pattern.
    pub tree_files: Vec<PathBuf>,
    /// The contract files, sorted, from every `contracts` pattern.
    pub contract_files: Vec<PathBuf>,
    /// Contracts and environments from the manifest and every contract file.
    pub contracts: ContractSet,
    pub specs: Vec<Spec>,
    pub refinements: Vec<Refinement>,
    /// `[project] tick`: what one instant is.
    pub tick: crate::lower::Tick,
}

/// How far [`Manifest::parse_with`] goes beyond the manifest's own text.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Expand {
    /// Patterns are checked, not expanded; no file is read.
    No,
    /// Patterns are expanded and the contract files read.
    Patterns,
    /// Also the tree files, at the same time as the contract files.
    AndReadTrees,
}

/// A manifest with its trees read and every reference checked.
#[derive(Clone, Debug)]
pub struct Project {
    pub manifest: Manifest,
    pub forest: Forest,
}

impl Project {
    /// Read the manifest at `path`, its contract files and its trees, and check
    /// every reference.
    pub fn load(path: &Path, store: &mut Store) -> Result<Project, InputErrors> {
        Project::load_with(path, store, &mut Memo::off())
    }

    /// [`Project::load`], bringing back what `memo` remembers instead of
    /// parsing it again, and adding what it parses to `memo.fresh`.
    pub fn load_with(
        path: &Path,
        store: &mut Store,
        memo: &mut Memo<'_>,
    ) -> Result<Project, InputErrors> {
        let file = file_name(path);
        let text = read_text(path, &file)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let (manifest, forest) =
            Manifest::parse_with(&text, &file, &dir, store, Expand::AndReadTrees, memo);
        let mut manifest = manifest?;
        let forest = match forest {
            Some(forest) => forest?,
            // The tree patterns had errors: those are in `manifest`'s.
            None => manifest.read_trees()?,
        };
        manifest.check_references(&forest)?;
        Ok(Project { manifest, forest })
    }
}

impl Manifest {
    /// The nearest `btltl.toml`: in `start` (a folder, or a file's folder), then
    /// in each parent folder, like cargo.
    pub fn find(start: &Path) -> Option<PathBuf> {
        let mut dir = if start.is_file() {
            start.parent()?.to_path_buf()
        } else {
            start.to_path_buf()
        };
        // A relative folder (`.`, `trees`) has fewer components than the
        // folders above it: walk up with `..`, keeping the path relative
        // (reports name files as the user wrote them), as far as the
        // absolute path goes.
        if dir.is_relative() {
            let depth = std::path::absolute(&dir).ok()?.components().count();
            for up in 0..depth {
                let candidate = dir.join(MANIFEST_NAME);
                if candidate.is_file() {
                    return Some(candidate);
                }
                // `.` then `..`, `../..` (not `./..`).
                dir = if up == 0 && dir == Path::new(".") {
                    PathBuf::from("..")
                } else {
                    dir.join("..")
                };
            }
            return None;
        }
        loop {
            let candidate = dir.join(MANIFEST_NAME);
            if candidate.is_file() {
                return Some(candidate);
            }
            if !dir.pop() {
                return None;
            }
        }
    }

    /// Read the manifest at `path` and every contract file it names.
    pub fn read_file(path: &Path, store: &mut Store) -> Result<Manifest, InputErrors> {
        let file = file_name(path);
        let text = read_text(path, &file)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Manifest::parse(&text, &file, &dir, store)
    }

    /// Parse manifest text `text` (the contents of `file`, whose patterns are
    /// relative to `dir`), then read the contract files it names.
    pub fn parse(
        text: &str,
        file: &Arc<str>,
        dir: &Path,
        store: &mut Store,
    ) -> Result<Manifest, InputErrors> {
        Manifest::parse_with(text, file, dir, store, Expand::Patterns, &mut Memo::off()).0
    }

    /// Like [`Manifest::parse`] but without touching the file system: the
    /// patterns are checked, not expanded, and no contract file is read (the
    /// file lists stay empty). For tests and fuzzing.
    pub fn parse_text(
        text: &str,
        file: &Arc<str>,
        store: &mut Store,
    ) -> Result<Manifest, InputErrors> {
        Manifest::parse_with(
            text,
            file,
            Path::new(""),
            store,
            Expand::No,
            &mut Memo::off(),
        )
        .0
    }

    /// The manifest, and with [`Expand::AndReadTrees`] its forest (`None`
    /// when the tree patterns themselves had errors, or the manifest could not
    /// be parsed at all).
    fn parse_with(
        text: &str,
        file: &Arc<str>,
        dir: &Path,
        store: &mut Store,
        expand: Expand,
        memo: &mut Memo<'_>,
    ) -> (
        Result<Manifest, InputErrors>,
        Option<Result<Forest, InputErrors>>,
    ) {
        let mut errors = InputErrors::default();
        let mut manifest = Manifest {
            file: Arc::clone(file),
            dir: dir.to_path_buf(),
            tree_files: Vec::new(),
            contract_files: Vec::new(),
            contracts: ContractSet::default(),
            specs: Vec::new(),
            refinements: Vec::new(),
            tick: crate::lower::Tick::Once,
        };
        let mut r = FileReader::new(file, text, &mut errors);
        let Some(doc) = r.parse() else {
            return (Err(errors), None);
        };
        r.check_keys(
            &doc,
            &[
                "project",
                "contracts",
                "environments",
                "specs",
                "refinements",
            ],
            "the manifest",
        );
        let [tree_patterns, exclude_patterns, contract_patterns] = r.project(&doc);
        manifest.tick = r.tick(&doc);
        if expand == Expand::No {
            r.contract_tables(&doc, store, &mut manifest.contracts);
            manifest.specs = r.specs(&doc, store);
            manifest.refinements = r.refinements(&doc);
            check_environment_refs(
                &manifest.contracts,
                &manifest.specs,
                &manifest.refinements,
                &mut errors,
            );
            return (errors.into_result(manifest), None);
        }
        // The trees need only their patterns: they are read on one side while
        // the rest of the manifest and the contract files, which need the one
        // store, are read on the other.
        let mut tree_errors = InputErrors::default();
        // Excluded files are compared by what they are, not by the way a
        // pattern reached them: a glob walks a folder once, through
        // whichever symbolic link it meets first.
        let real = |f: &PathBuf| std::fs::canonicalize(f).unwrap_or_else(|_| f.clone());
        let mut excluded: std::collections::HashSet<PathBuf> = Default::default();
        for p in &exclude_patterns {
            match leaves_the_project(&p.value) {
                // (An exclusion that matches nothing is no error.)
                None => excluded.extend(glob::expand(dir, &p.value).iter().map(real)),
                Some(why) => tree_errors.push(outside_the_project(p, why)),
            }
        }
        let tree_files: Vec<PathBuf> = expand_patterns(dir, &tree_patterns, &mut tree_errors)
            .into_iter()
            .filter(|f| excluded.is_empty() || !excluded.contains(&real(f)))
            .collect();
        let read_trees = expand == Expand::AndReadTrees && tree_errors.is_empty();
        let own = std::fs::canonicalize(
            dir.join(
                Path::new(file.as_ref())
                    .file_name()
                    .unwrap_or_else(|| MANIFEST_NAME.as_ref()),
            ),
        )
        .ok();
        let mut pattern_errors = InputErrors::default();
        let contract_files: Vec<PathBuf> =
            expand_patterns(dir, &contract_patterns, &mut pattern_errors)
                .into_iter()
                .filter(|p| own.is_none() || std::fs::canonicalize(p).ok() != own)
                .collect();
        let mut tree_memo = memo.sibling();
        let (forest, files_read) = rayon::join(
            || {
                read_trees
                    .then(|| super::include::read_forest_with(&tree_files, dir, &mut tree_memo))
            },
            || {
                r.contract_tables(&doc, store, &mut manifest.contracts);
                manifest.specs = r.specs(&doc, store);
                manifest.refinements = r.refinements(&doc);
                read_contract_files(&contract_files, store, memo)
            },
        );
        memo.absorb(tree_memo);
        errors.0.append(&mut tree_errors.0);
        manifest.tree_files = tree_files;
        if manifest.tree_files.is_empty() && !tree_patterns.is_empty() && errors.is_empty() {
            errors.push(InputError::at(
                tree_patterns[0].pos.clone(),
                "the `trees` patterns match no file",
            ));
        }
        errors.0.append(&mut pattern_errors.0);
        manifest.contract_files = contract_files;
        for (set, mut file_errors) in files_read {
            errors.0.append(&mut file_errors.0);
            if let Some(set) = set {
                merge(&mut manifest.contracts, set, &mut errors);
            }
        }
        check_environment_refs(
            &manifest.contracts,
            &manifest.specs,
            &manifest.refinements,
            &mut errors,
        );
        (errors.into_result(manifest), forest)
    }

    /// Read every tree file, and every file they include (confined to the
    /// manifest's folder, see [`super::include`]), into a [`Forest`] (all
    /// errors of all files).
    pub fn read_trees(&self) -> Result<Forest, InputErrors> {
        super::include::read_forest(&self.tree_files, &self.dir)
    }

    /// Check what needs the trees: spec and refinement trees exist, refinement
    /// abstracts are contracts, and `refinement`/`environment` appear only on
    /// interface contracts (keyed by a tree ID).
    pub fn check_references(&mut self, forest: &Forest) -> Result<(), InputErrors> {
        let mut errors = InputErrors::default();
        // Each spec and refinement names its tree by the forest's name for
        // it (`FILE#ID` where several files define the ID).
        for spec in &mut self.specs {
            match forest.resolve(&spec.tree.value) {
                Ok(name) => spec.tree.value = name,
                Err(e) => errors.push(InputError::at(
                    spec.tree.pos.clone(),
                    format!("spec \"{}\": {e}", spec.name),
                )),
            }
        }
        for r in &mut self.refinements {
            match forest.resolve(&r.implementation.value) {
                Ok(name) => r.implementation.value = name,
                Err(e) => errors.push(InputError::at(
                    r.implementation.pos.clone(),
                    format!("refinement \"{}\": {e}", r.name),
                )),
            }
        }
        for r in &self.refinements {
            if !self
                .contracts
                .contracts
                .contains_key(&r.abstract_contract.value)
            {
                errors.push(InputError::at(
                    r.abstract_contract.pos.clone(),
                    format!(
                        "refinement \"{}\": no contract \"{}\"",
                        r.name, r.abstract_contract.value
                    ),
                ));
            }
        }
        for c in self.contracts.contracts.values() {
            if forest.defines(&c.key) {
                continue;
            }
            let field = c
                .refinement
                .as_ref()
                .map(|r| ("refinement", &r.pos))
                .or(c.environment.as_ref().map(|e| ("environment", &e.pos)));
            if let Some((name, pos)) = field {
                errors.push(InputError::at(
                    pos.clone(),
                    format!(
                        "`{name}` is only for interface contracts, and \"{}\" is not a \
                         BehaviorTree ID",
                        c.key
                    ),
                ));
            }
        }
        errors.into_result(())
    }
}

impl ContractSet {
    /// Like [`ContractSet::read_file`] but hands back the errors beside the
    /// partial set (so that the manifest reports every file's errors at once).
    /// A contracts file whose TOML is already parsed (`doc`).
    fn from_parsed<'t>(
        file: &Arc<str>,
        text: &'t str,
        doc: Result<toml::Spanned<DeTable<'t>>, toml::de::Error>,
        store: &mut Store,
    ) -> (ContractSet, InputErrors) {
        let mut set = ContractSet::default();
        let mut errors = InputErrors::default();
        let mut r = FileReader::new(file, text, &mut errors);
        if let Some(doc) = r.parsed(doc) {
            r.check_keys(&doc, &["contracts", "environments"], "a contracts file");
            r.contract_tables(&doc, store, &mut set);
        }
        (set, errors)
    }
}

/// Read contract files: in parallel, then their formulas into the one store
/// in file order. A file this build parsed before (same name, same text)
/// comes back from `memo` instead. Per file, in order: its contracts (`None`
/// when it could not be read) and its errors.
fn read_contract_files(
    files: &[PathBuf],
    store: &mut Store,
    memo: &mut Memo<'_>,
) -> Vec<(Option<ContractSet>, InputErrors)> {
    use rayon::prelude::*;
    let texts: Vec<(Arc<str>, Result<String, InputErrors>)> = files
        .par_iter()
        .map(|path| {
            let file = file_name(path);
            let text = read_text(path, &file);
            (file, text)
        })
        .collect();
    let keys: Vec<Option<[u8; 32]>> = texts
        .iter()
        .map(|(file, text)| {
            let text = text.as_ref().ok().filter(|_| memo.is_on())?;
            Some(memo::contracts_key(file, text))
        })
        .collect();
    let recalled = memo.recall(&keys);
    // TOML for the files not recalled, in parallel.
    let parsed: Vec<_> = texts
        .par_iter()
        .zip(&recalled)
        .map(|((_, text), r)| match r {
            Some(_) => None,
            None => text.as_ref().ok().map(|t| DeTable::parse(t)),
        })
        .collect();
    let mut out = Vec::with_capacity(texts.len());
    for (((file, text), doc), (bytes, key)) in
        texts.iter().zip(parsed).zip(recalled.iter().zip(&keys))
    {
        let text = match text {
            Ok(text) => text,
            Err(e) => {
                out.push((None, e.clone()));
                continue;
            }
        };
        let remembered = bytes.as_ref().and_then(|b| {
            let set = memo::recall_contracts(b, file, store);
            if set.is_none() {
                memo.unusable += 1;
            }
            set
        });
        if let Some(set) = remembered {
            memo.recalled += 1;
            out.push((Some(set), InputErrors::default()));
            continue;
        }
        let doc = doc.unwrap_or_else(|| DeTable::parse(text));
        let (set, errs) = ContractSet::from_parsed(file, text, doc, store);
        if let Some(key) = key
            && errs.is_empty()
        {
            memo.fresh
                .push((*key, memo::remember_contracts(store, &set)));
        }
        out.push((Some(set), errs));
    }
    out
}

fn file_name(path: &Path) -> Arc<str> {
    Arc::from(path.to_string_lossy().as_ref())
}

fn read_text(path: &Path, file: &Arc<str>) -> Result<String, InputErrors> {
    crate::source::read_text(path, file).map_err(InputErrors::from)
}

/// Why a file pattern would reach outside the project, if it would: an
/// absolute pattern (`/**/*.xml` walks the whole file system) or one with a
/// `..` segment.
fn leaves_the_project(pattern: &str) -> Option<&'static str> {
    if Path::new(pattern).is_absolute() || pattern.starts_with('/') || pattern.starts_with('\\') {
        Some("is absolute")
    } else if pattern.split(['/', '\\']).any(|seg| seg == "..") {
        Some("goes up a folder with `..`")
    } else {
        None
    }
}

fn outside_the_project(p: &Located<String>, why: &str) -> InputError {
    InputError::at(
        p.pos.clone(),
        format!(
            "pattern \"{}\" {why}: patterns are relative to the manifest's folder and stay in it",
            p.value
        ),
    )
}

fn expand_patterns(
    dir: &Path,
    patterns: &[Located<String>],
    errors: &mut InputErrors,
) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in patterns {
        if let Some(why) = leaves_the_project(&p.value) {
            errors.push(outside_the_project(p, why));
            continue;
        }
        let found = glob::expand(dir, &p.value);
        if found.is_empty() && !glob::has_wildcards(&p.value) {
            errors.push(InputError::at(
                p.pos.clone(),
                format!("no file \"{}\"", dir.join(&p.value).display()),
            ));
        }
        out.extend(found);
    }
    out.sort();
    out.dedup();
    out
}

fn merge(into: &mut ContractSet, from: ContractSet, errors: &mut InputErrors) {
    for (k, c) in from.contracts {
        if let Some(first) = into.contracts.get(&k) {
            errors.push(InputError::at(
                c.pos.clone(),
                format!("contract \"{k}\" is already defined at {}", first.pos),
            ));
        } else {
            into.contracts.insert(k, c);
        }
    }
    for (k, e) in from.environments {
        if let Some(first) = into.environments.get(&k) {
            errors.push(InputError::at(
                e.pos.clone(),
                format!("environment \"{k}\" is already defined at {}", first.pos),
            ));
        } else {
            into.environments.insert(k, e);
        }
    }
}

fn check_environment_refs(
    set: &ContractSet,
    specs: &[Spec],
    refinements: &[Refinement],
    errors: &mut InputErrors,
) {
    let refs = set
        .contracts
        .values()
        .filter_map(|c| c.environment.as_ref())
        .chain(specs.iter().filter_map(|s| s.environment.as_ref()))
        .chain(refinements.iter().filter_map(|r| r.environment.as_ref()));
    for e in refs {
        if !set.environments.contains_key(&e.value) {
            let known: Vec<&str> = set.environments.keys().map(String::as_str).collect();
            let hint = if known.is_empty() {
                "none is defined".to_string()
            } else {
                format!("defined: {}", known.join(", "))
            };
            errors.push(InputError::at(
                e.pos.clone(),
                format!("no environment \"{}\" ({hint})", e.value),
            ));
        }
    }
}

type Value<'i> = Spanned<DeValue<'i>>;

/// Walks one TOML file, collecting errors.
struct FileReader<'a> {
    file: &'a Arc<str>,
    text: &'a str,
    lines: LineIndex,
    errors: &'a mut InputErrors,
}

fn type_name(v: &DeValue) -> &'static str {
    v.type_str()
}

impl<'a> FileReader<'a> {
    fn new(file: &'a Arc<str>, text: &'a str, errors: &'a mut InputErrors) -> Self {
        FileReader {
            file,
            text,
            lines: LineIndex::new(text),
            errors,
        }
    }

    fn pos(&self, span: Range<usize>) -> SourcePos {
        self.lines.pos(self.file, self.text, span.start)
    }

    fn error(&mut self, span: Range<usize>, message: impl Into<String>) {
        let e = InputError::at(self.pos(span), message);
        self.errors.push(e);
    }

    fn parse(&mut self) -> Option<DeTable<'a>> {
        self.parsed(DeTable::parse(self.text))
    }

    /// The table of a parse of this file's text, or its error reported.
    fn parsed(
        &mut self,
        result: Result<toml::Spanned<DeTable<'a>>, toml::de::Error>,
    ) -> Option<DeTable<'a>> {
        match result {
            Ok(doc) => Some(doc.into_inner()),
            Err(e) => {
                let span = e.span().unwrap_or(0..0);
                let message = e.message().trim_end().to_string();
                self.error(span, format!("TOML syntax error: {message}"));
                None
            }
        }
    }

    /// Report every key of `table` not in `allowed`.
    fn check_keys(&mut self, table: &DeTable, allowed: &[&str], context: &str) {
        for (k, _) in table.iter() {
            if !allowed.contains(&k.get_ref().as_ref()) {
                let list = allowed
                    .iter()
                    .map(|a| format!("`{a}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                self.error(
                    k.span(),
                    format!(
                        "unknown key `{}` in {context} (expected {list})",
                        k.get_ref()
                    ),
                );
            }
        }
    }

    fn table<'t>(&mut self, v: &'t Value<'a>, what: &str) -> Option<&'t DeTable<'a>> {
        match v.get_ref() {
            DeValue::Table(t) => Some(t),
            other => {
                let found = type_name(other);
                self.error(v.span(), format!("{what} must be a table, found {found}"));
                None
            }
        }
    }

    fn string(&mut self, v: &Value<'a>, what: &str) -> Option<Located<String>> {
        match v.get_ref() {
            DeValue::String(s) => Some(Located {
                value: s.to_string(),
                pos: self.pos(v.span()),
            }),
            other => {
                let found = type_name(other);
                self.error(v.span(), format!("{what} must be a string, found {found}"));
                None
            }
        }
    }

    fn string_list(&mut self, v: &Value<'a>, what: &str) -> Vec<Located<String>> {
        match v.get_ref() {
            DeValue::Array(items) => items
                .iter()
                .filter_map(|item| self.string(item, &format!("each of {what}")))
                .collect(),
            DeValue::String(_) => self.string(v, what).into_iter().collect(),
            other => {
                let found = type_name(other);
                self.error(
                    v.span(),
                    format!("{what} must be an array of strings, found {found}"),
                );
                Vec::new()
            }
        }
    }

    /// Parse the string `v` as LTL; `propositional` refuses temporal operators.
    fn formula(
        &mut self,
        v: &Value<'a>,
        store: &mut Store,
        what: &str,
        propositional: bool,
    ) -> Option<Formula> {
        let DeValue::String(s) = v.get_ref() else {
            let found = type_name(v.get_ref());
            self.error(
                v.span(),
                format!("{what} must be a string holding a formula, found {found}"),
            );
            return None;
        };
        let span = v.span();
        match parse(store, s) {
            Ok(f) => {
                if propositional && !store.is_propositional(f) {
                    self.error(
                        span,
                        format!(
                            "{what} must be propositional (no X, F, G, U, R, W, M), found \
                             \"{s}\""
                        ),
                    );
                    return None;
                }
                Some(Formula {
                    formula: f,
                    text: s.to_string(),
                    pos: self.pos(span),
                })
            }
            Err(e) => {
                let at = string_position(self.text, span.clone(), s, e.line, e.column)
                    .unwrap_or(span.start);
                let pos = self.lines.pos(self.file, self.text, at);
                self.errors.push(InputError::at(
                    pos,
                    format!("LTL syntax error in {what}: {}", e.message),
                ));
                None
            }
        }
    }

    /// `[project]`: the tree patterns, the excluded ones, and the contract
    /// patterns.
    fn project(&mut self, doc: &DeTable<'a>) -> [Vec<Located<String>>; 3] {
        let Some(v) = doc.get("project") else {
            self.error(0..0, "the manifest has no [project] table");
            return Default::default();
        };
        let Some(t) = self.table(v, "[project]") else {
            return Default::default();
        };
        self.check_keys(t, &["trees", "exclude", "contracts", "tick"], "[project]");
        let trees = match t.get("trees") {
            Some(v) => self.string_list(v, "`trees`"),
            None => {
                self.error(v.span(), "[project] has no `trees` (the tree files)");
                Vec::new()
            }
        };
        // Tree files not to read, though `trees` matches them.
        let exclude = match t.get("exclude") {
            Some(v) => self.string_list(v, "`exclude`"),
            None => Vec::new(),
        };
        let contracts = match t.get("contracts") {
            Some(v) => self.string_list(v, "`contracts`"),
            None => Vec::new(),
        };
        [trees, exclude, contracts]
    }

    /// `[project] tick`: `"once"` (`Tree::tickOnce()`, the default) or
    /// `"exactly-once"` (`Tree::tickExactlyOnce()`).
    fn tick(&mut self, doc: &DeTable<'a>) -> crate::lower::Tick {
        use crate::lower::Tick;
        let Some(v) = doc
            .get("project")
            .and_then(|p| p.get_ref().as_table())
            .and_then(|t| t.get("tick"))
        else {
            return Tick::Once;
        };
        let Some(s) = self.string(v, "[project] tick") else {
            return Tick::Once;
        };
        match s.value.as_str() {
            "once" => Tick::Once,
            "exactly-once" => Tick::ExactlyOnce,
            other => {
                self.error(
                    v.span(),
                    format!(
                        "[project] tick must be \"once\" (Tree::tickOnce) or \"exactly-once\" \
                         (Tree::tickExactlyOnce), found \"{other}\""
                    ),
                );
                Tick::Once
            }
        }
    }

    /// `[contracts.*]` and `[environments.*]` of this file into `set`.
    fn contract_tables(&mut self, doc: &DeTable<'a>, store: &mut Store, set: &mut ContractSet) {
        let mut local = ContractSet::default();
        if let Some(v) = doc.get("contracts")
            && let Some(t) = self.table(v, "[contracts]")
        {
            for (k, v) in t.iter() {
                let key = k.get_ref().to_string();
                let header = format!("[contracts.{key}]");
                let Some(ct) = self.table(v, &header) else {
                    continue;
                };
                // `ID[attribute=value, ...]`: a contract for some instances.
                if let Err(e) = crate::tree::selector::Selector::parse(&key) {
                    self.error(k.span(), e);
                    continue;
                }
                if let Some(c) = self.contract(&key, k.span(), ct, store) {
                    local.contracts.insert(key, c);
                }
            }
        }
        if let Some(v) = doc.get("environments")
            && let Some(t) = self.table(v, "[environments]")
        {
            for (k, v) in t.iter() {
                let name = k.get_ref().to_string();
                let header = format!("[environments.{name}]");
                let Some(et) = self.table(v, &header) else {
                    continue;
                };
                if let Some(e) = self.environment(&name, k.span(), et, store) {
                    local.environments.insert(name, e);
                }
            }
        }
        merge(set, local, self.errors);
    }

    fn contract(
        &mut self,
        key: &str,
        key_span: Range<usize>,
        t: &DeTable<'a>,
        store: &mut Store,
    ) -> Option<Contract> {
        let header = format!("[contracts.{key}]");
        self.check_keys(
            t,
            &[
                "success",
                "failure",
                "guarantee",
                "condition",
                "refinement",
                "environment",
            ],
            &header,
        );
        let before = self.errors.0.len();
        let mut field = |r: &mut Self, name: &str, propositional: bool| {
            t.get(name)
                .and_then(|v| r.formula(v, store, &format!("{header} {name}"), propositional))
        };
        let success = field(self, "success", true);
        let failure = field(self, "failure", true);
        let guarantee = field(self, "guarantee", false);
        let condition = field(self, "condition", true);
        if condition.is_some() {
            for other in ["success", "failure", "guarantee"] {
                if let Some(v) = t.get(other) {
                    self.error(
                        v.span(),
                        format!(
                            "{header}: `condition` is shorthand for success and failure; do \
                             not give `{other}` as well"
                        ),
                    );
                }
            }
        }
        let refinement = t.get("refinement").and_then(|v| {
            let s = self.string(v, &format!("{header} refinement"))?;
            match s.value.as_str() {
                "strong" => Some(Located {
                    value: RefinementKind::Strong,
                    pos: s.pos,
                }),
                "weak" => Some(Located {
                    value: RefinementKind::Weak,
                    pos: s.pos,
                }),
                other => {
                    self.error(
                        v.span(),
                        format!(
                            "{header} refinement must be \"strong\" or \"weak\", found \
                             \"{other}\""
                        ),
                    );
                    None
                }
            }
        });
        let environment = t
            .get("environment")
            .and_then(|v| self.string(v, &format!("{header} environment")));
        if self.errors.0.len() > before {
            return None;
        }
        let behavior = match &condition {
            Some(c) => {
                let nc = store.not(c.formula);
                Behavior::new(c.formula, nc, TRUE)
            }
            None => Behavior::new(
                success.as_ref().map_or(FALSE, |f| f.formula),
                failure.as_ref().map_or(FALSE, |f| f.formula),
                guarantee.as_ref().map_or(TRUE, |f| f.formula),
            ),
        };
        Some(Contract {
            key: key.to_string(),
            pos: self.pos(key_span),
            behavior,
            success,
            failure,
            guarantee,
            condition,
            refinement,
            environment,
        })
    }

    fn environment(
        &mut self,
        name: &str,
        key_span: Range<usize>,
        t: &DeTable<'a>,
        store: &mut Store,
    ) -> Option<Environment> {
        let header = format!("[environments.{name}]");
        self.check_keys(t, &["success", "failure", "guarantee"], &header);
        let before = self.errors.0.len();
        let mut field = |r: &mut Self, field: &str, propositional: bool| {
            t.get(field)
                .and_then(|v| r.formula(v, store, &format!("{header} {field}"), propositional))
        };
        let success = field(self, "success", true);
        let failure = field(self, "failure", true);
        let guarantee = field(self, "guarantee", false);
        if self.errors.0.len() > before {
            return None;
        }
        Some(Environment {
            name: name.to_string(),
            pos: self.pos(key_span),
            behavior: Behavior::new(
                success.as_ref().map_or(FALSE, |f| f.formula),
                failure.as_ref().map_or(FALSE, |f| f.formula),
                guarantee.as_ref().map_or(TRUE, |f| f.formula),
            ),
            success,
            failure,
            guarantee,
        })
    }

    /// The entries of an array of tables `[[what]]`, each with its span.
    fn entries<'t>(&mut self, doc: &'t DeTable<'a>, what: &str) -> Vec<&'t Value<'a>> {
        match doc.get(what) {
            None => Vec::new(),
            Some(v) => match v.get_ref() {
                DeValue::Array(items) => items.iter().collect(),
                other => {
                    let found = type_name(other);
                    self.error(
                        v.span(),
                        format!("`{what}` must be an array of tables ([[{what}]]), found {found}"),
                    );
                    Vec::new()
                }
            },
        }
    }

    fn required_string(
        &mut self,
        t: &DeTable<'a>,
        entry: &Value<'a>,
        key: &str,
        context: &str,
    ) -> Option<Located<String>> {
        match t.get(key) {
            Some(v) => self.string(v, &format!("{context} `{key}`")),
            None => {
                self.error(entry.span(), format!("{context} has no `{key}`"));
                None
            }
        }
    }

    fn specs(&mut self, doc: &DeTable<'a>, store: &mut Store) -> Vec<Spec> {
        let mut out: Vec<Spec> = Vec::new();
        for entry in self.entries(doc, "specs") {
            let Some(t) = self.table(entry, "each [[specs]] entry") else {
                continue;
            };
            self.check_keys(t, &["name", "tree", "environment", "formula"], "[[specs]]");
            let name = self.required_string(t, entry, "name", "[[specs]]");
            let context = match &name {
                Some(n) => format!("spec \"{}\"", n.value),
                None => "[[specs]]".to_string(),
            };
            let tree = self.required_string(t, entry, "tree", &context);
            let environment = t
                .get("environment")
                .and_then(|v| self.string(v, &format!("{context} `environment`")));
            let formula = match t.get("formula") {
                Some(v) => self.formula(v, store, &format!("{context} formula"), false),
                None => {
                    self.error(entry.span(), format!("{context} has no `formula`"));
                    None
                }
            };
            let (Some(name), Some(tree), Some(formula)) = (name, tree, formula) else {
                continue;
            };
            if let Some(first) = out.iter().find(|s| s.name == name.value) {
                let message = format!(
                    "spec \"{}\" is already defined at {}",
                    name.value, first.pos
                );
                self.errors.push(InputError::at(name.pos.clone(), message));
                continue;
            }
            out.push(Spec {
                name: name.value,
                pos: self.pos(entry.span()),
                tree,
                environment,
                formula,
            });
        }
        out
    }

    fn refinements(&mut self, doc: &DeTable<'a>) -> Vec<Refinement> {
        let mut out: Vec<Refinement> = Vec::new();
        for entry in self.entries(doc, "refinements") {
            let Some(t) = self.table(entry, "each [[refinements]] entry") else {
                continue;
            };
            self.check_keys(
                t,
                &["name", "implementation", "abstract", "environment", "kind"],
                "[[refinements]]",
            );
            let name = self.required_string(t, entry, "name", "[[refinements]]");
            let context = match &name {
                Some(n) => format!("refinement \"{}\"", n.value),
                None => "[[refinements]]".to_string(),
            };
            let implementation = self.required_string(t, entry, "implementation", &context);
            let abstract_contract = self.required_string(t, entry, "abstract", &context);
            let environment = t
                .get("environment")
                .and_then(|v| self.string(v, &format!("{context} `environment`")));
            let kind = match t.get("kind") {
                None => Some(RefinementKind::Strong),
                Some(v) => match self.string(v, &format!("{context} `kind`")) {
                    Some(s) if s.value == "strong" => Some(RefinementKind::Strong),
                    Some(s) if s.value == "weak" => Some(RefinementKind::Weak),
                    Some(s) => {
                        self.error(
                            v.span(),
                            format!(
                                "{context} `kind` must be \"strong\" or \"weak\", found \"{}\"",
                                s.value
                            ),
                        );
                        None
                    }
                    None => None,
                },
            };
            let (Some(name), Some(implementation), Some(abstract_contract), Some(kind)) =
                (name, implementation, abstract_contract, kind)
            else {
                continue;
            };
            if let Some(first) = out.iter().find(|r| r.name == name.value) {
                let message = format!(
                    "refinement \"{}\" is already defined at {}",
                    name.value, first.pos
                );
                self.errors.push(InputError::at(name.pos.clone(), message));
                continue;
            }
            out.push(Refinement {
                name: name.value,
                pos: self.pos(entry.span()),
                implementation,
                abstract_contract,
                environment,
                kind,
            });
        }
        out
    }
}

/// The byte offset in `text` of character (`line`, `column`) (1-based) of the
/// decoded string `decoded`, whose TOML token occupies `span` of `text`.
/// `None` if the token cannot be decoded to exactly `decoded`.
fn string_position(
    text: &str,
    span: Range<usize>,
    decoded: &str,
    line: usize,
    column: usize,
) -> Option<usize> {
    let raw = text.get(span.clone())?;
    let map = decode_map(raw)?;
    if map.decoded != decoded {
        return None;
    }
    // Byte offset in the decoded string of (line, column).
    let mut offset = 0;
    for (i, l) in decoded.split('\n').enumerate() {
        if i + 1 == line {
            let col_bytes: usize = l.chars().take(column - 1).map(char::len_utf8).sum();
            offset += col_bytes;
            return map.raw.get(offset).map(|&r| span.start + r);
        }
        offset += l.len() + 1;
    }
    map.raw.last().map(|&r| span.start + r)
}

/// A decoded TOML string and, for each of its bytes (and its end), the offset
/// in the raw token where that byte's source starts.
struct DecodeMap {
    decoded: String,
    raw: Vec<usize>,
}

/// Decode one TOML string token (basic, literal, or either multi-line form).
fn decode_map(raw: &str) -> Option<DecodeMap> {
    let (delim, basic) = if raw.starts_with("\"\"\"") {
        ("\"\"\"", true)
    } else if raw.starts_with("'''") {
        ("'''", false)
    } else if raw.starts_with('"') {
        ("\"", true)
    } else if raw.starts_with('\'') {
        ("'", false)
    } else {
        return None;
    };
    if raw.len() < 2 * delim.len() || !raw.ends_with(delim) {
        return None;
    }
    let body_start = delim.len();
    let body_end = raw.len() - delim.len();
    let mut i = body_start;
    if delim.len() == 3 {
        // A newline right after the opening delimiter is trimmed.
        if raw[i..].starts_with("\r\n") {
            i += 2;
        } else if raw[i..].starts_with('\n') {
            i += 1;
        }
    }
    let mut out = DecodeMap {
        decoded: String::new(),
        raw: Vec::new(),
    };
    let push = |out: &mut DecodeMap, c: char, at: usize| {
        out.decoded.push(c);
        out.raw.extend(std::iter::repeat_n(at, c.len_utf8()));
    };
    while i < body_end {
        let c = raw[i..].chars().next()?;
        if !basic || c != '\\' {
            push(&mut out, c, i);
            i += c.len_utf8();
            continue;
        }
        let esc = raw[i + 1..].chars().next()?;
        let simple = match esc {
            'b' => Some('\u{8}'),
            't' => Some('\t'),
            'n' => Some('\n'),
            'f' => Some('\u{c}'),
            'r' => Some('\r'),
            'e' => Some('\u{1b}'),
            '"' => Some('"'),
            '\\' => Some('\\'),
            _ => None,
        };
        if let Some(d) = simple {
            push(&mut out, d, i);
            i += 2;
            continue;
        }
        let hex_len = match esc {
            'x' => 2,
            'u' => 4,
            'U' => 8,
            _ => 0,
        };
        if hex_len > 0 {
            let hex = raw.get(i + 2..i + 2 + hex_len)?;
            let d = char::from_u32(u32::from_str_radix(hex, 16).ok()?)?;
            push(&mut out, d, i);
            i += 2 + hex_len;
            continue;
        }
        // Line-ending backslash (multi-line basic strings): skip whitespace and
        // newlines up to the next other character.
        if delim.len() == 3 && (esc == ' ' || esc == '\t' || esc == '\n' || esc == '\r') {
            let rest = &raw[i + 1..body_end];
            let skip = rest
                .char_indices()
                .find(|&(_, ch)| !ch.is_whitespace())
                .map_or(rest.len(), |(k, _)| k);
            i += 1 + skip;
            continue;
        }
        return None;
    }
    out.raw.push(body_end);
    Some(out)
}

#[cfg(test)]
mod tests;
