//! The value stored per key: an [`Outcome`] that is a verdict, with its
//! witness over proposition *names* (indices are per store, names are not).

use crate::ltl::{Lasso, Store};
use crate::obligation::Outcome;
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize, Debug, PartialEq, Eq)]
pub enum Stored {
    Holds,
    Vacuous,
    Violated {
        check: u32,
        witness: Option<StoredLasso>,
    },
}

/// A lasso as letters of indices into `names`.
#[derive(Serialize, Deserialize, Debug, PartialEq, Eq)]
pub struct StoredLasso {
    pub names: Vec<String>,
    pub prefix: Vec<Vec<u32>>,
    pub cycle: Vec<Vec<u32>>,
}

impl StoredLasso {
    fn from_lasso(store: &Store, lasso: &Lasso) -> Self {
        let mut aps: Vec<u32> = lasso
            .prefix
            .iter()
            .chain(&lasso.cycle)
            .flatten()
            .copied()
            .collect();
        aps.sort_unstable();
        aps.dedup();
        let index = |p: &u32| aps.binary_search(p).expect("collected above") as u32;
        let letters = |ls: &[Vec<u32>]| -> Vec<Vec<u32>> {
            ls.iter().map(|l| l.iter().map(index).collect()).collect()
        };
        StoredLasso {
            names: aps.iter().map(|&p| store.ap_name(p).to_string()).collect(),
            prefix: letters(&lasso.prefix),
            cycle: letters(&lasso.cycle),
        }
    }

    /// The lasso over `store`'s propositions; `None` when it names one the
    /// store does not have, or is malformed (then it cannot be a witness of
    /// this obligation).
    fn to_lasso(&self, store: &Store) -> Option<Lasso> {
        let ids: Vec<u32> = self
            .names
            .iter()
            .map(|n| store.ap_lookup(n))
            .collect::<Option<_>>()?;
        let letters = |ls: &[Vec<u32>]| -> Option<Vec<Vec<u32>>> {
            ls.iter()
                .map(|l| {
                    let mut letter: Vec<u32> = l
                        .iter()
                        .map(|&i| ids.get(i as usize).copied())
                        .collect::<Option<_>>()?;
                    letter.sort_unstable();
                    letter.dedup();
                    Some(letter)
                })
                .collect()
        };
        let cycle = letters(&self.cycle)?;
        if cycle.is_empty() {
            return None;
        }
        Some(Lasso {
            prefix: letters(&self.prefix)?,
            cycle,
        })
    }
}

impl Stored {
    /// What to keep of an outcome; `None` for outcomes that are not verdicts.
    pub fn from_outcome(store: &Store, outcome: &Outcome) -> Option<Stored> {
        Some(match outcome {
            Outcome::Holds => Stored::Holds,
            Outcome::Vacuous => Stored::Vacuous,
            Outcome::Violated { check, witness } => Stored::Violated {
                check: *check as u32,
                witness: witness.as_ref().map(|l| StoredLasso::from_lasso(store, l)),
            },
            Outcome::NoVerdict { .. } | Outcome::IllFormed(_) => return None,
        })
    }

    /// Back to an outcome over `store`; `None` when the value cannot be one
    /// (a witness naming unknown propositions).
    pub fn to_outcome(&self, store: &Store) -> Option<Outcome> {
        Some(match self {
            Stored::Holds => Outcome::Holds,
            Stored::Vacuous => Outcome::Vacuous,
            Stored::Violated { check, witness } => Outcome::Violated {
                check: *check as usize,
                witness: match witness {
                    Some(w) => Some(w.to_lasso(store)?),
                    None => None,
                },
            },
        })
    }

    pub fn encode(&self) -> Vec<u8> {
        postcard::to_stdvec(self).expect("postcard encodes plain enums and vectors")
    }

    pub fn decode(bytes: &[u8]) -> Option<Stored> {
        postcard::from_bytes(bytes).ok()
    }
}
