//! The parser on hostile input: random strings, random token soups and mutations
//! of the formulas of `../shared/ltl/labelled.tsv`. It must never panic; an error
//! must point at a line and column inside the input (one past the end of a line
//! at most); a success must be no deeper than `MAX_DEPTH` and print back to text
//! that parses to the same formula.
//!
//! Run with `--nocapture` to see how many inputs ran.

use btltl::ltl::parse::MAX_DEPTH;
use btltl::ltl::random::Rng;
use btltl::ltl::{Store, parse};
use proptest::prelude::*;

#[derive(Default, Debug)]
struct Tally {
    parsed: usize,
    rejected: usize,
}

impl Tally {
    fn total(&self) -> usize {
        self.parsed + self.rejected
    }
}

/// `src` for a failure message: whole if short, else its ends and its length.
fn shown(src: &str) -> String {
    let cs: Vec<char> = src.chars().collect();
    if cs.len() <= 120 {
        return format!("{src:?}");
    }
    let head: String = cs[..60].iter().collect();
    let tail: String = cs[cs.len() - 60..].iter().collect();
    format!("{head:?}..{tail:?} ({} characters)", cs.len())
}

/// Parse `src` and check every property; count the outcome.
fn check(src: &str, tally: &mut Tally) {
    let input = shown(src);
    let mut s = Store::new();
    match parse(&mut s, src) {
        Ok(f) => {
            assert!(s.depth(f) <= MAX_DEPTH, "{input}: depth {}", s.depth(f));
            let text = s.to_text(f);
            let again = parse(&mut s, &text).unwrap_or_else(|e| {
                panic!("{input} printed as {}, which fails: {e}", shown(&text))
            });
            assert_eq!(again, f, "{input} printed as {}", shown(&text));
            let mut fresh = Store::new();
            let g = parse(&mut fresh, &text).expect("parsed once already");
            assert_eq!(fresh.hash(g), s.hash(f), "{input}");
            tally.parsed += 1;
        }
        Err(e) => {
            let lines: Vec<&str> = src.split('\n').collect();
            assert!(
                (1..=lines.len()).contains(&e.line),
                "{input}: line {} of {}",
                e.line,
                lines.len()
            );
            let width = lines[e.line - 1].chars().count();
            assert!(
                (1..=width + 1).contains(&e.column),
                "{input}: column {} on a line of {width} characters",
                e.column
            );
            assert!(!e.message.is_empty());
            assert!(
                e.to_string()
                    .starts_with(&format!("{}:{}: ", e.line, e.column))
            );
            tally.rejected += 1;
        }
    }
}

/// Every token and near-token the lexer knows, and some it does not.
const TOKENS: &[&str] = &[
    "(", ")", "!", "X", "F", "G", "&", "|", "&&", "||", "^", "xor", "->", "=>", "<->", "<=>", "U",
    "R", "V", "W", "M", "true", "false", "0", "1", "a", "b", "p0", "F1", "X0", "G2", "aUb", "_x",
    ".y", "\"q r\"", "\"", "\"\"", "[]", "<>", "¬", "○", "◇", "□", "∧", "∨", "→", "↔", "<", "-",
    "=", ">", "$", "{", "}", "[", "]", "é", "💥", "\u{0}", "\u{feff}", "\r", "\t",
];

const SEPARATORS: &[&str] = &["", " ", "  ", "\n", "\t", "\r\n"];

fn token_soup(rng: &mut Rng) -> String {
    let n = rng.range(0, 30);
    let mut out = String::new();
    for _ in 0..n {
        let (token, separator): (&&str, &&str) = (rng.pick(TOKENS), rng.pick(SEPARATORS));
        out.push_str(token);
        out.push_str(separator);
    }
    out
}

fn random_char(rng: &mut Rng) -> char {
    match rng.below(4) {
        // Printable ASCII, where the lexer's symbols live.
        0 | 1 => char::from(rng.range(0x20, 0x7e) as u8),
        // Control characters and whitespace.
        2 => char::from(rng.range(0, 0x20) as u8),
        // Anywhere in Unicode.
        _ => loop {
            if let Some(c) = char::from_u32(rng.below(0x11_0000) as u32) {
                break c;
            }
        },
    }
}

fn random_string(rng: &mut Rng) -> String {
    let n = rng.range(0, 40);
    (0..n).map(|_| random_char(rng)).collect()
}

