//! btltl: formal verification of behavior trees against LTL specifications,
//! after Biggar & Zamani's compositional framework.
//!
//! The pipeline reads left to right: `ltl` (formulas) → `bdd` (Boolean functions)
//! → `decide` (LTL satisfiability, the engine every proof reduces to) → `report`
//! (text and JSON); `cli` is the command line over all of it.

pub mod bdd;
pub mod cli;
pub mod decide;
pub mod ltl;
pub mod report;
