use super::*;
use crate::behavior::{self, Behavior};
use crate::lower::{Options, lower};
use crate::ltl::parse;
use crate::read::manifest::Project;
use crate::source::SourcePos;
use crate::testing::{self, Rng};
use crate::tree::{Document, Forest, Kind, LeafRole, NodeId, TreeBuilder};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

fn word(s: &mut Store, prefix: &[&[&str]], cycle: &[&[&str]]) -> Lasso {
    let mut conv = |steps: &[&[&str]]| -> Vec<Vec<u32>> {
        steps
            .iter()
            .map(|step| {
                let mut v: Vec<u32> = step.iter().map(|n| testing::ap_index(s, n)).collect();
                v.sort_unstable();
                v
            })
            .collect()
    };
    Lasso {
        prefix: conv(prefix),
        cycle: conv(cycle),
    }
}

/// The Mars rover fixture: at `lowpower & storm` the failing tree runs
/// UnfoldPanels (and the storm can damage the rover), the fixed one Hibernate.
#[test]
fn mars_rover_ticks() {
    let mut s = Store::new();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mars_rover/btltl.toml");
    let project = Project::load(&path, &mut s).unwrap();
    let c = project.manifest.contracts.behaviors();
    let opts = Options {
        strict: true,
        ..Default::default()
    };
    let failing = lower(&mut s, &project.forest, &c, "MarsRover", &opts).unwrap();
    let fixed = lower(&mut s, &project.forest, &c, "MarsRoverFixed", &opts).unwrap();
    // lowpower & storm; then data without lowpower or storm; then sent.
    let w = word(
        &mut s,
        &[&["lowpower", "storm", "charging"], &["data"]],
        &[&["sent"]],
    );
    let t = simulate(&s, &failing.composition, &w);
    assert_eq!(
        running_paths(&failing, &t),
        [
            vec!["MarsRover/ReactiveFallback/ReactiveSequence[0]/UnfoldPanels"],
            vec!["MarsRover/ReactiveFallback/ReactiveSequence[2]/SendData"],
            vec!["MarsRover/ReactiveFallback/ReactiveSequence[2]/GetData"],
        ]
    );
    // Step 0: UnfoldPanels' guarantee needs charging and (day -> F !lowpower):
    // it holds. Step 1: SendData needs F(sent & !data): holds. Step 2 (the
    // cycle): GetData needs F data, which never comes again: not physical.
    assert_eq!(t.guarantees_hold, [true, true, false]);
    assert!(!t.is_physical());
    let storm_seq = failing
        .node("MarsRover/ReactiveFallback/ReactiveSequence[1]")
        .unwrap()
        .part;
    assert_eq!(
        t.statuses_of(storm_seq),
        [None, Some(Status::Failure), Some(Status::Failure)]
    );
    let t = simulate(&s, &fixed.composition, &w);
    assert_eq!(
        running_paths(&fixed, &t)[0],
        ["MarsRoverFixed/ReactiveFallback/ReactiveSequence[0]/Hibernate"]
    );
    let root = fixed.composition.root();
    assert_eq!(t.steps[0].status[root], Some(Status::Running));
}

