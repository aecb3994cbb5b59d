//! Independent LTL satisfiability oracles for differential testing: SPIN and lbt.
//!
//! Neither shares code with `btltl::decide`. They use our parser (formulas arrive
//! as Spot text and are translated from the parsed store) and, for lbt's models,
//! our lasso evaluator; the self-validation tests in `tests/oracles.rs` check the
//! whole of each oracle against Spot's verdicts.
//!
//! * [`spin_sat`]: a Promela model whose single process picks an arbitrary letter
//!   (a valuation of all propositions) at every step, forever, checked by
//!   `pan -a` against the never claim that `spin -f` builds for the formula
//!   itself. The claim accepts exactly the models of the formula, so a claim match
//!   (an acceptance cycle, or the assertion SPIN's translator puts where every
//!   continuation is accepted) is a model: satisfiable. A complete search without
//!   a match: unsatisfiable. SPIN's translator has no `X` here.
//! * [`lbt_sat`]: `lbt` translates the formula (prefix notation) into a
//!   generalised Büchi automaton with acceptance on states; this module parses it
//!   and checks emptiness itself (Tarjan's SCCs over the edges whose guard is
//!   satisfiable). Covers `X`. lbt is not always right (on one labelled formula
//!   its automaton accepts a word that is no model; it segfaults on variants of
//!   that formula), so a "sat" is only given after the accepted word has been
//!   checked by `btltl::ltl::evaluate` on the formula as written; a word that
//!   fails the check is no answer. An "unsat" cannot be checked this way.
//!
//! A timeout, a crash or any output we do not recognise is "no answer" (`None`),
//! never a verdict. Every call is counted; [`spin_stats`] and [`lbt_stats`] say how
//! often there was no answer, and [`spin_notes`] / [`lbt_notes`] keep the first
//! few reasons.

use btltl::ltl::{F, Lasso, Node, Store, evaluate, parse};
use std::collections::HashMap;
use std::fmt;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Condvar, Mutex, OnceLock};
use std::time::{Duration, Instant};

// ---- accounting -------------------------------------------------------------

/// Why an oracle gave no verdict.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum NoAnswer {
    /// The formula is outside what the tool handles (`X` for SPIN, too many
    /// propositions).
    Unsupported,
    /// The time budget ran out; the tool's process group was killed.
    TimedOut,
    /// The tool could not be started, crashed, or said something unrecognised.
    Failed,
}

/// How one oracle's calls ended, since the process started.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    pub sat: usize,
    pub unsat: usize,
    pub unsupported: usize,
    pub timed_out: usize,
    pub failed: usize,
}

impl Stats {
    pub fn asked(&self) -> usize {
        self.answered() + self.unanswered()
    }

    pub fn answered(&self) -> usize {
        self.sat + self.unsat
    }

    pub fn unanswered(&self) -> usize {
        self.unsupported + self.timed_out + self.failed
    }
}

impl fmt::Display for Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "asked {}, answered {} (sat {}, unsat {}), no answer {} \
             (unsupported {}, timed out {}, failed {})",
            self.asked(),
            self.answered(),
            self.sat,
            self.unsat,
            self.unanswered(),
            self.unsupported,
            self.timed_out,
            self.failed
        )
    }
}

const KEPT_NOTES: usize = 20;

struct Counters {
    counts: [AtomicUsize; 5],
    notes: Mutex<Vec<String>>,
}

impl Counters {
    const fn new() -> Self {
        Counters {
            counts: [
                AtomicUsize::new(0),
                AtomicUsize::new(0),
                AtomicUsize::new(0),
                AtomicUsize::new(0),
                AtomicUsize::new(0),
            ],
            notes: Mutex::new(Vec::new()),
        }
    }

    fn record(&self, formula: &str, result: &Result<bool, (NoAnswer, String)>) -> Option<bool> {
        let slot = match result {
            Ok(true) => 0,
            Ok(false) => 1,
            Err((NoAnswer::Unsupported, _)) => 2,
            Err((NoAnswer::TimedOut, _)) => 3,
            Err((NoAnswer::Failed, _)) => 4,
        };
        self.counts[slot].fetch_add(1, Ordering::Relaxed);
        if let Err((why, detail)) = result {
            let mut notes = self.notes.lock().unwrap_or_else(|e| e.into_inner());
            if notes.len() < KEPT_NOTES {
                notes.push(format!("{why:?} on {formula}: {detail}"));
            }
        }
        result.as_ref().ok().copied()
    }

    fn stats(&self) -> Stats {
        let c = |i: usize| self.counts[i].load(Ordering::Relaxed);
        Stats {
            sat: c(0),
            unsat: c(1),
            unsupported: c(2),
            timed_out: c(3),
            failed: c(4),
        }
    }

    fn notes(&self) -> Vec<String> {
        self.notes.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }
}

