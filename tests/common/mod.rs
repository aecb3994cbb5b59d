//! Helpers shared by the integration tests (`mod common;`). Each test crate uses
//! only part of them, hence the blanket `dead_code` allowance.
#![allow(dead_code)]

pub mod oracle;
