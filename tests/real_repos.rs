//! Real repository layouts: Nav2's navigator trees, one application per
//! file and most of them `MainTree`, check under one manifest with `trees =
//! ["behavior_trees/*.xml"]`; specs name `FILE#ID` (or `FILE` alone), a bare
//! ID that several files define is an error listing them, and `exclude`
//! leaves files out.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

/// A scratch project holding every Nav2 file of the shared corpus (humble,
/// foxy and main copies side by side) in `behavior_trees/`, with `manifest`.
fn nav2_layout(name: &str, manifest: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-repos-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let trees = dir.join("behavior_trees");
    std::fs::create_dir_all(&trees).unwrap();
    let corpus =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus/ros-navigation__navigation2");
    let mut copied = 0;
    for e in std::fs::read_dir(&corpus).unwrap() {
        let e = e.unwrap();
        if e.path().extension().is_some_and(|x| x == "xml") {
            std::fs::copy(e.path(), trees.join(e.file_name())).unwrap();
            copied += 1;
        }
    }
    assert!(copied >= 30, "only {copied} Nav2 files in the corpus");
    std::fs::write(dir.join("btltl.toml"), manifest).unwrap();
    dir
}

const HUMBLE_FOLLOW: &str =
    "behavior_trees/nav2_bt_navigator__behavior_trees__follow_point@humble.xml";
const MAIN_FOLLOW: &str = "behavior_trees/nav2_bt_navigator__behavior_trees__follow_point.xml";

fn run(dir: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_btltl"))
        .args(["check", "--no-cache", "--quiet"])
        .arg(dir)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code().unwrap(), text)
}

