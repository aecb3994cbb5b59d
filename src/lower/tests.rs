use super::*;
use crate::behavior::{fallback_all, negation, sequence, sequence_all};
use crate::ltl::{TRUE, parse};
use crate::read::manifest::Project;
use crate::read::xml::parse_document;
use crate::testing::propositionally_equivalent;
use std::path::Path;
use std::sync::Arc;

/// The options of `--strict`.
fn strict() -> Options {
    Options {
        strict: true,
        ..Default::default()
    }
}

fn p(s: &mut Store, src: &str) -> F {
    parse(s, src).unwrap_or_else(|e| panic!("{src}: {e}"))
}

fn forest(files: &[(&str, &str)]) -> Forest {
    let docs = files
        .iter()
        .map(|(name, text)| parse_document(text, &Arc::from(*name)).unwrap())
        .collect();
    Forest::new(docs).unwrap()
}

fn contracts(s: &mut Store, list: &[(&str, &str, &str, &str)]) -> BTreeMap<String, Behavior> {
    list.iter()
        .map(|&(k, succ, fail, g)| {
            let b = Behavior::new(p(s, succ), p(s, fail), p(s, g));
            (k.to_string(), b)
        })
        .collect()
}

fn lower_err(forest: &Forest, contracts: &BTreeMap<String, Behavior>, tree: &str) -> String {
    let mut s = Store::new();
    lower(&mut s, forest, contracts, tree, &Options::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn reactive_nodes_compose_exactly() {
    let f = forest(&[(
        "a.xml",
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveFallback>
    <ReactiveSequence><A/><Inverter><B/></Inverter><C/></ReactiveSequence>
    <ForceFailure><A/></ForceFailure>
    <KeepRunningUntilFailure><B/></KeepRunningUntilFailure>
    <ForceSuccess><AlwaysFailure/></ForceSuccess>
    <AlwaysSuccess/>
  </ReactiveFallback>
</BehaviorTree></root>"#,
    )]);
    let mut s = Store::new();
    let c = contracts(
        &mut s,
        &[
            ("A", "a", "!a & x", "F a"),
            ("B", "b", "false", "G b"),
            ("C", "c", "!c", "X c"),
            ("AlwaysSuccess", "false", "false", "false"),
        ],
    );
    let l = lower(&mut s, &f, &c, "Main", &strict()).unwrap();
    let (a, b, cc) = (c["A"], c["B"], c["C"]);
    let seq = sequence_all(&mut s, &[a, negation(b), cc]).unwrap();
    let ff = behavior::force_failure(&mut s, a);
    let kr = behavior::keep_running_until_failure(&mut s, b);
    let fs = behavior::force_success(&mut s, behavior::always_failure());
    let want = fallback_all(&mut s, &[seq, ff, kr, fs, behavior::always_success()]).unwrap();
    assert_eq!(l.behavior(), want);
    assert!(l.defaulted.is_empty());
    // Provenance: every node's own behavior, by path.
    assert_eq!(
        l.behavior_of("Main/ReactiveFallback/ReactiveSequence"),
        Some(seq)
    );
    assert_eq!(
        l.behavior_of("Main/ReactiveFallback/ReactiveSequence/Inverter/B"),
        Some(b)
    );
    assert_eq!(
        l.behavior_of("Main/ReactiveFallback/ReactiveSequence/Inverter"),
        Some(negation(b))
    );
    assert_eq!(
        l.behavior_of("Main/ReactiveFallback/ForceSuccess/AlwaysFailure"),
        Some(behavior::always_failure())
    );
    let n = l.node("Main/ReactiveFallback/AlwaysSuccess").unwrap();
    assert_eq!(n.origin, Origin::Builtin);
    assert_eq!((n.pos.line, n.pos.column), (7, 5));
    let n = l.node("Main/ReactiveFallback/ReactiveSequence/C").unwrap();
    assert_eq!(n.origin, Origin::Contract { key: "C".into() });
    assert_eq!(l.nodes.len(), l.composition.len());
    let leaves: Vec<&str> = l.leaves().map(|n| n.label.as_str()).collect();
    assert_eq!(
        leaves,
        ["A", "B", "C", "A", "B", "AlwaysFailure", "AlwaysSuccess"]
    );
    // Preconditions through the provenance.
    let pre_c = l
        .pre(&mut s, "Main/ReactiveFallback/ReactiveSequence/C")
        .unwrap();
    let want = p(&mut s, "a & !b & false");
    assert!(propositionally_equivalent(&s, pre_c, want));
    let pre_kr = l
        .pre(&mut s, "Main/ReactiveFallback/KeepRunningUntilFailure/B")
        .unwrap();
    let seq_f = seq.failure;
    let ff_f = ff.failure;
    assert_eq!(pre_kr, s.and([seq_f, ff_f]));
}

#[test]
fn leaves_without_contracts_get_fresh_propositions() {
    let f = forest(&[(
        "a.xml",
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveSequence><Move goal="a"/><Move goal="b"/><Condition ID="Ok"/><Seen/></ReactiveSequence>
</BehaviorTree>
<TreeNodesModel><Condition ID="Seen"/></TreeNodesModel></root>"#,
    )]);
    let mut s = Store::new();
    let l = lower(&mut s, &f, &BTreeMap::new(), "Main", &Options::default()).unwrap();
    let names: Vec<(&str, bool, Vec<&str>)> = l
        .defaulted
        .iter()
        .map(|d| {
            (
                d.path.as_str(),
                d.condition,
                d.propositions.iter().map(String::as_str).collect(),
            )
        })
        .collect();
    assert_eq!(
        names,
        [
            (
                "Main/ReactiveSequence/Move[0]",
                false,
                vec![
                    "Main/ReactiveSequence/Move[0]@s",
                    "Main/ReactiveSequence/Move[0]@f"
                ]
            ),
            (
                "Main/ReactiveSequence/Move[1]",
                false,
                vec![
                    "Main/ReactiveSequence/Move[1]@s",
                    "Main/ReactiveSequence/Move[1]@f"
                ]
            ),
            (
                "Main/ReactiveSequence/Ok",
                true,
                vec!["Main/ReactiveSequence/Ok@s"]
            ),
            (
                "Main/ReactiveSequence/Seen",
                true,
                vec!["Main/ReactiveSequence/Seen@s"]
            ),
        ]
    );
    let b = l.behavior_of("Main/ReactiveSequence/Move[1]").unwrap();
    let want_s = p(&mut s, "\"Main/ReactiveSequence/Move[1]@s\"");
    let want_f = p(
        &mut s,
        "\"Main/ReactiveSequence/Move[1]@f\" & !\"Main/ReactiveSequence/Move[1]@s\"",
    );
    assert_eq!(b, Behavior::new(want_s, want_f, TRUE));
    assert_eq!(s.to_text(b.success), "\"Main/ReactiveSequence/Move[1]@s\"");
    let ok = l.behavior_of("Main/ReactiveSequence/Ok").unwrap();
    let ok_s = p(&mut s, "\"Main/ReactiveSequence/Ok@s\"");
    assert_eq!(ok, behavior::condition(&mut s, ok_s));
    assert!(
        l.defaulted
            .iter()
            .all(|d| l.node(&d.path).unwrap().origin == Origin::Default)
    );
    // Strict: every such leaf is an error.
    let e = match lower(&mut s, &f, &BTreeMap::new(), "Main", &strict()) {
        Err(crate::lower::LowerError::Input(e)) => e,
        other => panic!("bad input expected: {other:?}"),
    };
    assert_eq!(e.0.len(), 4);
    assert_eq!(
        e.0[0].to_string(),
        "a.xml:2:21: leaf \"Move\" at Main/ReactiveSequence/Move[0] has no contract (strict mode)"
    );
}

const MAIN: &str = r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveFallback>
    <SubTree ID="Lib"/>
    <SubTree ID="Lib"/>
    <SubTree ID="Abstract"/>
    <Lib/>
  </ReactiveFallback>
</BehaviorTree></root>"#;

const LIB: &str = r#"<root BTCPP_format="4">
<BehaviorTree ID="Lib"><ReactiveSequence><A/><SubTree ID="Leaf"/></ReactiveSequence></BehaviorTree>
<BehaviorTree ID="Leaf"><Inverter><B/></Inverter></BehaviorTree>
<BehaviorTree ID="Abstract"><Sequence><A/><B/></Sequence></BehaviorTree>
</root>"#;

#[test]
fn subtrees_inline_across_files_or_use_their_interface() {
    let f = forest(&[("main.xml", MAIN), ("lib.xml", LIB)]);
    let mut s = Store::new();
    let c = contracts(
        &mut s,
        &[
            ("A", "a", "!a", "true"),
            ("B", "b", "!b", "F b"),
            ("Abstract", "a & b", "!a | !b", "F(a & b)"),
        ],
    );
    let l = lower(&mut s, &f, &c, "Main", &strict()).unwrap();
    let lib = {
        let nb = negation(c["B"]);
        sequence(&mut s, c["A"], nb)
    };
    let want = fallback_all(&mut s, &[lib, lib, c["Abstract"], lib]).unwrap();
    assert_eq!(l.behavior(), want);
    let paths: Vec<(&str, &Origin)> = l
        .nodes
        .iter()
        .map(|n| (n.path.as_str(), &n.origin))
        .collect();
    let inlined = |t: &str| Origin::Inlined { tree: t.into() };
    let contract = |k: &str| Origin::Contract { key: k.into() };
    assert_eq!(
        paths[..6],
        [
            (
                "Main/ReactiveFallback/Lib[0]/ReactiveSequence/A",
                &contract("A")
            ),
            (
                "Main/ReactiveFallback/Lib[0]/ReactiveSequence/Leaf/Inverter/B",
                &contract("B")
            ),
            (
                "Main/ReactiveFallback/Lib[0]/ReactiveSequence/Leaf/Inverter",
                &Origin::Composed
            ),
            (
                "Main/ReactiveFallback/Lib[0]/ReactiveSequence/Leaf",
                &inlined("Leaf")
            ),
            (
                "Main/ReactiveFallback/Lib[0]/ReactiveSequence",
                &Origin::Composed
            ),
            ("Main/ReactiveFallback/Lib[0]", &inlined("Lib")),
        ]
    );
    let n = l.node("Main/ReactiveFallback/Abstract").unwrap();
    assert_eq!(
        n.origin,
        Origin::Interface {
            tree: "Abstract".into()
        }
    );
    // A leaf whose tag names a tree is that tree.
    let n = l.node("Main/ReactiveFallback/Lib[2]").unwrap();
    assert_eq!(n.origin, inlined("Lib"));
    let n = l
        .node("Main/ReactiveFallback/Lib[1]/ReactiveSequence/Leaf/Inverter/B")
        .unwrap();
    assert_eq!(n.tree, "Leaf");
    assert_eq!(&*n.pos.file, "lib.xml");
    assert_eq!(n.pos.line, 3);
    // Lowering the implementation itself inlines it (its interface is for
    // references), and lowers the stateful Sequence exactly, saying so.
    let mut s2 = Store::new();
    let c2 = contracts(
        &mut s2,
        &[("A", "a", "!a", "true"), ("B", "b", "!b", "true")],
    );
    let l = lower(&mut s2, &f, &c2, "Abstract", &Options::default()).unwrap();
    assert!(l.abstractions.is_empty());
    assert_eq!(l.exact.len(), 1);
    assert_eq!(l.exact[0].path, "Abstract/Sequence");
    assert_eq!(l.exact[0].propositions, ["Abstract/Sequence/A@done"]);
}

#[test]
fn recursion_and_missing_trees_are_errors() {
    let f = forest(&[(
        "r.xml",
        r#"<root><BehaviorTree ID="A"><ReactiveSequence><X/><SubTree ID="B"/></ReactiveSequence></BehaviorTree>
<BehaviorTree ID="B"><Inverter><SubTree ID="A"/></Inverter></BehaviorTree>
<BehaviorTree ID="C"><SubTree ID="Nowhere"/></BehaviorTree>
<BehaviorTree ID="D"><SubTree ID="D"/></BehaviorTree></root>"#,
    )]);
    let none = BTreeMap::new();
    assert_eq!(
        lower_err(&f, &none, "A"),
        "r.xml:2:32: recursive SubTree: A -> B -> A (give one of these trees an interface \
         contract to break the cycle)"
    );
    assert_eq!(
        lower_err(&f, &none, "D"),
        "r.xml:4:22: recursive SubTree: D -> D (give one of these trees an interface contract \
         to break the cycle)"
    );
    assert_eq!(
        lower_err(&f, &none, "C"),
        "r.xml:3:22: SubTree \"Nowhere\" at C/Nowhere: no BehaviorTree with that ID and no \
         contract for it (known trees: A, B, C, D)"
    );
    assert_eq!(
        lower_err(&f, &none, "E"),
        "no BehaviorTree with ID \"E\" (known trees: A, B, C, D)"
    );
    // An interface contract breaks the cycle.
    let mut s = Store::new();
    let c = contracts(&mut s, &[("B", "b", "!b", "true")]);
    let l = lower(&mut s, &f, &c, "A", &Options::default()).unwrap();
    assert_eq!(
        l.node("A/ReactiveSequence/B").unwrap().origin,
        Origin::Interface { tree: "B".into() }
    );
}

#[test]
fn stateful_nodes_are_abstracted_never_reactive() {
    // (xml, the abstraction's fresh propositions)
    let cases: &[(&str, &[&str])] = &[
        (
            "<RetryUntilSuccessful num_attempts=\"2\"><A/></RetryUntilSuccessful>",
            &["M/ReactiveSequence/RetryUntilSuccessful@wait"],
        ),
        (
            "<Repeat num_cycles=\"2\"><A/></Repeat>",
            &["M/ReactiveSequence/Repeat@wait"],
        ),
        (
            "<SequenceWithMemory><A/><B/></SequenceWithMemory>",
            &[
                "M/ReactiveSequence/SequenceWithMemory/A@done",
                "M/ReactiveSequence/SequenceWithMemory@wait",
            ],
        ),
        (
            // (Exact up to 32 retries.)
            "<RecoveryNode number_of_retries=\"1000\"><A/><B/></RecoveryNode>",
            &["M/ReactiveSequence/RecoveryNode@last"],
        ),
        (
            "<RateController hz=\"1\"><A/></RateController>",
            &["M/ReactiveSequence/RateController@hold"],
        ),
        (
            "<Custom><A/><A/></Custom>",
            &["M/ReactiveSequence/Custom@s", "M/ReactiveSequence/Custom@f"],
        ),
        (
            "<Control ID=\"Mine\"><A/></Control>",
            &["M/ReactiveSequence/Mine@s", "M/ReactiveSequence/Mine@f"],
        ),
        (
            "<B _skipIf=\"x &gt; 1\"/>",
            &["M/ReactiveSequence/B@skip", "M/ReactiveSequence/B@skip.s"],
        ),
    ];
    for (xml, fresh) in cases {
        let text = format!(
            "<root><BehaviorTree ID=\"M\">\n<ReactiveSequence>\n  <A/>\n  {xml}\n</ReactiveSequence></BehaviorTree></root>"
        );
        let f = forest(&[("s.xml", &text)]);
        let mut s = Store::new();
        let c = contracts(&mut s, &[("A", "a", "!a", "F a"), ("B", "b", "!b", "G b")]);
        let l = lower(&mut s, &f, &c, "M", &Options::default()).unwrap();
        assert_eq!(l.abstractions.len(), 1, "{xml}: {:?}", l.abstractions);
        let a = &l.abstractions[0];
        assert_eq!(a.pos.line, 4, "{xml}");
        assert_eq!(a.propositions, *fresh, "{xml}");
        // The reactive reading of the node would be a different behavior.
        let node = if xml.contains("_skipIf") {
            l.node(&format!("{}@skip", a.path)).unwrap()
        } else {
            l.node(&a.path).unwrap()
        };
        assert!(
            matches!(
                node.origin,
                Origin::Abstracted { .. } | Origin::Unconstrained | Origin::Synthetic
            ),
            "{xml}: {:?}",
            node.origin
        );
    }
    // The memory Sequence is exactly `(d ? AlwaysSuccess : A) -> B`.
    let f = forest(&[(
        "m.xml",
        "<root><BehaviorTree ID=\"M\"><Sequence><A/><B/></Sequence></BehaviorTree></root>",
    )]);
    let mut s = Store::new();
    let c = contracts(&mut s, &[("A", "a", "!a", "F a"), ("B", "b", "!b", "G b")]);
    let l = lower(&mut s, &f, &c, "M", &Options::default()).unwrap();
    let d = s.ap("M/Sequence/A@done");
    let want = {
        let a = c["A"];
        let chosen = behavior::choose(&mut s, d, behavior::always_success(), a);
        sequence(&mut s, chosen, c["B"])
    };
    let got = l.behavior();
    assert_eq!(
        (got.success, got.failure, got.guarantee),
        (want.success, want.failure, want.guarantee)
    );
    // ... and `A@done` is state: false initially, then true exactly after an
    // instant at which the Sequence was ticked, A succeeded and B ran.
    let tick = s.ap("M/Sequence@tick");
    let passed = behavior::choose(&mut s, d, behavior::always_success(), c["A"]).success;
    let running = got.running(&mut s);
    let kept = s.ap("M/Sequence@kept");
    let next = s.and([tick, running, kept, passed]);
    let xd = s.next(d);
    let step = s.equiv(xd, next);
    let always = s.globally(step);
    let nd = s.not(d);
    let root_tick = s.globally(tick);
    let root_kept = s.globally(kept);
    let want_state = s.and([nd, always, root_tick, root_kept]);
    assert_eq!(got.state, want_state);
    assert!(l.abstractions.is_empty(), "{:?}", l.abstractions);
    assert_eq!(l.exact.len(), 1);
    assert_eq!(l.exact[0].propositions, ["M/Sequence/A@done"]);
    // Nav2's PipelineSequence too: its last child ticked is state.
    let f = forest(&[(
        "p.xml",
        "<root><BehaviorTree ID=\"M\"><PipelineSequence><A/><B/></PipelineSequence></BehaviorTree></root>",
    )]);
    let l = lower(&mut s, &f, &c, "M", &Options::default()).unwrap();
    assert!(l.abstractions.is_empty(), "{:?}", l.abstractions);
    assert_eq!(l.exact.len(), 1);
    assert_eq!(l.exact[0].id, "PipelineSequence");
    assert_eq!(l.exact[0].propositions, ["M/PipelineSequence/A@pipe"]);
    // Unknown controls: a contract keyed by their ID, or an error under --strict.
    let f = forest(&[(
        "u.xml",
        "<root><BehaviorTree ID=\"M\"><Custom><A/><B/></Custom></BehaviorTree></root>",
    )]);
    let mut s = Store::new();
    let c = contracts(&mut s, &[("Custom", "k", "!k", "F k")]);
    let l = lower(&mut s, &f, &c, "M", &Options::default()).unwrap();
    assert_eq!(l.behavior(), c["Custom"]);
    assert!(l.abstractions.is_empty());
    let err = lower(&mut s, &f, &BTreeMap::new(), "M", &strict())
        .unwrap_err()
        .to_string();
    assert!(err.contains("node \"Custom\" at M/Custom has children, unknown semantics and no contract (strict mode)"), "{err}");
    let f = forest(&[(
        "s.xml",
        "<root><BehaviorTree ID=\"M\"><Inverter><A/><B/></Inverter></BehaviorTree></root>",
    )]);
    assert_eq!(
        lower_err(&f, &BTreeMap::new(), "M"),
        "s.xml:1:28: Inverter needs exactly one child, and M/Inverter has 2"
    );
}

fn fixture() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/mars_rover/btltl.toml")
}

/// The Mars rover fixture: every tree lowers with contracts for every leaf,
/// pre(GetData) in the fixed tree is `!storm & !lowpower`, G has GetData's
/// success and failure, and the tree refined with G has the fixed tree's.
#[test]
fn mars_rover_fixture() {
    let mut s = Store::new();
    let project = Project::load(&fixture(), &mut s).unwrap_or_else(|e| panic!("{e}"));
    let c = project.manifest.contracts.behaviors();
    let strict = strict();
    let mut lowered = BTreeMap::new();
    for id in [
        "MarsRover",
        "MarsRoverFixed",
        "MarsRoverIdle",
        "MarsRoverRefined",
        "G",
    ] {
        let l = lower(&mut s, &project.forest, &c, id, &strict).unwrap_or_else(|e| panic!("{e}"));
        lowered.insert(id, l);
    }
    let fixed = &lowered["MarsRoverFixed"];
    let get = "MarsRoverFixed/ReactiveFallback/ReactiveSequence[2]/GetData";
    let pre = fixed.pre(&mut s, get).unwrap();
    let want = p(&mut s, "!storm & !lowpower");
    assert!(propositionally_equivalent(&s, pre, want));
    let idle = &lowered["MarsRoverIdle"];
    let pre = idle
        .pre(
            &mut s,
            "MarsRoverIdle/ReactiveFallback/ReactiveSequence[2]/Idle",
        )
        .unwrap();
    assert!(propositionally_equivalent(&s, pre, want));
    // The failing tree reaches Hibernate only without lowpower.
    let failing = &lowered["MarsRover"];
    let hib = "MarsRover/ReactiveFallback/ReactiveSequence[1]/Hibernate";
    assert_eq!(failing.node(hib).unwrap().label, "Hibernate");
    let pre = failing.pre(&mut s, hib).unwrap();
    let want = p(&mut s, "!lowpower & storm");
    assert!(propositionally_equivalent(&s, pre, want));

    let g = lowered["G"].behavior();
    let data = p(&mut s, "data");
    assert!(propositionally_equivalent(&s, g.success, data));
    assert!(propositionally_equivalent(&s, g.failure, FALSE_F));
    let refined = &lowered["MarsRoverRefined"];
    let (rb, fb) = (refined.behavior(), fixed.behavior());
    assert!(propositionally_equivalent(&s, rb.success, fb.success));
    assert!(propositionally_equivalent(&s, rb.failure, fb.failure));
    let inner = "MarsRoverRefined/ReactiveFallback/ReactiveSequence[2]/G/ReactiveFallback/\
                 ReactiveSequence/ReactiveFallback[1]/Inverter/IsBroken";
    let n = refined.node(inner).unwrap();
    assert_eq!(n.tree, "G");
    assert!(n.pos.file.ends_with("get_data.xml"));
    let pre = refined.pre(&mut s, inner).unwrap();
    // Reached when the storm and lowpower branches fail, there is no data,
    // and the sample branch succeeded (which needs a sample: Place never
    // succeeds).
    let want = p(&mut s, "!storm & !lowpower & !data & sample");
    assert!(propositionally_equivalent(&s, pre, want));
}

const FALSE_F: F = crate::ltl::FALSE;

/// Every shared case lowers strictly (each leaf has a contract).
#[test]
fn lowers_the_shared_cases() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/cases");
    let Ok(cases) = std::fs::read_dir(&dir) else {
        eprintln!("no shared cases at {}; skipped", dir.display());
        return;
    };
    let mut n = 0;
    for case in cases {
        let path = case.unwrap().path().join("btltl.toml");
        let mut s = Store::new();
        let project = Project::load(&path, &mut s).unwrap();
        let c = project.manifest.contracts.behaviors();
        for spec in &project.manifest.specs {
            let l = lower(&mut s, &project.forest, &c, &spec.tree.value, &strict())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(l.behavior().is_propositional(&s));
            n += 1;
        }
    }
    assert!(n > 10);
}

