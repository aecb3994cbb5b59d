//! Readers of the project's input files: BehaviorTree.CPP XML ([`xml`]).

pub mod xml;
