//! Differential tests of the LTL engine against independent checkers: SPIN (an
//! explicit-state model checker; X-free formulas only, as Debian builds it) and
//! lbt (a GPVW translator, with our own emptiness check in the oracle). Random
//! formulas; every answered formula must agree; unanswered ones are counted.
//!
//! Without the tools: in CI (`CI` set) the tests fail, since `.ci/run` installs
//! them; elsewhere they print a loud SKIPPED line.

mod common;

use btltl::decide::{Limits, satisfiable};
use btltl::ltl::Store;
use btltl::ltl::random::{FormulaGen, OpSet, Rng};
use common::oracle;
use std::sync::Mutex;
use std::time::Duration;

fn tool_present(name: &str, available: bool) -> bool {
    if available {
        return true;
    }
    if std::env::var_os("CI").is_some() {
        panic!("{name} is not installed, but CI must run the differential tests");
    }
    eprintln!(
        "SKIPPED: {name} not installed (apt-get install -y {name}); differential test not run"
    );
    false
}

/// Random formulas as text, with our verdicts. Every other one is a
/// conjunction of three smaller random formulas, so that unsatisfiable
/// formulas are well represented.
fn sample(seed: u64, count: usize, ops: OpSet, sizes: (usize, usize)) -> Vec<(String, bool)> {
    let mut rng = Rng::new(seed);
    (0..count)
        .map(|i| {
            let mut s = Store::new();
            let size = sizes.0 + i % (sizes.1 - sizes.0 + 1);
            let f = if i % 2 == 0 {
                FormulaGen::new(3, size, ops).generate(&mut s, &mut rng)
            } else {
                let part = FormulaGen::new(2, (size / 3).max(2), ops);
                let parts: Vec<_> = (0..3).map(|_| part.generate(&mut s, &mut rng)).collect();
                s.and(parts)
            };
            let ours = satisfiable(&mut s, f, &Limits::default())
                .expect("our engine decides small formulas")
                .verdict
                .is_sat();
            (s.to_text(f), ours)
        })
        .collect()
}

/// Ask `oracle` about every formula on two threads; return (answered, disagreements).
fn compare(
    formulas: &[(String, bool)],
    oracle: &(dyn Fn(&str) -> Option<bool> + Sync),
) -> (usize, Vec<String>) {
    let answered = Mutex::new(0usize);
    let wrong = Mutex::new(Vec::new());
    let next = Mutex::new(0usize);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        let i = *n;
                        *n += 1;
                        i
                    };
                    let Some((text, ours)) = formulas.get(i) else {
                        break;
                    };
                    if let Some(theirs) = oracle(text) {
                        *answered.lock().unwrap() += 1;
                        if theirs != *ours {
                            wrong.lock().unwrap().push(format!(
                                "{text}: btltl says {}, the oracle {}",
                                if *ours { "sat" } else { "unsat" },
                                if theirs { "sat" } else { "unsat" }
                            ));
                        }
                    }
                }
            });
        }
    });
    (answered.into_inner().unwrap(), wrong.into_inner().unwrap())
}

fn run(name: &str, formulas: &[(String, bool)], oracle: &(dyn Fn(&str) -> Option<bool> + Sync)) {
    let (answered, wrong) = compare(formulas, oracle);
    let sats = formulas.iter().filter(|(_, s)| *s).count();
    eprintln!(
        "{name}: {} formulas ({sats} sat), {answered} answered, {} unanswered, {} disagreements",
        formulas.len(),
        formulas.len() - answered,
        wrong.len()
    );
    assert!(wrong.is_empty(), "{name} disagrees:\n{}", wrong.join("\n"));
    assert!(
        answered * 10 >= formulas.len() * 8,
        "{name} answered only {answered} of {}",
        formulas.len()
    );
    assert!(
        sats > 0 && sats < formulas.len(),
        "the sample must mix sat and unsat"
    );
}

#[test]
fn spin_agrees_on_random_x_free_formulas() {
    if !tool_present("spin", oracle::spin_available()) {
        return;
    }
    let formulas = sample(0x5714, 240, OpSet::NextFree, (3, 15));
    run("spin", &formulas, &|t| {
        oracle::spin_sat(t, Duration::from_secs(20))
    });
}

#[test]
fn lbt_agrees_on_random_formulas() {
    if !tool_present("lbt", oracle::lbt_available()) {
        return;
    }
    let formulas = sample(0x1B7, 1500, OpSet::Full, (3, 20));
    run("lbt", &formulas, &|t| {
        oracle::lbt_sat(t, Duration::from_secs(10))
    });
}

#[test]
#[ignore = "thousands of SPIN runs, about an hour on 2 cores"]
fn spin_agrees_on_thousands_of_formulas() {
    if !tool_present("spin", oracle::spin_available()) {
        return;
    }
    let formulas = sample(0xB16, 4000, OpSet::NextFree, (3, 15));
    run("spin", &formulas, &|t| {
        oracle::spin_sat(t, Duration::from_secs(30))
    });
}

#[test]
#[ignore = "tens of thousands of lbt runs"]
fn lbt_agrees_on_many_formulas() {
    if !tool_present("lbt", oracle::lbt_available()) {
        return;
    }
    let formulas = sample(0xB17, 30_000, OpSet::Full, (3, 30));
    run("lbt", &formulas, &|t| {
        oracle::lbt_sat(t, Duration::from_secs(10))
    });
}
