//! The `btltl` command line (INTERFACE.md): argument parsing, dispatch, exit codes.

mod check;
mod hook;
mod progress;
mod sat;
mod watch;

/// Write to standard output; when the reader has gone away (`btltl ... | head`),
/// stop quietly instead of panicking as `println!` would.
fn write_out(args: std::fmt::Arguments<'_>) {
    let text = args.to_string();
    write_raw(&crate::report::clean_lines(&text));
}

/// `text` on standard output as it is: JSON and SARIF, whose strings serde
/// has escaped already (a `\u{..}` of [`crate::report::clean_lines`] in
/// them would not be JSON).
fn write_raw(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing the output: {e}");
        std::process::exit(crate::report::exit::NO_VERDICT);
    }
}

/// `value` as one line of JSON on standard output, streamed (a large report
/// is not built as a string first); errors as in [`write_out`].
fn write_json_line(value: &impl serde::Serialize) {
    use std::io::Write;
    let mut out = std::io::BufWriter::with_capacity(64 << 10, std::io::stdout().lock());
    let written = serde_json::to_writer(&mut out, value)
        .map_err(std::io::Error::from)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    if let Err(e) = written {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing the output: {e}");
        std::process::exit(crate::report::exit::NO_VERDICT);
    }
}

/// `println!` through [`write_out`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::write_out(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprintln!` with every non-printing character but newlines escaped
/// ([`crate::report::clean_lines`]): warnings and errors quote names too.
macro_rules! errln {
    ($($arg:tt)*) => {
        eprintln!("{}", $crate::report::clean_lines(&format!($($arg)*)))
    };
}