static SPIN: Counters = Counters::new();
static LBT: Counters = Counters::new();

/// How the SPIN oracle's calls in this process ended.
pub fn spin_stats() -> Stats {
    SPIN.stats()
}

/// How the lbt oracle's calls in this process ended.
pub fn lbt_stats() -> Stats {
    LBT.stats()
}

/// The first few reasons the SPIN oracle gave no answer.
pub fn spin_notes() -> Vec<String> {
    SPIN.notes()
}

/// The first few reasons the lbt oracle gave no answer.
pub fn lbt_notes() -> Vec<String> {
    LBT.notes()
}

type Decided = Result<bool, (NoAnswer, String)>;

fn failed(detail: impl Into<String>) -> (NoAnswer, String) {
    (NoAnswer::Failed, detail.into())
}

// ---- running tools ----------------------------------------------------------

/// At most this many tool pipelines run at once in this process (one per core),
/// however many test threads ask.
struct Permits {
    busy: Mutex<usize>,
    freed: Condvar,
}

static PERMITS: Permits = Permits {
    busy: Mutex::new(0),
    freed: Condvar::new(),
};

struct Permit;

fn max_jobs() -> usize {
    static JOBS: OnceLock<usize> = OnceLock::new();
    *JOBS.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn acquire() -> Permit {
    let mut busy = PERMITS.busy.lock().unwrap_or_else(|e| e.into_inner());
    while *busy >= max_jobs() {
        busy = PERMITS.freed.wait(busy).unwrap_or_else(|e| e.into_inner());
    }
    *busy += 1;
    Permit
}

impl Drop for Permit {
    fn drop(&mut self) {
        let mut busy = PERMITS.busy.lock().unwrap_or_else(|e| e.into_inner());
        *busy -= 1;
        PERMITS.freed.notify_one();
    }
}

/// A fresh directory per run, removed afterwards (kept when the environment
/// variable `BTLTL_KEEP_ORACLE_DIRS` is set, for debugging).
struct TempDir(PathBuf);

impl TempDir {
    fn new(tool: &str) -> Result<Self, (NoAnswer, String)> {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        loop {
            let n = NEXT.fetch_add(1, Ordering::Relaxed);
            let path = std::env::temp_dir()
                .join(format!("btltl-oracle-{tool}-{}-{n}", std::process::id()));
            match fs::create_dir(&path) {
                Ok(()) => return Ok(TempDir(path)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(failed(format!("cannot create {}: {e}", path.display()))),
            }
        }
    }

    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if std::env::var_os("BTLTL_KEEP_ORACLE_DIRS").is_none() {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

unsafe extern "C" {
    /// POSIX `kill(2)`; a negative pid names a process group.
    fn kill(pid: i32, sig: i32) -> i32;
}

const SIGKILL: i32 = 9;

enum Ran {
    Exited(ExitStatus),
    TimedOut,
}

/// Run `program` in `dir` in its own process group, stdin from `stdin` (a file in
/// `dir`) or empty, stdout to `out` and stderr to `out.err` (files in `dir`).
/// Past `deadline` the whole group is killed; it is not started at all if the
/// deadline has passed already.
fn run(
    dir: &Path,
    program: &str,
    args: &[&str],
    stdin: Option<&str>,
    out: &str,
    deadline: Instant,
) -> Result<Ran, (NoAnswer, String)> {
    use std::os::unix::process::CommandExt;
    if Instant::now() >= deadline {
        return Ok(Ran::TimedOut);
    }
    let io = |e: std::io::Error| failed(format!("{program}: {e}"));
    let input = match stdin {
        Some(name) => Stdio::from(File::open(dir.join(name)).map_err(io)?),
        None => Stdio::null(),
    };
    let mut child = Command::new(program)
        .args(args)
        .current_dir(dir)
        .stdin(input)
        .stdout(File::create(dir.join(out)).map_err(io)?)
        .stderr(File::create(dir.join(format!("{out}.err"))).map_err(io)?)
        .process_group(0)
        .spawn()
        .map_err(|e| failed(format!("cannot start {program}: {e}")))?;
    let kill_group = |child: &mut std::process::Child| {
        // The group id is the child's pid, which cannot have been reused: the
        // child has not been reaped yet.
        let pid = i32::try_from(child.id()).expect("pid fits in i32");
        // SAFETY: kill(2) has no memory-safety preconditions.
        unsafe {
            kill(-pid, SIGKILL);
        }
        let _ = child.wait();
    };
    let mut pause = Duration::from_millis(1);
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Ok(Ran::Exited(status)),
            Ok(None) => {}
            Err(e) => {
                kill_group(&mut child);
                return Err(failed(format!("waiting for {program}: {e}")));
            }
        }
        let now = Instant::now();
        if now >= deadline {
            kill_group(&mut child);
            return Ok(Ran::TimedOut);
        }
        std::thread::sleep(pause.min(deadline - now));
        pause = (pause * 2).min(Duration::from_millis(20));
    }
}

/// Run a tool step that must succeed; its stdout is returned.
fn step(
    dir: &Path,
    program: &str,
    args: &[&str],
    stdin: Option<&str>,
    out: &str,
    deadline: Instant,
) -> Result<String, (NoAnswer, String)> {
    match run(dir, program, args, stdin, out, deadline)? {
        Ran::TimedOut => Err((NoAnswer::TimedOut, format!("{program} ran out of time"))),
        Ran::Exited(status) => {
            let text = fs::read_to_string(dir.join(out)).unwrap_or_default();
            if status.success() {
                Ok(text)
            } else {
                let err = fs::read_to_string(dir.join(format!("{out}.err"))).unwrap_or_default();
                let first = text.lines().chain(err.lines()).next().unwrap_or("");
                Err(failed(format!("{program} {status}: {first}")))
            }
        }
    }
}

fn works(program: &str, args: &[&str], input: &str) -> bool {
    let Ok(mut child) = Command::new(program)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
    else {
        return false;
    };
    if let Some(mut stdin) = child.stdin.take() {
        let _ = stdin.write_all(input.as_bytes());
    }
    child
        .wait_with_output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty())
}

/// Parse Spot text for an oracle; a formula the tests wrote wrongly is a bug in
/// the test, not an unanswered question.
fn parsed(text: &str) -> (Store, F) {
    let mut store = Store::new();
    let f = parse(&mut store, text)
        .unwrap_or_else(|e| panic!("oracle given an unparsable formula {text:?}: {e}"));
    (store, f)
}

/// Tool-side names `p0, p1, ...` for the propositions of `f`.
fn proposition_names(store: &Store, f: F) -> HashMap<u32, String> {
    store
        .aps_of(f)
        .into_iter()
        .enumerate()
        .map(|(i, ap)| (ap, format!("p{i}")))
        .collect()
}

// ---- SPIN -------------------------------------------------------------------

/// The model enumerates `2^n` letters per step, so keep `n` modest.
const SPIN_MAX_PROPOSITIONS: usize = 10;

/// Whether `spin` and `gcc` can be run.
pub fn spin_available() -> bool {
    static AVAILABLE: OnceLock<bool> = OnceLock::new();
    *AVAILABLE.get_or_init(|| works("spin", &["-V"], "") && works("gcc", &["--version"], ""))
}

/// Satisfiability of an `X`-free formula (Spot syntax) according to SPIN, or
/// `None` when SPIN gave no answer within `timeout` (for the whole pipeline).
pub fn spin_sat(formula_spot_text: &str, timeout: Duration) -> Option<bool> {
    let (store, f) = parsed(formula_spot_text);
    spin_sat_formula(&store, f, timeout)
}

/// [`spin_sat`] on a formula already in a store.
pub fn spin_sat_formula(store: &Store, f: F, timeout: Duration) -> Option<bool> {
    let result = spin_decide(store, f, timeout);
    SPIN.record(&store.to_text(f), &result)
}

type Built = Result<(), (NoAnswer, String)>;

/// `(g)` in SPIN's LTL syntax.
fn spin_sub(store: &Store, g: F, names: &HashMap<u32, String>, out: &mut String) -> Built {
    out.push('(');
    spin_ltl(store, g, names, out)?;
    out.push(')');
    Ok(())
}

/// `(a) op (b)` in SPIN's LTL syntax.
fn spin_binary(
    store: &Store,
    (a, op, b): (F, &str, F),
    names: &HashMap<u32, String>,
    out: &mut String,
) -> Built {
    spin_sub(store, a, names, out)?;
    out.push_str(op);
    spin_sub(store, b, names, out)
}

/// `f` in SPIN's LTL syntax, fully parenthesised; `W`, `M` and `xor` rewritten
/// into `U`, `V`, `<->`.
fn spin_ltl(store: &Store, f: F, names: &HashMap<u32, String>, out: &mut String) -> Built {
    let sub = |g: F, out: &mut String| spin_sub(store, g, names, out);
    let binary =
        |a: F, op: &str, b: F, out: &mut String| spin_binary(store, (a, op, b), names, out);
    match store.node(f) {
        Node::True => out.push_str("true"),
        Node::False => out.push_str("false"),
        Node::Ap(i) => out.push_str(&names[i]),
        Node::Not(a) => {
            out.push('!');
            sub(*a, out)?;
        }
        Node::Next(_) => {
            return Err((
                NoAnswer::Unsupported,
                "X (Debian's SPIN is built without it)".into(),
            ));
        }
        Node::Finally(a) => {
            out.push_str("<>");
            sub(*a, out)?;
        }
        Node::Globally(a) => {
            out.push_str("[]");
            sub(*a, out)?;
        }
        Node::And(xs) | Node::Or(xs) => {
            let op = if matches!(store.node(f), Node::And(_)) {
                " && "
            } else {
                " || "
            };
            for (i, x) in xs.iter().enumerate() {
                if i > 0 {
                    out.push_str(op);
                }
                sub(*x, out)?;
            }
        }
        // a xor b == !(a <-> b)
        Node::Xor(a, b) => {
            out.push_str("!(");
            binary(*a, " <-> ", *b, out)?;
            out.push(')');
        }
        Node::Implies(a, b) => binary(*a, " -> ", *b, out)?,
        Node::Equiv(a, b) => binary(*a, " <-> ", *b, out)?,
        Node::Until(a, b) => binary(*a, " U ", *b, out)?,
        Node::Release(a, b) => binary(*a, " V ", *b, out)?,
        // Each rewrite copies one operand. Copying the right one, as here, keeps
        // one temporal operator; copying the left one instead ((a U b) | G a,
        // (a R b) & F a) made SPIN's translator time out on more of the labelled
        // formulas (24 against 14 of the 177 small ones with W or M, at 20 s),
        // though it is much faster on right-nested chains like
        // !p W (p W (!p W (p W G!p))).
        // a W b == b R (a | b)
        Node::WeakUntil(a, b) => {
            sub(*b, out)?;
            out.push_str(" V (");
            binary(*a, " || ", *b, out)?;
            out.push(')');
        }
        // a M b == b U (a & b)
        Node::StrongRelease(a, b) => {
            sub(*b, out)?;
            out.push_str(" U (");
            binary(*a, " && ", *b, out)?;
            out.push(')');
        }
    }
    Ok(())
}

/// The Promela model: one global `v` whose low `n` bits are the propositions and
/// whose bit `n` (`go`) is 0 only in the initial state. Every step assigns all of
/// `v` in one transition, so the claim never sees a half-updated letter.
fn promela_model(n: usize, claim: &str) -> String {
    let mut m = String::from("/* btltl test oracle: every word over the propositions */\nint v;\n");
    m.push_str(&format!("#define go ((v >> {n}) & 1)\n"));
    for i in 0..n {
        m.push_str(&format!("#define p{i} ((v >> {i}) & 1)\n"));
    }
    m.push_str("active proctype world() {\n  do\n");
    for letter in 0..(1u32 << n) {
        m.push_str(&format!("  :: v = {}\n", letter | (1 << n)));
    }
    m.push_str("  od\n}\n");
    m.push_str(claim);
    m
}

/// What `pan -a` found, from its report.
fn read_pan_report(report: &str) -> Result<bool, (NoAnswer, String)> {
    let errors = report
        .lines()
        .find_map(|l| l.split_once("errors: ").map(|(_, n)| n.trim().to_string()))
        .ok_or_else(|| failed("pan printed no error count"))?;
    let errors: u64 = errors
        .parse()
        .map_err(|_| failed(format!("pan error count {errors:?}")))?;
    for incomplete in [
        "max search depth too small",
        "out of memory",
        "hash table is full",
    ] {
        if report.contains(incomplete) {
            return Err(failed(format!("pan: {incomplete}")));
        }
    }
    if errors == 0 {
        if report.contains("Search not completed") {
            return Err(failed("pan: search not completed, no error"));
        }
        return Ok(false);
    }
    // Our model has no assertion and never ends, so every error is the claim
    // matching. The translator turns "every continuation is accepted" into an
    // assertion in the claim; a claim that reaches its end has matched too.
    let matched = [
        "acceptance cycle",
        "assertion violated",
        "end state in claim reached",
        "claim violated",
    ];
    if matched.iter().any(|m| report.contains(m)) {
        Ok(true)
    } else {
        let first = report.lines().next().unwrap_or("");
        Err(failed(format!("pan: unrecognised error: {first}")))
    }
}

fn spin_decide(store: &Store, f: F, timeout: Duration) -> Decided {
    let names = proposition_names(store, f);
    if names.len() > SPIN_MAX_PROPOSITIONS {
        return Err((
            NoAnswer::Unsupported,
            format!("{} propositions", names.len()),
        ));
    }
    let mut body = String::new();
    spin_ltl(store, f, &names, &mut body)?;
    // The claim also reads the initial state, where every proposition is 0: skip
    // it. Only that state has !go, so this is `X body` on our model.
    let claim_formula = format!("!go U (go && ({body}))");

    let _permit = acquire();
    let deadline = Instant::now() + timeout;
    let tmp = TempDir::new("spin")?;
    let dir = tmp.path();
    let claim = step(
        dir,
        "spin",
        &["-f", &claim_formula],
        None,
        "claim.pml",
        deadline,
    )?;
    if !claim.trim_start().starts_with("never") {
        let first = claim.lines().next().unwrap_or("");
        return Err(failed(format!("spin -f: {first}")));
    }
    fs::write(dir.join("model.pml"), promela_model(names.len(), &claim))
        .map_err(|e| failed(format!("writing model: {e}")))?;
    step(
        dir,
        "spin",
        &["-a", "model.pml"],
        None,
        "spin-a.out",
        deadline,
    )?;
    if !dir.join("pan.c").exists() {
        return Err(failed("spin -a wrote no pan.c"));
    }
    // NOREDUCE: no partial-order reduction. No SAFETY (it drops cycle detection),
    // no BITSTATE/HC (lossy state storage). MEMLIM turns a blow-up into an error.
    step(
        dir,
        "gcc",
        &[
            "-O0",
            "-w",
            "-DNOREDUCE",
            "-DMEMLIM=1024",
            "-o",
            "pan",
            "pan.c",
        ],
        None,
        "gcc.out",
        deadline,
    )?;
    // -a: acceptance cycles; -n: no unreached-code report; -m: depth bound
    // (reported if hit); -w: hash table size (chained, so not a bound).
    let report = step(
        dir,
        "./pan",
        &["-a", "-n", "-m1000000", "-w18"],
        None,
        "pan.out",
        deadline,
    )?;
    read_pan_report(&report)
}

// ---- lbt --------------------------------------------------------------------

/// Whether `lbt` can be run.
pub fn lbt_available() -> bool {
    static AVAILABLE: OnceLock<bool> = OnceLock::new();
    *AVAILABLE.get_or_init(|| works("lbt", &[], "t\n"))
}

/// Satisfiability of a formula (Spot syntax, `X` allowed) according to lbt and
/// our emptiness check, or `None` when lbt crashed, ran out of `timeout`, or
/// printed something we cannot read.
pub fn lbt_sat(formula_spot_text: &str, timeout: Duration) -> Option<bool> {
    let (store, f) = parsed(formula_spot_text);
    lbt_sat_formula(&store, f, timeout)
}

/// [`lbt_sat`] on a formula already in a store.
pub fn lbt_sat_formula(store: &Store, f: F, timeout: Duration) -> Option<bool> {
    let result = lbt_decide(store, f, timeout);
    LBT.record(&store.to_text(f), &result)
}

/// `f` in lbt's prefix notation; `W`, `M` rewritten into `U`, `V`.
fn lbt_prefix(store: &Store, f: F, names: &HashMap<u32, String>, out: &mut String) {
    let op = |o: &str, args: &[F], out: &mut String| {
        out.push_str(o);
        for a in args {
            out.push(' ');
            lbt_prefix(store, *a, names, out);
        }
    };
    match store.node(f) {
        Node::True => out.push('t'),
        Node::False => out.push('f'),
        Node::Ap(i) => out.push_str(&names[i]),
        Node::Not(a) => op("!", &[*a], out),
        Node::Next(a) => op("X", &[*a], out),
        Node::Finally(a) => op("F", &[*a], out),
        Node::Globally(a) => op("G", &[*a], out),
        Node::And(xs) | Node::Or(xs) => {
            let o = if matches!(store.node(f), Node::And(_)) {
                "& "
            } else {
                "| "
            };
            // & x0 & x1 x2
            for x in &xs[..xs.len() - 1] {
                out.push_str(o);
                lbt_prefix(store, *x, names, out);
                out.push(' ');
            }
            lbt_prefix(store, xs[xs.len() - 1], names, out);
        }
        Node::Xor(a, b) => op("^", &[*a, *b], out),
        Node::Implies(a, b) => op("i", &[*a, *b], out),
        Node::Equiv(a, b) => op("e", &[*a, *b], out),
        Node::Until(a, b) => op("U", &[*a, *b], out),
        Node::Release(a, b) => op("V", &[*a, *b], out),
        Node::WeakUntil(a, b) => {
            // a W b == b V (a | b)
            out.push_str("V ");
            lbt_prefix(store, *b, names, out);
            out.push(' ');
            op("|", &[*a, *b], out);
        }
        Node::StrongRelease(a, b) => {
            // a M b == b U (a & b)
            out.push_str("U ");
            lbt_prefix(store, *b, names, out);
            out.push(' ');
            op("&", &[*a, *b], out);
        }
    }
}

fn lbt_decide(store: &Store, f: F, timeout: Duration) -> Decided {
    let names = proposition_names(store, f);
    let mut input = String::new();
    lbt_prefix(store, f, &names, &mut input);
    input.push('\n');

    let _permit = acquire();
    let deadline = Instant::now() + timeout;
    let tmp = TempDir::new("lbt")?;
    let dir = tmp.path();
    fs::write(dir.join("formula.txt"), &input)
        .map_err(|e| failed(format!("writing formula: {e}")))?;
    let text = step(dir, "lbt", &[], Some("formula.txt"), "gba.txt", deadline)?;
    let gba = Gba::parse(&text).map_err(|e| failed(format!("lbt output: {e}")))?;
    let Some(word) = gba.accepted_word().map_err(failed)? else {
        return Ok(false);
    };
    // A "sat" is only given with a model: the accepted word, checked by the
    // lasso evaluator on the formula as written.
    let aps = store.aps_of(f);
    let to_letter = |letter: &Vec<u32>| -> Result<Vec<u32>, (NoAnswer, String)> {
        let mut on = letter
            .iter()
            .map(|&p| {
                aps.get(p as usize)
                    .copied()
                    .ok_or_else(|| failed(format!("lbt's guard mentions p{p}")))
            })
            .collect::<Result<Vec<u32>, _>>()?;
        on.sort_unstable();
        Ok(on)
    };
    let lasso = Lasso {
        prefix: word
            .prefix
            .iter()
            .map(to_letter)
            .collect::<Result<_, _>>()?,
        cycle: word.cycle.iter().map(to_letter).collect::<Result<_, _>>()?,
    };
    if evaluate(store, f, &lasso) {
        Ok(true)
    } else {
        Err(failed(format!(
            "the word lbt's automaton accepts is no model: {:?} ({:?})^w",
            word.prefix, word.cycle
        )))
    }
}

/// A guard on a transition: a Boolean function of the propositions `p<N>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Gate {
    True,
    False,
    Ap(u32),
    Not(Box<Gate>),
    And(Box<Gate>, Box<Gate>),
    Or(Box<Gate>, Box<Gate>),
}

