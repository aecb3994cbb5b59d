use super::*;
use crate::tree::Forest;

fn read(text: &str) -> Result<Document, InputError> {
    parse_document(text, &Arc::from("t.xml"))
}

const ROVER: &str = r#"<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="MarsRover">
  <include path="other.xml"/>
  <BehaviorTree ID="MarsRover">
    <ReactiveFallback name="top">
      <ReactiveSequence>
        <IsLowPower/>
        <UnfoldPanels speed="2"/>
      </ReactiveSequence>
      <ReactiveSequence>
        <Condition ID="IsStorm"/>
        <Action ID="Hibernate"/>
      </ReactiveSequence>
      <SubTree ID="GetAndSend" _autoremap="true"/>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="GetAndSend">
    <Sequence>
      <RetryUntilSuccessful num_attempts="3"><GetData/></RetryUntilSuccessful>
      <Parallel success_count="1" failure_count="{n}"><A/><B/></Parallel>
      <Inverter><SendData/></Inverter>
      <PipelineSequence><A/></PipelineSequence>
      <Custom><A/><B/></Custom>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="IsLowPower"/>
    <Action ID="UnfoldPanels"><input_port name="speed" default="1"/></Action>
  </TreeNodesModel>
</root>
"#;

#[test]
fn reads_trees_models_and_positions() {
    let doc = read(ROVER).unwrap();
    assert_eq!(doc.format.as_deref(), Some("4"));
    assert_eq!(doc.main_tree.as_deref(), Some("MarsRover"));
    assert_eq!(doc.includes.len(), 1);
    assert_eq!(doc.includes[0].path, "other.xml");
    assert_eq!(doc.trees.len(), 2);
    let m = doc.models.get("UnfoldPanels").unwrap();
    assert_eq!(m.category, Category::Action);
    assert_eq!(m.ports[0].name, "speed");
    assert_eq!(m.ports[0].default.as_deref(), Some("1"));

    let t = doc.tree("MarsRover").unwrap();
    assert_eq!((t.pos.line, t.pos.column), (4, 3));
    let paths: Vec<(&str, &Kind, usize, usize)> = t
        .nodes()
        .iter()
        .map(|n| (n.path.as_str(), &n.kind, n.pos.line, n.pos.column))
        .collect();
    let leaf = |id: &str, role| Kind::Leaf {
        id: id.into(),
        role,
    };
    assert_eq!(
        paths,
        vec![
            ("MarsRover/ReactiveFallback", &Kind::ReactiveFallback, 5, 5),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[0]",
                &Kind::ReactiveSequence,
                6,
                7
            ),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[0]/IsLowPower",
                &leaf("IsLowPower", LeafRole::Condition),
                7,
                9
            ),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[0]/UnfoldPanels",
                &leaf("UnfoldPanels", LeafRole::Action),
                8,
                9
            ),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[1]",
                &Kind::ReactiveSequence,
                10,
                7
            ),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[1]/IsStorm",
                &leaf("IsStorm", LeafRole::Condition),
                11,
                9
            ),
            (
                "MarsRover/ReactiveFallback/ReactiveSequence[1]/Hibernate",
                &leaf("Hibernate", LeafRole::Action),
                12,
                9
            ),
            (
                "MarsRover/ReactiveFallback/GetAndSend",
                &Kind::SubTree {
                    id: "GetAndSend".into()
                },
                14,
                7
            ),
        ]
    );
    let top = t.node(t.root());
    assert_eq!(top.instance_name(), Some("top"));
    let unfold = t.node(3);
    assert_eq!(unfold.attribute("speed"), Some("2"));
    assert_eq!(unfold.tag, "UnfoldPanels");
    let sub = t.node(7);
    assert_eq!(sub.attribute("_autoremap"), Some("true"));

    let g = doc.tree("GetAndSend").unwrap();
    let kinds: Vec<(&str, &Kind)> = g
        .nodes()
        .iter()
        .map(|n| (n.path.as_str(), &n.kind))
        .collect();
    assert_eq!(kinds[0], ("GetAndSend/Sequence", &Kind::Sequence));
    assert_eq!(
        kinds[1],
        (
            "GetAndSend/Sequence/RetryUntilSuccessful",
            &Kind::Decorator {
                id: "RetryUntilSuccessful".into()
            }
        )
    );
    assert_eq!(
        kinds[3],
        (
            "GetAndSend/Sequence/Parallel",
            &Kind::Parallel {
                success: Some(1),
                failure: None
            }
        )
    );
    assert_eq!(kinds[4].0, "GetAndSend/Sequence/Parallel/A");
    assert_eq!(kinds[6], ("GetAndSend/Sequence/Inverter", &Kind::Inverter));
    assert_eq!(
        kinds[8].1,
        &Kind::Control {
            id: "PipelineSequence".into()
        }
    );
    assert_eq!(
        kinds[10],
        (
            "GetAndSend/Sequence/Custom",
            &Kind::Control {
                id: "Custom".into()
            }
        )
    );
    let forest = Forest::new(vec![doc]).unwrap();
    assert_eq!(forest.main_trees(), ["MarsRover"]);
}