/// `println!` of JSON through [`write_raw`]: exact, not escaped for a
/// terminal.
macro_rules! jsonln {
    ($($arg:tt)*) => {
        $crate::cli::write_raw(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` through [`write_out`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::cli::write_out(format_args!($($arg)*))
    };
}
use {errln, jsonln, out, outln};

use crate::decide::{EngineChoice, Limits};
use crate::report::exit;
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser, Debug)]
#[command(
    name = "btltl",
    version,
    about = "Verify behavior trees against LTL specifications, compositionally"
)]
pub struct Cli {
    #[command(flatten)]
    pub global: Global,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Text,
    Json,
    Sarif,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum EngineArg {
    Explicit,
    Symbolic,
    Portfolio,
}

#[derive(Args, Debug, Clone)]
pub struct Global {
    /// Output format.
    #[arg(long, global = true, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Parallel jobs (default: all cores).
    #[arg(long, global = true)]
    pub jobs: Option<usize>,
    /// Print only what matters (verdicts and errors).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// List every note on every obligation (a tree's abstractions and
    /// leaves without a contract are otherwise summarised once per tree).
    #[arg(long, short, global = true)]
    pub verbose: bool,
    #[arg(long, global = true, value_enum, default_value_t = Color::Auto)]
    pub color: Color,
    /// Wall-clock limit per obligation, in seconds; hitting it is exit 3 for
    /// that obligation (the rest are still reported). Default for check,
    /// verify and watch: 60 (a pre-commit hook must end); for sat and entails:
    /// none.
    #[arg(long, global = true, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Which LTL engine decides: explicit automata, symbolic (BDD) fixpoints,
    /// or both racing (the default).
    #[arg(long, global = true, value_enum, default_value_t = EngineArg::Portfolio)]
    pub engine: EngineArg,
    /// Most automaton states one decision may create (a memory ceiling).
    #[arg(long, global = true, value_name = "N")]
    pub max_states: Option<usize>,
    /// Most BDD nodes one decision may allocate (a memory ceiling).
    #[arg(long, global = true, value_name = "N")]
    pub max_bdd_nodes: Option<usize>,
    /// Most heap the whole process may use while deciding, in MiB, shared
    /// by all jobs (default: 1536); a decision that finds it passed stops
    /// with exit 3 naming it. 0: no budget.
    #[arg(long, global = true, value_name = "MIB")]
    pub max_memory: Option<usize>,
}

/// The default of `--max-memory`, in MiB: with the allocator's own overhead
/// the process stays under 2 GiB of resident memory.
pub const DEFAULT_MAX_MEMORY_MIB: usize = 1536;

impl Global {
    /// The resource limits the flags ask for; `default_timeout` when no
    /// `--timeout` is given.
    pub fn limits(&self, default_timeout: Option<Duration>) -> Result<Limits, String> {
        let mut limits = Limits {
            engine: match self.engine {
                EngineArg::Explicit => EngineChoice::Explicit,
                EngineArg::Symbolic => EngineChoice::Symbolic,
                EngineArg::Portfolio => EngineChoice::Portfolio,
            },
            timeout: default_timeout,
            ..Limits::default()
        };
        if let Some(t) = self.timeout {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!(
                    "--timeout must be a positive number of seconds, not {t}"
                ));
            }
            limits.timeout = Some(Duration::from_secs_f64(t));
        }
        if let Some(n) = self.max_states {
            limits.max_states = n;
        }
        if let Some(n) = self.max_bdd_nodes {
            limits.max_bdd_nodes = n;
        }
        Ok(limits)
    }
}

/// What `check` and `watch` take: the project, and how to use the cache.
#[derive(Args, Debug)]
pub struct ProjectArgs {
    /// The manifest, or a folder to search from (then its parents).
    path: Option<PathBuf>,
    /// A leaf without a contract is an error instead of a default.
    #[arg(long)]
    strict: bool,
    /// Decide everything afresh; read and write no cache.
    #[arg(long, conflicts_with = "cache")]
    no_cache: bool,
    /// The cache folder (default: .btltl/cache beside the manifest).
    #[arg(long, value_name = "DIR")]
    cache: Option<PathBuf>,
}

impl ProjectArgs {
    fn options(&self, limits: Limits) -> crate::check::CheckOptions {
        crate::check::CheckOptions {
            strict: self.strict,
            limits,
            cache: match (self.no_cache, &self.cache) {
                (true, _) => crate::check::CacheChoice::Off,
                (false, Some(dir)) => crate::check::CacheChoice::Dir(dir.clone()),
                (false, None) => crate::check::CacheChoice::Default,
            },
            progress: None,
        }
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Verify every obligation of a btltl.toml: specs, refinements, contracts.
    Check {
        #[command(flatten)]
        project: ProjectArgs,
    },
    /// One-off: does TREE.xml satisfy the spec? No manifest needed.
    Verify {
        tree_file: PathBuf,
        /// The LTL spec.
        #[arg(long)]
        spec: String,
        /// The BehaviorTree ID (default: main_tree_to_execute, or the only tree).
        #[arg(long)]
        tree: Option<String>,
        /// A TOML file of [contracts.*] and [environments.*].
        #[arg(long)]
        contracts: Option<PathBuf>,
        /// The environment's guarantee (success and failure false).
        #[arg(long)]
        env: Option<String>,
        #[arg(long)]
        strict: bool,
    },
    /// Print the composed behavior (success, failure, guarantee) of a tree.
    Behavior {
        tree_file: Option<PathBuf>,
        #[arg(long)]
        tree: Option<String>,
        #[arg(long)]
        contracts: Option<PathBuf>,
        #[arg(long)]
        strict: bool,
    },
    /// LTL satisfiability of one formula, or of each line of FILE.
    Sat {
        /// The formula (Spot syntax).
        formula: Option<String>,
        /// Read one formula per line from FILE ('-' for standard input); one
        /// JSON object per line out with --format json.
        #[arg(
            short = 'F',
            long = "file",
            value_name = "FILE",
            conflicts_with = "formula"
        )]
        file: Option<PathBuf>,
    },
    /// Does every word of LHS satisfy RHS? A counterexample word when not.
    Entails {
        lhs: Option<String>,
        rhs: Option<String>,
        /// Read `LHS<TAB>RHS` per line from FILE ('-' for standard input).
        #[arg(short = 'F', long = "file", value_name = "FILE", conflicts_with_all = ["lhs", "rhs"])]
        file: Option<PathBuf>,
    },
    /// `check`, then again on every change of a tree, a contract file or the
    /// manifest, printing only what changed (Ctrl-C to stop).
    Watch {
        #[command(flatten)]
        project: ProjectArgs,
        /// Stop (exit 0) after N re-checks; for tests and scripts.
        #[arg(long, hide = true, value_name = "N")]
        max_rechecks: Option<usize>,
    },
    /// Git hooks that run `btltl check`.
    Hook {
        #[command(subcommand)]
        action: HookCommand,
    },
}

#[derive(Subcommand, Debug)]
pub enum HookCommand {
    /// Install a pre-commit hook that runs `btltl check --quiet` on the
    /// manifest of the repository at PATH (default: the current folder).
    /// An existing hook is kept unless --chain or --force says otherwise.
    Install {
        /// A folder of the repository (the manifest is searched from there up).
        path: Option<PathBuf>,
        /// Keep an existing hook: move it to pre-commit.btltl-chained and run it
        /// before btltl.
        #[arg(long, conflicts_with = "force")]
        chain: bool,
        /// Replace an existing hook (a copy is kept beside it).
        #[arg(long)]
        force: bool,
    },
}

/// Per-obligation timeout of the commands a hook or CI runs unattended.
pub const UNATTENDED_TIMEOUT: Duration = Duration::from_secs(60);

/// Run the command line; returns the process exit code.
pub fn run(cli: Cli) -> i32 {
    let default_timeout = match cli.command {
        Command::Sat { .. } | Command::Entails { .. } => None,
        _ => Some(UNATTENDED_TIMEOUT),
    };
    let limits = match cli.global.limits(default_timeout) {
        Ok(l) => l,
        Err(e) => {
            errln!("error: {e}");
            return exit::BAD_INPUT;
        }
    };
    let budget = cli.global.max_memory.unwrap_or(DEFAULT_MAX_MEMORY_MIB);
    crate::memory::set_budget((budget > 0).then(|| budget.saturating_mul(1 << 20)));
    // Deciding recurses as deep as a formula has propositions (a BDD is a
    // chain of them): the workers get the stack the main thread has
    // (`DECISION_STACK`). The pool is built once per process (a second
    // `run` in one process keeps it); a pool that someone else built first,
    // or threads that could not start, are said, not hidden: `--jobs` and
    // the stack size may then not hold.
    static POOL_BUILT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let mut pool = rayon::ThreadPoolBuilder::new().stack_size(crate::decide::DECISION_STACK);
    if let Some(jobs) = cli.global.jobs {
        pool = pool.num_threads(jobs.max(1));
    }
    match pool.build_global() {
        Ok(()) => POOL_BUILT.store(true, std::sync::atomic::Ordering::Relaxed),
        Err(_) if POOL_BUILT.load(std::sync::atomic::Ordering::Relaxed) => {}
        Err(e) => errln!(
            "warning: the worker threads were not set up ({e}); deciding on rayon's existing pool"
        ),
    }
    match &cli.command {
        Command::Check { project } => check::run_check(
            &cli.global,
            project.path.as_deref(),
            &project.options(limits),
        ),
        Command::Watch {
            project,
            max_rechecks,
        } => watch::run_watch(
            &cli.global,
            project.path.as_deref(),
            &project.options(limits),
            *max_rechecks,
        ),
        Command::Verify {
            tree_file,
            spec,
            tree,
            contracts,
            env,
            strict,
        } => check::run_verify(
            &cli.global,
            &limits,
            &check::VerifyArgs {
                tree_file,
                spec,
                tree: tree.as_deref(),
                contracts: contracts.as_deref(),
                env: env.as_deref(),
                strict: *strict,
            },
        ),
        Command::Behavior {
            tree_file,
            tree,
            contracts,
            strict,
        } => check::run_behavior(
            &cli.global,
            tree_file.as_deref(),
            tree.as_deref(),
            contracts.as_deref(),
            *strict,
        ),
        Command::Sat { formula, file } => sat::run_sat(&cli.global, &limits, formula, file),
        Command::Entails { lhs, rhs, file } => {
            sat::run_entails(&cli.global, &limits, lhs, rhs, file)
        }
        Command::Hook {
            action: HookCommand::Install { path, chain, force },
        } => hook::install(
            path.as_deref(),
            match (chain, force) {
                (true, _) => hook::Existing::Chain,
                (_, true) => hook::Existing::Force,
                _ => hook::Existing::Refuse,
            },
        ),
    }
}
