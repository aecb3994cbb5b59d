//! Synthetic BehaviorTree.CPP repositories, for incremental-check tests and
//! benchmarks.
//!
//! [`generate`] builds, deterministically from a seed, a [`Repo`]: many tree
//! files, leaf contracts over a few propositions each, shared SubTrees (some
//! with strong or weak interface contracts their bodies really refine, some
//! inlined), one spec per tree (a configurable few of which fail), reactive and
//! memory control nodes. [`Repo::write_to`] writes it as a project folder
//! (`btltl.toml`, `trees/`, `contracts/`).
//!
//! The repo keeps its own *dependency model* ([`Repo::obligations`]): for each
//! obligation id the check will report, the files, contract keys and subtrees it
//! depends on, and a fingerprint — a canonical text of everything its formulas
//! are built from (leaf contracts, node kinds and order, interface contracts
//! instead of bodies, and the paths that name the fresh propositions of memory
//! nodes). It is computed from the generator's own structures, not from btltl's
//! lowering, so tests can say which obligations an edit must re-decide
//! independently of the cache. [`Repo::apply`] performs an [`Edit`] and returns
//! that set.
//!
//! Why every spec that should hold does: every leaf's success, failure and
//! guarantee imply the proposition `ok`, and each operator used here
//! (reactive and memory sequence and fallback, inverter) keeps that property,
//! so every logical run satisfies `G ok`. Node kinds whose lowering introduces
//! outcomes that claim nothing (`Parallel`, `Retry`, `Timeout`, ...) are left
//! out for that reason.

mod deps;
mod edit;
pub mod families;
mod generate;
mod model;
pub mod outcome;
#[cfg(test)]
mod tests;

pub use deps::{Deps, ObligationModel};
pub use edit::{Edit, EditKind};
pub use generate::{Params, generate};
pub use model::{Contract, Ctl, Node, Repo, Spec, TreeDef, TreeRole};

/// SplitMix64: a small deterministic generator (no dependency, same stream on
/// every platform).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5eed_5eed_5eed_5eed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }

    pub fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}
