//! btltl: formal verification of behavior trees against LTL specifications,
//! after Biggar & Zamani's compositional framework.
//!
//! The pipeline reads left to right:
//! `read` (BehaviorTree.CPP XML, the `btltl.toml` manifest) → `tree` (the tree
//! model) → `lower` (tree → `behavior`, the algebra of the paper) → `obligation`
//! (what must be proved) → `decide` (LTL satisfiability over `ltl` formulas and
//! `bdd` Boolean functions) → `report` (text and JSON). `simulate` replays a word
//! on a lowered tree tick by tick; `check` runs the whole pipeline for a
//! project (with `store`, the content-addressed cache beside it); `cli` is the
//! command line over all of it; `memory` counts the heap for the budget all
//! decisions share. `synth` generates synthetic repositories for
//! tests and benchmarks.

/// This build of btltl: a blake3 of its sources and locked dependencies (see
/// `build.rs`). Hashed into the key of everything a run derives and the cache
/// keeps (verdicts, plan records, parsed files), so no build trusts another's
/// work.
pub const BUILD_ID: &str = env!("BTLTL_BUILD_ID");

pub mod bdd;
pub mod behavior;
pub mod check;
pub mod cli;
pub mod decide;
pub mod lower;
pub mod ltl;
pub mod memory;
pub mod obligation;
pub mod read;
pub mod report;
pub mod simulate;
pub mod source;
pub mod store;
pub mod synth;
pub mod tree;

#[cfg(test)]
mod testing;
