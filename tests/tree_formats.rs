//! Trees in BehaviorTree.CPP v4 XML (`tree show --format btcpp`, `--tree FILE.xml`): the
//! XML read by an independent parser (Python's `xml.etree`) against BT.CPP's rules, loaded
//! back into the same tree, and run as the same mission.

mod common;

use common::signnav;
use std::process::Command;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("signnav-trees-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn stdout_of(args: &[&str]) -> String {
    let out = signnav(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

/// Python's XML parser checks the file the way BT.CPP reads it: version 4, the main tree
/// there, every node a built-in or declared in the TreeNodesModel; prints the count of
/// action and condition nodes the tree uses.
const CHECK: &str = r#"
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "root" and root.get("BTCPP_format") == "4", root.attrib
main = root.get("main_tree_to_execute")
trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
assert main in trees, (main, list(trees))
model = {n.get("ID"): n.tag for n in root.find("TreeNodesModel")}
builtin = {"Sequence", "ReactiveSequence", "Fallback", "ReactiveFallback", "Inverter",
           "ForceSuccess", "Timeout", "Sleep", "IfThenElse", "SubTree"}
leaves = 0
for node in trees[main].iter():
    if node is trees[main]:
        continue
    assert node.tag in builtin or node.tag in model, "undeclared node " + node.tag
    if model.get(node.tag) in ("Action", "Condition"):
        leaves += 1
    if node.tag in ("Timeout", "Sleep"):
        assert node.get("msec", "").isdigit(), node.attrib
print(leaves)
"#;

#[test]
fn the_default_tree_as_btcpp_xml_passes_an_xml_parser_and_loads_back() {
    let dir = scratch("roundtrip");
    let xml = stdout_of(&["tree", "show", "--format", "btcpp"]);
    let file = dir.join("default.xml");
    std::fs::write(&file, &xml).unwrap();
    let checked = Command::new("python3")
        .args(["-c", CHECK])
        .arg(&file)
        .output()
        .expect("python3");
    assert!(
        checked.status.success(),
        "{}",
        String::from_utf8_lossy(&checked.stderr)
    );
    let json = stdout_of(&["tree", "show", "--format", "json"]);
    let actions = json.matches("\"Action\"").count();
    assert_eq!(
        String::from_utf8_lossy(&checked.stdout).trim(),
        actions.to_string()
    );
    // Loaded back it is the same tree, and DOT shows the same numbered actions.
    let file_arg = file.to_str().unwrap();
    assert_eq!(
        stdout_of(&["tree", "show", "--tree", file_arg, "--format", "json"]),
        json
    );
    assert_eq!(
        stdout_of(&["tree", "show", "--tree", file_arg]),
        stdout_of(&["tree", "show"])
    );
    // A mission run with the XML tree is the mission run with the default one.
    let mission = |tree: Option<&str>| {
        let mut args = vec![
            "mission",
            "--map",
            "maps/mall.geojson",
            "--goal",
            "Taxi Stand",
            "--seed",
            "4",
            "--report",
            "-",
        ];
        if let Some(t) = tree {
            args.extend(["--tree", t]);
        }
        stdout_of(&args)
    };
    assert_eq!(mission(Some(file_arg)), mission(None));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_xml_tree_with_an_unknown_node_is_refused_with_its_path() {
    let dir = scratch("unknown");
    let file = dir.join("bad.xml");
    std::fs::write(
        &file,
        "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\"><BehaviorTree ID=\"Main\">\
         <Sequence><ChooseGoal/><RetryUntilSuccessful num_attempts=\"3\"><FollowGoal/>\
         </RetryUntilSuccessful></Sequence></BehaviorTree></root>",
    )
    .unwrap();
    for args in [
        vec!["tree", "show", "--tree", file.to_str().unwrap()],
        vec![
            "mission",
            "--map",
            "maps/mall.geojson",
            "--goal",
            "Taxi Stand",
            "--tree",
            file.to_str().unwrap(),
        ],
    ] {
        let out = signnav(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("BehaviorTree[Main].Sequence[1].RetryUntilSuccessful: unknown node"),
            "{err}"
        );
    }
    // Not XML at all: a clear error, not a JSON parse message.
    std::fs::write(&file, "<root><BehaviorTree ID=\"x\"><Sequence>").unwrap();
    let out = signnav(&["tree", "show", "--tree", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("never closed"));
    let _ = std::fs::remove_dir_all(&dir);
}