#[test]
fn operators_tick_as_classical_nodes() {
    use crate::behavior::composition::Operator as Op;
    let mut s = Store::new();
    let mut c = Composition::new();
    let succ = c.leaf(behavior::always_success());
    let fail = c.leaf(behavior::always_failure());
    let run = c.leaf(Behavior::new(
        crate::ltl::FALSE,
        crate::ltl::FALSE,
        crate::ltl::TRUE,
    ));
    let run2 = c.leaf(Behavior::new(
        crate::ltl::FALSE,
        crate::ltl::FALSE,
        crate::ltl::TRUE,
    ));
    // Parallel 2-of-4 with one success, one failure, two running: RUNNING;
    // every child ticked.
    let par = c
        .apply(
            &mut s,
            Op::ParallelMOfN { m: 2 },
            vec![succ, fail, run, run2],
        )
        .unwrap();
    let inv = c.apply(&mut s, Op::Negation, vec![par]).unwrap();
    let krf = c
        .apply(&mut s, Op::KeepRunningUntilFailure, vec![inv])
        .unwrap();
    let fs = c.apply(&mut s, Op::ForceSuccess, vec![krf]).unwrap();
    let f2 = c.leaf(behavior::always_failure());
    let seq = c.apply(&mut s, Op::Sequence, vec![fs, f2]).unwrap();
    let w = Lasso {
        prefix: vec![],
        cycle: vec![vec![]],
    };
    let t = simulate(&s, &c, &w);
    let st = &t.steps[0].status;
    assert_eq!(st[par], Some(Status::Running));
    assert_eq!(st[run2], Some(Status::Running));
    assert_eq!(st[krf], Some(Status::Running));
    assert_eq!(st[fs], Some(Status::Running));
    assert_eq!(st[f2], None, "the sequence stops at a running child");
    assert_eq!(st[seq], Some(Status::Running));
    assert_eq!(t.steps[0].running, [run, run2]);

    let mut c = Composition::new();
    let a = c.leaf(behavior::always_success());
    let b = c.leaf(behavior::always_success());
    let d = c.leaf(behavior::always_failure());
    let par = c
        .apply(&mut s, Op::ParallelMOfN { m: 2 }, vec![a, b, d])
        .unwrap();
    let t = simulate(&s, &c, &w);
    assert_eq!(t.steps[0].status[par], Some(Status::Success));
    let mut c = Composition::new();
    let a = c.leaf(behavior::always_failure());
    let b = c.leaf(behavior::always_success());
    let d = c.leaf(behavior::always_failure());
    let par = c
        .apply(&mut s, Op::ParallelMOfN { m: 2 }, vec![a, b, d])
        .unwrap();
    let t = simulate(&s, &c, &w);
    assert_eq!(t.steps[0].status[par], Some(Status::Failure));
    // Choice on a proposition.
    let mut c = Composition::new();
    let a = c.leaf(behavior::always_failure());
    let b = c.leaf(behavior::always_success());
    let m = s.ap("m");
    let ch = c
        .apply(&mut s, Op::Choose { guard: m }, vec![a, b])
        .unwrap();
    let w = word(&mut s, &[&["m"]], &[&[]]);
    let t = simulate(&s, &c, &w);
    assert_eq!(
        t.statuses_of(ch),
        [Some(Status::Failure), Some(Status::Success)]
    );
    assert_eq!(t.statuses_of(a), [Some(Status::Failure), None]);
}

// ---- Theorem 5.1 on random trees ---------------------------------------------

/// Definition 4.7 at every ticked node of a physical run: SUCCESS iff `s`,
/// FAILURE iff `f`, and `g` holds where it returns RUNNING. `behaviors` gives
/// each part's behavior (the lowered ones, or a mutant algebra's).
fn models_everywhere(
    store: &Store,
    comp: &Composition,
    behaviors: &[Behavior],
    word: &Lasso,
    trace: &Trace,
) -> bool {
    (0..comp.len()).all(|p| {
        let b = behaviors[p];
        let sv = evaluate_all(store, b.success, word);
        let fv = evaluate_all(store, b.failure, word);
        let gv = evaluate_all(store, b.guarantee, word);
        trace
            .steps
            .iter()
            .enumerate()
            .all(|(i, step)| match step.status[p] {
                None => true,
                Some(Status::Success) => sv[i] && !fv[i],
                Some(Status::Failure) => fv[i] && !sv[i],
                Some(Status::Running) => !sv[i] && !fv[i] && gv[i],
            })
    })
}

