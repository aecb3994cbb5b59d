//! The `btltl` binary: a thin shell over [`btltl::cli`].

use clap::Parser;

// Lowering and planning allocate many small formulas; mimalloc makes a warm
// `check` of a large repository markedly faster than the system allocator.
// Counted, for the memory budget that all decisions share (`btltl::memory`).
#[global_allocator]
static ALLOCATOR: btltl::memory::Counting<mimalloc::MiMalloc> =
    btltl::memory::Counting(mimalloc::MiMalloc);

/// No transparent huge pages for this process. mimalloc asks for them, and
/// then the first touch of each 2 MiB region is a page fault that zeroes all
/// of it: for a `check` that lives 40 ms, most of its system time. Measured on
/// a one-leaf edit of a 500-tree repository (hyperfine, 30 runs): system time
/// 21.6 -> 16.4 ms, the slowest tenth 63 -> 44 ms; a cold check is unchanged.
#[cfg(target_os = "linux")]
fn without_huge_pages() {
    // SAFETY: prctl(PR_SET_THP_DISABLE) takes integers only and changes
    // nothing but this process's page-fault policy.
    unsafe {
        libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0);
    }
}

fn main() {
    #[cfg(target_os = "linux")]
    without_huge_pages();
    let cli = btltl::cli::Cli::parse();
    // The work runs on a thread with the stack a decision may need (the
    // main thread's is fixed by the system at 8 MiB).
    let code = std::thread::Builder::new()
        .name("main".into())
        .stack_size(btltl::decide::DECISION_STACK)
        .spawn(move || btltl::cli::run(cli))
        .map(|worker| worker.join().unwrap_or(101))
        .unwrap_or_else(|e| {
            eprintln!("error: cannot start: {e}");
            3
        });
    std::process::exit(code);
}