#[test]
fn groot_v3_form() {
    let doc = read(
        r#"<root main_tree_to_execute="BehaviorTree">
    <BehaviorTree ID="BehaviorTree">
        <ReactiveSequence>
            <Control ID="Fallback">
                <Decorator ID="Inverter"><Condition ID="IsObstacle" distance="1.0"/></Decorator>
                <SubTreePlus ID="Turn" __autoremap="1"/>
                <Decorator ID="MyDecorator"><Action ID="Back"/></Decorator>
            </Control>
            <Action ID="Forward"/>
        </ReactiveSequence>
    </BehaviorTree>
</root>"#,
    )
    .unwrap();
    assert_eq!(doc.format, None);
    let t = &doc.trees[0];
    let kinds: Vec<(&str, &Kind, &str)> = t
        .nodes()
        .iter()
        .map(|n| (n.path.as_str(), &n.kind, n.tag.as_str()))
        .collect();
    assert_eq!(
        kinds[1],
        (
            "BehaviorTree/ReactiveSequence/Fallback",
            &Kind::Fallback,
            "Control"
        )
    );
    assert_eq!(
        kinds[3],
        (
            "BehaviorTree/ReactiveSequence/Fallback/Inverter/IsObstacle",
            &Kind::Leaf {
                id: "IsObstacle".into(),
                role: LeafRole::Condition
            },
            "Condition"
        )
    );
    assert_eq!(kinds[4].1, &Kind::SubTree { id: "Turn".into() });
    assert_eq!(
        kinds[5].1,
        &Kind::Decorator {
            id: "MyDecorator".into()
        }
    );
}

fn error_of(text: &str) -> String {
    read(text).unwrap_err().to_string()
}

#[test]
fn errors_name_file_line_and_column() {
    assert_eq!(
        error_of("<root>\n  <BehaviorTree ID=\"A\">\n    <X>\n  </BehaviorTree>\n</root>"),
        "t.xml:4:3: malformed XML: expected 'X' tag, not 'BehaviorTree'"
    );
    assert_eq!(
        error_of("<root>\n  <BehaviorTree>\n    <X/>\n  </BehaviorTree>\n</root>"),
        "t.xml:2:3: <BehaviorTree> without an ID attribute"
    );
    assert_eq!(
        error_of("<root>\n <BehaviorTree ID=\"A\">\n  <X/>\n  <Y/>\n </BehaviorTree>\n</root>"),
        "t.xml:4:3: BehaviorTree \"A\" has 2 root nodes; it must have exactly one"
    );
    assert_eq!(
        error_of("<root>\n <BehaviorTree ID=\"A\"/>\n</root>"),
        "t.xml:2:2: BehaviorTree \"A\" has no root node"
    );
    assert_eq!(
        error_of(
            "<root><BehaviorTree ID=\"A\"><Sequence><SubTree/></Sequence></BehaviorTree></root>"
        ),
        "t.xml:1:38: <SubTree> without an ID attribute"
    );
    assert_eq!(
        error_of("<root><Behaviortree ID=\"A\"><X/></Behaviortree></root>"),
        "t.xml:1:7: unexpected element <Behaviortree> in <root> (expected <BehaviorTree>, \
         <TreeNodesModel> or <include>)"
    );
    assert_eq!(
        error_of("<bt/>"),
        "t.xml:1:1: expected a <root> element (BehaviorTree.CPP XML), found <bt>"
    );
    assert_eq!(
        error_of(
            "<root><BehaviorTree ID=\"A\"><Action ID=\"X\"><Y/></Action></BehaviorTree></root>"
        ),
        "t.xml:1:28: <Action> is a leaf (action or condition \"X\") but has child elements"
    );
    assert_eq!(
        error_of(
            "<root><BehaviorTree ID=\"A\"><X/></BehaviorTree>\n<BehaviorTree ID=\"A\"><X/></BehaviorTree></root>"
        ),
        "t.xml:2:1: BehaviorTree ID \"A\" is already defined at t.xml:1:7"
    );
    let deep = format!(
        "<root><BehaviorTree ID=\"A\">{}<X/>{}</BehaviorTree></root>",
        "<Inverter>".repeat(MAX_DEPTH + 1),
        "</Inverter>".repeat(MAX_DEPTH + 1)
    );
    assert!(error_of(&deep).contains("nested deeper than"));
    let e = read_file(Path::new("/nonexistent/x.xml")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/x.xml:1:1: cannot read file")
    );
}

