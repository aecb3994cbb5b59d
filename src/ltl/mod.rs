//! Formulas (`tl/` in Spot's terms): the hash-consed store, the parser and
//! printer, negation normal form, simplification, and evaluation on lassos.
//! Nothing here knows about automata.

pub mod families;
pub mod formula;
pub mod lasso;
pub mod nnf;
pub mod parse;
pub mod portable;
pub mod print;
pub mod random;
pub mod relativize;
pub mod simplify;
pub mod substitute;

pub use formula::{ContentHash, F, FALSE, Node, Store, TRUE};
pub use lasso::{Lasso, evaluate};
pub use parse::{ParseError, parse};