/// Each part's behavior recomputed bottom-up with `negation` in place of the
/// algebra's (to show that the property test catches a wrong operator).
fn recompose(
    store: &mut Store,
    comp: &Composition,
    negation: fn(&mut Store, Behavior) -> Behavior,
) -> Vec<Behavior> {
    let mut out: Vec<Behavior> = Vec::with_capacity(comp.len());
    for part in comp.parts() {
        let kids: Vec<Behavior> = part.children.iter().map(|&c| out[c]).collect();
        let b = match part.kind {
            PartKind::Leaf => part.behavior,
            PartKind::Op(Operator::Negation) => negation(store, kids[0]),
            PartKind::Op(op) => op.apply(store, &kids).unwrap(),
        };
        out.push(b);
    }
    out
}

fn prototype_negation(store: &mut Store, b: Behavior) -> Behavior {
    let ns = store.not(b.success);
    let nf = store.not(b.failure);
    Behavior::new(ns, nf, b.guarantee)
}

fn correct_negation(_: &mut Store, b: Behavior) -> Behavior {
    behavior::negation(b)
}

const ACTIONS: usize = 5;

/// Random leaf contracts over `p0..p2`: actions with disjoint success and
/// failure and a random guarantee (`true` a quarter of the time), and two
/// conditions.
fn random_contracts(rng: &mut Rng, s: &mut Store) -> BTreeMap<String, Behavior> {
    let aps: Vec<F> = (0..3).map(|i| s.ap(&format!("p{i}"))).collect();
    let mut c = BTreeMap::new();
    for i in 0..ACTIONS {
        let mut b = testing::behavior(rng, s, &aps, 4);
        if rng.chance(1, 4) {
            b.guarantee = crate::ltl::TRUE;
        }
        c.insert(format!("Act{i}"), b);
    }
    for (i, &p) in aps.iter().take(2).enumerate() {
        c.insert(format!("Is{i}"), behavior::condition(s, p));
    }
    c
}

/// A random reactive tree (ReactiveSequence, ReactiveFallback, Inverter and
/// the exact decorators over contract, condition, built-in and contract-less
/// leaves), as a one-tree forest.
fn random_forest(rng: &mut Rng) -> Forest {
    fn grow(
        rng: &mut Rng,
        b: &mut TreeBuilder,
        parent: Option<NodeId>,
        depth: usize,
        pos: &SourcePos,
    ) {
        let leaf = depth >= 4 || (depth > 0 && rng.chance(2, 5));
        let (kind, arity) = if leaf {
            let id = match rng.below(14) {
                0..=7 => format!("Act{}", rng.below(ACTIONS)),
                8..=10 => format!("Is{}", rng.below(2)),
                11 => "AlwaysSuccess".to_string(),
                12 => "AlwaysFailure".to_string(),
                _ => "Free".to_string(),
            };
            let kind = Kind::Leaf {
                id,
                role: LeafRole::Unknown,
            };
            (kind, 0)
        } else {
            match rng.below(9) {
                0..=2 => (Kind::ReactiveSequence, 2 + rng.below(2)),
                3..=5 => (Kind::ReactiveFallback, 2 + rng.below(2)),
                6 => (Kind::Inverter, 1),
                7 => (
                    [Kind::ForceSuccess, Kind::ForceFailure][rng.below(2)].clone(),
                    1,
                ),
                _ => (Kind::KeepRunningUntilFailure, 1),
            }
        };
        let tag = kind.id().to_string();
        let id = b.add(parent, kind, &tag, vec![], pos.clone());
        for _ in 0..arity {
            grow(rng, b, Some(id), depth + 1, pos);
        }
    }
    let file: Arc<str> = Arc::from("random.xml");
    let pos = SourcePos::new(&file, 1, 1);
    let mut b = TreeBuilder::new("T", pos.clone());
    grow(rng, &mut b, None, 0, &pos);
    let doc = Document {
        file,
        format: Some("4".into()),
        main_tree: None,
        trees: vec![b.finish()],
        models: BTreeMap::new(),
        includes: vec![],
        content: [0; 32],
        notes: vec![],
    };
    Forest::new(vec![doc]).unwrap()
}

