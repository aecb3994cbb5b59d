//! Scalable formula families used by benchmarks and tests, as Spot-syntax text.

/// `sticky(n)`: `n` flags that, once set, stay set; at every instant either all
/// are set or the first unset one is eventually set — yet never all set at once.
/// Unsatisfiable for every `n`.
pub fn sticky(n: usize) -> String {
    let d = |i: usize| format!("d{i}");
    let all: Vec<String> = (0..n).map(d).collect();
    let all = all.join(" & ");
    let mut cases = vec![format!("({all})")];
    for i in 0..n {
        let mut parts: Vec<String> = (0..i).map(d).collect();
        parts.push(format!("!{}", d(i)));
        parts.push(format!("F {}", d(i)));
        cases.push(format!("({})", parts.join(" & ")));
    }
    let keep: Vec<String> = (0..n)
        .map(|i| format!("({} -> X {})", d(i), d(i)))
        .collect();
    format!(
        "G({}) & G({}) & !F({all})",
        cases.join(" | "),
        keep.join(" & ")
    )
}

/// `patrol(n)`: at every instant the first raised alarm is eventually lowered,
/// or none is raised and the robot patrols; every alarm eventually stays raised or
/// stays lowered — yet the robot patrols only finitely often. Unsatisfiable for
/// every `n`.
pub fn patrol(n: usize) -> String {
    let a = |i: usize| format!("a{i}");
    let mut cases = Vec::new();
    for i in 0..n {
        let mut parts: Vec<String> = (0..i).map(|j| format!("!{}", a(j))).collect();
        parts.push(a(i));
        parts.push(format!("F !{}", a(i)));
        cases.push(format!("({})", parts.join(" & ")));
    }
    let none: Vec<String> = (0..n).map(|j| format!("!{}", a(j))).collect();
    cases.push(format!("({} & patrolling)", none.join(" & ")));
    let settle: Vec<String> = (0..n)
        .map(|i| format!("(FG {} | FG !{})", a(i), a(i)))
        .collect();
    format!(
        "G({}) & G({}) & !GF patrolling",
        cases.join(" | "),
        settle.join(" & ")
    )
}

/// The Rozier–Vardi binary counter of `n` bits (`m` marks the first bit of each
/// `n`-bit block, `b` is the bit): satisfiable, with models that count from 0
/// to `2^n - 1`, so the automaton must track `n` bits.
pub fn counter(n: usize) -> String {
    assert!(n >= 1);
    let x = |k: usize| "X".repeat(k);
    let mut block: Vec<String> = (1..n).map(|i| format!("{}!m", x(i))).collect();
    block.push(format!("{}m", x(n)));
    let zeros: Vec<String> = (1..n).map(|i| format!("{}!b", x(i))).collect();
    let xn = x(n);
    let copy = format!("X((!m & (b <-> {xn}b)) U m)");
    let mut parts = vec![
        "!b".to_string(),
        "m".to_string(),
        format!("G(m -> ({}))", block.join(" & ")),
    ];
    parts.extend(zeros);
    parts.push(format!("G((!b & m) -> ({xn}b & {copy}))"));
    parts.push(format!(
        "G((b & m) -> ({xn}!b & X((b & !m & {xn}!b) U (m | (!b & !m & {xn}b & {copy})))))"
    ));
    parts.join(" & ")
}