/// Differential check against the shared cases' independent verdicts: sample
/// random lassos that are logical runs of the lowered tree and of its
/// environment; none may violate a spec whose expected verdict is `holds`
/// (such a word would be a counterexample the reference says cannot exist,
/// so our behavior would be weaker than the reference's). Specs expected to
/// fail are counted when a sampled word shows it, so the test is seen to have
/// teeth.
#[test]
fn sampled_logical_runs_agree_with_the_shared_verdicts() {
    use crate::ltl::lasso::evaluate_all;
    use crate::testing::{Rng, lasso};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/cases");
    let Ok(cases) = std::fs::read_dir(&dir) else {
        eprintln!("no shared cases at {}; skipped", dir.display());
        return;
    };
    let mut rng = Rng::new(2020);
    let (mut runs, mut holds_checked, mut fails_shown, mut fails_total) = (0, 0, 0, 0);
    for case in cases {
        let case = case.unwrap().path();
        let expected: BTreeMap<String, String> =
            serde_json::from_str(&std::fs::read_to_string(case.join("expected.json")).unwrap())
                .unwrap();
        let mut s = Store::new();
        let project = Project::load(&case.join("btltl.toml"), &mut s).unwrap();
        let c = project.manifest.contracts.behaviors();
        let envs = &project.manifest.contracts.environments;
        for spec in &project.manifest.specs {
            let verdict = expected[&spec.name].as_str();
            let l = lower(&mut s, &project.forest, &c, &spec.tree.value, &strict()).unwrap();
            let env = spec
                .environment
                .as_ref()
                .map_or(Behavior::new(FALSE_F, FALSE_F, TRUE), |e| {
                    envs[&e.value].behavior
                });
            let tree_runs = l.behavior().logical_runs(&mut s);
            let env_runs = env.logical_runs(&mut s);
            let both = s.and([tree_runs, env_runs]);
            let mut aps = s.aps_of(both);
            aps.extend(s.aps_of(spec.formula.formula));
            aps.sort_unstable();
            aps.dedup();
            let mut shown = false;
            for _ in 0..300 {
                let w = lasso(&mut rng, &aps, 3, 4);
                if !evaluate_all(&s, both, &w)[0] {
                    continue;
                }
                runs += 1;
                let ok = evaluate_all(&s, spec.formula.formula, &w)[0];
                match verdict {
                    "holds" => {
                        holds_checked += 1;
                        assert!(
                            ok,
                            "{}: spec {} holds per the reference, but this logical run of \
                             our behavior violates it: {w:?}",
                            case.display(),
                            spec.name
                        );
                    }
                    _ => shown |= !ok,
                }
            }
            if verdict == "fails" {
                fails_total += 1;
                fails_shown += usize::from(shown);
            }
        }
    }
    eprintln!(
        "{runs} sampled logical runs; {holds_checked} checked against `holds` specs; \
         {fails_shown} of {fails_total} failing specs shown failing by a sample"
    );
    assert!(holds_checked > 1000);
    assert!(fails_shown * 2 > fails_total);
}