impl Gate {
    fn eval(&self, letter: &HashMap<u32, bool>) -> bool {
        match self {
            Gate::True => true,
            Gate::False => false,
            Gate::Ap(p) => letter[p],
            Gate::Not(g) => !g.eval(letter),
            Gate::And(a, b) => a.eval(letter) && b.eval(letter),
            Gate::Or(a, b) => a.eval(letter) || b.eval(letter),
        }
    }

    fn propositions(&self, out: &mut Vec<u32>) {
        match self {
            Gate::True | Gate::False => {}
            Gate::Ap(p) => out.push(*p),
            Gate::Not(g) => g.propositions(out),
            Gate::And(a, b) | Gate::Or(a, b) => {
                a.propositions(out);
                b.propositions(out);
            }
        }
    }

    /// A letter satisfying the guard, as the propositions it makes true (by
    /// trying all valuations of the propositions it mentions; lbt's guards are
    /// short conjunctions).
    pub fn witness(&self) -> Result<Option<Vec<u32>>, String> {
        let mut aps = Vec::new();
        self.propositions(&mut aps);
        aps.sort_unstable();
        aps.dedup();
        if aps.len() > 20 {
            return Err(format!("guard over {} propositions", aps.len()));
        }
        let mut letter = HashMap::new();
        for mask in 0u32..(1 << aps.len()) {
            for (bit, ap) in aps.iter().enumerate() {
                letter.insert(*ap, mask >> bit & 1 == 1);
            }
            if self.eval(&letter) {
                let mut on: Vec<u32> = aps
                    .iter()
                    .enumerate()
                    .filter(|&(bit, _)| mask >> bit & 1 == 1)
                    .map(|(_, &ap)| ap)
                    .collect();
                on.sort_unstable();
                return Ok(Some(on));
            }
        }
        Ok(None)
    }