#[derive(Default, Debug)]
struct Tally {
    words: usize,
    physical: usize,
    /// Physical runs in which some leaf returns RUNNING at some step.
    physical_running: usize,
    /// Physical runs outside `G(s | f | g)` of the root.
    not_logical: usize,
    /// Physical runs where some ticked node violates Definition 4.7.
    not_modelled: usize,
}

/// Sample random trees and lassos; on every physical run check the root's
/// logical runs and Definition 4.7 at every node, with the algebra's
/// behaviors recomputed using `negation`.
fn theorem_5_1(
    seed: u64,
    trees: usize,
    words: usize,
    negation: fn(&mut Store, Behavior) -> Behavior,
) -> Tally {
    let mut rng = Rng::new(seed);
    let mut tally = Tally::default();
    for _ in 0..trees {
        let mut s = Store::new();
        let contracts = random_contracts(&mut rng, &mut s);
        let forest = random_forest(&mut rng);
        let l = lower(&mut s, &forest, &contracts, "T", &Options::default()).unwrap();
        let behaviors = recompose(&mut s, &l.composition, negation);
        let root = behaviors[l.composition.root()];
        let runs = root.logical_runs(&mut s);
        let aps = alphabet(&s, &l.composition);
        for _ in 0..words {
            let w = testing::lasso(&mut rng, &aps, 3, 3);
            let t = simulate(&s, &l.composition, &w);
            tally.words += 1;
            if !t.is_physical() {
                continue;
            }
            tally.physical += 1;
            if t.steps.iter().any(|st| !st.running.is_empty()) {
                tally.physical_running += 1;
            }
            if !evaluate_all(&s, runs, &w)[0] {
                tally.not_logical += 1;
            }
            if !models_everywhere(&s, &l.composition, &behaviors, &w, &t) {
                tally.not_modelled += 1;
            }
        }
    }
    tally
}

/// Theorem 5.1: every physical run of a reactive tree is a logical run of its
/// lowered behavior, and (Theorem 4.19) the behavior of every node models the
/// node along the run.
#[test]
fn physical_runs_are_logical_runs() {
    let tally = theorem_5_1(5_1, 400, 40, correct_negation);
    eprintln!("Theorem 5.1, correct algebra: {tally:?}");
    assert_eq!(tally.not_logical, 0, "{tally:?}");
    assert_eq!(tally.not_modelled, 0, "{tally:?}");
    // Rejection sampling keeps enough physical runs, most of them with a
    // running leaf somewhere.
    assert!(tally.physical * 4 >= tally.words, "{tally:?}");
    assert!(tally.physical_running >= 2000, "{tally:?}");
}

/// The same test catches the authors' prototype negation `(!s, !f, g)`.
#[test]
fn physical_run_test_catches_the_prototype_negation() {
    let tally = theorem_5_1(5_1, 400, 40, prototype_negation);
    eprintln!("Theorem 5.1, prototype negation: {tally:?}");
    assert!(tally.not_modelled > 0, "{tally:?}");
    assert!(tally.not_logical > 0, "{tally:?}");
}