/// `number_of_retries` is read: with 0, Nav2 (jazzy on) returns FAILURE
/// without ticking a child and humble ticks the first child once, so the
/// lowering chooses between the first child and a FAILURE that ticks
/// nothing; with 6 the recovery may run. The behaviors differ.
#[test]
fn recovery_node_reads_its_number_of_retries() {
    use crate::decide::{Limits, Verdict, entails};
    let mut text = String::from("<root>");
    for n in [0, 1, 2, 3, 6] {
        text.push_str(&format!(
            "<BehaviorTree ID=\"R{n}\"><RecoveryNode number_of_retries=\"{n}\"><A/><B/>\
             </RecoveryNode></BehaviorTree>"
        ));
    }
    text.push_str("</root>");
    let f = forest(&[("r.xml", &text)]);
    let mut s = Store::new();
    // A runs while c, fails otherwise unless a; B (the recovery) runs until b.
    let c = contracts(
        &mut s,
        &[("A", "a", "!a & !c", "true"), ("B", "b", "false", "true")],
    );
    let holds = |s: &mut Store, n: usize, assume: &str, claim: &str| -> bool {
        let l = lower(s, &f, &c, &format!("R{n}"), &Options::default()).unwrap();
        let b = l.behavior();
        let runs = b.logical_runs(s);
        let assume = p(s, assume);
        // `FAILS` in the claim: the root returns FAILURE at that instant.
        let failure = s.to_text(b.failure);
        let claim = p(s, &claim.replace("FAILS", &format!("({failure})")));
        let lhs = s.and2(runs, assume);
        match entails(s, lhs, claim, &Limits::default()).unwrap().verdict {
            Verdict::Unsat => true,
            Verdict::Sat(_) => false,
        }
    };
    // Without retries the recovery is never ticked; with them it is.
    let never = "G !\"R0/RecoveryNode/B@tick\"";
    assert!(holds(&mut s, 0, "true", never));
    let never6 = "G !\"R6/RecoveryNode/B@tick\"";
    assert!(!holds(&mut s, 6, "true", never6));
    // A fails, the recovery runs; then it succeeds while A would run (so
    // A runs after one recovery); then A fails again: the root fails at
    // instant 2 exactly when one retry was all it had.
    let word = "!a & !c & !b & X(b & c & !a) & XX(!a & !c & !b)";
    assert!(holds(&mut s, 1, word, "XX FAILS"));
    assert!(!holds(&mut s, 2, word, "XX FAILS"));
    assert!(!holds(&mut s, 6, word, "XX FAILS"));
    // With no retry at all it fails at once.
    assert!(holds(&mut s, 0, word, "FAILS"));
    assert!(!holds(&mut s, 1, word, "FAILS"));
    // Two rounds of the same: two retries are used up at instant 4.
    let word2 =
        "!a & !c & !b & X(b & c & !a) & XX(!a & !c & !b) & XXX(b & c & !a) & XXXX(!a & !c & !b)";
    assert!(holds(&mut s, 2, word2, "XXXX FAILS"));
    assert!(!holds(&mut s, 2, word2, "XX FAILS"));
    assert!(!holds(&mut s, 3, word2, "XXXX FAILS"));
}