    /// Some letter satisfies the guard.
    pub fn satisfiable(&self) -> Result<bool, String> {
        Ok(self.witness()?.is_some())
    }
}

/// lbt's generalised Büchi automaton: acceptance sets are sets of states; a run
/// is accepting when it visits every set infinitely often (no sets: every
/// infinite run is accepting). Guards sit on transitions.
#[derive(Clone, Debug)]
pub struct Gba {
    pub acceptance_sets: usize,
    /// `None` only when the automaton has no state.
    pub initial: Option<usize>,
    /// Per state (dense index): the acceptance sets it belongs to.
    pub sets: Vec<Vec<usize>>,
    /// Per state: `(target index, guard)`.
    pub edges: Vec<Vec<(usize, Gate)>>,
}

struct Tokens<'a> {
    inner: std::str::SplitAsciiWhitespace<'a>,
}

impl<'a> Tokens<'a> {
    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        self.inner
            .next()
            .ok_or_else(|| format!("input ends where {what} was expected"))
    }

    fn number(&mut self, what: &str) -> Result<u64, String> {
        let t = self.next(what)?;
        t.parse()
            .map_err(|_| format!("expected {what}, found {t:?}"))
    }

    fn gate(&mut self, depth: usize) -> Result<Gate, String> {
        if depth > 10_000 {
            return Err("guard nested too deeply".into());
        }
        let t = self.next("a guard")?;
        Ok(match t {
            "t" => Gate::True,
            "f" => Gate::False,
            "!" => Gate::Not(Box::new(self.gate(depth + 1)?)),
            "&" => Gate::And(
                Box::new(self.gate(depth + 1)?),
                Box::new(self.gate(depth + 1)?),
            ),
            "|" => Gate::Or(
                Box::new(self.gate(depth + 1)?),
                Box::new(self.gate(depth + 1)?),
            ),
            _ => match t.strip_prefix('p').map(str::parse::<u32>) {
                Some(Ok(p)) => Gate::Ap(p),
                _ => return Err(format!("expected a guard, found {t:?}")),
            },
        })
    }
}