/// Theorem 5.1 for compositions with the parallel operators (Lemma 4.17's
/// M-of-N included) and guarded choice, which the lowering does not produce
/// (BehaviorTree.CPP's Parallel is stateful) but the algebra defines.
#[test]
fn physical_runs_are_logical_runs_with_parallel_operators() {
    let mut rng = Rng::new(417);
    let mut tally = Tally::default();
    for _ in 0..300 {
        let mut s = Store::new();
        let aps: Vec<F> = (0..3).map(|i| s.ap(&format!("p{i}"))).collect();
        let guard = s.ap("m");
        let mut c = Composition::new();
        let root = random_composition(&mut rng, &mut s, &mut c, &aps, guard, 0);
        assert_eq!(root, c.root());
        let runs = c.behavior().logical_runs(&mut s);
        let alpha = alphabet(&s, &c);
        let behaviors: Vec<Behavior> = c.parts().iter().map(|p| p.behavior).collect();
        for _ in 0..30 {
            let w = testing::lasso(&mut rng, &alpha, 3, 3);
            let t = simulate(&s, &c, &w);
            tally.words += 1;
            if !t.is_physical() {
                continue;
            }
            tally.physical += 1;
            if t.steps.iter().any(|st| !st.running.is_empty()) {
                tally.physical_running += 1;
            }
            if !evaluate_all(&s, runs, &w)[0] {
                tally.not_logical += 1;
            }
            if !models_everywhere(&s, &c, &behaviors, &w, &t) {
                tally.not_modelled += 1;
            }
        }
    }
    eprintln!("Theorem 5.1, parallel operators: {tally:?}");
    assert_eq!(tally.not_logical, 0, "{tally:?}");
    assert_eq!(tally.not_modelled, 0, "{tally:?}");
    assert!(tally.physical * 4 >= tally.words, "{tally:?}");
    assert!(tally.physical_running >= 1000, "{tally:?}");
}

fn random_composition(
    rng: &mut Rng,
    s: &mut Store,
    c: &mut Composition,
    aps: &[F],
    guard: F,
    depth: usize,
) -> PartId {
    use crate::behavior::composition::Operator as Op;
    if depth >= 3 || (depth > 0 && rng.chance(1, 3)) {
        let mut b = testing::behavior(rng, s, aps, 3);
        if rng.chance(1, 3) {
            b.guarantee = crate::ltl::TRUE;
        }
        return c.leaf(b);
    }
    let (op, n) = match rng.below(8) {
        0 => (Op::ParallelSequence, 2 + rng.below(2)),
        1 => (Op::ParallelFallback, 2 + rng.below(2)),
        2 | 3 => {
            let n = 2 + rng.below(3);
            (
                Op::ParallelMOfN {
                    m: 1 + rng.below(n),
                },
                n,
            )
        }
        4 => (Op::Sequence, 2),
        5 => (Op::Fallback, 2),
        6 => (Op::Choose { guard }, 2),
        _ => (Op::Negation, 1),
    };
    let kids = (0..n)
        .map(|_| random_composition(rng, s, c, aps, guard, depth + 1))
        .collect();
    c.apply(s, op, kids).unwrap()
}

/// The fixture's words: a hand-made physical run of the fixed rover is a
/// logical run of its behavior.
#[test]
fn a_physical_run_of_the_fixed_rover() {
    let mut s = Store::new();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mars_rover/btltl.toml");
    let project = Project::load(&path, &mut s).unwrap();
    let c = project.manifest.contracts.behaviors();
    let fixed = lower(
        &mut s,
        &project.forest,
        &c,
        "MarsRoverFixed",
        &Options {
            strict: true,
            ..Default::default()
        },
    )
    .unwrap();
    // Storm: hibernate; then lowpower by day: charge until power is back; then
    // fetch data, then send it, and stay with data sent.
    let w = word(
        &mut s,
        &[
            &["storm", "lowpower", "hibernating"],
            &["lowpower", "charging", "day"],
            &["day"],
            &["data"],
        ],
        &[&["sent"], &["data", "sent"]],
    );
    let t = simulate(&s, &fixed.composition, &w);
    let runs = running_paths(&fixed, &t);
    assert_eq!(
        runs[1],
        ["MarsRoverFixed/ReactiveFallback/ReactiveSequence[1]/UnfoldPanels"]
    );
    assert!(t.is_physical(), "{runs:?} {:?}", t.guarantees_hold);
    let lg = fixed.behavior().logical_runs(&mut s);
    assert!(crate::ltl::evaluate(&s, lg, &w));
    let spec = parse(&mut s, "F sent").unwrap();
    assert!(crate::ltl::evaluate(&s, spec, &w));
}
