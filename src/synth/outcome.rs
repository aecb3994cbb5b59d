//! Reading what `btltl check --format json` printed (INTERFACE.md), for the
//! tests and benchmarks that drive the binary on generated repositories.

use serde_json::Value;
use std::collections::BTreeMap;

/// One obligation of the JSON output.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Reported {
    pub status: String,
    pub cached: bool,
    /// `decided`, `cache` or `refinement` (`decided` when absent).
    pub source: String,
    pub carried_by: Option<String>,
}

/// A parsed `check` output: obligations by id, and the summary object.
#[derive(Clone, Debug)]
pub struct CheckOutput {
    pub obligations: BTreeMap<String, Reported>,
    pub summary: Value,
}

impl CheckOutput {
    pub fn parse(stdout: &str) -> Result<CheckOutput, String> {
        let v: Value =
            serde_json::from_str(stdout).map_err(|e| format!("not JSON ({e}): {stdout:.300}"))?;
        let list = v["obligations"]
            .as_array()
            .ok_or_else(|| format!("no \"obligations\" array: {stdout:.300}"))?;
        let mut obligations = BTreeMap::new();
        for o in list {
            let id = o["id"]
                .as_str()
                .ok_or("an obligation without an id")?
                .to_string();
            let r = Reported {
                status: o["status"].as_str().unwrap_or("?").to_string(),
                cached: o["cached"].as_bool().unwrap_or(false),
                source: o["source"].as_str().unwrap_or("decided").to_string(),
                carried_by: o["carried_by"].as_str().map(str::to_string),
            };
            if obligations.insert(id.clone(), r).is_some() {
                return Err(format!("obligation {id} reported twice"));
            }
        }
        Ok(CheckOutput {
            obligations,
            summary: v["summary"].clone(),
        })
    }

    /// Status per obligation id.
    pub fn statuses(&self) -> BTreeMap<String, String> {
        self.obligations
            .iter()
            .map(|(k, v)| (k.clone(), v.status.clone()))
            .collect()
    }

    /// Ids whose verdict was decided by the engine in this run.
    pub fn decided(&self) -> std::collections::BTreeSet<String> {
        self.obligations
            .iter()
            .filter(|(_, v)| v.source == "decided")
            .map(|(k, _)| k.clone())
            .collect()
    }
}

/// For each obligation the planner makes of the project at `manifest`, the
/// content hashes of its formulas (every check's, and the vacuity formula's):
/// what a cache keyed by formula content sees. Tests compare the generator's
/// dependency model with it, with no cache involved.
pub fn formula_keys(manifest: &std::path::Path) -> Result<BTreeMap<String, String>, String> {
    use crate::ltl::Store;
    use crate::read::manifest::Project;
    let mut store = Store::new();
    let project = Project::load(manifest, &mut store).map_err(|e| format!("{e:?}"))?;
    let plan = crate::obligation::plan_project(
        &project,
        &mut store,
        &crate::lower::Options {
            strict: true,
            ..Default::default()
        },
    );
    let mut keys = BTreeMap::new();
    for ob in &plan.obligations {
        let mut key = String::new();
        for c in &ob.checks {
            key.push_str(&store.hash(c.formula).to_hex());
            key.push(if c.expect == crate::obligation::Expect::Unsat {
                'u'
            } else {
                's'
            });
        }
        if let Some(r) = ob.runs {
            key.push_str(&store.hash(r).to_hex());
        }
        if let Some(e) = ob.planning_error.as_ref().or(ob.planning_timeout.as_ref()) {
            key.push_str(e);
        }
        keys.insert(ob.id.clone(), key);
    }
    Ok(keys)
}

/// One `btltl check --format json` process.
#[derive(Debug)]
pub struct Run {
    pub output: CheckOutput,
    pub code: Option<i32>,
    pub stderr: String,
}

/// Run `bin check PROJECT --format json EXTRA...` and parse what it prints.
pub fn run_check(
    bin: &std::path::Path,
    project: &std::path::Path,
    extra: &[&str],
) -> Result<Run, String> {
    let out = std::process::Command::new(bin)
        .arg("check")
        .arg(project)
        .args(["--format", "json"])
        .args(extra)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let output = CheckOutput::parse(&stdout).map_err(|e| {
        format!(
            "check {extra:?} (exit {:?}): {e}\nstderr: {stderr}",
            out.status.code()
        )
    })?;
    Ok(Run {
        output,
        code: out.status.code(),
        stderr,
    })
}