impl Gba {
    /// Read lbt's output format (see `/usr/share/doc/lbt/index.html`).
    pub fn parse(text: &str) -> Result<Gba, String> {
        let mut tokens = Tokens {
            inner: text.split_ascii_whitespace(),
        };
        let states = tokens.number("the number of states")?;
        let acceptance_sets = usize::try_from(tokens.number("the number of acceptance sets")?)
            .map_err(|e| e.to_string())?;
        let states = usize::try_from(states).map_err(|e| e.to_string())?;
        let mut ids = HashMap::new();
        let mut initial = None;
        let mut sets = Vec::with_capacity(states);
        let mut raw_edges = Vec::with_capacity(states);
        for index in 0..states {
            let id = tokens.number("a state id")?;
            if ids.insert(id, index).is_some() {
                return Err(format!("state {id} defined twice"));
            }
            match tokens.next("an initial flag")? {
                "0" => {}
                "1" if initial.is_none() => initial = Some(index),
                "1" => return Err("two initial states".into()),
                t => return Err(format!("expected an initial flag, found {t:?}")),
            }
            let mut member = Vec::new();
            loop {
                let t = tokens.next("an acceptance set or -1")?;
                if t == "-1" {
                    break;
                }
                let set: usize = t
                    .parse()
                    .map_err(|_| format!("expected an acceptance set, found {t:?}"))?;
                if set >= acceptance_sets {
                    return Err(format!(
                        "acceptance set {set} of {acceptance_sets} (ids are not 0..n)"
                    ));
                }
                member.push(set);
            }
            let mut out = Vec::new();
            loop {
                let t = tokens.next("a transition or -1")?;
                if t == "-1" {
                    break;
                }
                let target: u64 = t
                    .parse()
                    .map_err(|_| format!("expected a target state, found {t:?}"))?;
                out.push((target, tokens.gate(0)?));
            }
            sets.push(member);
            raw_edges.push(out);
        }
        if let Some(t) = tokens.inner.next() {
            return Err(format!("unexpected {t:?} after the last state"));
        }
        if states > 0 && initial.is_none() {
            return Err("no initial state".into());
        }
        let edges = raw_edges
            .into_iter()
            .map(|out| {
                out.into_iter()
                    .map(|(target, gate)| match ids.get(&target) {
                        Some(&i) => Ok((i, gate)),
                        None => Err(format!("transition to undefined state {target}")),
                    })
                    .collect::<Result<Vec<_>, String>>()
            })
            .collect::<Result<Vec<_>, String>>()?;
        Ok(Gba {
            acceptance_sets,
            initial,
            sets,
            edges,
        })
    }

