//! btltl: formal verification of behavior trees against LTL specifications,
//! after Biggar & Zamani's compositional framework.
//!
//! The pipeline reads left to right: `ltl` (formulas) → `bdd` (Boolean functions)
//! → `decide` (LTL satisfiability, the engine every proof reduces to).

pub mod bdd;
pub mod decide;
pub mod ltl;