/// `RetryUntilSuccessful` and `Repeat` count their attempts
/// (`retry_node.cpp`, `repeat_node.cpp`): a count below 1 answers at once
/// without ticking the child; a failure of an IDLE child returns RUNNING
/// (wake-up); a failure of a RUNNING child ticks it again in the same tick.
#[test]
fn retry_and_repeat_count_their_attempts() {
    use crate::decide::{Limits, Verdict, entails};
    let mut text = String::from("<root>");
    for n in ["0", "1", "2", "3", "-1"] {
        text.push_str(&format!(
            "<BehaviorTree ID=\"R{n}\"><RetryUntilSuccessful num_attempts=\"{n}\"><A/>\
             </RetryUntilSuccessful></BehaviorTree><BehaviorTree ID=\"P{n}\">\
             <Repeat num_cycles=\"{n}\"><A/></Repeat></BehaviorTree>"
        ));
    }
    text.push_str("</root>");
    let f = forest(&[("r.xml", &text)]);
    let mut s = Store::new();
    // A succeeds on a, runs on c, fails otherwise.
    let c = contracts(&mut s, &[("A", "a", "!a & !c", "true")]);
    let options = Options {
        tick: Tick::ExactlyOnce,
        ..Default::default()
    };
    let holds = |s: &mut Store, tree: &str, assume: &str, claim: &str| -> bool {
        let l = lower(s, &f, &c, tree, &options).unwrap();
        let b = l.behavior();
        let runs = b.logical_runs(s);
        let assume = p(s, assume);
        let (success, failure) = (s.to_text(b.success), s.to_text(b.failure));
        let claim = claim
            .replace("FAILS", &format!("({failure})"))
            .replace("SUCCEEDS", &format!("({success})"));
        let claim = p(s, &claim);
        let lhs = s.and2(runs, assume);
        match entails(s, lhs, claim, &Limits::default()).unwrap().verdict {
            Verdict::Unsat => true,
            Verdict::Sat(_) => false,
        }
    };
    // No attempt at all: the looping result at once, the child never ticked.
    assert!(holds(&mut s, "R0", "true", "G FAILS"));
    let l = lower(&mut s, &f, &c, "R0", &options).unwrap();
    let pre = l.pre(&mut s, "R0/RetryUntilSuccessful/A").unwrap();
    assert!(propositionally_equivalent(&s, pre, crate::ltl::FALSE));
    assert!(holds(&mut s, "P0", "true", "G SUCCEEDS"));
    // A child that fails at once: one failure per tick (the wake-up
    // RUNNING in between), so the root fails at instant n - 1.
    let failing = "G(!a & !c)";
    assert!(holds(&mut s, "R1", failing, "FAILS"));
    assert!(holds(&mut s, "R2", failing, "!FAILS & X FAILS"));
    assert!(holds(&mut s, "R3", failing, "!FAILS & X !FAILS & XX FAILS"));
    assert!(!holds(&mut s, "R3", failing, "X FAILS"));
    assert!(holds(&mut s, "R-1", failing, "G !FAILS"));
    let succeeding = "G a";
    assert!(holds(
        &mut s,
        "P3",
        succeeding,
        "!SUCCEEDS & X !SUCCEEDS & XX SUCCEEDS"
    ));
    assert!(holds(&mut s, "P-1", succeeding, "G !SUCCEEDS"));
    // A child that ran, then fails: it is ticked again in the same tick, so
    // two attempts go at instant 1.
    let ran = "(!a & c) & X G(!a & !c)";
    assert!(holds(&mut s, "R2", ran, "!FAILS & X FAILS"));
    assert!(holds(&mut s, "R3", ran, "!X FAILS & XX FAILS"));
    assert!(!holds(&mut s, "R3", ran, "!XX FAILS"));
    let ran_ok = "(!a & c) & X G a";
    assert!(holds(&mut s, "P3", ran_ok, "!X SUCCEEDS & XX SUCCEEDS"));
    // Different counts, different behaviors.
    let behavior = |s: &mut Store, tree: &str| {
        let l = lower(s, &f, &c, tree, &options).unwrap();
        l.behavior().logical_runs(s)
    };
    let (r2, r3) = (behavior(&mut s, "R2"), behavior(&mut s, "R3"));
    assert_ne!(s.to_text(r2), s.to_text(r3));
}