    /// Some infinite word is accepted: a strongly connected component reachable
    /// from the initial state over satisfiable guards, with a cycle, meeting every
    /// acceptance set.
    pub fn nonempty(&self) -> Result<bool, String> {
        Ok(self.accepted_word()?.is_some())
    }

    /// An accepted word `prefix · cycle^ω`, each letter the lbt propositions
    /// (`p<N>`, by `N`) it makes true; `None` when the language is empty.
    pub fn accepted_word(&self) -> Result<Option<Word>, String> {
        let Some(initial) = self.initial else {
            return Ok(None);
        };
        // Edges with a satisfiable guard, each with one letter that takes it.
        let mut succ: Vec<Vec<(usize, Vec<u32>)>> = Vec::with_capacity(self.edges.len());
        for out in &self.edges {
            let mut next = Vec::new();
            for (target, gate) in out {
                if let Some(letter) = gate.witness()? {
                    next.push((*target, letter));
                }
            }
            succ.push(next);
        }
        let targets: Vec<Vec<usize>> = succ
            .iter()
            .map(|out| out.iter().map(|(t, _)| *t).collect())
            .collect();
        for scc in sccs_reachable_from(initial, &targets) {
            let cyclic = scc.len() > 1 || targets[scc[0]].contains(&scc[0]);
            if !cyclic {
                continue;
            }
            // A member of each acceptance set, if the component meets them all.
            let mut member = vec![None; self.acceptance_sets];
            for &s in &scc {
                for &set in &self.sets[s] {
                    member[set].get_or_insert(s);
                }
            }
            let Some(members) = member.into_iter().collect::<Option<Vec<usize>>>() else {
                continue;
            };
            let mut inside = vec![false; succ.len()];
            for &s in &scc {
                inside[s] = true;
            }
            let anywhere = |_: usize| true;
            let within = |s: usize| inside[s];
            let entry = scc[0];
            let prefix = path(&succ, initial, |s| s == entry, anywhere)
                .ok_or("no path into a reachable component")?;
            // Round the component: through one member of every set, back to entry,
            // over at least one edge.
            let mut cycle = Vec::new();
            let mut at = entry;
            for m in members {
                cycle.extend(
                    path(&succ, at, |s| s == m, within)
                        .ok_or("component not strongly connected")?,
                );
                at = m;
            }
            cycle.extend(
                path(&succ, at, |s| s == entry, within)
                    .ok_or("component not strongly connected")?,
            );
            if cycle.is_empty() {
                let (next, letter) = succ[entry]
                    .iter()
                    .find(|(t, _)| inside[*t])
                    .ok_or("cyclic component without an inner edge")?;
                cycle.push(letter.clone());
                cycle.extend(
                    path(&succ, *next, |s| s == entry, within)
                        .ok_or("component not strongly connected")?,
                );
            }
            return Ok(Some(Word { prefix, cycle }));
        }
        Ok(None)
    }
}

