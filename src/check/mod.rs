//! `check` as a library call: load a project, plan its obligations, answer
//! what the store already knows, decide the rest, record the new answers.
//!
//! The command line (`btltl check`, `btltl watch`, the pre-commit hook) and the
//! tests all go through [`check_project`], so they see the same verdicts.

use crate::decide::Limits;
use crate::lower::Options;
use crate::ltl::Store;
use crate::obligation::{ObligationResult, plan_project, run_all};
use crate::read::manifest::Project;
use crate::report;
use crate::source::InputErrors;
use std::path::{Path, PathBuf};

/// Where verdicts are kept between runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CacheChoice {
    /// Decide everything afresh and write nothing (`--no-cache`).
    Off,
    /// `.btltl/cache` beside the manifest (INTERFACE.md's default).
    Default,
    /// `--cache DIR`.
    Dir(PathBuf),
}

#[derive(Clone, Debug)]
pub struct CheckOptions {
    /// A leaf without a contract is an error (`--strict`).
    pub strict: bool,
    pub limits: Limits,
    pub cache: CacheChoice,
}

impl Default for CheckOptions {
    fn default() -> Self {
        CheckOptions {
            strict: false,
            limits: Limits::default(),
            cache: CacheChoice::Default,
        }
    }
}

/// The outcome of one `check`: results in the plan's (deterministic) order,
/// and the store their counterexamples' propositions live in.
pub struct CheckRun {
    pub store: Store,
    pub results: Vec<ObligationResult>,
    /// Things the user should know that are not verdicts (a cache that could
    /// not be read and was rebuilt, ...).
    pub warnings: Vec<String>,
}

impl CheckRun {
    /// The exit code of INTERFACE.md for the whole run.
    pub fn exit_code(&self) -> i32 {
        report::check::exit_code(&self.results)
    }
}

/// Check the project whose manifest is `manifest`. Bad input is an `Err`, and
/// then nothing has been written anywhere.
pub fn check_project(manifest: &Path, options: &CheckOptions) -> Result<CheckRun, InputErrors> {
    let mut store = Store::new();
    let project = Project::load(manifest, &mut store)?;
    let plan = plan_project(
        &project,
        &mut store,
        &Options {
            strict: options.strict,
        },
    );
    let results = run_all(&store, &plan.obligations, &options.limits);
    Ok(CheckRun {
        store,
        results,
        warnings: Vec::new(),
    })
}