/// The exact `Parallel` (`parallel_node.cpp`): the check after each child
/// returns before the children after it are ticked, it reads the
/// remembered results, and `failure_count_ == FT` is an equality.
#[test]
fn parallel_returns_at_its_thresholds_in_child_order() {
    use crate::decide::{Limits, Verdict, entails};
    let tree = |id: &str, body: &str| format!("<BehaviorTree ID=\"{id}\">{body}</BehaviorTree>");
    let text = [
        tree(
            "P",
            "<Parallel success_count=\"1\" failure_count=\"2\"><A/><B/><C/></Parallel>",
        ),
        tree(
            "Z",
            "<Parallel success_count=\"2\" failure_count=\"0\"><A/><B/></Parallel>",
        ),
        tree(
            "H",
            "<Parallel success_count=\"2\" failure_count=\"2\"><A/><B/></Parallel>",
        ),
    ]
    .concat();
    let f = forest(&[("p.xml", &format!("<root>{text}</root>"))]);
    let mut s = Store::new();
    let c = contracts(
        &mut s,
        &[
            ("A", "a", "!a & fa", "true"),
            ("B", "b", "!b & fb", "true"),
            ("C", "c", "!c & fc", "true"),
        ],
    );
    let holds = |s: &mut Store, id: &str, claim: &str| -> bool {
        let l = lower(s, &f, &c, id, &Options::default()).unwrap();
        assert_eq!(l.exact.len(), 1, "{id}: one exact node");
        let b = l.behavior();
        let runs = b.logical_runs(s);
        let (succ, fail) = (s.to_text(b.success), s.to_text(b.failure));
        let claim = claim
            .replace("SUCC", &format!("({succ})"))
            .replace("FAIL", &format!("({fail})"));
        let claim = p(s, &claim);
        let ok = entails(s, runs, claim, &Limits::default()).unwrap().verdict;
        matches!(ok, Verdict::Unsat)
    };
    let fresh = "!\"P/Parallel/A@done\" & !\"P/Parallel/B@done\" & !\"P/Parallel/C@done\"";
    // Two failures fail it before C is ticked, whatever C would answer.
    let first = format!("G(({fresh} & !a & fa & !b & fb & c) -> FAIL)");
    assert!(holds(&mut s, "P", &first));
    // A's failure is remembered while B and C run: B's failure at the
    // next instant is the second.
    let remembered =
        format!("G(({fresh} & !a & fa & !b & !fb & !c & !fc) -> X((!b & fb & c) -> FAIL))");
    assert!(holds(&mut s, "P", &remembered));
    // A success returns at once; it is not the only way to SUCCESS.
    assert!(holds(&mut s, "P", &format!("G(({fresh} & a) -> SUCC)")));
    assert!(!holds(&mut s, "P", "G(SUCC -> a)"));
    // FT = 0: after the first child, its failure count is 0 (FAILURE) or
    // 1 (the second cannot make two successes): it always fails.
    assert!(holds(&mut s, "Z", "G FAIL"));
    // FT = 2 of 2 with M = 2: one failure makes success unreachable.
    let fresh = "!\"H/Parallel/A@done\" & !\"H/Parallel/B@done\"";
    assert!(holds(
        &mut s,
        "H",
        &format!("G(({fresh} & !a & fa) -> FAIL)")
    ));
    assert!(!holds(&mut s, "H", "G((!a & fa) -> FAIL)"));
    // BehaviorTree.CPP throws on a failure threshold above N.
    let body = "<Parallel failure_count=\"3\"><A/><B/></Parallel>";
    let f = forest(&[("e.xml", &format!("<root>{}</root>", tree("E", body)))]);
    let e = lower_err(&f, &c, "E");
    assert!(
        e.contains("failure threshold 3 is more than its 2 children") && e.contains("e.xml:1:"),
        "{e}"
    );
}