/// An ultimately periodic word; letters list the propositions that hold.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Word {
    pub prefix: Vec<Vec<u32>>,
    pub cycle: Vec<Vec<u32>>,
}

/// The letters along a shortest path (possibly empty) from `from` to a state
/// satisfying `goal`, through states satisfying `allowed` (breadth first).
fn path(
    succ: &[Vec<(usize, Vec<u32>)>],
    from: usize,
    goal: impl Fn(usize) -> bool,
    allowed: impl Fn(usize) -> bool,
) -> Option<Vec<Vec<u32>>> {
    let mut parent: Vec<Option<(usize, usize)>> = vec![None; succ.len()];
    let mut seen = vec![false; succ.len()];
    let mut queue = std::collections::VecDeque::from([from]);
    seen[from] = true;
    while let Some(s) = queue.pop_front() {
        if goal(s) {
            let mut letters = Vec::new();
            let mut at = s;
            while let Some((p, e)) = parent[at] {
                letters.push(succ[p][e].1.clone());
                at = p;
            }
            letters.reverse();
            return Some(letters);
        }
        for (e, (t, _)) in succ[s].iter().enumerate() {
            if !seen[*t] && allowed(*t) {
                seen[*t] = true;
                parent[*t] = Some((s, e));
                queue.push_back(*t);
            }
        }
    }
    None
}