#[test]
fn many_main_trees_check_under_one_manifest() {
    let manifest = format!(
        "[project]\ntrees = [\"behavior_trees/*.xml\"]\n\n\
         [[specs]]\nname = \"humble-follow\"\ntree = \"{HUMBLE_FOLLOW}#MainTree\"\nformula = \"G (p | !p)\"\n\n\
         [[specs]]\nname = \"humble-follow-by-file\"\ntree = \"{HUMBLE_FOLLOW}\"\nformula = \"G (p | !p)\"\n\n\
         [[specs]]\nname = \"main-follow\"\ntree = \"{MAIN_FOLLOW}#FollowPoint\"\nformula = \"G (p | !p)\"\n"
    );
    let dir = nav2_layout("many", &manifest);
    let (code, json) = common::check_json(&dir);
    assert_eq!(code, 0, "{json}");
    let st = common::statuses(&json);
    for id in [
        "spec:humble-follow",
        "spec:humble-follow-by-file",
        "spec:main-follow",
    ] {
        assert_eq!(st[id], "holds", "{id}: {json}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bare_id_defined_in_many_files_is_an_error_listing_them() {
    let manifest = "[project]\ntrees = [\"behavior_trees/*.xml\"]\n\n\
                    [[specs]]\nname = \"which\"\ntree = \"MainTree\"\nformula = \"G (p | !p)\"\n";
    let dir = nav2_layout("bare", manifest);
    let (code, text) = run(&dir);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("btltl.toml:6:8"), "{text}");
    assert!(text.contains("\"MainTree\" is defined in"), "{text}");
    assert!(
        text.contains(&format!("{HUMBLE_FOLLOW}#MainTree")),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn excluded_files_are_not_read() {
    // Without the humble and foxy copies and the docking example, no file
    // defines MainTree, and FollowPoint is named by its ID.
    let manifest = "[project]\ntrees = [\"behavior_trees/*.xml\"]\n\
                    exclude = [\"behavior_trees/*@*.xml\", \"behavior_trees/nav2_docking*\"]\n\n\
                    [[specs]]\nname = \"follow\"\ntree = \"FollowPoint\"\nformula = \"G (p | !p)\"\n";
    let dir = nav2_layout("exclude", manifest);
    let (code, json) = common::check_json(&dir);
    assert_eq!(code, 0, "{json}");
    assert_eq!(common::statuses(&json)["spec:follow"], "holds");
    // The excluded files' trees are not there at all.
    let manifest = "[project]\ntrees = [\"behavior_trees/*.xml\"]\n\
                    exclude = [\"behavior_trees/*@*.xml\", \"behavior_trees/nav2_docking*\"]\n\n\
                    [[specs]]\nname = \"main\"\ntree = \"MainTree\"\nformula = \"G (p | !p)\"\n";
    std::fs::write(dir.join("btltl.toml"), manifest).unwrap();
    let (code, text) = run(&dir);
    assert_eq!(code, 2, "{text}");
    assert!(
        text.contains("no BehaviorTree with ID \"MainTree\""),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn battery() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/battery")
}

/// A scratch copy of `fixtures/battery` with its manifest's instance
/// contracts replaced by `contracts`.
fn battery_with(name: &str, contracts: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("btltl-battery-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    common::copy_dir(&battery(), &dir);
    let manifest = std::fs::read_to_string(dir.join("btltl.toml")).unwrap();
    let start = manifest
        .find("[contracts.\"IsBatteryLow[name=Critical]\"]")
        .unwrap();
    let end = manifest.find("[contracts.Stop]").unwrap();
    let manifest = format!("{}{contracts}\n{}", &manifest[..start], &manifest[end..]);
    std::fs::write(dir.join("btltl.toml"), manifest).unwrap();
    dir
}

#[test]
fn instance_contracts_tell_two_battery_checks_apart() {
    let (code, json) = common::check_json(&battery());
    assert_eq!(code, 1, "{json}");
    let st = common::statuses(&json);
    assert_eq!(st["spec:only-follows-or-stops"], "fails", "{json}");
    assert_eq!(st["spec:no-charging-when-critical"], "holds", "{json}");
    // One contract for both: they always agree, and the wrong claim is
    // proved (GoCharge is never reached).
    let shared = battery_with(
        "shared",
        "[contracts.IsBatteryLow]\ncondition = \"battery_low\"\n",
    );
    let (_, json) = common::check_json(&shared);
    assert_eq!(
        common::statuses(&json)["spec:only-follows-or-stops"],
        "holds",
        "{json}"
    );
    let _ = std::fs::remove_dir_all(&shared);
}

#[test]
fn instance_contracts_that_tie_or_do_not_parse_are_errors() {
    let tie = battery_with(
        "tie",
        "[contracts.\"IsBatteryLow[name=Critical]\"]\ncondition = \"a\"\n\n\
         [contracts.\"IsBatteryLow[min_battery=0.2]\"]\ncondition = \"b\"\n",
    );
    let (code, text) = run(&tie);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("tree.xml:8:9"), "{text}");
    assert!(text.contains("matches the contracts"), "{text}");
    // The more specific one wins instead of tying.
    let specific = battery_with(
        "specific",
        "[contracts.\"IsBatteryLow[name=Critical, min_battery=0.2]\"]\ncondition = \"below_20\"\n\n\
         [contracts.\"IsBatteryLow[min_battery=0.2]\"]\ncondition = \"b\"\n\n\
         [contracts.IsBatteryLow]\ncondition = \"below_50\"\n",
    );
    let (code, json) = common::check_json(&specific);
    assert_eq!(code, 1, "{json}");
    assert_eq!(
        common::statuses(&json)["spec:no-charging-when-critical"],
        "holds",
        "{json}"
    );
    let bad = battery_with(
        "bad",
        "[contracts.\"IsBatteryLow[min_battery]\"]\ncondition = \"a\"\n",
    );
    let (code, text) = run(&bad);
    assert_eq!(code, 2, "{text}");
    assert!(text.contains("is not attribute=value"), "{text}");
    for d in [tie, specific, bad] {
        let _ = std::fs::remove_dir_all(d);
    }
}