/// The catalogue's newer rows: a `Parallel` without thresholds (all must
/// succeed), `ParallelAll`'s `max_failures`, `Switch`'s cases, `Loop*`'s
/// `if_empty`, a `Sleep` that never fails; and their input errors.
#[test]
fn catalogue_rows_lower_as_documented() {
    use crate::decide::{Limits, Verdict, entails};
    let tree = |id: &str, body: &str| format!("<BehaviorTree ID=\"{id}\">{body}</BehaviorTree>");
    let text = [
        tree("P", "<Parallel><A/><B/></Parallel>"),
        tree("PA1", "<ParallelAll><A/><B/></ParallelAll>"),
        tree(
            "PA2",
            "<ParallelAll max_failures=\"2\"><A/><B/></ParallelAll>",
        ),
        tree(
            "S",
            "<Switch2 variable=\"{v}\" case_1=\"1\" case_2=\"2\"><A/><B/><C/></Switch2>",
        ),
        tree(
            "L",
            "<LoopInt queue=\"1;2\" if_empty=\"FAILURE\"><A/></LoopInt>",
        ),
        tree("Z", "<Sleep msec=\"10\"/>"),
    ]
    .concat();
    let f = forest(&[("c.xml", &format!("<root>{text}</root>"))]);
    let mut s = Store::new();
    let c = contracts(
        &mut s,
        &[
            ("A", "a", "!a & fa", "true"),
            ("B", "b", "!b & fb", "true"),
            ("C", "c", "!c & fc", "true"),
        ],
    );
    // `claim` holds on every logical run of tree `id` (`SUCC`/`FAIL` = its
    // success/failure formulas).
    let holds = |s: &mut Store, id: &str, claim: &str| -> bool {
        let l = lower(s, &f, &c, id, &Options::default()).unwrap();
        let b = l.behavior();
        let runs = b.logical_runs(s);
        let (succ, fail) = (s.to_text(b.success), s.to_text(b.failure));
        let claim = claim
            .replace("SUCC", &format!("({succ})"))
            .replace("FAIL", &format!("({fail})"));
        let claim = p(s, &claim);
        let ok = entails(s, runs, claim, &Limits::default()).unwrap().verdict;
        matches!(ok, Verdict::Unsat)
    };
    // A Parallel without thresholds succeeds only when both do (the
    // default -1 is "all"), and one failure fails it.
    assert!(holds(&mut s, "P", "G(SUCC -> \"P/Parallel/A@done\" | a)"));
    assert!(!holds(&mut s, "P", "G !SUCC"));
    // ParallelAll completes only when both have: one failure fails it
    // with the default max_failures, two are needed with 2.
    // (`fresh`: neither child recalled.)
    let fresh = |t: &str| format!("!\"{t}/ParallelAll/A@done\" & !\"{t}/ParallelAll/B@done\"");
    let (f1, f2) = (fresh("PA1"), fresh("PA2"));
    assert!(holds(
        &mut s,
        "PA1",
        &format!("G(({f1} & !a & fa & b) -> FAIL)")
    ));
    assert!(!holds(
        &mut s,
        "PA2",
        &format!("G(({f2} & !a & fa & b) -> FAIL)")
    ));
    assert!(holds(
        &mut s,
        "PA2",
        &format!("G(({f2} & !a & fa & b) -> SUCC)")
    ));
    let running = format!("G(({f1} & a & !b & !fb) -> !SUCC & !FAIL)");
    assert!(holds(&mut s, "PA1", &running));
    // A Switch answers as the child of the chosen case.
    assert!(holds(&mut s, "S", "G(\"S/Switch2@case1\" -> (SUCC <-> a))"));
    assert!(holds(
        &mut s,
        "S",
        "G(!\"S/Switch2@case1\" & !\"S/Switch2@case2\" -> (SUCC <-> c))"
    ));
    // A Loop never succeeds with if_empty FAILURE, and fails on an empty
    // queue without ticking its child.
    assert!(holds(&mut s, "L", "G !SUCC"));
    assert!(!holds(&mut s, "L", "G(FAIL -> !a & fa)"));
    assert!(holds(&mut s, "L", "G(\"L/LoopInt@empty\" -> FAIL)"));
    // Sleep never fails.
    assert!(holds(&mut s, "Z", "G !FAIL"));
    // Input errors, at the node.
    for (body, want) in [
        (
            "<ParallelAll max_failures=\"3\"><A/><B/></ParallelAll>",
            "max_failures 3 is more than its 2 children",
        ),
        (
            "<ParallelAll max_failures=\"{k}\"><A/><B/></ParallelAll>",
            "not an integer literal",
        ),
        (
            "<Switch3 variable=\"{v}\"><A/><B/></Switch3>",
            "Switch3 needs 4 children (3 cases and the default), and E/Switch3 has 2",
        ),
    ] {
        let f = forest(&[("e.xml", &format!("<root>{}</root>", tree("E", body)))]);
        let e = lower_err(&f, &c, "E");
        assert!(e.contains(want) && e.contains("e.xml:1:"), "{body}: {e}");
    }
}

