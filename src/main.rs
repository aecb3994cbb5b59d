//! The `btltl` binary: a thin shell over [`btltl::cli`].

use clap::Parser;

// Lowering and planning allocate many small formulas; mimalloc makes a warm
// `check` of a large repository markedly faster than the system allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let cli = btltl::cli::Cli::parse();
    std::process::exit(btltl::cli::run(cli));
}
