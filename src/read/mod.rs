//! Readers of the project's input files: BehaviorTree.CPP XML ([`xml`]) and the
//! `btltl.toml` manifest with its contract files ([`manifest`]); [`glob`] expands
//! the manifest's file patterns; [`include`] follows `<include>`s, confined to
//! the project folder; [`memo`] remembers parsed files by content between runs.

pub mod glob;
pub mod include;
pub mod manifest;
pub mod memo;
pub mod xml;