#[test]
fn display_paths_use_names_no_sibling_shares() {
    let f = forest(&[(
        "a.xml",
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveSequence name="Top">
    <ReactiveFallback name="Twice"><A name="own"/><B/></ReactiveFallback>
    <ReactiveFallback name="Twice"><C/></ReactiveFallback>
    <D name="E"/>
    <E name="with space"/>
    <F name="a/b"/>
  </ReactiveSequence>
</BehaviorTree></root>"#,
    )]);
    let mut s = Store::new();
    let l = lower(&mut s, &f, &BTreeMap::new(), "Main", &Options::default()).unwrap();
    let shown = l.display_paths();
    let get = |p: &str| shown.get(p).cloned().unwrap_or_else(|| p.to_string());
    assert_eq!(get("Main/ReactiveSequence"), "Main/Top");
    // Two siblings named alike keep their IDs; their children follow their
    // parent's display.
    assert_eq!(
        get("Main/ReactiveSequence/ReactiveFallback[0]"),
        "Main/Top/ReactiveFallback[0]"
    );
    assert_eq!(
        get("Main/ReactiveSequence/ReactiveFallback[0]/A"),
        "Main/Top/ReactiveFallback[0]/own"
    );
    // A name that is a sibling's segment, or has a space, is not used; a
    // slash is escaped.
    assert_eq!(get("Main/ReactiveSequence/D"), "Main/Top/D");
    assert_eq!(get("Main/ReactiveSequence/E"), "Main/Top/E");
    assert_eq!(get("Main/ReactiveSequence/F"), "Main/Top/a%2Fb");
    // Rewriting text: a path, its hidden propositions and its descendants;
    // a longer ID that merely starts alike is left alone.
    let text = "at Main/ReactiveSequence/F@s, Main/ReactiveSequence/ReactiveFallback[1]/C and Main/ReactiveSequenceX";
    assert_eq!(
        crate::report::with_display_paths(text, &shown),
        "at Main/Top/a%2Fb@s, Main/Top/ReactiveFallback[1]/C and Main/ReactiveSequenceX"
    );
}

/// A status atom below a child ticked twice in one instant reads the node's
/// last tick of the instant, in whichever pass: a node that only the first
/// pass ticks keeps that pass's answer.
#[test]
fn status_atoms_read_the_last_tick_below_a_child_ticked_twice() {
    use crate::decide::{Limits, Verdict, entails};
    let f = forest(&[(
        "r.xml",
        r#"<root BTCPP_format="4"><BehaviorTree ID="T"><RecoveryNode number_of_retries="1">
             <Sequence><A/><B/></Sequence><C/></RecoveryNode></BehaviorTree></root>"#,
    )]);
    let mut s = Store::new();
    // A succeeds on a, fails on !a & x; B runs on c, fails otherwise unless b;
    // C (the recovery) succeeds on y.
    let c = contracts(
        &mut s,
        &[
            ("A", "a", "!a & x", "true"),
            ("B", "b", "!b & !c", "true"),
            ("C", "y", "!y", "true"),
        ],
    );
    let options = Options {
        tick: Tick::ExactlyOnce,
        ..Default::default()
    };
    let l = lower(&mut s, &f, &c, "T", &options).unwrap();
    let b = l.behavior();
    let runs = b.logical_runs(&mut s);
    // Instant 0: A succeeds, B runs. Instant 1: B fails, the recovery
    // succeeds, and the Sequence, ticked again from its first child, fails
    // at A: B is ticked in the first pass only.
    let word = p(&mut s, "a & !b & c & X(!a & x & !b & !c & y)");
    let holds = |s: &mut Store, claim: &str| -> bool {
        let claim = p(s, claim);
        let defs = l.status_definitions(s, &[claim]).unwrap();
        assert!(defs.notes.is_empty(), "{:?}", defs.notes);
        let lhs = s.and([runs, word, defs.formula]);
        match entails(s, lhs, claim, &Limits::default()).unwrap().verdict {
            Verdict::Unsat => true,
            Verdict::Sat(_) => false,
        }
    };
    assert!(holds(&mut s, "\"B:running\" & X \"B:failure\""));
    assert!(holds(
        &mut s,
        "X (\"B:ticked\" & \"A:failure\" & \"C:success\")"
    ));
    assert!(holds(&mut s, "X \"T:failure\""));
    assert!(!holds(&mut s, "X \"B:running\""));
}

