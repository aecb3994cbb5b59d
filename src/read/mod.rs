//! Readers of the project's input files: BehaviorTree.CPP XML ([`xml`]) and the
//! `btltl.toml` manifest with its contract files ([`manifest`]); [`glob`] expands
//! the manifest's file patterns.

pub mod glob;
pub mod manifest;
pub mod xml;