/// Every BehaviorTree.CPP file of the shared corpus reads, every tree's paths are
/// unique, and every node's position points at its element's `<`.
#[test]
fn reads_the_shared_corpus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus");
    let Ok(repos) = std::fs::read_dir(&dir) else {
        eprintln!("no shared corpus at {}; skipped", dir.display());
        return;
    };
    let mut files = 0;
    let mut nodes = 0;
    for repo in repos {
        let repo = repo.unwrap().path();
        if !repo.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&repo).unwrap() {
            let f = f.unwrap().path();
            if f.extension().is_none_or(|e| e != "xml") {
                continue;
            }
            let text = std::fs::read_to_string(&f).unwrap();
            let doc = read_file(&f).unwrap_or_else(|e| panic!("{e}"));
            files += 1;
            let lines: Vec<&str> = text.lines().collect();
            for tree in &doc.trees {
                let mut paths: Vec<&str> = tree.nodes().iter().map(|n| n.path.as_str()).collect();
                let total = paths.len();
                paths.sort_unstable();
                paths.dedup();
                assert_eq!(paths.len(), total, "{}: duplicate paths", f.display());
                for n in tree.nodes() {
                    nodes += 1;
                    let line = lines[n.pos.line - 1];
                    let at: String = line.chars().skip(n.pos.column - 1).collect();
                    assert!(
                        at.starts_with(&format!("<{}", n.tag)),
                        "{}: {} at {}:{} is not <{}",
                        f.display(),
                        n.path,
                        n.pos.line,
                        n.pos.column,
                        n.tag
                    );
                }
            }
        }
    }
    assert!(files > 50, "only {files} corpus files");
    eprintln!("read {files} corpus files, {nodes} nodes");
}

#[test]
fn raw_less_than_in_an_attribute_is_read_as_tinyxml2_does_with_a_note() {
    // Two on one line, one in single quotes on the next; a `<` in a
    // comment, a CDATA section and a `>` in a value are left alone.
    let text = "<root BTCPP_format=\"4\"><!-- a < b --><BehaviorTree ID=\"M\">\
                <Sequence><Script code=\"x < 3 or y<2\"/>\n<Script code='z < 1' \
                other=\"a > b\"/><Script code=\"w\"/></Sequence></BehaviorTree></root>";
    let doc = parse_document(text, &Arc::from("lt.xml")).unwrap();
    let notes: Vec<String> = doc.notes.iter().map(|(p, _)| p.to_string()).collect();
    assert_eq!(notes, ["lt.xml:1:85", "lt.xml:1:93", "lt.xml:2:17"]);
    assert!(doc.notes[0].1.contains("write &lt;"));
    let tree = doc.tree("M").unwrap();
    let codes: Vec<&str> = tree
        .nodes()
        .iter()
        .filter_map(|n| n.attribute("code"))
        .collect();
    assert_eq!(codes, ["x < 3 or y<2", "z < 1", "w"]);
    // Positions after the `<` are where they are in the file.
    let third = tree
        .nodes()
        .iter()
        .find(|n| n.attribute("code") == Some("w"))
        .unwrap();
    assert_eq!(third.pos.to_string(), "lt.xml:2:37");
    // The content hash is of the file as written.
    assert_eq!(doc.content, content_hash("lt.xml", text));
    // Malformed XML is still refused, at its place.
    let bad = "<root><BehaviorTree ID=\"M\"><A code=\"x < 3\"></BehaviorTree></root>";
    let err = parse_document(bad, &Arc::from("bad.xml"))
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("bad.xml:1:"), "{err}");
}

/// The positions the reader computes are roxmltree's (`text_pos_at`), asked
/// in document order and out of it, on text with several lines, multi-byte
/// characters and tabs, and past the end.
#[test]
fn positions_are_roxmltree_s() {
    let text = "<root>\n\t<A é=\"ü\"/><B/>\n  <C>\u{1F600}<D/></C>\r\n<E/>\n</root>\n";
    let doc = roxmltree::Document::parse(text).unwrap();
    let positions = Positions::new(doc.input_text());
    let mut offsets: Vec<usize> = doc.descendants().map(|n| n.range().start).collect();
    offsets.extend([text.len(), text.len() + 10, 3]);
    for round in 0..2 {
        for &o in &offsets {
            let want = doc.text_pos_at(o);
            let got = positions.at(o);
            assert_eq!(
                got,
                (want.row as usize, want.col as usize),
                "offset {o}, round {round}"
            );
        }
        offsets.reverse();
    }
}