/// A reactive node of `n` leaves without contracts.
fn wide(kind: &str, n: usize) -> Forest {
    let leaves: String = (0..n).map(|i| format!("<L{i}/>")).collect();
    let text = format!(
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main"><{kind}>{leaves}</{kind}></BehaviorTree></root>"#
    );
    forest(&[("wide.xml", &text)])
}

#[test]
fn a_wide_reactive_node_lowers_in_near_linear_space() {
    // Each child's tick condition names all of its left siblings: built for
    // every child, n children make conditions of 1, 2, ..., n operands.
    // They are built on demand instead (`Lowerer::defer_child`), and the
    // balanced fold keeps the behavior at n log n.
    for kind in ["ReactiveFallback", "ReactiveSequence"] {
        let operands = |n: usize| {
            let mut s = Store::new();
            lower(
                &mut s,
                &wide(kind, n),
                &BTreeMap::new(),
                "Main",
                &Options::default(),
            )
            .unwrap();
            s.operand_count() as f64
        };
        let (small, large) = (operands(1000), operands(4000));
        // n log n grows 4.8 times from 1,000 to 4,000; n² 16 times.
        assert!(large / small < 6.0, "{kind}: {small} -> {large} operands");
    }
}

#[test]
fn a_deferred_tick_condition_is_the_step_its_parent_adds() {
    // Every child's tick condition and definition, built on demand, is
    // the precondition within its parent, as for a stateful child.
    let f = forest(&[(
        "a.xml",
        r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveFallback>
    <ReactiveSequence><A/><Inverter><B/></Inverter><C/></ReactiveSequence>
    <IfThenElse><A/><B/><C/></IfThenElse>
    <Sequence><A/><B/><RetryUntilSuccessful num_attempts="2"><C/></RetryUntilSuccessful></Sequence>
    <C/>
  </ReactiveFallback>
</BehaviorTree></root>"#,
    )]);
    let mut s = Store::new();
    let l = lower(&mut s, &f, &BTreeMap::new(), "Main", &Options::default()).unwrap();
    let mut deferred = 0;
    for p in 0..l.composition.len() {
        let Some(parent) = l.composition.part(p).parent else {
            continue;
        };
        if l.tick_local[p].is_some() {
            continue;
        }
        deferred += 1;
        let local = l.tick_local(&mut s, p);
        // (The store flattens conjunctions: the precondition from the root
        // is the parent's with this one step added.)
        let above = crate::behavior::pre::pre(&mut s, &l.composition, parent);
        let whole = crate::behavior::pre::pre(&mut s, &l.composition, p);
        assert_eq!(s.and2(above, local), whole, "{}", l.nodes[p].path);
        let own = s.ap(&tick_name(&l.nodes[parent].path));
        let child = s.ap(&tick_name(&l.nodes[p].path));
        let when = s.and2(own, local);
        let iff = s.equiv(child, when);
        let def = s.globally(iff);
        assert_eq!(l.tick_def(&mut s, p), def, "{}", l.nodes[p].path);
    }
    assert!(deferred >= 8, "{deferred} deferred children");
}

#[test]
fn what_the_lowering_reads_is_recorded_and_nothing_else_changes_it() {
    // Every read goes through `view::View`, which records it: the lowered
    // tree's and inlined SubTrees' IDs, every contract key consulted (the
    // instance range `ID[` included) and the models asked about.
    let f = forest(&[
        (
            "a.xml",
            r#"<root BTCPP_format="4"><BehaviorTree ID="Main">
  <ReactiveSequence><Move goal="a"/><SubTree ID="Inner"/><Seen/><Iface/></ReactiveSequence>
</BehaviorTree>
<BehaviorTree ID="Inner"><ReactiveFallback><Check/><Move goal="b"/></ReactiveFallback></BehaviorTree>
<BehaviorTree ID="Iface"><AlwaysSuccess/></BehaviorTree>
<BehaviorTree ID="Unused"><Move/></BehaviorTree></root>"#,
        ),
        (
            // (A model in the tree's own file is read with the file.)
            "models.xml",
            r#"<root BTCPP_format="4"><TreeNodesModel><Condition ID="Seen"/></TreeNodesModel></root>"#,
        ),
    ]);
    let mut s = Store::new();
    let mut cs = contracts(
        &mut s,
        &[
            ("Move[goal=a]", "at_a", "false", "F at_a"),
            ("Move", "moved", "false", "true"),
            ("Check", "ok", "!ok", "true"),
            ("Iface", "true", "false", "true"),
            ("Other", "x", "false", "true"),
        ],
    );
    let l = lower(&mut s, &f, &cs, "Main", &Options::default()).unwrap();
    let set = |xs: &[&str]| xs.iter().map(|x| x.to_string()).collect::<BTreeSet<_>>();
    assert_eq!(
        l.reads.contracts,
        set(&[
            "Check",
            "Check[",
            "Iface",
            "Inner",
            "Move",
            "Move[",
            "Move[goal=a]",
            "Seen",
            "Seen["
        ])
    );
    assert_eq!(
        l.reads.trees,
        set(&["Check", "Iface", "Inner", "Main", "Move", "Seen"])
    );
    assert_eq!(l.reads.models, set(&["Seen"]));
    // A contract outside the reads changes nothing; one inside does.
    let before = l.composition.behavior();
    let other = p(&mut s, "y");
    cs.get_mut("Other").unwrap().success = other;
    let again = lower(&mut s, &f, &cs, "Main", &Options::default()).unwrap();
    assert_eq!(again.composition.behavior(), before);
    cs.get_mut("Check").unwrap().success = other;
    let changed = lower(&mut s, &f, &cs, "Main", &Options::default()).unwrap();
    assert_ne!(changed.composition.behavior(), before);
}