/// Tarjan's algorithm, iterative, over the states reachable from `root`.
pub fn sccs_reachable_from(root: usize, succ: &[Vec<usize>]) -> Vec<Vec<usize>> {
    const UNSEEN: usize = usize::MAX;
    struct Search {
        index: Vec<usize>,
        low: Vec<usize>,
        on_stack: Vec<bool>,
        stack: Vec<usize>,
        next_index: usize,
        /// (state, how many of its successors were looked at)
        calls: Vec<(usize, usize)>,
    }
    impl Search {
        fn enter(&mut self, v: usize) {
            self.index[v] = self.next_index;
            self.low[v] = self.next_index;
            self.next_index += 1;
            self.stack.push(v);
            self.on_stack[v] = true;
            self.calls.push((v, 0));
        }
    }
    let n = succ.len();
    let mut s = Search {
        index: vec![UNSEEN; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        next_index: 0,
        calls: Vec::new(),
    };
    let mut sccs = Vec::new();
    s.enter(root);
    while let Some(&(v, i)) = s.calls.last() {
        if i < succ[v].len() {
            s.calls.last_mut().expect("nonempty").1 += 1;
            let w = succ[v][i];
            if s.index[w] == UNSEEN {
                s.enter(w);
            } else if s.on_stack[w] {
                s.low[v] = s.low[v].min(s.index[w]);
            }
            continue;
        }
        s.calls.pop();
        if let Some(&(u, _)) = s.calls.last() {
            s.low[u] = s.low[u].min(s.low[v]);
        }
        if s.low[v] == s.index[v] {
            let mut scc = Vec::new();
            loop {
                let w = s.stack.pop().expect("v is on the stack");
                s.on_stack[w] = false;
                scc.push(w);
                if w == v {
                    break;
                }
            }
            sccs.push(scc);
        }
    }
    sccs
}
