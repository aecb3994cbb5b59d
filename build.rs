//! Sets `BTLTL_BUILD_ID`: a blake3 of the sources that can change what this
//! crate derives, and of its locked dependencies (`src/build_id.rs` says
//! which). Everything the cache stores that this build *derived* (plan
//! records, parsed files, verdicts) is keyed by it, so a rebuilt tool never
//! trusts what another build of it worked out: a change to the reader, the
//! lowering or an engine invalidates the cache without anyone having to
//! remember to bump a version.

use std::path::PathBuf;

#[path = "src/build_id.rs"]
mod build_id;

fn main() {
    let root = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("set by cargo"));
    println!(
        "cargo:rustc-env=BTLTL_BUILD_ID={}",
        build_id::build_id(&root)
    );
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=Cargo.toml");
    println!("cargo:rerun-if-changed=Cargo.lock");
}