/// One to four random edits of `line`.
fn mutate(rng: &mut Rng, line: &str) -> String {
    let mut cs: Vec<char> = line.chars().collect();
    for _ in 0..rng.range(1, 4) {
        let at = rng.range(0, cs.len());
        match rng.below(8) {
            0 if !cs.is_empty() => {
                cs.remove(at.min(cs.len() - 1));
            }
            1 => cs.insert(at, random_char(rng)),
            2 if !cs.is_empty() => {
                let i = at.min(cs.len() - 1);
                cs[i] = random_char(rng);
            }
            3 => {
                let t: Vec<char> = rng.pick(TOKENS).chars().collect();
                cs.splice(at..at, t);
            }
            4 if at < cs.len() => {
                let end = rng.range(at, cs.len());
                let copy: Vec<char> = cs[at..end].to_vec();
                cs.splice(at..at, copy);
            }
            5 => cs.truncate(at),
            6 if cs.len() >= 2 => {
                let (i, j) = (at.min(cs.len() - 1), rng.below(cs.len()));
                cs.swap(i, j);
            }
            _ => {
                let wrapped = format!("{}({})", rng.pick(&["", "!", "X", "F", "G"]), {
                    cs.iter().collect::<String>()
                });
                cs = wrapped.chars().collect();
            }
        }
    }
    cs.into_iter().collect()
}

fn labelled_lines() -> &'static [String] {
    static LINES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    LINES.get_or_init(|| {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/ltl/labelled.tsv");
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("{path}: {e} (shared/ must sit beside the project)"));
        text.lines()
            .map(|l| {
                l.split_once('\t')
                    .expect("verdict<TAB>formula")
                    .1
                    .to_string()
            })
            .collect()
    })
}

#[test]
fn labelled_formulas_and_their_mutations() {
    let lines = labelled_lines();
    let mut rng = Rng::new(21);
    let mut exact = Tally::default();
    let mut mutated = Tally::default();
    for line in lines {
        check(line, &mut exact);
        for _ in 0..5 {
            check(&mutate(&mut rng, line), &mut mutated);
        }
    }
    assert_eq!(exact.rejected, 0, "every labelled formula parses");
    println!(
        "labelled.tsv: {} exact lines parsed; mutations: {mutated:?}",
        exact.parsed
    );
    // Both outcomes are exercised, so both branches of `check` ran.
    assert!(
        mutated.parsed > 1000 && mutated.rejected > 1000,
        "{mutated:?}"
    );
}

#[test]
fn token_soups_and_random_strings() {
    let mut rng = Rng::new(22);
    let mut soups = Tally::default();
    let mut strings = Tally::default();
    for _ in 0..30_000 {
        check(&token_soup(&mut rng), &mut soups);
        check(&random_string(&mut rng), &mut strings);
    }
    // Random bytes, made valid UTF-8 the lossy way.
    let mut bytes = Tally::default();
    for _ in 0..10_000 {
        let raw: Vec<u8> = (0..rng.range(0, 40))
            .map(|_| rng.below(256) as u8)
            .collect();
        check(&String::from_utf8_lossy(&raw), &mut bytes);
    }
    println!("token soups: {soups:?}; random strings: {strings:?}; random bytes: {bytes:?}");
    assert!(soups.parsed > 100 && soups.rejected > 10_000, "{soups:?}");
    assert_eq!(strings.total() + bytes.total(), 40_000);
}

#[test]
fn pathological_nesting() {
    let mut tally = Tally::default();
    let n = 5 * MAX_DEPTH;
    let half = MAX_DEPTH / 2;
    for src in [
        "(".repeat(n),
        ")".repeat(n),
        "!".repeat(n),
        format!("{}a", "!".repeat(n)),
        format!("{}a", "FGX".repeat(n)),
        format!("{}a{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH)),
        format!("{}a{}", "(!".repeat(half), ")".repeat(half)),
        format!("{}a{}", "(b U ".repeat(n), ")".repeat(n)),
        format!("{}a{}", "(b & (c | ".repeat(half), "))".repeat(half)),
        vec!["a"; n].join(" -> "),
        vec!["a"; n].join(" xor "),
        vec!["a"; n].join(" <-> "),
        vec!["a"; n].join(" & "),
        format!("\"{}", "x".repeat(n)),
        "\n".repeat(n),
    ] {
        check(&src, &mut tally);
    }
    println!("pathological: {tally:?}");
    assert!(tally.parsed >= 2 && tally.rejected >= 8, "{tally:?}");
}

fn soup_strategy() -> impl Strategy<Value = String> {
    proptest::collection::vec(
        (
            proptest::sample::select(TOKENS),
            proptest::sample::select(SEPARATORS),
        ),
        0..30,
    )
    .prop_map(|parts| parts.into_iter().map(|(t, s)| format!("{t}{s}")).collect())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn any_string(src in any::<String>()) {
        check(&src, &mut Tally::default());
    }

    #[test]
    fn any_token_soup(src in soup_strategy()) {
        check(&src, &mut Tally::default());
    }

    #[test]
    fn any_mutation_of_a_labelled_line(index in any::<proptest::sample::Index>(), seed in any::<u64>()) {
        let lines = labelled_lines();
        let line = index.get(lines);
        check(&mutate(&mut Rng::new(seed), line), &mut Tally::default());
    }
}
