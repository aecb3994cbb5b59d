//! The `btltl` binary: a thin shell over [`btltl::cli`].

use clap::Parser;

fn main() {
    let cli = btltl::cli::Cli::parse();
    std::process::exit(btltl::cli::run(cli));
}
