//! btltl: formal verification of behavior trees against LTL specifications,
//! after Biggar & Zamani's compositional framework.
//!
//! The pipeline reads left to right: `ltl` (formulas) → `bdd` (Boolean functions)
//! → `decide` (LTL satisfiability, the engine every proof reduces to). Trees come
//! in through `read` (BehaviorTree.CPP XML, the `btltl.toml` manifest) into the
//! `tree` model, are lowered by `lower` to a `behavior` (the algebra of the
//! paper), and `simulate` replays a word on a lowered tree tick by tick.

pub mod bdd;
pub mod behavior;
pub mod decide;
pub mod lower;
pub mod ltl;
pub mod read;
pub mod simulate;
pub mod source;
pub mod tree;

#[cfg(test)]
mod testing;
